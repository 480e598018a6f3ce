"""Parameter sweeps: frequencies along one parameter or over a two-parameter grid,
with modes tracked point to point (MAC) and veering / crossing detection."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from ..classify import degenerate_groups
from ..config import ConfigError
from ..schema import GROUP_RTOL, MAX_SWEEP_POINTS, TYPES
from ..tracking import track_modes
from . import studyfile
from .batch import _float_array, as_gear, check_memory, solve_slots, threads_arg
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
CALL_BYTES = 2**27
"""Shapes solved per Rust call (bytes): the points are solved in calls of this size and
tracked as they come, so a sweep holds the shapes of a few points, never of all."""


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

    def save(self, path):
        """Write the result to a .npz file; see `load`. Returns the path written (".npz" is
        added to a name without it)."""
        meta = {"paths": self.paths, "shape": list(self.shape), "config": self.config, "veering": self.veering}
        arrays = {k: getattr(self, k) for k in ("values", "eigenvalues", "order", "types", "purity")}
        return studyfile.save(path, "sweep", meta, arrays)

    @classmethod
    def load(cls, path) -> "SweepResult":
        """Read a result written by `save`; its content is checked (`studies.filecheck`) and any
        problem is a ConfigError naming the file and the entry."""
        meta, arrays = studyfile.load(path, "sweep", "sweep")
        return cls(paths=meta["paths"], shape=tuple(meta["shape"]), config=meta["config"],
                   veering=meta["veering"], **arrays)


def sweep(gear, paths, values, threads: int | None = None) -> SweepResult:
    """Solve `gear` along a parameter or over a grid of two.

    gear: a `PlanetaryGear` or a config dict. paths: one path (see `planetmodes.studies.paths`)
    or a pair; values: a 1-D array (config units) or a pair of 1-D arrays (the grid is their
    outer product, first path slowest), at most `schema.MAX_SWEEP_POINTS` points whose result
    fits in memory. threads: 1 or more, capped at the machine's cores.
    The points are solved in calls of `CALL_BYTES` of shapes and tracked as they come.
    """
    gear = as_gear(gear)
    if isinstance(paths, str):
        paths, values = [paths], [values]
    if not isinstance(paths, (list, tuple)) or isinstance(values, (str, bytes)) \
            or not hasattr(values, "__len__"):
        raise ConfigError("paths", "give one path and its values, or two paths and two value arrays", paths)
    paths = list(paths)
    if not 1 <= len(paths) <= 2 or len(values) != len(paths):
        raise ConfigError("paths", "give one path and its values, or two paths and two value arrays", paths)
    threads = threads_arg(threads)
    axes = []
    for p, v in zip(paths, values):
        v = _float_array(v, f"values[{p}]")
        if v.ndim != 1 or v.size < 1:
            raise ConfigError(f"values[{p}]", "must be a non-empty 1-D array", v.shape)
        if not np.all(np.isfinite(v)):
            raise ConfigError(f"values[{p}]", "must be finite", float(v[~np.isfinite(v)][0]))
        axes.append(v)
    shape = tuple(a.size for a in axes)
    points = math.prod(shape)
    if points > MAX_SWEEP_POINTS:
        raise ConfigError("values", f"at most {MAX_SWEEP_POINTS} points", points)
    n = gear.n_dof
    # kept: values, eigenvalues, order, types, purity, and the raw types and purity per point
    check_memory("values", points * (8 * len(paths) + n * (8 + 8 + 1 + 8 + 1 + 8)), f"{points} points")
    targets, cols = [], []
    for c, p in enumerate(paths):
        for t in resolve_path(gear, p):
            targets.append(t)
            cols.append(c)
    grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    eigenvalues = np.zeros((points, n))
    raw_types = np.zeros((points, n), dtype=np.int8)
    raw_purity = np.zeros((points, n))
    order = np.zeros((points, n), dtype=np.intp)
    tracker = _Tracker(shape, np.diag(gear.mass_matrix()))
    step = max(1, CALL_BYTES // (8 * n * n))
    for start in range(0, points, step):
        stop = min(points, start + step)
        res = solve_slots(gear, targets, grid[start:stop][:, cols], shapes=True, purity=True,
                          threads=threads)
        if not np.all(res.ok):
            bad = int(np.flatnonzero(~res.ok)[0])
            raise ConfigError(f"values[{start + bad}]", f"sweep point is not physical: {res.failures[bad]}",
                              grid[start + bad].tolist())
        eigenvalues[start:stop], raw_types[start:stop], raw_purity[start:stop] = \
            res.eigenvalues, res.types, res.purity
        for k in range(start, stop):
            order[k] = tracker.add(k, res.eigenvalues[k - start], res.shapes[k - start])
    types = np.take_along_axis(raw_types, order, axis=1)
    purity = np.take_along_axis(raw_purity, order, axis=1)
    out = SweepResult(paths, shape, grid, eigenvalues, order, types, purity, gear.to_dict())
    if len(shape) == 1:
        out.veering = _veering(out.tracked_frequencies_hz, grid[:, 0], types, purity)
    return out


class _Tracker:
    """Chain MAC tracking point to point, fed one point at a time: along the last axis,
    rows linked on their first point. Keeps only the shapes later points are tracked
    against (the previous point, and in a grid the first point of the previous row)."""

    def __init__(self, shape: tuple, m_diag: np.ndarray):
        self.shape = shape
        self.gear = SimpleNamespace(mass_matrix=lambda: np.diag(m_diag))
        self.kept: dict = {}     # point -> (modes, order)

    def previous(self, k: int) -> int:
        if len(self.shape) == 2 and k % self.shape[1] == 0:
            return k - self.shape[1]  # first point of a row: the first point of the row before
        return k - 1

    def add(self, k: int, eigenvalues: np.ndarray, shapes: np.ndarray) -> np.ndarray:
        """The order of point k (column tracked to each mode of the first point)."""
        modes = SimpleNamespace(gear=self.gear, shapes=np.array(shapes), eigenvalues=eigenvalues)
        if k == 0:
            order = np.arange(len(eigenvalues))
        else:
            prev_modes, prev_order = self.kept[self.previous(k)]
            order = track_modes(prev_modes, modes).permutation[prev_order]
        self.kept[k] = (modes, order)
        # later points need this point and, in a grid, the first point of this row
        need = {k, k - k % self.shape[1]} if len(self.shape) == 2 else {k}
        for old in [j for j in self.kept if j not in need]:
            del self.kept[old]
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
