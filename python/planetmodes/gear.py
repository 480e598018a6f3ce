"""`PlanetaryGear`: the model object (config in, matrices and modes out)."""

from __future__ import annotations

import math
from functools import cached_property, lru_cache
from operator import itemgetter
from pathlib import Path
from collections.abc import Mapping
from typing import Any

import numpy as np

from . import _core, parameters
from .config import ConfigError, ResolvedGear, number, resolve_normalized, validate
from .overlap import check_planets
from .schema import BODY_TABLES, DOF_NAMES, FIXED, FIXED_DOFS, HELD_KEYS, body_names, field_bounds, field_range
from .units import to_si
from .toml import dumps_toml, load_toml

__all__ = ["PlanetaryGear", "flat_parameters", "mesh_spring_indices", "MESH_TABLES"]


def flat_parameters(rg: ResolvedGear) -> tuple[list[int], np.ndarray]:
    """The Rust core's flat view of a resolved gear (or a `_FlatView`): (bearing counts, params).

    Slots are named by their parameter paths (`_core.param_names`,
    docs/INTERNAL_INTERFACES.md); angles in rad. Where each slot's value sits in a
    resolved gear is worked out once per layout (`_slot_plan`, in runs `_slot_runs`).
    """
    bodies = rg.bodies
    counts = [len(b["bearings"]) for b in bodies]
    angles = (rg.phi_sp, rg.phi_rp, rg.psi)
    out: list = []
    extend = out.extend
    for kind, a, b, get in _slot_runs(rg.planets, tuple(counts)):
        if kind == 3:
            extend(get(bodies[a]["bearings"][b]))
        elif kind == 2:
            extend(get(bodies[a]))
        elif kind == 4:
            extend(get(rg.sun_meshes[a]))
        elif kind == 5:
            extend(get(rg.ring_meshes[a]))
        else:
            extend(get(angles if kind == 0 else rg.alpha))
    return counts, np.array(out, dtype=float)


@lru_cache(maxsize=256)
def _slot_runs(planets: int, counts: tuple[int, ...]) -> tuple:
    """`_slot_plan` in runs of consecutive slots read from one place: (kind, a, b, get),
    get(place) the tuple of the run's values (an itemgetter of the angle or planet indices,
    kinds 0, 1, or of the field names read in turn)."""
    runs: list = []
    for kind, a, b, c in _slot_plan(planets, counts):
        where, key = {0: ((0, None, None), a), 1: ((1, None, None), a), 2: ((2, a, None), b),
                      3: ((3, a, b), c)}.get(kind, ((kind, a, None), b))
        if runs and tuple(runs[-1][:3]) == where:
            runs[-1][3].append(key)
        else:
            runs.append([*where, [key]])
    return tuple((k, a, b, _getter(keys)) for k, a, b, keys in runs)


def _getter(keys):
    """operator.itemgetter of `keys`, always returning a tuple (also for one key)."""
    get = itemgetter(*keys)
    return get if len(keys) > 1 else (lambda x: (get(x),))


@lru_cache(maxsize=256)
def _slot_plan(planets: int, counts: tuple[int, ...]) -> tuple:
    """Per slot of the layout (`parameters.slot_names` order), where `flat_parameters`
    reads its value: (0, angle) of (phi_sp, phi_rp, psi), (1, planet) planet angle,
    (2, body, field), (3, body, bearing, field), (4 | 5, planet, field) sun | ring mesh."""
    path = parameters.path
    where: dict[str, tuple] = {name: (0, k, None, None) for k, name in enumerate(parameters.GEAR_ANGLES)}
    for i in range(planets):
        where[path(parameters.PLANET_ANGLES.name, i + 1)] = (1, i, None, None)
    for b in range(planets + 3):
        table, planet = (BODY_TABLES[b], None) if b < 3 else ("planet", b - 2)
        for f in parameters.BODY:
            where[path(f"{table}.{f}", planet)] = (2, b, f, None)
        for k in range(counts[b]):
            for f in parameters.BEARING:
                where[path(f"{table}.bearings[{k}].{f}", planet)] = (3, b, k, f)
    for i in range(planets):
        for f in parameters.MESH:
            where[path(f"sun_mesh.{f}", i + 1)] = (4, i, f, None)
            where[path(f"ring_mesh.{f}", i + 1)] = (5, i, f, None)
    return tuple(where[n] for n in parameters.slot_names(planets, counts))


@lru_cache(maxsize=64)
def _no_held(n: int) -> np.ndarray:
    """The held mask of a gear of n DOFs that holds none: (n,) all False, read-only, shared."""
    out = np.zeros(n, dtype=bool)
    out.setflags(write=False)
    return out


class _FlatView:
    """What `flat_parameters` reads of a `ResolvedGear`, straight from a normalized config
    (the same numbers: angles by math.radians, a planet's body, bearings and meshes the
    nominal tables merged with its override), without resolving a copy of every planet's
    tables; ``held`` as `ResolvedGear.held` (() when no table holds a DOF)."""

    __slots__ = ("planets", "alpha", "phi_sp", "phi_rp", "psi", "bodies", "sun_meshes", "ring_meshes", "held")

    def __init__(self, cfg: Mapping[str, Any]):
        p = self.planets = cfg["planets"]
        rad = math.radians
        self.alpha = [rad(a) for a in cfg["planet_angles_deg"]]
        self.phi_sp, self.phi_rp, self.psi = (rad(cfg[k]) for k in parameters.GEAR_ANGLES)
        carrier = cfg["carrier"]
        planet, sun_mesh, ring_mesh = cfg["planet"], cfg["sun_mesh"], cfg["ring_mesh"]
        bodies = [cfg["sun"], cfg["ring"], carrier if "base_radius" in carrier else {"base_radius": 0.0, **carrier}]
        bodies += [planet] * p
        sun, ring = [sun_mesh] * p, [ring_mesh] * p
        overrides = cfg["planet_overrides"]
        for o in overrides:
            i = o["planet"] - 1
            bodies[3 + i] = {**planet, **{k: v for k, v in o.items() if k in parameters.BODY or k == "bearings"}}
            if "sun_mesh" in o:
                sun[i] = {**sun_mesh, **o["sun_mesh"]}
            if "ring_mesh" in o:
                ring[i] = {**ring_mesh, **o["ring_mesh"]}
        self.bodies, self.sun_meshes, self.ring_meshes = bodies, sun, ring
        tables = (cfg["sun"], cfg["ring"], carrier, planet, *overrides)
        self.held = resolve_normalized(cfg).held if any(k in t for t in tables for k in HELD_KEYS) else ()


MESH_TABLES = ("sun_mesh", "ring_mesh")
"""The mesh tables, which also name the mesh springs ("sun_mesh.planet2", ...)."""


def mesh_spring_indices(names, which=MESH_TABLES) -> list[int]:
    """Indices in the element names `names` (`PlanetaryGear.elements`) of the translational
    mesh springs (not the tilt springs) of the meshes `which` ("sun_mesh", "ring_mesh" or
    both), in element order (planet order within a mesh)."""
    which = (which,) if isinstance(which, str) else tuple(which)
    return [e for e, n in enumerate(names)
            if ".planet" in n and n.partition(".planet")[0] in which and not n.endswith(".tilt")]


class PlanetaryGear:
    """A single-stage helical planetary gear (Eritenel & Parker 2009 model).

    Build it with `from_dict`, `from_toml` or `planetmodes.examples`. Immutable:
    the config is validated once and every method works on that copy. A gear whose
    planets' pitch circles intersect is refused (`planetmodes.overlap`: `ConfigError`
    naming ``planet_angles_deg`` or ``planets`` and the two planets).

    Held DOFs (``fixed`` / ``fixed_dofs`` in the body tables, `planetmodes.config`) are
    constraints: removed from the eigenproblem, so the gear has `n_free` modes, whose
    shapes are on the full DOF list (`dof_labels`, n entries) with zeros at the held DOFs.
    """

    def __init__(self, config: Mapping[str, Any]):
        self._config = validate(config)
        self._resolved = None   # resolved on first use
        view = _FlatView(self._config)
        self._counts, self._params = flat_parameters(view)
        check_planets(self._config, self._counts, self._params)
        if not any(view.held):
            self._held_mask, self._held = _no_held(self.n_dof), None
            return
        self._held_mask = np.array([d in h for h in view.held for d in DOF_NAMES], dtype=bool)
        self._held_mask.setflags(write=False)
        if self._held_mask.all():
            raise ConfigError(f"{FIXED}, {FIXED_DOFS}", "every DOF of the gear is held: nothing is "
                              "left free to vibrate", f"{self.n_dof} held DOFs")
        # the core's `held` argument: None when nothing is held (the unreduced solve)
        self._held = self._held_mask.tolist()

    # ---- construction and round trip -------------------------------------------------
    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "PlanetaryGear":
        """A gear from a config dict (the TOML schema); raises `ConfigError`."""
        return cls(d)

    @classmethod
    def from_toml(cls, path: str | Path) -> "PlanetaryGear":
        """A gear from a TOML config file; raises `ConfigError`."""
        return cls(load_toml(path))

    def to_dict(self) -> dict:
        """The normalized config (defaults filled in); `from_dict` gives the same gear."""
        return validate(self._config)

    def to_toml(self, path: str | Path | None = None) -> str:
        """The config as TOML text; also written to `path` if given."""
        text = dumps_toml(self._config)
        if path is not None:
            Path(path).write_text(text)
        return text

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PlanetaryGear) and self._config == other._config

    def __repr__(self) -> str:
        name = self._config.get("name", "gear")
        held = f", {self.n_dof - self.n_free} held" if self._held is not None else ""
        return f"<PlanetaryGear {name!r}: {self.planets} planets, {self.n_dof} DOFs{held}>"

    def replace(self, changes: Mapping[str, Any]) -> "PlanetaryGear":
        """A new gear with some parameters changed (this gear is unchanged).

        changes: {parameter path: value}, paths in the Monte Carlo syntax
        (`planetmodes.studies.paths`): ``"ring_mesh.stiffness"`` (every planet's),
        ``"sun_mesh.stiffness@2"``, ``"planet.bearings[*].radial"``, ``"planet_angles_deg"``,
        ``"helix_angle_deg"``, tied paths ``"a + b"``. A value is in config units (SI,
        degrees for ``_deg`` fields) or a quantity string (``"6.5 kN/um"``); a path that
        addresses several values takes one value for all of them or a sequence of one per
        value (``"planet_angles_deg": [0, 95, 180, 270]``). Later paths win over earlier ones.

        Every value is checked against its field's bound (a ConfigError naming the path and
        the value); the rest of the config is not validated again, and the gear equals
        `from_dict` of the edited config. Planets that would overlap are refused as there.
        """
        set_config_value = _paths().set_config_value
        if type(changes) is not dict and not isinstance(changes, Mapping):
            raise ConfigError("changes", "must be a mapping of parameter paths to values", changes)
        # copy on write: the new config shares every table the changes do not touch (both
        # gears are immutable), and copies the ones they write into
        cfg, params, copied = dict(self._config), self._params.copy(), set()
        moved = False   # a change that moves planet centres (the overlap rule)
        layout = (self.planets, tuple(self._counts))
        for path, value in changes.items():
            plan = _edit_plan(path, *layout) if type(path) is str else _edit_plan_of(self, path)
            if isinstance(value, (list, tuple, np.ndarray)):
                if len(value) != len(plan):
                    raise ConfigError(path, f"addresses {len(plan)} values: give one value or "
                                      f"{len(plan)}", value)
                values = list(value)
            else:
                values = [value] * len(plan)
            for (t, slot, key, moves, bearing, (lo, slo, hi, shi)), v in zip(plan, values):
                # a float within its field's bounds as it is (`_float_test`), else the checks
                # and conversions of `_field_value` (which name the path in their errors)
                if not (type(v) is float and (v > lo if slo else v >= lo) and (v < hi if shi else v <= hi)):
                    v = _field_value(t, v)
                moved |= moves
                if key not in copied:
                    if key in cfg:
                        cfg[key] = _plain_copy(cfg[key])
                    copied.add(key)
                # the resolved view only for a planet's bearings (their nominal list is copied)
                set_config_value(cfg, t, v, self.resolved if bearing else None)
                # config units -> the core's: math.radians is to_internal's product
                params[slot] = math.radians(v) if t.is_angle else float(v)
        gear = object.__new__(PlanetaryGear)
        gear._config, gear._resolved = cfg, None   # resolved on first use
        gear._counts, gear._params = list(self._counts), params
        gear._held_mask, gear._held = self._held_mask, self._held   # held DOFs are not parameters
        if moved:
            check_planets(cfg, gear._counts, params)
        return gear

    def _slot_index(self) -> dict[str, int]:
        """{parameter path: slot of the core's flat vector} of this gear's layout."""
        return parameters.slot_index(self.planets, tuple(self._counts))

    # ---- geometry ----------------------------------------------------------------------
    @property
    def planets(self) -> int:
        """Number of planets p."""
        return self._config["planets"]

    @property
    def n_dof(self) -> int:
        """Number of DOFs n = 6 (p + 3)."""
        return 6 * (self.planets + 3)

    @property
    def n_free(self) -> int:
        """Number of free DOFs, n minus the held ones: the number of modes."""
        return int(self.n_dof - np.count_nonzero(self._held_mask))

    def held_dofs(self) -> np.ndarray:
        """Which DOFs are held (constraints): boolean mask, shape (n,), in `dof_labels` order
        (read-only); all False when nothing is held."""
        return self._held_mask

    def fixed_members(self) -> list[str]:
        """The bodies held whole (all six DOFs), in matrix order: ["ring"] for a gear whose
        ring has ``fixed = true`` (the member that sets the speed ratios)."""
        whole = self._held_mask.reshape(-1, len(DOF_NAMES)).all(axis=1)
        return [b for b, w in zip(self.body_names(), whole) if w]

    def held_labels(self) -> list[str]:
        """The labels of the held DOFs ("ring.phi", ...), in matrix order."""
        return [lb for lb, h in zip(self.dof_labels(), self._held_mask) if h]

    @property
    def resolved(self) -> ResolvedGear:
        """Per-planet view (overrides applied, angles in rad)."""
        if self._resolved is None:
            self._resolved = resolve_normalized(self._config)
        return self._resolved

    @property
    def planet_angles_rad(self) -> np.ndarray:
        """Planet angular positions alpha_i, shape (p,), rad."""
        return self._alpha.copy()

    @cached_property
    def _alpha(self) -> np.ndarray:
        """The planet angles (p,) rad, read-only: the core's slots (`resolved.alpha`)."""
        out = self._params[_angle_slots(self.planets, tuple(self._counts))]
        out.setflags(write=False)
        return out

    @cached_property
    def _mass_diagonal(self) -> np.ndarray:
        """diag(M) (n,), read-only (`mass_matrix`)."""
        out = _core.mass_diagonal(self.planets, self._counts, self._params)
        out.setflags(write=False)
        return out

    @cached_property
    def _free_mass_diagonal(self) -> np.ndarray:
        """diag(M) (n,) with the held DOFs' masses 0, read-only (`classify._free_masses`)."""
        if self._held is None:
            return self._mass_diagonal
        out = np.where(self._held_mask, 0.0, self._mass_diagonal)
        out.setflags(write=False)
        return out

    def dof_labels(self) -> list[str]:
        """Names of the n DOFs in matrix order: "sun.phi", ..., "planet3.z" (held ones
        included: the rows of every mode shape)."""
        return [f"{b}.{d}" for b in body_names(self.planets) for d in DOF_NAMES]

    def body_names(self) -> list[str]:
        """["sun", "ring", "carrier", "planet1", ...]."""
        return body_names(self.planets)

    # ---- matrices ----------------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        """M, shape (n, n), diagonal: (J^x, J^x, J^z, m, m, m) per body, kg m^2 and kg."""
        return np.diag(self._mass_diagonal)

    def stiffness_matrix(self) -> np.ndarray:
        """K, shape (n, n), symmetric positive semi-definite, SI units."""
        return _core.stiffness_matrix(self.planets, self._counts, self._params)

    def elements(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
        """Every spring: (names, stiffness (E,), bodies (E, 2) with -1 for ground, rows (E, 2, 6)).

        The deflection of element e is rows[e, 0] . q[bodies[e, 0]] + rows[e, 1] . q[bodies[e, 1]].
        """
        return _core.elements(self.planets, self._counts, self._params)

    def spring_deflections(self, q, elements=None) -> np.ndarray:
        """The deflection of every spring (`elements`) for the DOF vectors q, shape (..., n)
        real or complex (m, rad): shape (..., E). `elements`: `self.elements()` if the
        caller has it."""
        names, k, bodies, rows = self.elements() if elements is None else elements
        q = np.asarray(q)
        qb = q.reshape(q.shape[:-1] + (-1, 6))                 # (..., bodies, 6)
        delta = np.zeros(q.shape[:-1] + (len(k),), dtype=np.result_type(q, float))
        for side in range(2):
            b = bodies[:, side]
            ok = b >= 0
            delta[..., ok] += np.einsum("...ek,ek->...e", qb[..., b[ok], :], rows[ok, side, :])
        return delta

    def mesh_springs(self, which=MESH_TABLES) -> list[int]:
        """Indices into `elements()` of the translational mesh springs (`mesh_spring_indices`)."""
        return mesh_spring_indices(self.elements()[0], which)

    def is_tuned(self) -> bool:
        """True when the structured solver applies: p >= 3 identical planets and
        meshes, equally spaced (tolerance 1e-12 relative, 1e-12 rad), and no DOF held."""
        return self.structured_reason() is None

    def structured_reason(self) -> str | None:
        """Why the structured solver does not apply to this gear ("needs at least 3 planets,
        got 2", "does not reduce a gear with held DOFs (ring.phi, ...)"), or None if it does."""
        if self._held is not None:
            return f"does not reduce a gear with held DOFs ({', '.join(self.held_labels())})"
        return _core.tuned_reason(self.planets, self._counts, self._params)

    # ---- modes -------------------------------------------------------------------------
    def modes(self, method: str = "auto", operating=None):
        """All n_free natural modes, ascending (n when nothing is held); see `planetmodes.Modes`.

        method: "full" (dense solve), "structured" (tuned, equally spaced gears only),
        or "auto" (structured when the gear qualifies).
        operating: an `OperatingPoint`: the modes at speed instead (`planetmodes.spinning`;
        method "full", "structured" or "auto", the structured solve at speed when the gear
        qualifies).
        """
        if operating is not None:
            return self.spinning_modes(operating, method)
        return _solve_modes()(self, method)

    def natural_frequencies_hz(self) -> np.ndarray:
        """Natural frequencies, shape (n_free,), Hz, ascending (eigenvalues only, no shapes),
        from an accurate solve: every frequency to high relative accuracy, the rigid-body
        modes exact zeros by structure. The structured solver (factored reduced problems)
        when the gear qualifies (`is_tuned`), else the full factored solve: the same
        numbers to about 1e-13, as `modes()` (method "auto")."""
        if self.is_tuned():
            lam = _core.solve_structured(self.planets, self._counts, self._params, False)[0]
        else:
            lam = _core.solve_factored(self.planets, self._counts, self._params, False, self._held)[0]
        return np.sqrt(lam) / (2.0 * math.pi)

    def free_motions(self) -> np.ndarray:
        """The free rigid motions of the gear: an M-orthonormal basis of the null space of
        K on the free DOFs, shape (n, r) with r the structural count of rigid-body modes
        (0 for a gear held by its bearings or its constraints), zeros at the held DOFs.
        Whole-gear translations or rotations when bearings are missing, a free rotation
        of a member without torsional support, ..."""
        _, shapes, n_zero, _ = _core.solve_factored(self.planets, self._counts, self._params, True,
                                                    self._held)
        return np.ascontiguousarray(shapes[:, :n_zero])

    # ---- mesh phasing (planetmodes.phasing) ---------------------------------------------
    def mesh_phases(self, operating=None, sun_ring_phase: float = 0.0):
        """Sun-planet and ring-planet mesh phases (mesh cycles) from the ``[teeth]`` table
        and the planet angles: `phasing.MeshPhases`; `operating` sets the direction."""
        from .phasing import mesh_phases

        return mesh_phases(self, operating, sun_ring_phase)

    def assembly_check(self) -> list[dict]:
        """Whether each planet's angle can be assembled with the tooth counts (a report, not
        an error): `phasing.assembly_check`."""
        from .phasing import assembly_check

        return assembly_check(self)

    def mesh_participation(self, harmonics=range(1, 6), operating=None, sun_ring_phase: float = 0.0,
                           meshes: str = "both"):
        """Generalized force of each mesh harmonic on each mode: `phasing.MeshParticipation`."""
        from .phasing import mesh_participation

        return mesh_participation(self, harmonics, operating, sun_ring_phase, meshes)

    # ---- at speed (planetmodes.operating, planetmodes.spinning) ------------------------
    def operating_point(self):
        """The config's ``[operating]`` table as an `OperatingPoint`, or None."""
        from .operating import operating_point

        return operating_point(self)

    def speeds(self, op):
        """Spin speeds of every body at `op` (rad/s about E3), ratio, mesh frequency:
        `operating.Speeds`."""
        from .operating import speeds

        return speeds(self, op)

    def _speed_matrices(self, op):
        sp = self.speeds(op)
        return _core.speed_matrices(self.planets, self._counts, self._params, sp.bodies, sp.carrier)

    def gyroscopic_matrix(self, op) -> np.ndarray:
        """G at `op`, shape (n, n), skew-symmetric, N s/m and N m s/rad: the matrix of q'
        in M q'' + G q' + (K - C) q = c + f (coordinates in the carrier frame)."""
        return self._speed_matrices(op)[0]

    def centripetal_stiffness_matrix(self, op) -> np.ndarray:
        """C at `op`, shape (n, n), diagonal: the matrix subtracted from K (N/m, N m/rad)."""
        return self._speed_matrices(op)[1]

    def centripetal_force(self, op) -> np.ndarray:
        """c at `op`, shape (n,), N: the constant centripetal load on the planets."""
        return self._speed_matrices(op)[2]

    def static_response(self, op, torque: float):
        """Steady deflection at `op` under `torque` (N m) on the input member, the element
        forces, reactions and load-sharing factor: `planetmodes.static.StaticResponse`."""
        from .static import static_response

        return static_response(self, op, torque)

    def spinning_modes(self, op, method: str = "auto"):
        """The modes at `op`: `planetmodes.spinning.SpinningModes` (`method` as there)."""
        from .spinning import solve_spinning

        return solve_spinning(self, op, method=method)


_BY_NAME = {p.name: p for p in parameters.TABLE}
_GEOMETRY = ("planet_angles_deg", "sun_pressure_angle_deg")
"""Paths (besides base radii) that move planet centres: the overlap rule checks them."""


class _Layout:
    """What `studies.paths.resolve_path` reads of a gear: its planet and bearing counts."""

    __slots__ = ("planets", "_counts")

    def __init__(self, planets: int, counts: tuple[int, ...]):
        self.planets, self._counts = planets, list(counts)


@lru_cache(maxsize=1024)
def _edit_plan(path: str, planets: int, counts: tuple[int, ...]) -> tuple:
    """Per target of `path` on a gear layout: (target, slot of the core's flat vector, the
    config key `set_config_value` writes under, whether it moves planet centres). Depends
    on the layout only, so it is worked out once (errors are raised, not cached)."""
    return _plan_targets(_Layout(planets, counts), path)


@lru_cache(maxsize=256)
def _angle_slots(planets: int, counts: tuple[int, ...]) -> np.ndarray:
    """(p,) read-only: the slots of the planet angles in the core's flat vector of a layout."""
    index = parameters.slot_index(planets, counts)
    name = parameters.PLANET_ANGLES.name
    out = np.array([index[parameters.path(name, i + 1)] for i in range(planets)], dtype=np.intp)
    out.setflags(write=False)
    return out


def _edit_plan_of(gear, path) -> tuple:
    """`_edit_plan` uncached (a path that is not a str: resolve_path names it in its error)."""
    return _plan_targets(gear, path)


def _paths():
    """`planetmodes.studies.paths` (imported on first use: it imports this module's
    neighbours; a plain attribute read afterwards, not an import statement per call)."""
    global _PATHS
    if _PATHS is None:
        from .studies import paths

        _PATHS = paths
    return _PATHS


_PATHS = None


@lru_cache(maxsize=1)
def _solve_modes():
    """`modes.solve_modes` (imported on first use: planetmodes.modes imports classify, which
    this module's importers may not need)."""
    from .modes import solve_modes

    return solve_modes


def _plan_targets(gear, path) -> tuple:
    config_key, resolve_path = _paths().config_key, _paths().resolve_path
    slots = parameters.slot_index(gear.planets, tuple(gear._counts))
    return tuple((t, slots[t.label], config_key(t), t.path in _GEOMETRY or t.path.endswith("base_radius"),
                  t.path.startswith("planet.bearings"), _float_test(t.path))
                 for t in resolve_path(gear, path))


@lru_cache(maxsize=None)
def _float_test(path: str) -> tuple[float, bool, float, bool]:
    """(low, strict low, high, strict high): `_field_value`'s checks of a float for the
    field a target's path ends with, folded into two comparisons (`schema.field_bounds`, or
    the open interval of a "range" field): a float x passes them exactly when
    `_field_value` returns it unchanged (NaN and inf fail: the bounds are finite)."""
    p, _ = _field_rule(path)
    if p.bound == "range":
        return float(p.low), True, float(p.high), True
    low, strict, high = field_bounds(path.rsplit(".", 1)[-1], p.bound)
    return low, strict, high, False


def _field_value(target, value) -> float:
    """One value for `target` (a `studies.paths.Target`) in config units, checked like the
    config checks its field (quantity strings converted; ConfigError naming the path)."""
    p, limits = _field_rule(target.path)
    x = to_si(value, p.unit, target.label)
    if p.bound == "range":
        x = number(x, target.label)
        if not p.low < x < p.high:
            raise ConfigError(target.label, f"must be in ({p.low:g}, {p.high:g})", x)
        return x
    return number(x, target.label, p.bound, limits)


@lru_cache(maxsize=None)
def _field_rule(path: str) -> tuple:
    """(parameter of `parameters.TABLE`, representable range `schema.field_range`) of the
    config field a target's path ends with."""
    name = path.rsplit(".", 1)[-1]
    return _BY_NAME[name], field_range(name)


def _plain_copy(value):
    """A deep copy of plain config data (dicts, lists, numbers, strings), faster than
    `copy.deepcopy` (no memo: config data has no shared or cyclic parts)."""
    if isinstance(value, dict):
        return {k: _plain_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain_copy(v) for v in value]
    return value
