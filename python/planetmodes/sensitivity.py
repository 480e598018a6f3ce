"""Eigenvalue and frequency sensitivities of a gear's modes to its parameters.

Algorithm. For mass-normalized modes (``q^T M q = 1``) of ``K q = lambda M q``, the
derivative of a simple eigenvalue with respect to a parameter x is

    d lambda / dx = q^T (dK/dx - lambda dM/dx) q,

with dK/dx and dM/dx exact (the Rust core differentiates every spring row with dual
numbers: stiffnesses and masses enter linearly, angles, radii and axial positions
through the kinematics; `_core.eigenvalue_derivatives`). A degenerate group (modes Q of
one eigenvalue, the multiplicity groups of `Modes`) has no single derivative: the
one-sided derivatives of its g eigenvalues (ordered ascending, x increasing) are the
eigenvalues of the g x g projected derivative ``Q^T (dK - lambda dM) Q``, its *splitting
rates*, and the eigenvectors give the basis the change splits the group into
(`Sensitivity.splitting`). A tuned change (every planet's mesh stiffness at once) moves a
pair of a tuned gear as a pair (equal rates); one planet's splits it.

Paths. Parameters are named by the Monte Carlo path syntax (`planetmodes.studies.paths`):
``"sun_mesh.stiffness@2"`` (one planet), ``"ring_mesh.stiffness"`` (every planet's,
moved together), ``"planet.bearings[*].radial"``, tied paths ``"a + b"``. A path that
addresses several values is the common shift of all of them: its derivative is the sum
of theirs. Units are the config's: per SI unit, per degree for ``_deg`` paths (the slots
hold rad: d/d deg = pi/180 d/d rad).

Normalized frequency sensitivity: ``(theta / f) df/dtheta = theta / (2 lambda) d lambda /
dtheta``, the percent change of f per percent of the parameter, with theta the path's
nominal value (for a path addressing several values, the mean of theirs: the common shift
of all of them is the derivative, so that moving every planet angle at once, a rotation of
the planet set, has sensitivity 0 on an axisymmetric gear). It is 0 for a rigid-body mode
(lambda exactly 0 by structure, and it stays 0) and for a parameter at 0.
"""

from __future__ import annotations

import math

import numpy as np

from . import _core, parameters
from .export import TableExport

__all__ = ["Sensitivity", "sensitivity", "default_paths"]

_UNITS = {p.name: p.unit for p in parameters.TABLE}
_NO_FIELD = "carrier.base_radius"
"""The slot of the layout with no config field (the carrier has no base radius)."""


def default_paths(gear) -> list[str]:
    """The config's fields as a designer edits them: every slot's path with the planet
    (``@i``) dropped (one path moves the field of every planet), in slot order:
    ``["sun_pressure_angle_deg", ..., "planet_angles_deg", "sun.base_radius", ...]``."""
    out: list[str] = []
    for name in parameters.slot_names(gear.planets, tuple(gear._counts)):
        base = name.partition("@")[0]
        if base != _NO_FIELD and base not in out:
            out.append(base)
    return out


def path_unit(path: str) -> str:
    """The config unit of a path's field ("N/m", "deg", ...; of its first member if tied)."""
    first = path.split("+")[0].strip().partition("@")[0]
    return _UNITS[first.rsplit(".", 1)[-1]]


def _path_slots(gear, path: str):
    """(slots, d slot / d theta per config unit, nominal theta in config units) of one path."""
    from .studies.paths import nominal_value, resolve_path, slot_name

    index = gear._slot_index()
    targets = resolve_path(gear, path)
    slots = [index[slot_name(t)] for t in targets]
    per_unit = [math.pi / 180.0 if t.is_angle else 1.0 for t in targets]
    return slots, per_unit, float(np.mean([nominal_value(gear, t) for t in targets]))


class Sensitivity(TableExport):
    """Sensitivities of every mode of a `Modes` result to parameter paths.

    Attributes
    ----------
    paths : list of P str, the parameter paths (columns)
    units : list of P str, their config units
    eigenvalue : (N, P) float64, d lambda / d theta in rad^2/s^2 per config unit of the
        path (per deg for ``_deg`` paths); in a degenerate group the splitting rates,
        ascending (the one-sided derivatives of the ordered eigenvalues)
    frequency : (N, P) float64, the normalized (theta / f) df/dtheta (dimensionless;
        0 for rigid-body modes)
    frequency_hz : (N, P) float64, df/dtheta in Hz per config unit (0 for rigid-body modes)
    groups : list of int arrays, the modes' degenerate groups (0-based indices)
    modes : the `Modes` they belong to

    Tables (`records`, `to_csv`, ...): "sensitivity", one row per mode and path.
    """

    TABLES = ("sensitivity",)

    def __init__(self, modes, paths, units, eigenvalue, frequency, blocks, groups):
        self.modes = modes
        self.paths = list(paths)
        self.units = list(units)
        self.eigenvalue = eigenvalue
        self.frequency = frequency
        self.groups = groups
        self._blocks = blocks   # [path][group] -> g x g projected derivative (per config unit)
        f = modes.frequencies_hz
        moving = modes.eigenvalues > 0
        self.frequency_hz = np.zeros_like(eigenvalue)
        # f = sqrt(lambda) / 2 pi: df = d lambda / (8 pi^2 f)
        self.frequency_hz[moving] = eigenvalue[moving] / (8.0 * math.pi**2 * f[moving, None])

    def _column(self, path: str) -> int:
        if path not in self.paths:
            raise ValueError(f"path: not one of this result's paths ({', '.join(self.paths)}), got {path!r}")
        return self.paths.index(path)

    def _group_of(self, index: int) -> int:
        for gi, g in enumerate(self.groups):
            if index in g:
                return gi
        raise ValueError(f"mode: must be 1..{len(self.modes)}, got {index + 1}")

    def splitting(self, mode: int, path: str) -> tuple[np.ndarray, np.ndarray]:
        """The splitting rates of the degenerate group of `mode` (1-based, as the tables)
        under `path`: (rates (g,) ascending, rad^2/s^2 per config unit; basis (n, g), the
        M-orthonormal modes of the group the change splits it into, one per rate)."""
        gi = self._group_of(int(mode) - 1)
        rates, u = np.linalg.eigh(self._blocks[self._column(path)][gi])
        return rates, self.modes.shapes[:, self.groups[gi]] @ u

    def rows(self, mode: int | None = None, top: int | None = None) -> list[dict]:
        """Records, ranked per mode by |normalized frequency sensitivity|: mode (1-based),
        frequency_hz, path, unit, d_eigenvalue, d_frequency_hz, normalized; `mode` one
        mode only, `top` the first `top` paths of each mode."""
        modes = range(len(self.modes)) if mode is None else [self._check_mode(mode)]
        f = self.modes.frequencies_hz
        out = []
        for i in modes:
            order = np.argsort(-np.abs(self.frequency[i]), kind="stable")[:top]
            for j in order:
                out.append({"mode": i + 1, "frequency_hz": float(f[i]), "path": self.paths[j],
                            "unit": self.units[j], "d_eigenvalue": float(self.eigenvalue[i, j]),
                            "d_frequency_hz": float(self.frequency_hz[i, j]),
                            "normalized": float(self.frequency[i, j])})
        return out

    def _check_mode(self, mode) -> int:
        m = int(mode)
        if not 1 <= m <= len(self.modes):
            raise ValueError(f"mode: must be 1..{len(self.modes)} (the table's mode numbers), got {mode!r}")
        return m - 1

    def table(self, mode: int, top: int = 10) -> str:
        """The `top` parameters of mode `mode` (1-based), ranked by the normalized
        sensitivity (theta / f) df/dtheta, with df/dtheta in Hz per config unit."""
        rows = self.rows(mode, top)
        i = self._check_mode(mode)
        head = (f"mode {i + 1}: {self.modes.frequencies_hz[i]:.6g} Hz, {self.modes.types[i]}"
                f"{f' (group of {self.modes.multiplicity[i]})' if self.modes.multiplicity[i] > 1 else ''}")
        lines = [head, f"{'parameter':<36}  {'(theta/f) df/dtheta':>19}  {'df/dtheta (Hz/unit)':>19}  unit"]
        for r in rows:
            lines.append(f"{r['path']:<36}  {r['normalized']:>19.6g}  {r['d_frequency_hz']:>19.6g}  {r['unit']}")
        return "\n".join(lines)

    def _records(self, table: str) -> list[dict]:
        return self.rows()


def sensitivity(modes, paths=None) -> Sensitivity:
    """Sensitivities of every mode of `modes` to `paths` (default `default_paths`): see
    the module docs and `Sensitivity`. Raises ConfigError naming a path that does not
    resolve on the gear."""
    from .classify import degenerate_groups

    gear = modes.gear
    if paths is None:
        paths = default_paths(gear)
    elif isinstance(paths, str):
        paths = [paths]
    paths = [str(p) for p in paths]
    resolved = [_path_slots(gear, p) for p in paths]
    slots = sorted({s for r in resolved for s in r[0]})
    groups = degenerate_groups(modes.eigenvalues, modes.rtol)
    sizes = [len(g) for g in groups]
    raw = _core.eigenvalue_derivatives(gear.planets, gear._counts, gear._params,
                                       np.asfortranarray(modes.shapes), modes.eigenvalues, sizes, slots)
    row = {s: i for i, s in enumerate(slots)}
    n, p = len(modes), len(paths)
    lam = modes.eigenvalues
    eig, freq = np.zeros((n, p)), np.zeros((n, p))
    blocks = []
    moving = lam > 0
    for j, (ss, per_unit, theta) in enumerate(resolved):
        shift = sum(raw[row[s]] * c for s, c in zip(ss, per_unit))     # per config unit
        off, mine = 0, []
        for g in groups:
            k = len(g)
            b = shift[off:off + k * k].reshape(k, k, order="F")
            off += k * k
            mine.append(b)
            eig[g, j] = np.linalg.eigvalsh(b) if k > 1 else b[0, 0]
        blocks.append(mine)
        freq[moving, j] = theta * eig[moving, j] / (2.0 * lam[moving])
    return Sensitivity(modes, paths, [path_unit(p) for p in paths], eig, freq, blocks, groups)
