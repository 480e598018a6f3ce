"""`PlanetaryGear`: the model object (config in, matrices and modes out)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import _core, parameters
from .config import ResolvedGear, resolve, validate
from .overlap import check_planets
from .schema import BODY_TABLES, CENTRAL_MEMBERS, DOF_NAMES, body_names
from .toml import dumps_toml, load_toml

__all__ = ["PlanetaryGear", "flat_parameters"]


def flat_parameters(rg: ResolvedGear) -> tuple[list[int], np.ndarray]:
    """The Rust core's flat view of a resolved gear: (bearing counts, params).

    Slots are named by their parameter paths (`_core.param_names`,
    docs/INTERNAL_INTERFACES.md); angles in rad.
    """
    path = parameters.path
    angles = dict(zip(parameters.GEAR_ANGLES, (rg.phi_sp, rg.phi_rp, rg.psi)))
    values: dict[str, float] = dict(angles)
    for i, a in enumerate(rg.alpha):
        values[path(parameters.PLANET_ANGLES.name, i + 1)] = a
    for b, body in enumerate(rg.bodies):
        table, planet = (BODY_TABLES[b], None) if b < 3 else ("planet", b - 2)
        for f in parameters.BODY:
            values[path(f"{table}.{f}", planet)] = body[f]
        for k, br in enumerate(body["bearings"]):
            for f in parameters.BEARING:
                values[path(f"{table}.bearings[{k}].{f}", planet)] = br[f]
    for i in range(rg.planets):
        for f in parameters.MESH:
            values[path(f"sun_mesh.{f}", i + 1)] = rg.sun_meshes[i][f]
            values[path(f"ring_mesh.{f}", i + 1)] = rg.ring_meshes[i][f]
    counts = [len(b["bearings"]) for b in rg.bodies]
    names = _core.param_names(rg.planets, counts)
    return counts, np.array([values[n] for n in names], dtype=float)


class PlanetaryGear:
    """A single-stage helical planetary gear (Eritenel & Parker 2009 model).

    Build it with `from_dict`, `from_toml` or `planetmodes.examples`. Immutable:
    the config is validated once and every method works on that copy. A gear whose
    planets' pitch circles intersect is refused (`planetmodes.overlap`: `ConfigError`
    naming ``planet_angles_deg`` or ``planets`` and the two planets).
    """

    def __init__(self, config: Mapping[str, Any]):
        self._config = validate(config)
        self._resolved = resolve(self._config)
        self._counts, self._params = flat_parameters(self._resolved)
        check_planets(self._config, self._counts, self._params)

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
        return f"<PlanetaryGear {name!r}: {self.planets} planets, {self.n_dof} DOFs>"

    # ---- geometry ----------------------------------------------------------------------
    @property
    def planets(self) -> int:
        """Number of planets p."""
        return self._resolved.planets

    @property
    def n_dof(self) -> int:
        """Number of DOFs n = 6 (p + 3)."""
        return 6 * (self.planets + 3)

    @property
    def resolved(self) -> ResolvedGear:
        """Per-planet view (overrides applied, angles in rad)."""
        return self._resolved

    @property
    def planet_angles_rad(self) -> np.ndarray:
        """Planet angular positions alpha_i, shape (p,), rad."""
        return np.array(self._resolved.alpha)

    def dof_labels(self) -> list[str]:
        """Names of the n DOFs in matrix order: "sun.phi", ..., "planet3.z"."""
        return [f"{b}.{d}" for b in body_names(self.planets) for d in DOF_NAMES]

    def body_names(self) -> list[str]:
        """["sun", "ring", "carrier", "planet1", ...]."""
        return body_names(self.planets)

    # ---- matrices ----------------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        """M, shape (n, n), diagonal: (J^x, J^x, J^z, m, m, m) per body, kg m^2 and kg."""
        return np.diag(_core.mass_diagonal(self.planets, self._counts, self._params))

    def stiffness_matrix(self) -> np.ndarray:
        """K, shape (n, n), symmetric positive semi-definite, SI units."""
        return _core.stiffness_matrix(self.planets, self._counts, self._params)

    def elements(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
        """Every spring: (names, stiffness (E,), bodies (E, 2) with -1 for ground, rows (E, 2, 6)).

        The deflection of element e is rows[e, 0] . q[bodies[e, 0]] + rows[e, 1] . q[bodies[e, 1]].
        """
        return _core.elements(self.planets, self._counts, self._params)

    def is_tuned(self) -> bool:
        """True when the structured solver applies: p >= 3 identical planets and
        meshes, equally spaced (tolerance 1e-12 relative, 1e-12 rad)."""
        return _core.tuned_reason(self.planets, self._counts, self._params) is None

    # ---- modes -------------------------------------------------------------------------
    def modes(self, method: str = "auto"):
        """All n natural modes, ascending; see `planetmodes.Modes`.

        method: "full" (dense solve), "structured" (tuned, equally spaced gears only),
        or "auto" (structured when the gear qualifies).
        """
        from .modes import solve_modes

        return solve_modes(self, method)

    def natural_frequencies_hz(self) -> np.ndarray:
        """Natural frequencies, shape (n,), Hz, ascending (eigenvalues only, no shapes),
        from an accurate solve: every frequency to high relative accuracy, the rigid-body
        modes exact zeros by structure. The structured solver (factored reduced problems)
        when the gear qualifies (`is_tuned`), else the full factored solve: the same
        numbers to about 1e-13, as `modes()` (method "auto")."""
        if self.is_tuned():
            lam = _core.solve_structured(self.planets, self._counts, self._params, False)[0]
        else:
            lam = _core.solve_factored(self.planets, self._counts, self._params, False)[0]
        return np.sqrt(lam) / (2.0 * math.pi)

    def free_motions(self) -> np.ndarray:
        """The free rigid motions of the gear: an M-orthonormal basis of the null space of
        K, shape (n, r) with r the structural count of rigid-body modes (0 for a gear held
        by its bearings). Whole-gear translations or rotations when bearings are missing,
        a free rotation of a member without torsional support, ..."""
        _, shapes, n_zero, _ = _core.solve_factored(self.planets, self._counts, self._params, True)
        return np.ascontiguousarray(shapes[:, :n_zero])
