"""Parameter sweeps: frequencies along one parameter or over a two-parameter grid,
with modes tracked point to point (MAC) and veering / crossing detection.

An axis of a sweep is one parameter path or several tied paths ("a + b", see
`studies.paths`) moved together: every target is set to the swept value, or, with
``relative=True``, scaled by it (value = factor * the target's nominal value), which ties
parameters of different sizes or units. Points and modes in records count from 1."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..classify import group_ids
from ..config import ConfigError
from ..export import TableExport, format_hz
from ..schema import BATCH_RTOL, GROUP_RTOL, MAX_SWEEP_POINTS, TYPES, UNIT_QUANTITIES, field_unit
from . import studyfile
from .batch import _float_array, as_gear, check_memory, fast_bound, rtol_arg, solve_slots, threads_arg
from .paths import join_tie, nominal_value, resolve_path
from .sweep_tracking import Tracker

__all__ = ["sweep", "SweepResult", "sweep_spec", "SWEEP_KEYS"]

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
class SweepResult(TableExport):
    """A sweep. paths: one string per axis (tied paths joined by " + "); relative: per axis,
    True when its values are factors of the nominal values; values (points, d) in config
    units (or factors) on a grid of `shape`; frequencies_hz (points, n) ascending; order
    (points, n): column of frequencies_hz tracked to mode j of the first point; types
    (points, n) codes (0 RA, 1 TT, 2 P; `type_names` the names) and purity (points, n) of
    the tracked modes; veering: list of dicts (modes and groups 1-based, kind
    "veering"/"crossing", point 1-based, value, gap_hz, same_type) of a 1-D sweep;
    solver_path (points,) int8 codes into `studies.batch.PATHS` (0 fast, 1 accurate) and
    error_bound (points,) the largest relative error bound of each point's eigenvalues
    (within `rtol`, the sweep's bound; see `solve_batch`).

    Tables (`records`, `to_csv`, `to_json`, `to_pandas`): "points" (long form: point
    1-based, the value of each axis, mode 1-based as tracked from the first point,
    frequency_hz, type, purity) and "veering" (the events)."""

    paths: list
    shape: tuple
    values: np.ndarray
    eigenvalues: np.ndarray
    order: np.ndarray
    types: np.ndarray
    purity: np.ndarray
    config: dict = field(default_factory=dict)
    veering: list = field(default_factory=list)
    relative: list = field(default_factory=list)
    solver_path: np.ndarray | None = None
    error_bound: np.ndarray | None = None
    rtol: float = BATCH_RTOL

    TABLES = ("points", "veering")

    def __post_init__(self):
        # results written before the per-point solver choice came from the fast path
        if self.solver_path is None:
            self.solver_path = np.zeros(len(self.eigenvalues), dtype=np.int8)
        if self.error_bound is None:
            self.error_bound = fast_bound(self.eigenvalues) if len(self.eigenvalues) else np.zeros(0)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(self.eigenvalues) / (2.0 * math.pi)

    @property
    def tracked_frequencies_hz(self) -> np.ndarray:
        return np.take_along_axis(self.frequencies_hz, self.order, axis=1)

    @property
    def type_names(self) -> np.ndarray:
        """(points, n) object array: the type names of `types` (the tracked modes)."""
        return np.array(TYPES, dtype=object)[self.types]

    def is_relative(self, axis: int = 0) -> bool:
        """True when the values of `axis` are factors of the nominal values."""
        return bool(self.relative[axis]) if axis < len(self.relative) else False

    def plot(self, **kwargs):
        """Figure: tracked frequencies against the swept parameter, coloured by type,
        veering regions marked (`plotting.plot_sweep`)."""
        from ..plotting import plot_sweep

        return plot_sweep(self, **kwargs)

    def _records(self, table: str) -> list[dict]:
        if table == "veering":
            return [dict(e) for e in self.veering]
        f = self.tracked_frequencies_hz
        names = self.type_names
        keys = [f"{p} (factor)" if self.is_relative(a) else p for a, p in enumerate(self.paths)]
        out = []
        for k in range(f.shape[0]):
            at = {key: float(v) for key, v in zip(keys, self.values[k])}
            for j in range(f.shape[1]):
                out.append({"point": k + 1, **at, "mode": j + 1, "frequency_hz": float(f[k, j]),
                            "type": names[k, j], "purity": float(self.purity[k, j])})
        return out

    def __repr__(self) -> str:
        axes = " x ".join(f"{p}{' (factor)' if self.is_relative(a) else ''} "
                          f"{self.values[:, a].min():g} to {self.values[:, a].max():g}"
                          for a, p in enumerate(self.paths))
        shape = " x ".join(str(n) for n in self.shape)
        f = self.frequencies_hz
        events = f", {len(self.veering)} veering/crossing events" if len(self.shape) == 1 else ""
        return (f"<SweepResult: {axes}, {shape} points, {f.shape[1]} modes "
                f"({format_hz(f.min())} to {format_hz(f.max())} Hz){events}>")

    def _saved(self) -> tuple[dict, dict]:
        """(metadata, arrays) as `save` writes them."""
        meta = {"paths": self.paths, "shape": list(self.shape), "config": self.config, "veering": self.veering,
                "relative": [bool(r) for r in self.relative], "rtol": self.rtol}
        arrays = {k: getattr(self, k) for k in ("values", "eigenvalues", "order", "types", "purity",
                                                 "solver_path", "error_bound")}
        return meta, arrays

    def save(self, path):
        """Write the result to a .npz file, or to a zarr store (`studies.zarrfile`, fast) when
        `path` ends with ".zarr"; see `load`. Returns the path written (".npz" is added to
        another name without it)."""
        from . import store, zarrfile

        meta, arrays = self._saved()
        if store.is_store(path):
            return zarrfile.save(path, "sweep", meta, arrays)
        return studyfile.save(path, "sweep", meta, arrays)

    @classmethod
    def open(cls, path) -> "SweepResult":
        """A sweep store (a complete `pm.sweep(..., store=path)` run or a `.save` to .zarr):
        as `load` (a sweep fits in memory: at most `schema.MAX_SWEEP_POINTS` points)."""
        return cls.load(path)

    @classmethod
    def load(cls, path) -> "SweepResult":
        """Read a result written by `save` (.npz or .zarr); its content is checked
        (`studies.filecheck`) and any problem is a ConfigError naming the file and the entry."""
        from . import store, zarrfile

        meta, arrays = zarrfile.read(path, "sweep") if store.is_store(path) else \
            studyfile.load(path, "sweep", "sweep")
        if "operating" in meta:   # at speed (studies.speed_sweep)
            from .speed_sweep import SpeedSweepResult as cls

            arrays["operating"] = meta["operating"]
        return cls(paths=meta["paths"], shape=tuple(meta["shape"]), config=meta["config"],
                   veering=meta["veering"], relative=list(meta.get("relative", [])),
                   rtol=meta.get("rtol", BATCH_RTOL), **arrays)


def _axis_paths(paths, values) -> tuple[list[str], list]:
    """(one path string per axis, one value array per axis) from sweep's arguments."""
    if isinstance(paths, str):
        return [join_tie(paths)], [values]
    if not isinstance(paths, (list, tuple)) or isinstance(values, (str, bytes)) \
            or not hasattr(values, "__len__"):
        raise ConfigError("paths", "give one path and its values, or two paths and two value arrays", paths)
    paths = list(paths)
    for p in paths:
        if not (isinstance(p, str) or (isinstance(p, (list, tuple)) and all(isinstance(q, str) for q in p))):
            raise ConfigError("paths", "every axis is a parameter path or a list of tied paths", p)
    return [join_tie(p) for p in paths], values


def sweep(gear, paths, values, threads: int | None = None, relative=False,
          rtol: float = BATCH_RTOL, *, operating=None, store=None, chunk_size: int | None = None) -> SweepResult:
    """Solve `gear` along a parameter or over a grid of two.

    paths: one axis or a pair of axes; an axis is a parameter path (see
        `planetmodes.studies.paths`), tied paths "a + b" or a list of tied paths
        (["a", "b"] inside the pair: ``[["a", "b"]]`` is one tied axis).
    values: a 1-D array per axis (config units, or factors with `relative`); a grid is the
        outer product, first axis slowest; at most `schema.MAX_SWEEP_POINTS` points whose
        result fits in memory.
    gear: a `PlanetaryGear` or a config dict. threads: 1 or more, capped at the machine's
        cores. The points are solved in calls of `CALL_BYTES` of shapes and tracked as they come.
    relative: True (every axis) or one bool per axis: the values are factors on each
        target's nominal value instead of the value itself.
    rtol: the relative error bound asked of every eigenvalue at every point (default
        `schema.BATCH_RTOL`): the fast path where its bound is within it, the accurate
        path elsewhere (`SweepResult.solver_path`, `.error_bound`).
    operating: an `OperatingPoint` (or a table, or True for the gear's [operating] table):
        every point at speed, an axis may be the speed "operating.speed_rpm"
        (`studies.speed_sweep`, a `SpeedSweepResult`; rtol does not apply).
    store: a path ending with ".zarr" (or an fsspec URL): the points are written to this
        store chunk by chunk as they are solved (`studies.sweep_store`); rerunning the same
        sweep with the store resumes after its last complete chunk. chunk_size: points per
        stored chunk (default `sweep_store.CHUNK`); the result does not depend on it.
    Raises ConfigError naming the path or value for an unknown path, tied paths of
    different units swept by value, or a point that is not physical.
    """
    gear = as_gear(gear)
    if operating is not None:
        from .speed_sweep import plan_at_speed

        plan = plan_at_speed(gear, paths, values, operating, threads, relative)
    else:
        plan = _plan(gear, paths, values, relative, rtol, threads)
    if store is not None:
        from .sweep_store import run

        return run(plan, store, chunk_size)
    arrays = {name: np.zeros((plan.points,) + ((plan.n,) if wide else ()), dtype=dtype)
              for name, (dtype, wide) in plan.arrays.items()}
    state: dict = {}
    for start in range(0, plan.points, plan.step):
        stop = min(plan.points, start + plan.step)
        rows, state = plan.solve(start, stop, state)
        for name, a in rows.items():
            arrays[name][start:stop] = a
    return plan.finish(arrays)


@dataclass
class _Plan:
    """A sweep checked and laid out, solved in calls of points by `solve` (rows of
    `arrays`: name -> (dtype, one column per mode)) with the tracking state carried from
    call to call (a dict: point -> (tracked shapes, order); `sweep_store` stores it with
    every chunk), and made a result by `finish` from the full arrays. `identity`: what
    makes two runs the same sweep (a JSON table)."""

    shape: tuple
    grid: np.ndarray
    n: int
    step: int
    arrays: dict
    solve: object
    finish: object
    identity: dict
    complex_shapes: bool = False
    dofs: int = 0
    """Rows of every point's shapes (the gear's n DOFs): the tracking state's shapes (n, N)."""

    @property
    def points(self) -> int:
        return int(self.grid.shape[0])


def _axes(paths, values, relative):
    """(paths, relative flags, axis value arrays, grid, shape) of a sweep's arguments, checked."""
    paths, values = _axis_paths(paths, values)
    if not 1 <= len(paths) <= 2 or len(values) != len(paths):
        raise ConfigError("paths", "give one path and its values, or two paths and two value arrays", paths)
    if isinstance(relative, (bool, np.bool_)):
        rel = [bool(relative)] * len(paths)
    elif isinstance(relative, (list, tuple)) and all(isinstance(r, (bool, np.bool_)) for r in relative):
        rel = [bool(r) for r in relative]
    else:
        raise ConfigError("relative", f"give one bool or one per axis ({len(paths)})", relative)
    if len(rel) != len(paths):
        raise ConfigError("relative", f"give one bool or one per axis ({len(paths)})", relative)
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
    grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    return paths, rel, axes, grid, shape


def _targets(gear, paths, rel, grid, skip=None):
    """(targets, (points, targets) values in config units) of the sweep's axes."""
    targets, cols, scale, owner = [], [], [], {}
    for c, p in enumerate(paths):
        if p == skip:
            continue
        ts = resolve_path(gear, p)
        units = sorted({field_unit(t.path) for t in ts})
        if not rel[c] and len(units) > 1:
            raise ConfigError(p, "tied paths of different units ("
                              + ", ".join(f"{u}: {UNIT_QUANTITIES.get(u, u)}" for u in units)
                              + ") cannot take one value: sweep them by a factor (relative=True)", p)
        for t in ts:
            if t in owner:
                raise ConfigError("paths", f"{t.label} is swept by two axes ({owner[t]} and {p})", paths)
            owner[t] = p
            targets.append(t)
            cols.append(c)
            scale.append(nominal_value(gear, t) if rel[c] else 1.0)
    values = grid[:, cols] * np.array(scale)[None, :] if targets else np.zeros((grid.shape[0], 0))
    return targets, values


def raise_failure(res, start: int, shape: tuple) -> None:
    """ConfigError naming the first point of a call that did not solve (none: nothing)."""
    if not np.all(res.ok):
        bad = int(np.flatnonzero(~res.ok)[0])
        if len(shape) == 1:
            raise ConfigError(f"values[{start + bad}]", res.failures[bad])
        i, j = np.unravel_index(start + bad, shape)
        raise ConfigError("values", f"{res.failures[bad]} (at values[0][{i}] and values[1][{j}])")


def _plan(gear, paths, values, relative, rtol, threads) -> _Plan:
    paths, rel, axes, grid, shape = _axes(paths, values, relative)
    threads = threads_arg(threads)
    rtol = rtol_arg(rtol)
    points = grid.shape[0]
    n = gear.n_free  # modes per point (n_dof unless DOFs are held)
    # kept: values, eigenvalues, order, types, purity, and the raw types and purity per point
    check_memory("values", points * (8 * len(paths) + n * (8 + 8 + 1 + 8 + 1 + 8)), f"{points} points")
    targets, target_values = _targets(gear, paths, rel, grid)
    m_diag = gear._mass_diagonal
    config = gear.to_dict()

    def solve(start, stop, state):
        res = solve_slots(gear, targets, target_values[start:stop], shapes=True, purity=True,
                          threads=threads, rtol=rtol)
        raise_failure(res, start, shape)
        tracker = Tracker(shape, m_diag, threads)
        tracker.kept = state
        order = tracker.add(start, res.eigenvalues, res.shapes)
        return {"eigenvalues": res.eigenvalues, "raw_types": res.types, "raw_purity": res.purity,
                "order": order, "solver_path": res.solver_path, "error_bound": res.error_bound}, tracker.kept

    def finish(a):
        order = a["order"].astype(np.intp)
        tracked = order + np.arange(0, order.size, n)[:, None]    # flat indices of the tracked modes
        types = a["raw_types"].ravel()[tracked]
        purity = a["raw_purity"].ravel()[tracked]
        out = SweepResult(paths, shape, grid, a["eigenvalues"], order, types, purity, config, relative=rel,
                          solver_path=a["solver_path"], error_bound=a["error_bound"], rtol=rtol)
        if len(shape) == 1:
            out.veering = _veering(out.tracked_frequencies_hz, grid[:, 0], types, purity)
        return out

    arrays = {"eigenvalues": ("f8", True), "raw_types": ("i1", True), "raw_purity": ("f8", True),
              "order": ("i2", True), "solver_path": ("i1", False), "error_bound": ("f8", False)}
    identity = {"config": config, "paths": paths, "axes": [a.tolist() for a in axes], "relative": rel,
                "rtol": rtol}
    return _Plan(shape, grid, n, max(1, CALL_BYTES // (8 * gear.n_dof * n)), arrays, solve,
                 finish, identity, dofs=gear.n_dof)


SWEEP_KEYS = ("path", "start", "stop", "count", "spacing", "relative", "rtol", "operating")
"""The keys of a config's [sweep] table (path, start, stop and count required; operating: a
table {fixed, input, speed_rpm} or true for the gear's [operating] table, `studies.speed`)."""


def sweep_spec(table, where: str = "sweep") -> dict:
    """A config's [sweep] table checked: {"path", "values" (1-D array), "relative", "log",
    "rtol", "operating"} (rtol optional, default `schema.BATCH_RTOL`: see `sweep`; operating
    optional, as given: checked against the gear by `studies.speed.operating_arg`).

    start/stop are numbers in the path's unit or quantity strings ("5 kN/um"), or factors
    with ``relative = true``; spacing "linear" (default) or "log"; count >= 2.
    """
    from ..units import to_si

    if not isinstance(table, dict):
        raise ConfigError(where, "must be a table", table)
    for key in table:
        if key not in SWEEP_KEYS:
            raise ConfigError(f"{where}.{key}", f"unknown key (one of {', '.join(SWEEP_KEYS)})", table[key])
    for key in ("path", "start", "stop", "count"):
        if key not in table:
            raise ConfigError(f"{where}.{key}", "required field is missing")
    path = table["path"]
    if isinstance(path, list) and all(isinstance(p, str) for p in path):
        path = join_tie(path)
    if not isinstance(path, str) or not path.strip():
        raise ConfigError(f"{where}.path", "must be a parameter path (a string)", path)
    relative = table.get("relative", False)
    if not isinstance(relative, bool):
        raise ConfigError(f"{where}.relative", "must be true or false", relative)
    spacing = table.get("spacing", "linear")
    if spacing not in ("linear", "log"):
        raise ConfigError(f"{where}.spacing", "must be 'linear' or 'log'", spacing)
    count = table["count"]
    if isinstance(count, bool) or not isinstance(count, int) or count < 2:
        raise ConfigError(f"{where}.count", "must be an integer >= 2", count)
    if count > MAX_SWEEP_POINTS:
        raise ConfigError(f"{where}.count", f"must be <= {MAX_SWEEP_POINTS}", count)
    units = {field_unit(m) for m in path.split("+")}
    unit = units.pop() if len(units) == 1 else ""
    ends = []
    for key in ("start", "stop"):
        v = table[key]
        if isinstance(v, str) and not relative and unit:
            v = to_si(v, unit, f"{where}.{key}")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{where}.{key}", "must be a finite number" + ("" if relative else
                              " or a quantity string"), v)
        ends.append(float(v))
    if spacing == "log" and min(ends) <= 0:
        raise ConfigError(f"{where}.start", "start and stop must be > 0 with spacing = \"log\"", ends)
    values = np.geomspace(*ends, count) if spacing == "log" else np.linspace(*ends, count)
    rtol = rtol_arg(table.get("rtol", BATCH_RTOL), f"{where}.rtol")
    return {"path": path, "values": values, "relative": relative, "log": spacing == "log", "rtol": rtol,
            "operating": table.get("operating")}


def _veering(f: np.ndarray, x: np.ndarray, types=None, purity=None) -> list[dict]:
    """Veering (interior gap minimum, no crossing) and crossing (tracked order swaps) events
    between every two tracked modes that are neighbours in frequency somewhere in the sweep.

    Two pure modes of different types (purity > `PURE`) are uncoupled (Section 3): a gap
    minimum between them is a near approach, not a veering. MAC tracking follows the shapes,
    so a veering sampled more coarsely than its width shows as a crossing of two modes of
    the same type: events carry `same_type` so such a case can be told apart. Degenerate
    groups of the first point (TT pairs, planet groups) count once: `modes` names the first
    member of each, `groups` all members. Mode numbers and `point` count from 1 (the
    event at point k is at row k - 1 of the result's arrays)."""
    events = []
    pts = f.shape[0]
    if pts < 3:
        return events
    rank0 = np.argsort(np.argsort(f[0], kind="stable"), kind="stable")  # order at the first point
    # degenerate groups of the first point move together: one event per pair of groups
    by_rank = np.argsort(f[0], kind="stable")
    ids = group_ids(f[0][by_rank] ** 2)                      # `degenerate_groups` of the first point
    group_of = np.empty(f.shape[1], dtype=int)
    group_of[by_rank] = ids
    sizes = np.bincount(ids)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    # each group's columns ascending (1-based), and its member of lowest rank (its first)
    members = [[] for _ in range(sizes.size)]
    for col, gi in enumerate(group_of.tolist()):
        members[gi].append(col + 1)
    reps = by_rank[starts]
    by_f = reps[np.argsort(f[:, reps], axis=1, kind="stable")]      # (points, groups)
    lo, hi = by_f[:, :-1].ravel(), by_f[:, 1:].ravel()                 # neighbours in frequency
    swap = rank0[lo] > rank0[hi]
    n = f.shape[1]
    # every pair (a, b) once, a the one of lower first-point rank, in the order of those ranks
    seen = np.zeros(n * n, dtype=bool)
    seen[np.where(swap, hi, lo) * n + np.where(swap, lo, hi)] = True
    codes = np.flatnonzero(seen)
    a_all, b_all = codes // n, codes % n
    ranked = np.lexsort((rank0[b_all], rank0[a_all]))
    a_all, b_all = a_all[ranked], b_all[ranked]
    fa = f[:, a_all]
    keep = fa.any(axis=0)                 # not a mode that is zero at every point (rigid)
    a_all, b_all = a_all[keep], b_all[keep]
    fa, fb = fa[:, keep], f[:, b_all]                                  # (points, pairs)
    d = fb - fa
    # a gap within round-off of zero (the two modes of a degenerate pair) has no sign:
    # its noise must not read as crossings
    sign = np.where(np.abs(d) > DEGENERATE_RTOL * np.maximum(np.abs(fa), np.abs(fb)), np.sign(d), 0.0)
    live = sign.any(axis=0)
    # crossings: a sign change between consecutive signed points of a pair; where both
    # points are signed (every point of most pairs) that is a change from the point before
    signed = sign != 0
    flip = np.zeros_like(signed)
    flip[1:] = signed[1:] & signed[:-1] & (sign[1:] != sign[:-1])
    gappy = np.flatnonzero(live & ~signed.all(axis=0))    # pairs with unsigned points among signed
    if gappy.size:
        s, on = sign[:, gappy], signed[:, gappy]
        last = np.maximum.accumulate(np.where(on, np.arange(pts)[:, None], -1), axis=0)  # last signed row <= k
        before = np.vstack([np.full((1, gappy.size), -1), last[:-1]])                    # ... < k
        flip[:, gappy] = on & (before >= 0) & (s != s[np.maximum(before, 0), np.arange(gappy.size)[None, :]])
    group_of = group_of.tolist()

    def add_events(kind, k, c, gap):
        """The events of `kind` at points k (E,) of pairs c (E,) with gaps gap (E,)."""
        a, b = a_all[c], b_all[c]
        same = (types[k, a] == types[k, b]).tolist() if types is not None else [None] * len(c)
        values = np.asarray(x, dtype=float)[k].tolist()
        for k_, a_, b_, v, g_, s_ in zip(k.tolist(), a.tolist(), b.tolist(), values, gap.tolist(), same):
            events.append({"modes": [a_ + 1, b_ + 1], "kind": kind, "point": k_ + 1, "value": v, "gap_hz": g_,
                           "same_type": s_, "groups": [members[group_of[a_]], members[group_of[b_]]]})

    k, c = np.nonzero(flip)
    add_events("crossing", k, c, np.abs(d[k, c]))
    # veerings: pairs without a crossing whose gap has an interior minimum, all candidates
    # at once (c: candidate pairs, k: the point of each one's smallest interior gap)
    c = np.flatnonzero(live & ~flip.any(axis=0) & signed[0] & signed[-1])
    gaps = d[:, c] * sign[0, c][None, :]                                # (points, candidates)
    k = np.argmin(gaps[1:-1], axis=0) + 1                               # interior minimum
    at = np.arange(c.size)
    g = gaps[k, at]
    veer = (g < VEER_RATIO * np.minimum(gaps[0], gaps[-1])) & (g <= gaps[k - 1, at]) & (g <= gaps[k + 1, at])
    a, b = a_all[c], b_all[c]
    if types is not None:   # two pure modes of different types do not interact
        veer &= ~((types[k, a] != types[k, b]) & (np.minimum(purity[k, a], purity[k, b]) > PURE))
    lo, hi = np.minimum(f[k, a], f[k, b]), np.maximum(f[k, a], f[k, b])
    fk = f[k]                                                           # (candidates, n)
    between = (fk > (lo * (1 + DEGENERATE_RTOL))[:, None]) & (fk < (hi * (1 - DEGENERATE_RTOL))[:, None])
    veer &= ~between.any(axis=1)                                        # neighbours where closest
    add_events("veering", k[veer], c[veer], g[veer])
    events.sort(key=lambda e: (e["point"], e["modes"]))
    return events
