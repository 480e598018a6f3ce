"""Sweeps written to a zarr v3 store as they run (`pm.sweep(..., store="s.zarr")`), resumed
after a crash or Ctrl-C, read back by `SweepResult.load` / `SweepResult.open`.

Algorithm: the sweep's `sweep._Plan` is solved chunk by chunk (`chunk_size` points, one
Rust call each), in point order, and every chunk is written as soon as it is solved: its
rows of the plan's working arrays, then the tracking state after it (the shapes and order
of the one or two points later points are tracked against: the last point and, in a grid,
the first point of its row), then its `chunk_done` flag. Tracking is a chain from point to
point and the state carried across chunks is exactly the in-memory one, so the result does
not depend on the chunk size, and a resumed run (which restarts after the last complete
chunk from that chunk's stored state) writes the same store as an uninterrupted one. When
every chunk is done, the plan's `finish` (tracked types and purity, veering events) makes
the result, which is written in the layout of `SweepResult.save` (`studies.zarrfile`).

Layout (a zarr v3 group):

* attribute "planetmodes": kind "sweep", format `store.FORMAT`, version, and "run": the
  sweep's identity (config, paths, axis values, relative, rtol or operating point,
  chunk_size, version) with "complete" (false until the result is written); once complete,
  also the metadata `SweepResult.save` writes;
* group "run": the working arrays (points, ...) in chunks of `chunk_size` rows (the plan's
  `arrays`: eigenvalues or omega, raw types and purity, order, ...), chunk_done (chunks,)
  uint8, track_points (chunks, 2) int64 (-1: none), track_order (chunks, 2, N) int16,
  track_shapes (chunks, 2, n, W) float64 (complex shapes at speed as (re, im) pairs,
  W = 2N) and at speed track_omega (chunks, 2, N) float64, all created with the store;
  deleted once the result is written;
* the result arrays of `SweepResult.save` (values, eigenvalues, order, types, purity, ...).

A store of another sweep (any entry of the identity) is refused with a ConfigError naming
the first difference; a store that is not a sweep store, likewise.
"""

from __future__ import annotations

import sys

import numpy as np

from ..config import ConfigError
from .sweep_tracking import kept_points

__all__ = ["run", "CHUNK"]

CHUNK = 1024
"""Points per stored chunk by default (at p = 4 about 15 MB of shapes per Rust call)."""
_KEPT = 2
"""Tracking state points stored per chunk (the last point, the first of its row)."""


def _identity(plan, chunk: int) -> dict:
    from .. import __version__

    return {**plan.identity, "chunk_size": chunk, "version": __version__}


def _chunk_arg(chunk_size, plan) -> int:
    if chunk_size is None:
        return min(CHUNK, plan.step)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise ConfigError("chunk_size", "must be an integer >= 1", chunk_size)
    return int(chunk_size)


def _tracking_arrays(plan) -> dict:
    """{name: shape per chunk} of the float tracking state: track_shapes (2, n, W) and, at
    speed, track_omega (2, N)."""
    width = 2 * plan.n if plan.complex_shapes else plan.n
    out = {"track_shapes": (_KEPT, plan.dofs, width)}
    if plan.complex_shapes:
        out["track_omega"] = (_KEPT, plan.n)
    return out


def _create(where: str, plan, ident: dict):
    from .store import ATTR, FORMAT, codec, group

    from .. import __version__

    g = group(where, mode="w")
    chunk = ident["chunk_size"]
    r = g.create_group("run")
    p, n = plan.points, plan.n
    for name, (dtype, wide) in plan.arrays.items():
        shape, chunks = ((p, n), (chunk, n)) if wide else ((p,), (chunk,))
        r.create_array(name, shape=shape, chunks=chunks, dtype=dtype, fill_value=0, compressors=codec())
    c = -(-p // chunk)
    r.create_array("chunk_done", shape=(c,), chunks=(1,), dtype="u1", fill_value=0)
    r.create_array("track_points", shape=(c, _KEPT), chunks=(1, _KEPT), dtype="i8", fill_value=-1)
    r.create_array("track_order", shape=(c, _KEPT, n), chunks=(1, _KEPT, n), dtype="i2", fill_value=0)
    for name, shape in _tracking_arrays(plan).items():
        r.create_array(name, shape=(c, *shape), chunks=(1, *shape), dtype="f8", fill_value=0, compressors=codec())
    g.attrs[ATTR] = {"kind": "sweep", "format": FORMAT, "version": __version__, "run": {**ident, "complete": False}}
    return g


def _prepare(where: str, plan, ident: dict):
    """The group of a run: new, or an existing store of the same sweep."""
    from .store import ATTR, _difference, _exists, check_codecs, group

    if not _exists(where):
        return _create(where, plan, ident)
    try:
        g = group(where, mode="r+")
        meta = dict(g.attrs).get(ATTR)
        names = set(g.array_keys()) | set(g.group_keys())
    except Exception as exc:
        raise ConfigError(where, f"not a planetmodes sweep store ({type(exc).__name__}: {exc})") from None
    if meta is None and names <= {"run"}:
        return _create(where, plan, ident)   # killed while creating it
    if not isinstance(meta, dict) or meta.get("kind") != "sweep":
        raise ConfigError(where, "not a planetmodes sweep store (no 'planetmodes' attributes of kind 'sweep')")
    old = meta.get("run")
    if not isinstance(old, dict):
        raise ConfigError(where, "a saved sweep result, not a store written as a sweep runs: give another "
                          "store path to run the sweep")
    for key in list(ident) + [k for k in old if k not in ident and k != "complete"]:
        d = _difference(old.get(key, "(absent)"), ident.get(key, "(absent)"), key)
        if d:
            field, a, b = d
            raise ConfigError(where, f"the store holds another sweep: {field} is {a!r} in the store, {b!r} "
                              "in this sweep; give another store path (or delete it) to start afresh")
    if old.get("complete") is not True:
        try:
            r = g["run"]
            missing = [k for k in (*plan.arrays, "chunk_done", "track_points", "track_order", *_tracking_arrays(plan))
                       if k not in r]
        except Exception as exc:
            raise ConfigError(where, f"run: not a readable group ({type(exc).__name__}: {exc})") from None
        if missing:
            raise ConfigError(where, f"run/{missing[0]}: missing from the store (delete it to start afresh)")
        check_codecs(r, where)
        c = -(-plan.points // ident["chunk_size"])
        tracking = [(k, (c, *shape)) for k, shape in _tracking_arrays(plan).items()]
        for k, want in (("chunk_done", (c,)), ("track_points", (c, _KEPT)), ("track_order", (c, _KEPT, plan.n)),
                        *tracking):
            if tuple(r[k].shape) != want:
                raise ConfigError(where, f"run/{k}: shape {r[k].shape}, {want} expected (delete the store to "
                                  "start afresh)")
        for k, (dtype, wide) in plan.arrays.items():
            want = (plan.points, plan.n) if wide else (plan.points,)
            if tuple(r[k].shape) != want or r[k].dtype != np.dtype(dtype):
                raise ConfigError(where, f"run/{k}: {r[k].dtype} of shape {r[k].shape}, this sweep writes "
                                  f"{np.dtype(dtype)} of shape {want} (delete the store to start afresh)")
    return g


def _read(r, name: str, where: str, index=Ellipsis) -> np.ndarray:
    try:
        return np.asarray(r[name][index])
    except Exception as exc:   # a chunk file that does not decode, a damaged array
        raise ConfigError(where, f"run/{name}: does not decode ({type(exc).__name__}: {exc}); delete the "
                          "store to start afresh") from None


def _done(r) -> np.ndarray:
    c = r["chunk_done"].shape[0]
    try:
        return np.asarray(r["chunk_done"][:]) == 1
    except Exception:   # a flag file that does not decode: that chunk is not done
        out = np.zeros(c, dtype=bool)
        for k in range(c):
            try:
                out[k] = r["chunk_done"][k] == 1
            except Exception:
                break
        return out


def _save_state(r, k: int, state: dict, complex_shapes: bool) -> None:
    pts = sorted(state)
    shapes = [np.ascontiguousarray(state[p][0]) for p in pts]
    if complex_shapes:
        shapes = [s.astype(np.complex128).view(np.float64) for s in shapes]
    block = np.zeros((1,) + r["track_shapes"].shape[1:])
    order = np.zeros((1,) + r["track_order"].shape[1:], dtype=np.int16)
    index = np.full((1, _KEPT), -1, dtype=np.int64)
    for j, p in enumerate(pts):
        index[0, j], block[0, j], order[0, j] = p, shapes[j], state[p][1]
    r["track_shapes"][k:k + 1] = block
    r["track_order"][k:k + 1] = order
    r["track_points"][k:k + 1] = index
    if complex_shapes:
        # at speed: the tracked frequencies too (a degenerate group tracks by its subspace)
        omega = np.zeros((1,) + r["track_omega"].shape[1:])
        for j, p in enumerate(pts):
            omega[0, j] = state[p][2]
        r["track_omega"][k:k + 1] = omega


def _load_state(r, k: int, plan, chunk: int, where: str) -> dict:
    """The tracking state after chunk `k`, checked: exactly the points later chunks need."""
    index = _read(r, "track_points", where, k)
    block = _read(r, "track_shapes", where, k)
    order = _read(r, "track_order", where, k).astype(np.intp)
    n, width = plan.n, 2 * plan.n if plan.complex_shapes else plan.n
    if index.shape != (_KEPT,) or block.ndim != 3 or block.shape[0] != _KEPT or block.shape[2] != width \
            or order.shape != (_KEPT, n) or np.any((order < 0) | (order >= n)) or block.dtype != np.float64:
        raise ConfigError(where, "run/track_shapes: the tracking state does not fit this sweep (delete the "
                          "store to start afresh)")
    last = min(plan.points, (k + 1) * chunk) - 1
    need = kept_points(last, plan.shape)
    if set(index.tolist()) - {-1} != need:
        raise ConfigError(where, f"run/track_points[{k}]: {index.tolist()}, the tracking state of points "
                          f"{sorted(need)} expected (delete the store to start afresh)")
    omega = None
    if plan.complex_shapes:
        omega = _read(r, "track_omega", where, k)
        if omega.shape != (_KEPT, n) or omega.dtype != np.float64 or not np.all(np.isfinite(omega)):
            raise ConfigError(where, "run/track_omega: the tracking state does not fit this sweep (delete the "
                              "store to start afresh)")
    out = {}
    for j, p in enumerate(index.tolist()):
        if p >= 0:
            s = np.ascontiguousarray(block[j])
            out[int(p)] = (s.view(np.complex128), order[j], omega[j]) if plan.complex_shapes else (s, order[j])
    return out


def run(plan, path, chunk_size=None):
    """`pm.sweep(..., store=path)`: solve the chunks the store lacks, write each as it is
    solved, then the result; returns the `SweepResult` (see the module docs)."""
    from .store import ATTR, location
    from .zarrfile import save as save_result

    where = location(path)
    chunk = _chunk_arg(chunk_size, plan)
    ident = _identity(plan, chunk)
    g = _prepare(where, plan, ident)
    if dict(g.attrs)[ATTR]["run"].get("complete") is True:
        from .sweep import SweepResult

        return SweepResult.load(where)
    r = g["run"]
    done = _done(r)
    c = done.size
    first = int(np.argmin(done)) if not done.all() else c
    complex_shapes = plan.complex_shapes
    try:
        state = {} if first == 0 else _load_state(r, first - 1, plan, chunk, where)
        for k in range(first, c):
            a, b = k * chunk, min(plan.points, (k + 1) * chunk)
            rows, state = plan.solve(a, b, state)
            try:
                for name, v in rows.items():
                    r[name][a:b] = v
                _save_state(r, k, state, complex_shapes)
                r["chunk_done"][k] = 1
            except (ValueError, TypeError, KeyError, OSError) as exc:   # a damaged array of the store
                raise ConfigError(where, f"run: chunk {k} cannot be written ({type(exc).__name__}: {exc}); "
                                  "delete the store to start afresh") from None
    except KeyboardInterrupt:
        left = int((~_done(r)).sum())
        msg = (f"interrupted: {c - left} of {c} chunks are complete in {where}; run the same sweep with "
               f"store={where!r} again to resume (the complete chunks are kept)")
        print(msg, file=sys.stderr)
        raise KeyboardInterrupt(msg) from None
    result = plan.finish({name: _read(r, name, where) for name in plan.arrays})
    meta, arrays = result._saved()
    save_result(where, "sweep", {**meta, "run": {**ident, "complete": True}}, arrays, mode="a")
    del g["run"]
    return result
