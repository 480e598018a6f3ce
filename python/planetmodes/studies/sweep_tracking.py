"""The chain of a sweep's mode tracking: which point each point is tracked to, which
points later calls (or chunks of a store) still need, and the chain tracker of the static
sweep (`Tracker`). The sweep at speed (`speed_sweep`) and the sweep store (`sweep_store`)
follow the same two rules.

Along the last axis a point is tracked to the point before it; in a two-parameter grid
the first point of a row is tracked to the first point of the row before, so the rows
link on their first point."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..classify import group_ids
from ..schema import GROUP_RTOL


def previous_points(ks: np.ndarray, shape: tuple) -> np.ndarray:
    """The points (flat indices) that the points `ks` (flat indices, each >= 1, any array
    shape) of a sweep of `shape` are tracked to: the point before, or for the first point
    of a grid's row the first point of the row before."""
    ks = np.asarray(ks)
    if len(shape) == 2:
        return np.where(ks % shape[1] == 0, ks - shape[1], ks - 1)
    return ks - 1


def previous_point(k: int, shape: tuple) -> int:
    """`previous_points` of one point `k`."""
    return int(previous_points(k, shape))


def kept_points(last: int, shape: tuple) -> set:
    """The points whose tracking state the points after `last` need: `last` itself and,
    in a grid, the first point of its row."""
    return {last, last - last % shape[1]} if len(shape) == 2 else {last}


class Tracker:
    """Chain MAC tracking point to point, fed one call of points at a time: along the last
    axis, rows linked on their first point. Keeps only the shapes later points are tracked
    against (the last point of the call, and in a grid the first point of its row). Each
    step is the Rust core's two-stage optimal assignment (`tracking.track_shapes`, the one
    of the Monte Carlo too), all pairs of a call in one `_core.track_stack`. Every point,
    the first included, holds the batch solver's raw shapes, so the reference of `order`
    (the first point) is in the same solver basis as the points tracked to it; the first
    point's order is the identity."""

    def __init__(self, shape: tuple, m_diag: np.ndarray, threads: int | None = None):
        self.shape = shape
        self.m_diag = np.asarray(m_diag, dtype=float)
        self.threads = threads
        self.kept: dict = {}     # point -> (shapes, order)

    def add(self, start: int, eigenvalues: np.ndarray, shapes: np.ndarray) -> np.ndarray:
        """The orders (c, N) of points start .. start + c - 1 (column tracked to each mode of
        the first point), from their eigenvalues (c, N) ascending and shapes (c, n, N)."""
        count, n_modes = eigenvalues.shape
        stop = start + count
        order = np.empty((count, n_modes), dtype=np.intp)
        ks = np.arange(max(start, 1), stop)
        prev = previous_points(ks, self.shape)
        if ks.size:
            inside = prev >= start
            modes = shapes.transpose(0, 2, 1)     # (c, N, n): the batch's layout, each mode a row
            if inside.all() and np.all(np.diff(prev) == 1):
                ref = modes[prev[0] - start:prev[-1] - start + 1]     # consecutive: a view, no copy
            else:
                ref = modes[np.where(inside, prev - start, 0)]
                for i in np.flatnonzero(~inside):
                    ref[i] = self.kept[int(prev[i])][0].T
            rows = slice(ks[0] - start, count)    # the tracked points of this call
            labels = group_ids(eigenvalues[rows], GROUP_RTOL)  # `sweep.DEGENERATE_RTOL`
            perm, _ = _core.track_stack(np.ascontiguousarray(ref), np.ascontiguousarray(modes[rows]),
                                        self.m_diag, labels, threads=self.threads)
        if start == 0:
            order[0] = np.arange(n_modes)
        for i, (k, p) in enumerate(zip(ks.tolist(), prev.tolist())):
            before = order[p - start] if p >= start else self.kept[p][1]
            order[k - start] = perm[i][before]
        self.kept = {k: (self.kept[k] if k < start else (np.array(shapes[k - start]), order[k - start]))
                     for k in kept_points(stop - 1, self.shape)}
        return order
