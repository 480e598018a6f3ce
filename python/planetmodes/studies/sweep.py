"""Parameter sweeps: frequencies along one parameter or over a two-parameter grid,
with modes tracked point to point (MAC) and veering / crossing detection."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from ..classify import degenerate_groups
from ..config import ConfigError
from ..schema import GROUP_RTOL, TYPES
from ..tracking import track_modes
from . import studyfile
from .batch import solve_slots
from .paths import resolve_path

__all__ = ["sweep", "SweepResult"]

VEER_RATIO = 0.5
"""An interior minimum of the gap between neighbouring tracked modes below this
fraction of the gaps at both ends of the sweep counts as a veering."""
DEGENERATE_RTOL = GROUP_RTOL
"""Gaps below this fraction of the frequency are round-off (degenerate pairs): neither
side of a crossing nor the start of a veering (`schema.GROUP_RTOL`)."""
PURE = 1.0 - 1e-6
"""Modes purer than this are taken as exactly of their type (types do not interact)."""


@dataclass
class SweepResult:
    """A sweep. values (points, d) config units on a grid of `shape`; frequencies_hz (points, n)
    ascending; order (points, n): column of frequencies_hz tracked to mode j of the first point;
    types (points, n) codes (0 RA, 1 TT, 2 P) and purity (points, n) of the tracked modes;
    veering: list of dicts (modes, kind "veering"/"crossing", point, value, gap_hz)."""

    paths: list
    shape: tuple
    values: np.ndarray
    eigenvalues: np.ndarray
    order: np.ndarray
    types: np.ndarray
    purity: np.ndarray
    config: dict = field(default_factory=dict)
    veering: list = field(default_factory=list)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(self.eigenvalues) / (2.0 * math.pi)

    @property
    def tracked_frequencies_hz(self) -> np.ndarray:
        return np.take_along_axis(self.frequencies_hz, self.order, axis=1)

    def type_names(self) -> np.ndarray:
        return np.array(TYPES, dtype=object)[self.types]

    def plot(self, **kwargs):
        """Figure: tracked frequencies against the swept parameter, coloured by type,
        veering regions marked (`plotting.plot_sweep`)."""
        from ..plotting import plot_sweep

        return plot_sweep(self, **kwargs)

    def save(self, path) -> None:
        """Write the result to a .npz file; see `load`."""
        meta = {"paths": self.paths, "shape": list(self.shape), "config": self.config, "veering": self.veering}
        arrays = {k: getattr(self, k) for k in ("values", "eigenvalues", "order", "types", "purity")}
        studyfile.save(path, "sweep", meta, arrays)

    @classmethod
    def load(cls, path) -> "SweepResult":
        """Read a result written by `save`."""
        meta, arrays = studyfile.load(path, "sweep", "sweep")
        return cls(paths=meta["paths"], shape=tuple(meta["shape"]), config=meta["config"],
                   veering=meta["veering"], **arrays)


def sweep(gear, paths, values, threads: int | None = None) -> SweepResult:
    """Solve `gear` along a parameter or over a grid of two.

    paths: one path (see `planetmodes.studies.paths`) or a pair; values: a 1-D array (config units)
    or a pair of 1-D arrays (the grid is their outer product, first path slowest).
    """
    if isinstance(paths, str):
        paths, values = [paths], [values]
    paths = list(paths)
    if not 1 <= len(paths) <= 2 or len(values) != len(paths):
        raise ConfigError("paths", "give one path and its values, or two paths and two value arrays", paths)
    axes = []
    for p, v in zip(paths, values):
        v = np.asarray(v, dtype=float)
        if v.ndim != 1 or v.size < 1:
            raise ConfigError(f"values[{p}]", "must be a non-empty 1-D array", v.shape)
        axes.append(v)
    grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    shape = tuple(a.size for a in axes)
    targets, cols = [], []
    for c, p in enumerate(paths):
        for t in resolve_path(gear, p):
            targets.append(t)
            cols.append(c)
    res = solve_slots(gear, targets, grid[:, cols], shapes=True, purity=True, threads=threads)
    if not np.all(res.ok):
        bad = int(np.flatnonzero(~res.ok)[0])
        raise ConfigError(f"values[{bad}]", f"sweep point is not physical: {res.failures[bad]}", grid[bad].tolist())
    m_diag = np.diag(gear.mass_matrix())
    order = _track(res, shape, gear, m_diag)
    types = np.take_along_axis(res.types, order, axis=1)
    purity = np.take_along_axis(res.purity, order, axis=1)
    out = SweepResult(paths, shape, grid, res.eigenvalues, order, types, purity, gear.to_dict())
    if len(shape) == 1:
        out.veering = _veering(out.tracked_frequencies_hz, grid[:, 0], types, purity)
    return out


def _track(res, shape, gear, m_diag) -> np.ndarray:
    """Chain MAC tracking point to point: along the last axis, rows linked on the first column."""
    pts = res.eigenvalues.shape[0]
    n = res.eigenvalues.shape[1]
    order = np.zeros((pts, n), dtype=np.intp)
    order[0] = np.arange(n)
    fake = SimpleNamespace(mass_matrix=lambda: np.diag(m_diag))
    modes = lambda k: SimpleNamespace(gear=fake, shapes=res.shapes[k], eigenvalues=res.eigenvalues[k])  # noqa: E731
    idx = np.arange(pts).reshape(shape)
    for k in range(1, pts):
        pos = np.unravel_index(k, shape)
        prev = idx[(pos[0] - 1, 0)] if len(shape) == 2 and pos[1] == 0 else k - 1
        perm = track_modes(modes(prev), modes(k)).permutation
        order[k] = perm[order[prev]]
    return order


def _veering(f: np.ndarray, x: np.ndarray, types=None, purity=None) -> list[dict]:
    """Veering (interior gap minimum, no crossing) and crossing (tracked order swaps) events
    between every two tracked modes that are neighbours in frequency somewhere in the sweep.

    Two pure modes of different types (purity > `PURE`) are uncoupled (Section 3): a gap
    minimum between them is a near approach, not a veering. MAC tracking follows the shapes,
    so a veering sampled more coarsely than its width shows as a crossing of two modes of
    the same type: events carry `same_type` so such a case can be told apart. Degenerate
    groups of the first point (TT pairs, planet groups) count once: `modes` names the first
    member of each, `groups` all members."""
    events = []
    pts = f.shape[0]
    if pts < 3:
        return events
    rank0 = np.argsort(np.argsort(f[0], kind="stable"), kind="stable")  # order at the first point
    # degenerate groups of the first point move together: one event per pair of groups
    group_of = np.empty(f.shape[1], dtype=int)
    groups = degenerate_groups(np.sort(f[0]) ** 2)
    for gi, g in enumerate(groups):
        group_of[np.argsort(f[0], kind="stable")[g]] = gi
    members = [sorted(int(c) + 1 for c in np.flatnonzero(group_of == gi)) for gi in range(len(groups))]
    lead = np.array([min(np.flatnonzero(group_of == gi), key=lambda c: rank0[c]) for gi in range(len(groups))])
    pairs = set()
    for k in range(pts):
        reps = lead[np.unique(group_of)]
        by_f = reps[np.argsort(f[k, reps], kind="stable")]
        for a, b in zip(by_f[:-1], by_f[1:]):
            pairs.add((a, b) if rank0[a] < rank0[b] else (b, a))
    tol = lambda a, b: DEGENERATE_RTOL * np.maximum(np.abs(f[:, a]), np.abs(f[:, b]))  # noqa: E731
    for a, b in sorted(pairs, key=lambda ab: (rank0[ab[0]], rank0[ab[1]])):
        if np.all(f[:, a] == 0):
            continue
        d = f[:, b] - f[:, a]
        # a gap within round-off of zero (the two modes of a degenerate pair) has no sign:
        # its noise must not read as crossings
        sign = np.where(np.abs(d) > tol(a, b), np.sign(d), 0.0)
        if not sign.any():
            continue
        same = (lambda k: bool(types[k, a] == types[k, b])) if types is not None else (lambda k: None)
        nz = np.flatnonzero(sign)
        flips = nz[1:][sign[nz[1:]] != sign[nz[:-1]]]
        for k in flips:
            events.append({"modes": [int(a) + 1, int(b) + 1], "kind": "crossing", "point": int(k),
                           "value": float(x[k]), "gap_hz": float(abs(d[k])), "same_type": same(k),
                           "groups": [members[group_of[a]], members[group_of[b]]]})
        if flips.size or sign[0] == 0 or sign[-1] == 0:
            continue
        g = d * sign[0]
        k = int(np.argmin(g[1:-1])) + 1
        if types is not None and types[k, a] != types[k, b] and min(purity[k, a], purity[k, b]) > PURE:
            continue
        lo, hi = sorted((f[k, a], f[k, b]))
        between = (f[k] > lo * (1 + DEGENERATE_RTOL)) & (f[k] < hi * (1 - DEGENERATE_RTOL))
        if between.any():
            continue  # not neighbours where they come closest
        if g[k] < VEER_RATIO * min(g[0], g[-1]) and g[k] <= g[k - 1] and g[k] <= g[k + 1]:
            events.append({"modes": [int(a) + 1, int(b) + 1], "kind": "veering", "point": k,
                           "value": float(x[k]), "gap_hz": float(g[k]), "same_type": same(k),
                           "groups": [members[group_of[a]], members[group_of[b]]]})
    events.sort(key=lambda e: (e["point"], e["modes"]))
    return events
