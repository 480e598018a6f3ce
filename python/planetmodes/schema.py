"""The names, codes, labels and tolerances shared across planetmodes: the one source of each.

* Mode types (Section 3 of Eritenel & Parker 2009): `TYPES` in code order (0 RA, 1 TT,
  2 P, the codes of the Rust core's `types` arrays), `MIXED` for a mode below the purity
  threshold, `SHORT_CODES` (input aliases "RA", "TT", "P") and `SHORT_LABELS` (the
  table labels "R-A", "T-T", "P", "mixed").
* DOFs: `DOF_NAMES` (phi, theta, beta, x, y, z) per body, in matrix order (Eqs. 15-16),
  with the index of each (`PHI` ... `Z`).
* Bodies: `CENTRAL_MEMBERS` (sun, ring, carrier: bodies 0, 1, 2), then planets 1..p;
  `BODY_TABLES` the body tables of a config; `body_names(p)`.
* Tolerances of degenerate groups, read from the Rust core so that both sides agree:
  `GROUP_RTOL`, `GROUP_ATOL`, `SPLIT_TOL`.
* Units: `FIELD_UNITS`, the unit of every numeric config field in the config (SI; angles
  in deg; from the parameter table), and `UNIT_QUANTITIES`, what each unit measures;
  `field_unit(path)`.
* Mode numbering: `mode_number(index)` (0-based index -> the 1-based mode number of
  every table, record, label and CLI argument).
"""

from __future__ import annotations

from . import _core, parameters

__all__ = [
    "TYPES", "MIXED", "SHORT_CODES", "SHORT_LABELS", "short_label",
    "DOF_NAMES", "DOFS_PER_BODY", "PHI", "THETA", "BETA", "X", "Y", "Z",
    "CENTRAL_MEMBERS", "BODY_TABLES", "body_names", "body_index",
    "GROUP_RTOL", "GROUP_ATOL", "SPLIT_TOL",
    "FIELD_UNITS", "UNIT_QUANTITIES", "field_unit", "mode_number",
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


# ---- tolerances (from the Rust core) -------------------------------------------------------
GROUP_RTOL: float = _core.GROUP_RTOL
"""Relative eigenvalue tolerance of a degenerate group: ascending neighbours l_i, l_{i+1}
belong together when l_{i+1} - l_i <= GROUP_RTOL |l_{i+1}| + GROUP_ATOL max|l|."""
GROUP_ATOL: float = _core.GROUP_ATOL
"""Absolute part of the group tolerance, a fraction of the largest |eigenvalue| (it
groups the rigid-body zeros)."""
SPLIT_TOL: float = _core.SPLIT_TOL
"""A degenerate group is split into pure-type blocks only when its type content is this
close to whole numbers of modes."""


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
