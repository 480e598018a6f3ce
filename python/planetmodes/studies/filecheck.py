"""The schema of a saved study: what `studyfile.read` accepts after decoding a file.

Every entry of the metadata and every array is checked: the exact set of keys, the
types of the metadata values, each array's dtype kind, shape (consistent with the
config's mode count n, its DOF count 6 (p + 3) less the held DOFs, and with the other
arrays) and range:

* config: a valid gear config (`config.validate`); parameter paths resolve on it;
* eigenvalues: finite, >= 0 and ascending in each row (no NaN reaches a plot);
* order: each row a permutation of 0..n-1; types: codes 0, 1, 2; purity and MAC in [0, 1];
* Monte Carlo with ``modes`` K (`studies.selection`; absent in older files: all modes):
  types, purity, order and mac have K' columns, K <= K' <= n, order a permutation of
  0..K'-1; ``max_frequency_hz`` null or a finite number > 0;
* Monte Carlo: the perturbations rebuild the study (`MonteCarlo`), whose target labels and
  parameter names must be the file's; sample indices strictly increasing below `samples`;
  accepted plus rejected samples make `samples`;
* sweep: 1 or 2 axes (paths or tied paths) with a grid `shape` whose product is the number
  of points, one `relative` flag per axis; veering events with the fields `sweep._veering`
  writes (modes and points from 1).

`check(file, kind, meta, arrays)` raises one `ConfigError` whose path is the file and whose
message names the entry: ``"study.npz: eigenvalues: must be finite and >= 0, ..."``.
"""

from __future__ import annotations

import numbers

import numpy as np

from ..config import ConfigError, validate
from ..schema import BATCH_RTOL, MAX_SAMPLES, MAX_SWEEP_POINTS, MIXED, TYPES

__all__ = ["check"]

_MISSING = object()
_MC_META = ("config", "perturbations", "seed", "samples", "parameter_names", "target_labels",
            "nominal_types", "rejected", "failures", "rtol")
_MC_MODES = ("modes", "max_frequency_hz")
_MC_ARRAYS = ("sample_index", "target_values", "parameters", "eigenvalues", "types", "purity",
              "order", "mac", "nominal_frequencies_hz", "nominal_multiplicity", "solver_path",
              "error_bound")
_SWEEP_META = ("paths", "shape", "config", "veering", "relative", "rtol")
_SWEEP_ARRAYS = ("values", "eigenvalues", "order", "types", "purity", "solver_path", "error_bound")
_EVENT_KEYS = ("modes", "kind", "point", "value", "gap_hz", "same_type", "groups")
_PURITY_TOL = 1e-9


class _Checker:
    """Checks of one file's entries; `fail` raises the ConfigError naming file and entry."""

    def __init__(self, file: str):
        self.file = file

    def fail(self, entry: str, problem: str, value=_MISSING):
        if value is _MISSING:
            raise ConfigError(self.file, f"{entry}: {problem}")
        raise ConfigError(self.file, f"{entry}: {problem}", _short(value))

    def keys(self, what: str, table: dict, expected: tuple) -> None:
        for key in table:
            if key not in expected:
                self.fail(f"{what} {key!r}", "unknown entry (not written by planetmodes)")
        for key in expected:
            if key not in table:
                self.fail(f"{what} {key!r}", "missing")

    def integer(self, entry: str, value, low: int, high: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) \
                or value < low or (high is not None and value > high):
            self.fail(entry, f"must be an integer in [{low}, {high if high is not None else 'inf'}]", value)
        return int(value)

    def strings(self, entry: str, value, count: int | None = None) -> list:
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            self.fail(entry, "must be a list of strings", value)
        if count is not None and len(value) != count:
            self.fail(entry, f"must have {count} entries, has {len(value)}")
        return value

    def array(self, arrays: dict, name: str, kinds: str, shape: tuple) -> np.ndarray:
        """An array of dtype kind in `kinds` ("f" float, "iu" integer) and `shape` (None: any)."""
        a = arrays[name]
        if a.dtype.kind not in kinds:
            self.fail(name, f"must hold {'numbers' if 'f' in kinds else 'integers'}", str(a.dtype))
        if a.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, a.shape)):
            want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
            self.fail(name, f"must have shape {want}", a.shape)
        return a

    def real(self, arrays: dict, name: str, shape: tuple, low=None, high=None) -> np.ndarray:
        a = self.array(arrays, name, "fiu", shape).astype(float, copy=False)
        bad = ~np.isfinite(a)
        if low is not None:
            bad |= a < low
        if high is not None:
            bad |= a > high
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            rng = "finite" + (f" and >= {low:g}" if low is not None else "") + \
                (f" and <= {high:g}" if high is not None else "")
            self.fail(f"{name}{list(where)}", f"must be {rng}", float(a[where]))
        return a

    def codes(self, arrays: dict, name: str, shape: tuple, high: int) -> np.ndarray:
        a = self.array(arrays, name, "iu", shape)
        if a.size and (a.min() < 0 or a.max() > high):
            self.fail(name, f"must hold integers in [0, {high}]", [int(a.min()), int(a.max())])
        return a

    def ascending_eigenvalues(self, arrays: dict, shape: tuple) -> np.ndarray:
        lam = self.real(arrays, "eigenvalues", shape, low=0.0)
        if lam.shape[1] > 1 and np.any(np.diff(lam, axis=1) < 0):
            self.fail("eigenvalues", "every row must be ascending")
        return lam

    def permutations(self, arrays: dict, shape: tuple) -> np.ndarray:
        order = self.codes(arrays, "order", shape, shape[1] - 1)
        if order.size and np.any(np.sort(order, axis=1) != np.arange(shape[1])):
            row = int(np.flatnonzero(np.any(np.sort(order, axis=1) != np.arange(shape[1]), axis=1))[0])
            self.fail(f"order[{row}]", "must be a permutation of the modes")
        return order

    def gear(self, config):
        from ..gear import PlanetaryGear

        if not isinstance(config, dict):
            self.fail("config", "must be a table", config)
        try:
            return PlanetaryGear.from_dict(validate(config))
        except ConfigError as exc:
            self.fail("config", str(exc))


def _short(value, keep: int = 80):
    text = repr(value)
    return value if len(text) <= keep else text[:keep] + "..."


def check(file: str, kind: str, meta: dict, arrays: dict | None) -> None:
    """Check a decoded study against its kind's schema (arrays None: the metadata only)."""
    c = _Checker(file)
    if kind == "montecarlo":
        _check_montecarlo(c, meta, arrays)
    elif kind == "campbell":
        from .campbell_store import check as check_campbell

        check_campbell(c, meta, arrays)
    else:
        _check_sweep(c, meta, arrays)


def _rtol(c: _Checker, meta: dict) -> None:
    """The study's rtol (a number in (0, 1)); files written before the per-sample solver
    choice have none and get the default."""
    rtol = meta.setdefault("rtol", BATCH_RTOL)
    if isinstance(rtol, bool) or not isinstance(rtol, numbers.Real) or not 0.0 < rtol < 1.0:
        c.fail("rtol", "must be a number in (0, 1)", rtol)


def _check_montecarlo(c: _Checker, meta: dict, arrays: dict | None) -> None:
    from .batch import PATHS, STATUS
    from .montecarlo import KEEP_MESSAGES, MonteCarlo
    from .speed import check_saved, saved_mode_count, speed_keys

    _rtol(c, meta)
    speed_meta, speed_arrays = speed_keys(meta)   # a study at speed (studies.speed)
    for key in _MC_MODES:   # files written before modes= tracked every mode
        meta.setdefault(key, None)
    c.keys("metadata", meta, _MC_META + _MC_MODES + speed_meta)
    gear = c.gear(meta["config"])
    n = gear.n_free  # modes (the DOF count unless DOFs are held)
    if speed_meta:
        n = saved_mode_count(c, gear, meta)
    samples = c.integer("samples", meta["samples"], 1, MAX_SAMPLES)
    seed = c.integer("seed", meta["seed"], 0)
    modes = n if meta["modes"] is None else c.integer("modes", meta["modes"], 1, n)
    f = meta["max_frequency_hz"]
    if f is not None and (isinstance(f, bool) or not isinstance(f, numbers.Real) or not np.isfinite(f)
                          or f <= 0 or meta["modes"] is None):
        c.fail("max_frequency_hz", "must be null or a finite number > 0 (with the modes it chose)", f)
    if not isinstance(meta["perturbations"], list):
        c.fail("perturbations", "must be a list of tables", meta["perturbations"])
    try:
        study = MonteCarlo(gear, meta["perturbations"], samples, seed)
    except ConfigError as exc:
        c.fail("perturbations", str(exc))
    labels = c.strings("target_labels", meta["target_labels"])
    if labels != [t.label for t in study.targets]:
        c.fail("target_labels", "do not match the perturbations", labels)
    names = c.strings("parameter_names", meta["parameter_names"])
    if names != list(study.parameter_names):
        c.fail("parameter_names", "do not match the perturbations", names)
    types = c.strings("nominal_types", meta["nominal_types"], n)
    for j, t in enumerate(types):
        if t not in TYPES and t != MIXED:
            c.fail(f"nominal_types[{j}]", f"must be one of {list(TYPES) + [MIXED]}", t)
    rejected = meta["rejected"]
    if not isinstance(rejected, dict):
        c.fail("rejected", "must be a table of counts", rejected)
    for reason, count in rejected.items():
        if reason not in list(STATUS.values())[1:]:
            c.fail(f"rejected[{reason!r}]", f"must be one of {list(STATUS.values())[1:]}", reason)
        c.integer(f"rejected[{reason!r}]", count, 0, samples)
    failures = meta["failures"]
    if not isinstance(failures, list) or len(failures) > KEEP_MESSAGES:
        c.fail("failures", f"must be a list of at most {KEEP_MESSAGES} [sample, message] pairs",
               failures)
    for i, f in enumerate(failures):
        if not (isinstance(f, list) and len(f) == 2 and isinstance(f[1], str)):
            c.fail(f"failures[{i}]", "must be a [sample, message] pair", f)
        c.integer(f"failures[{i}][0]", f[0], 0, samples - 1)
    if arrays is None:
        if speed_meta:
            check_saved(c, meta, None, None, n)
        return
    # files written before the per-sample solver choice have neither array (fast path only)
    legacy = "solver_path" not in arrays and "error_bound" not in arrays
    c.keys("array", arrays, (_MC_ARRAYS[:-2] if legacy else _MC_ARRAYS) + speed_arrays)
    index = c.codes(arrays, "sample_index", (None,), samples - 1)
    s = index.size
    if s and np.any(np.diff(index) <= 0):
        c.fail("sample_index", "must be strictly increasing")
    if s + sum(rejected.values()) != samples:
        c.fail("rejected", f"accepted ({s}) and rejected samples must add up to samples ({samples})",
               rejected)
    c.real(arrays, "target_values", (s, len(labels)))
    c.real(arrays, "parameters", (s, len(names)))
    c.ascending_eigenvalues(arrays, (s, n))
    k = tracked_width(c, arrays["order"], modes, n)
    c.codes(arrays, "types", (s, k), len(TYPES) - 1)
    c.real(arrays, "purity", (s, k), 0.0, 1.0 + _PURITY_TOL)
    c.permutations(arrays, (s, k))
    c.real(arrays, "mac", (s, k), 0.0, 1.0 + _PURITY_TOL)
    if not legacy:
        c.codes(arrays, "solver_path", (s,), len(PATHS) - 1)
        c.real(arrays, "error_bound", (s,), 0.0)
    f0 = c.real(arrays, "nominal_frequencies_hz", (n,), low=0.0)
    if np.any(np.diff(f0) < 0):
        c.fail("nominal_frequencies_hz", "must be ascending")
    mult = c.codes(arrays, "nominal_multiplicity", (n,), n)
    if np.any(mult < 1):
        c.fail("nominal_multiplicity", "must be >= 1", int(mult.min()))
    if speed_meta:
        check_saved(c, meta, arrays, s, n)


def tracked_width(c: _Checker, order, modes: int, n: int) -> int:
    """K', the columns of the tracked arrays (those of `order`): n for a study of every mode
    (`modes` n), else in [modes, n]; `c.fail` names order otherwise."""
    k = order.shape[1] if getattr(order, "ndim", 0) == 2 else -1
    if not (modes <= k <= n) or (modes == n and k != n):
        c.fail("order", f"must have {n} columns" if modes == n else
               f"must have {modes} to {n} columns (the modes tracked)", tuple(getattr(order, "shape", ())))
    return k


def _check_sweep(c: _Checker, meta: dict, arrays: dict | None) -> None:
    from .paths import resolve_path

    if "relative" not in meta:
        meta["relative"] = []   # files written before relative sweeps: every axis by value
    _rtol(c, meta)
    from .speed import SPEED_PATH, check_saved, saved_mode_count, speed_keys

    speed_meta, speed_arrays = speed_keys(meta, outputs_in_meta=False)   # at speed (studies.speed_sweep)
    c.keys("metadata", meta, _SWEEP_META + speed_meta)
    gear = c.gear(meta["config"])
    n = gear.n_free  # modes (the DOF count unless DOFs are held)
    if speed_meta:
        n = saved_mode_count(c, gear, meta)
    paths = c.strings("paths", meta["paths"])
    if not 1 <= len(paths) <= 2:
        c.fail("paths", "must hold one or two parameter paths", paths)
    for i, p in enumerate(paths):
        if speed_meta and p == SPEED_PATH:
            continue
        try:
            resolve_path(gear, p)
        except ConfigError as exc:
            c.fail(f"paths[{i}]", str(exc))
    relative = meta["relative"]
    if not isinstance(relative, list) or len(relative) not in (0, len(paths)) \
            or not all(isinstance(r, bool) for r in relative):
        c.fail("relative", f"must be a list of {len(paths)} booleans (one per axis)", relative)
    shape = meta["shape"]
    if not isinstance(shape, list) or len(shape) != len(paths):
        c.fail("shape", f"must be a list of {len(paths)} sizes (one per path)", shape)
    shape = [c.integer(f"shape[{i}]", v, 1, MAX_SWEEP_POINTS) for i, v in enumerate(shape)]
    points = int(np.prod(shape))
    if points > MAX_SWEEP_POINTS:
        c.fail("shape", f"more than {MAX_SWEEP_POINTS} points", shape)
    events = meta["veering"]
    if not isinstance(events, list):
        c.fail("veering", "must be a list of events", events)
    for i, e in enumerate(events):
        _check_event(c, f"veering[{i}]", e, n, points)
    if arrays is None:
        return
    from .batch import PATHS

    # files written before the per-point solver choice have neither array (fast path only)
    legacy = "solver_path" not in arrays and "error_bound" not in arrays
    c.keys("array", arrays, (_SWEEP_ARRAYS[:-2] if legacy else _SWEEP_ARRAYS) + speed_arrays)
    c.real(arrays, "values", (points, len(paths)))
    c.ascending_eigenvalues(arrays, (points, n))
    c.permutations(arrays, (points, n))
    c.codes(arrays, "types", (points, n), len(TYPES) - 1)
    c.real(arrays, "purity", (points, n), 0.0, 1.0 + _PURITY_TOL)
    if not legacy:
        c.codes(arrays, "solver_path", (points,), len(PATHS) - 1)
        c.real(arrays, "error_bound", (points,), 0.0)
    if speed_meta:
        check_saved(c, meta, arrays, points, n)


def _check_event(c: _Checker, where: str, e, n: int, points: int) -> None:
    if not isinstance(e, dict):
        c.fail(where, "must be a table", e)
    c.keys(where, e, _EVENT_KEYS)
    if e["kind"] not in ("veering", "crossing"):
        c.fail(f"{where}.kind", "must be 'veering' or 'crossing'", e["kind"])
    modes = e["modes"]
    if not isinstance(modes, list) or len(modes) != 2:
        c.fail(f"{where}.modes", "must be a pair of mode numbers", modes)
    for m in modes:
        c.integer(f"{where}.modes", m, 1, n)
    c.integer(f"{where}.point", e["point"], 1, points)
    for key, low in (("value", None), ("gap_hz", 0.0)):
        v = e[key]
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not np.isfinite(v) \
                or (low is not None and v < low):
            c.fail(f"{where}.{key}", "must be a finite number" + (" >= 0" if low is not None else ""), v)
    if e["same_type"] not in (True, False, None):
        c.fail(f"{where}.same_type", "must be true, false or null", e["same_type"])
    groups = e["groups"]
    if not isinstance(groups, list) or len(groups) != 2 or not all(isinstance(g, list) and g for g in groups):
        c.fail(f"{where}.groups", "must be a pair of lists of mode numbers", groups)
    for g in groups:
        for m in g:
            c.integer(f"{where}.groups", m, 1, n)
