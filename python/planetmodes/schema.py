"""The names, codes, labels and tolerances shared across planetmodes: the one source of each.

* Mode types (Section 3 of Eritenel & Parker 2009): `TYPES` in code order (0 RA, 1 TT,
  2 P, the codes of the Rust core's `types` arrays), `MIXED` for a mode below the purity
  threshold, `SHORT_CODES` (input aliases "RA", "TT", "P") and `SHORT_LABELS` (the
  table labels "R-A", "T-T", "P", "mixed").
* DOFs: `DOF_NAMES` (phi, theta, beta, x, y, z) per body, in matrix order (Eqs. 15-16),
  with the index of each (`PHI` ... `Z`).
* Bodies: `CENTRAL_MEMBERS` (sun, ring, carrier: bodies 0, 1, 2), then planets 1..p;
  `BODY_TABLES` the body tables of a config; `body_names(p)`.
* Held DOFs (constraints): the body-table keys `FIXED` (the whole body) and `FIXED_DOFS`
  (a list of `DOF_NAMES`), `HELD_KEYS` both.
* Tolerances of degenerate groups, read from the Rust core so that both sides agree:
  `GROUP_RTOL`, `GROUP_ATOL`, `SPLIT_TOL`.
* Units: `FIELD_UNITS`, the unit of every numeric config field in the config (SI; angles
  in deg; from the parameter table), and `UNIT_QUANTITIES`, what each unit measures;
  `field_unit(path)`.
* Mode numbering: `mode_number(index)` (0-based index -> the 1-based mode number of
  every table, record, label and CLI argument).
* Limits (the one place of every bound on a size or a value): the representable range
  of each kind of field (`QUANTITIES`, `FIELD_QUANTITY`, `field_range`), the planet and
  bearing counts, sample and sweep point counts, threads, picture resolution, file sizes
  and the memory budget of a result (`memory_budget`).
"""

from __future__ import annotations

import sys

from . import _core, parameters

__all__ = [
    "TYPES", "MIXED", "SHORT_CODES", "SHORT_LABELS", "short_label",
    "DOF_NAMES", "DOFS_PER_BODY", "PHI", "THETA", "BETA", "X", "Y", "Z",
    "CENTRAL_MEMBERS", "BODY_TABLES", "body_names", "body_index",
    "FIXED", "FIXED_DOFS", "HELD_KEYS",
    "GROUP_RTOL", "GROUP_ATOL", "SPLIT_TOL", "TIE", "BATCH_RTOL",
    "FIELD_UNITS", "UNIT_QUANTITIES", "field_unit", "mode_number",
    "QUANTITIES", "FIELD_QUANTITY", "field_range", "field_bounds", "MAX_PLANETS", "MAX_BEARINGS",
    "MAX_SAMPLES", "MAX_SWEEP_POINTS", "MAX_DPI", "MAX_FRAMES", "MAX_CONFIG_BYTES", "MAX_STUDY_META_BYTES",
    "MAX_NESTING", "MEMORY_FRACTION", "machine_threads", "memory_budget",
]

# ---- mode types ----------------------------------------------------------------------------
TYPES = ("rotational-axial", "translational-tilting", "planet")
"""Mode type names; a type's code (as in the core's `types` arrays) is its index."""
MIXED = "mixed"
"""The label of a mode whose best purity is below the threshold."""
SHORT_CODES = {"RA": TYPES[0], "TT": TYPES[1], "P": TYPES[2]}
"""Short codes accepted wherever a type is named (`classify.canonical_type`)."""
SHORT_LABELS = {TYPES[0]: "R-A", TYPES[1]: "T-T", TYPES[2]: "P", MIXED: "mixed"}
"""Labels of the types in tables and figures, as in the paper's Table 2."""


def short_label(mode_type: str) -> str:
    """The short label of a type name ("rotational-axial" -> "R-A"); other text unchanged."""
    return SHORT_LABELS.get(mode_type, mode_type)


# ---- degrees of freedom --------------------------------------------------------------------
DOF_NAMES = ("phi", "theta", "beta", "x", "y", "z")
"""Per body, in matrix order: rotations about and translations along the body's basis."""
DOFS_PER_BODY = len(DOF_NAMES)
PHI, THETA, BETA, X, Y, Z = range(DOFS_PER_BODY)

# ---- bodies --------------------------------------------------------------------------------
CENTRAL_MEMBERS = ("sun", "ring", "carrier")
"""Bodies 0, 1, 2; planet i (1-based) is body 2 + i."""
BODY_TABLES = CENTRAL_MEMBERS + ("planet",)
"""The body tables of a config, in body order (the planet table stands for planets 1..p)."""


def body_names(planets: int) -> list[str]:
    """["sun", "ring", "carrier", "planet1", ..., "planet<p>"]: the bodies in matrix order."""
    return list(CENTRAL_MEMBERS) + [f"planet{i + 1}" for i in range(planets)]


def body_index(table: str, planet: int | None = None) -> int:
    """Matrix-order index of a body: a central member by name, or planet `planet` (1-based)
    of the "planet" table."""
    if table in CENTRAL_MEMBERS:
        return CENTRAL_MEMBERS.index(table)
    if table == "planet" and planet is not None and planet >= 1:
        return len(CENTRAL_MEMBERS) - 1 + planet
    raise ValueError(f"body: expected one of {list(CENTRAL_MEMBERS)} or 'planet' with a planet "
                     f"number >= 1, got {table!r}, planet {planet!r}")


# ---- held DOFs (constraints) ---------------------------------------------------------------
FIXED = "fixed"
"""Body-table key: ``fixed = true`` holds all six DOFs of the body exactly (q = 0 against
ground, for a planet too: a constraint, removed from the eigenproblem, not a stiff spring)."""
FIXED_DOFS = "fixed_dofs"
"""Body-table key: the list of the body's DOFs held exactly (names of `DOF_NAMES`)."""
HELD_KEYS = (FIXED, FIXED_DOFS)
"""The keys of a body table (and of a planet override) that hold DOFs."""


# ---- tolerances (from the Rust core) -------------------------------------------------------
GROUP_RTOL: float = _core.GROUP_RTOL
"""Relative eigenvalue tolerance of a degenerate group: ascending neighbours l_i, l_{i+1}
belong together when l_{i+1} - l_i <= GROUP_RTOL |l_{i+1}| + GROUP_ATOL max|l|."""
GROUP_ATOL: float = _core.GROUP_ATOL
"""Absolute part of the group tolerance, a fraction of the largest |eigenvalue| (it
groups the rigid-body zeros)."""
BATCH_RTOL: float = _core.BATCH_RTOL
"""Default relative error bound a batch (`solve_batch`, Monte Carlo, sweeps) asks of every
eigenvalue: per sample, the fast path's result stands when its bound eps * lambda_max /
lambda_min is within it, otherwise the accurate factored path solves the sample."""
SPLIT_TOL: float = _core.SPLIT_TOL
"""A degenerate group is split into pure-type blocks only when its type content is this
close to whole numbers of modes."""
TIE: float = _core.TIE
"""Entries within this relative distance of the largest count as tied (the pivot rule of
the canonical degenerate bases, `classify.canonical_shapes`)."""


# ---- units of the config fields ------------------------------------------------------------
FIELD_UNITS = {p.name: p.unit for p in parameters.TABLE}
"""Unit of each numeric config field as the config holds it (SI, angles in degrees), by
field name (the last part of its path), from the parameter table (`parameters.TABLE`).
Quantity strings in a config ("6.19 kN/um") are converted to these units
(`planetmodes.units`)."""
UNIT_QUANTITIES = {
    "deg": "angle", "m": "length", "kg": "mass", "kg m^2": "moment of inertia",
    "N/m": "translational stiffness", "N m/rad": "rotational stiffness",
}
"""What each unit of `FIELD_UNITS` measures, for messages."""


def field_unit(path: str) -> str:
    """The config unit of a field or parameter path ("sun.bearings[0].radial@2" -> "N/m");
    "" for anything else."""
    field = str(path).partition("@")[0].rsplit(".", 1)[-1]
    return FIELD_UNITS.get(field, "")


# ---- mode numbering --------------------------------------------------------------------------
def mode_number(index: int) -> int:
    """The mode number (1-based: tables, records, labels, CLI arguments) of a 0-based array
    index; mode k is column k - 1 of `Modes.shapes` and entry k - 1 of every array."""
    return int(index) + 1


# ---- limits --------------------------------------------------------------------------------
# The bounds below are far outside any real planetary gear and keep every product the
# solvers form finite: the scaled stiffness K_ij / sqrt(M_i M_j) is at most about
# 1e20 N/m * (1e3 m)^2 / 1e-12 kg m^2 = 1e38, its square 1e76 (double precision ends
# near 1e308), and no mass or inertia is small enough to divide into an overflow.
QUANTITIES = {  # kind of field -> (low, high), both ends included, in the field's unit
    "mass": (1e-12, 1e12),                  # kg
    "inertia": (1e-12, 1e12),               # kg m^2
    "radius": (1e-6, 1e3),                  # m
    "position": (-1e3, 1e3),                # m
    "stiffness": (0.0, 1e20),               # N/m
    "rotational stiffness": (0.0, 1e20),    # N m/rad
    "planet angle": (-720.0, 720.0),        # deg
}
"""The representable range of each kind of numeric field (units: `FIELD_UNITS`). Planet
angles are bounded to two turns either way so that every angle keeps ~1e-13 deg of
resolution (at 1e20 deg a double cannot tell 0 from 280 deg): the model and the tuned
test then see the same geometry."""
FIELD_QUANTITY = {
    "base_radius": "radius", "mass": "mass", "tilt_inertia": "inertia",
    "polar_inertia": "inertia", "mass_center": "position", "axial_position": "position",
    "radial": "stiffness", "axial": "stiffness", "tilt": "rotational stiffness",
    "torsional": "rotational stiffness", "stiffness": "stiffness",
    "tilt_stiffness": "rotational stiffness", "stiffness_center": "position",
    "planet_angles_deg": "planet angle",
}
"""The kind (a key of `QUANTITIES`) of every numeric config field by its key; the pressure
and helix angles have their own open ranges, (0, 90) and (-90, 90) deg (the parameter
table)."""


def field_range(name: str) -> tuple[float, float, str] | None:
    """(low, high, unit) of the config field `name` ("mass", "stiffness", ...), or None."""
    return _FIELD_RANGES.get(name)


_FIELD_RANGES = {name: (*QUANTITIES[kind], FIELD_UNITS[name]) for name, kind in FIELD_QUANTITY.items()}


def field_bounds(name: str, bound: str) -> tuple[float, bool, float]:
    """(low, strict, high): the checks of a field `name` of bound kind `bound` ("positive",
    "nonneg", "finite") and its representable range (`field_range`) folded together, so a
    float x passes both when ``(x > low if strict else x >= low) and x <= high`` (NaN and
    inf fail: the bounds are finite)."""
    low, strict = {"positive": (0.0, True), "nonneg": (0.0, False)}.get(bound, (-sys.float_info.max, False))
    high = sys.float_info.max
    limits = field_range(name)
    if limits is not None:
        if limits[0] > low:
            low, strict = float(limits[0]), False
        high = min(high, float(limits[1]))
    return low, strict, high


MAX_PLANETS = 256
"""Planets of one gear: real planetary gears have 3 to a few tens; at 256 a full solve
(n = 1554 DOFs) takes seconds and its shapes ~20 MB."""
MAX_BEARINGS = 64
"""Bearings of one body (real shafts have one to four)."""
MAX_SAMPLES = 10**9
"""Samples of one Monte Carlo study (the result is also checked against `memory_budget`)."""
MAX_SWEEP_POINTS = 10**6
"""Points of one sweep (the result is also checked against `memory_budget`)."""
MAX_DPI = 1200
"""Resolution of a written picture, dots per inch (print quality is 300-600)."""
MAX_FRAMES = 600
"""Frames of a mode animation (50 s at 12 frames per second)."""
MAX_CONFIG_BYTES = 10 * 2**20
"""Size of a TOML config file (a config with 256 planets overridden is ~100 kB)."""
MAX_STUDY_META_BYTES = 64 * 2**20
"""Size of the JSON metadata of a saved study."""
MAX_NESTING = 32
"""Nesting depth of the free-form tables ([montecarlo], [sweep]) and of study metadata."""
MEMORY_FRACTION = 0.5
"""A study's result may use at most this fraction of the memory available when it starts."""


def machine_threads() -> int:
    """Cores this process may run on (the cap of every `threads` argument)."""
    import os

    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def memory_budget() -> int:
    """Bytes a result may take: `MEMORY_FRACTION` of the memory available now (the least of
    Linux MemAvailable, the cgroup's limit less its usage, and RLIMIT_AS less this process's
    address space), 4 GiB where none is known."""
    import os

    def read(path: str) -> str:
        try:
            with open(path) as fh:
                return fh.read()
        except OSError:
            return ""

    avail = []
    for line in read("/proc/meminfo").splitlines():
        if line.startswith("MemAvailable:") and line.split()[1].isdigit():
            avail.append(int(line.split()[1]) * 1024)
    limit, used = read("/sys/fs/cgroup/memory.max").strip(), read("/sys/fs/cgroup/memory.current").strip()
    if limit.isdigit():
        avail.append(int(limit) - (int(used) if used.isdigit() else 0))
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY and soft > 0:
            size = read("/proc/self/statm").split()
            pages = int(size[0]) if size and size[0].isdigit() else 0
            avail.append(int(soft) - pages * os.sysconf("SC_PAGE_SIZE"))
    except (ImportError, OSError, ValueError):
        pass
    return int(MEMORY_FRACTION * max(0, min(avail) if avail else 4 * 2**30))
