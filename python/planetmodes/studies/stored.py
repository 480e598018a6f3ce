"""A Monte Carlo result in a chunked store (`studies.store`), read lazily: nothing but the
metadata and one batch of rows is in memory at a time.

`summary()` and `pair_splitting()` read the store batch by batch (`READ_BYTES` per batch):
moments merged across batches, extrema, and exact quantiles by radix selection
(`studies.streaming`), so they equal the in-memory result's (means and standard deviations
to round-off, the rest exactly). The plots draw an evenly spread subset of at most
`PLOT_SAMPLES` accepted samples (whole chunks). `load()` reads everything into an
in-memory `MonteCarloResult` (when it fits). A partial store (a run interrupted before its
end) is read over its complete chunks: `complete` is False and `samples_done` counts them.
"""

from __future__ import annotations

import math

import numpy as np

from ..classify import degenerate_groups
from ..config import ConfigError, integer, number, validate
from ..export import TableExport
from . import streaming
from .batch import PATHS, STATUS, check_memory
from .store import ATTR, complete_chunks, location, open_group, sample_arrays

__all__ = ["StoredMonteCarloResult", "READ_BYTES", "PLOT_SAMPLES"]

READ_BYTES = 1 << 24
"""Bytes of stored per-sample arrays read per batch (16 MiB; the arrays derived from them
take a few times that)."""
PLOT_SAMPLES = 200_000
"""Accepted samples the plots of a stored result draw at most."""
_FAILURE_ROWS = 4096
"""Chunks whose failure index is read at once."""


class StoredMonteCarloResult(TableExport):
    """A Monte Carlo result read lazily from a store (`MonteCarloResult.open`).

    Metadata as `MonteCarloResult` (config, perturbations, seed, samples, parameter_names,
    target_labels, nominal_frequencies_hz, nominal_types, nominal_multiplicity, rtol,
    modes, max_frequency_hz, tracked_modes, rejected, failures, accepted); chunk_size: rows
    per storage chunk; complete: every chunk solved; samples_done: samples of the complete
    chunks (all that is read).
    Tables "summary" and "splitting" as `MonteCarloResult`'s; `load()` for the others.
    """

    TABLES = ("summary", "splitting")
    _INDEX = {"summary": "mode"}

    def __init__(self, path):
        self.path = location(path)
        self._g = g = open_group(self.path, mode="r")
        meta = dict(g.attrs)[ATTR]
        check_layout(self.path, meta, g)
        for key in ("config", "perturbations", "seed", "samples", "chunk_size", "rtol", "parameter_names",
                    "target_labels", "nominal_types"):
            setattr(self, key, meta[key])
        self.version = meta["version"]
        self.modes, self.max_frequency_hz = meta.get("modes"), meta.get("max_frequency_hz")
        self.tracked_modes = int(g["order"].shape[1])   # K' (n unless modes), checked by check_layout
        self.speed = meta.get("speed")   # a study at speed (studies.speed): its SpeedSpec as a dict
        self.nominal_frequencies_hz = np.asarray(g["nominal_frequencies_hz"][:], dtype=float)
        self.nominal_multiplicity = np.asarray(g["nominal_multiplicity"][:])
        self.done = complete_chunks(g)
        self.complete = bool(self.done.all())
        counts = np.zeros(256, dtype=np.int64)
        for a, b in self._spans(1):
            counts += np.bincount(self._read("status", a, b), minlength=256)
        if counts[len(STATUS):].any():
            code = int(np.flatnonzero(counts[len(STATUS):])[0]) + len(STATUS)
            raise ConfigError(self.path, f"status: holds the code {code} in a complete chunk (codes are "
                              f"0 to {len(STATUS) - 1})")
        counts = counts[:len(STATUS)]
        self.accepted = int(counts[0])
        self.samples_done = int(counts.sum())
        self.rejected = {STATUS[c]: int(k) for c, k in enumerate(counts) if c != 0 and k}

    # ---- reading ---------------------------------------------------------------------
    def _spans(self, bytes_per_row: int):
        """Row ranges [a, b) covering the complete chunks, each about `READ_BYTES` of rows."""
        chunk, s = self.chunk_size, self.samples
        per = max(1, READ_BYTES // max(1, bytes_per_row) // chunk)
        k, c = 0, len(self.done)
        while k < c:
            if not self.done[k]:
                k += 1
                continue
            j = k
            while j < c and self.done[j] and j - k < per:
                j += 1
            yield k * chunk, min(s, j * chunk)
            k = j

    def batches(self, names=("eigenvalues", "order", "purity", "mac"), chunks=None):
        """Iterator of dicts of the accepted rows of one batch: the arrays `names` and
        "sample_index"; over the complete chunks (or the chunk numbers `chunks`)."""
        names = list(names)
        width = sum(int(np.prod(self._g[n].shape[1:])) * self._g[n].dtype.itemsize for n in names) + 1
        spans = self._spans(width) if chunks is None else \
            (((k * self.chunk_size, min(self.samples, (k + 1) * self.chunk_size)) for k in chunks))
        for a, b in spans:
            ok = self._read("status", a, b) == 0
            out = {n: self._read(n, a, b)[ok] for n in names}
            out["sample_index"] = np.arange(a, b)[ok]
            _check_rows(self.path, out, self.tracked_modes)
            yield out

    def _read(self, name: str, a: int, b: int) -> np.ndarray:
        try:
            return self._g[name][a:b]
        except Exception as exc:   # a chunk file that does not decode
            raise ConfigError(self.path, f"{name}: the rows {a} to {b - 1} do not decode "
                              f"({type(exc).__name__}: {exc})") from None

    def _tracked(self):
        """Batches of (tracked frequencies Hz, tracked purity, mac) of the accepted rows."""
        for part in self.batches(("eigenvalues", "order", "purity", "mac")):
            order = part["order"].astype(np.intp)
            f = np.take_along_axis(np.sqrt(part["eigenvalues"]) / (2.0 * math.pi), order, axis=1)
            yield f, np.take_along_axis(part["purity"], order, axis=1), part["mac"]

    # ---- statistics ------------------------------------------------------------------
    def summary(self, quantiles=(0.05, 0.5, 0.95), ambiguous_mac: float = 0.8) -> list[dict]:
        """As `MonteCarloResult.summary`, read batch by batch (exact quantiles)."""
        from .montecarlo import _quantile_names

        names = _quantile_names(quantiles)
        ambiguous_mac = number(ambiguous_mac, "ambiguous_mac")
        n = self.tracked_modes   # all, or the lowest ones of a study with modes=
        mom, pur = streaming.Moments(n), streaming.Moments(n)
        amb = np.zeros(n, dtype=np.int64)
        for f, p, mac in self._tracked():
            mom.add(f)
            pur.add(p)
            amb += np.count_nonzero(mac < ambiguous_mac, axis=0)
        values = self._quantiles(lambda: (f for f, _, _ in self._tracked()), mom, list(names.values()))
        rows = []
        for j, f0 in enumerate(self.nominal_frequencies_hz[:n]):
            row = {"mode": j + 1, "nominal_hz": float(f0), "type": self.nominal_types[j],
                   "multiplicity": int(self.nominal_multiplicity[j]), "samples": int(mom.n)}
            if mom.n:
                row.update(mean_hz=float(mom.mean[j]), std_hz=float(mom.std[j]),
                           **{name: values[(j, q)] for name, q in names.items()},
                           purity_mean=float(pur.mean[j]), purity_min=float(pur.min[j]),
                           ambiguous=float(amb[j] / mom.n))
            rows.append(row)
        return rows

    def _quantiles(self, batches, mom, qs) -> dict:
        if not mom.n:
            return {}
        kmin, kmax = streaming.keys_of(mom.min), streaming.keys_of(mom.max)
        wanted = [(c, q) for c in range(len(mom.mean)) for q in qs]
        return dict(zip(wanted, streaming.exact_quantiles(batches, mom.n, kmin, kmax, wanted)))

    def _groups(self):
        lam0 = (2 * math.pi * self.nominal_frequencies_hz) ** 2
        return [g for g in degenerate_groups(lam0) if len(g) > 1 and self.nominal_frequencies_hz[g[0]] != 0.0
                and max(g) < self.tracked_modes]

    def _splits(self, groups):
        for f, _, _ in self._tracked():
            yield np.stack([(f[:, g].max(axis=1) - f[:, g].min(axis=1)) / self.nominal_frequencies_hz[g[0]]
                            for g in groups], axis=1) if groups else np.zeros((len(f), 0))

    def pair_splitting(self) -> list[dict]:
        """As `MonteCarloResult.pair_splitting`, read batch by batch (exact quantiles)."""
        groups = self._groups()
        mom = streaming.Moments(len(groups))
        for split in self._splits(groups):
            mom.add(split)
        values = self._quantiles(lambda: self._splits(groups), mom, [0.5, 0.95])
        rows = []
        for c, g in enumerate(groups):
            row = {"modes": [int(i) + 1 for i in g], "type": self.nominal_types[g[0]],
                   "nominal_hz": float(self.nominal_frequencies_hz[g[0]]), "samples": int(mom.n)}
            if mom.n:
                row.update(mean=float(mom.mean[c]), std=float(mom.std[c]), max=float(mom.max[c]),
                           q50=values[(c, 0.5)], q95=values[(c, 0.95)])
            rows.append(row)
        return rows

    def path_counts(self) -> dict:
        """Accepted samples per solver path name (`studies.batch.PATHS`)."""
        counts = np.zeros(len(PATHS), dtype=np.int64)
        for part in self.batches(("solver_path",)):
            counts += np.bincount(part["solver_path"], minlength=len(PATHS))[:len(PATHS)]
        return {PATHS[c]: int(k) for c, k in enumerate(counts) if k}

    @property
    def failures(self) -> list:
        """The first `montecarlo.KEEP_MESSAGES` (sample, message) failures of the complete chunks."""
        from .montecarlo import KEEP_MESSAGES

        out, c = [], len(self.done)
        for k0 in range(0, c, _FAILURE_ROWS):   # the index of many chunks per read
            k1 = min(c, k0 + _FAILURE_ROWS)
            idx = self._read("failure_index", k0, k1)
            for r in np.flatnonzero(self.done[k0:k1] & (idx[:, 0] >= 0)):
                msg = self._read("failure_message", k0 + r, k0 + r + 1)[0]
                out += [(int(i), str(m)) for i, m in zip(idx[r], msg) if i >= 0]
                if len(out) >= KEEP_MESSAGES:
                    return out[:KEEP_MESSAGES]
        return out

    def _records(self, table: str) -> list[dict]:
        return self.summary() if table == "summary" else self.pair_splitting()

    # ---- in memory -------------------------------------------------------------------
    def load(self, chunks=None):
        """The result (its complete chunks, or the chunk numbers `chunks`) as an in-memory
        `MonteCarloResult` (a `speed.SpeedMonteCarloResult` at speed); ConfigError when it
        would not fit in memory."""
        names = list(sample_arrays(self.speed))
        rows = self.samples_done if chunks is None else len(chunks) * self.chunk_size
        width = sum(int(np.prod(self._g[n].shape[1:])) * self._g[n].dtype.itemsize for n in names)
        check_memory("store", rows * width, self.path)
        parts = list(self.batches(names, chunks))
        cat = (lambda key: np.concatenate([p[key] for p in parts])) if parts else \
            (lambda key: np.zeros((0,) + self._g[key].shape[1:], dtype=self._g[key].dtype) if key != "sample_index"
             else np.zeros(0, dtype=np.int64))
        from .speed import stored_result

        res = stored_result(dict(
            config=self.config, perturbations=self.perturbations, seed=self.seed, samples=self.samples,
            parameter_names=list(self.parameter_names), target_labels=list(self.target_labels),
            sample_index=cat("sample_index"), target_values=cat("target_values"), parameters=cat("parameters"),
            eigenvalues=cat("eigenvalues"), types=cat("types"), purity=cat("purity"), order=cat("order"),
            mac=cat("mac"), nominal_frequencies_hz=self.nominal_frequencies_hz,
            nominal_types=list(self.nominal_types), nominal_multiplicity=self.nominal_multiplicity,
            rejected=dict(self.rejected), failures=self.failures, solver_path=cat("solver_path"),
            error_bound=cat("error_bound"), rtol=self.rtol, modes=self.modes,
            max_frequency_hz=self.max_frequency_hz), self.speed, {k: cat(k) for k in names})
        # every sample's status code, for save(".zarr") (of a whole, complete store only)
        res._status = self._read("status", 0, self.samples) if chunks is None and self.complete else None
        return res

    def plot_sample(self):
        """An in-memory `MonteCarloResult` of about `PLOT_SAMPLES` accepted samples at most:
        every k-th complete chunk (what the plots draw)."""
        done = np.flatnonzero(self.done)
        per_chunk = max(1, self.samples_done // max(1, len(done)))
        step = max(1, math.ceil(len(done) * per_chunk / PLOT_SAMPLES))
        return self.load(chunks=done[::step].tolist())

    def plot_distributions(self, **kwargs):
        """Figures as `MonteCarloResult`'s, of `plot_sample()`."""
        return self.plot_sample().plot_distributions(**kwargs)

    def plot_pair_splitting(self, **kwargs):
        return self.plot_sample().plot_pair_splitting(**kwargs)

    def plot_correlation(self, **kwargs):
        return self.plot_sample().plot_correlation(**kwargs)

    def gear(self, i: int):
        """The PlanetaryGear of sample number `i` (accepted samples of complete chunks)."""
        from ..gear import PlanetaryGear
        from .paths import resolve_path, set_config_value

        i = integer(i, "sample")
        k = i // self.chunk_size if 0 <= i < self.samples else -1
        if k < 0 or not self.done[k] or int(self._g["status"][i]) != 0:
            why = "does not exist" if k < 0 else "is not solved yet" if not self.done[k] else "was rejected"
            raise ConfigError("sample", f"sample {why} (see rejected)", i)
        base = PlanetaryGear.from_dict(self.config)
        cfg = validate(self.config)
        for label, v in zip(self.target_labels, self._g["target_values"][i]):
            for t in resolve_path(base, label):
                set_config_value(cfg, t, v, base.resolved)
        return PlanetaryGear.from_dict(cfg)

    _IN_MEMORY = ("frequencies_hz", "eigenvalues", "types", "purity", "order", "mac", "parameters",
                  "target_values", "sample_index", "solver_path", "error_bound", "tracked_frequencies_hz",
                  "tracked_purity", "type_names", "relative_splitting")

    def __getattr__(self, name: str):
        if name in StoredMonteCarloResult._IN_MEMORY:
            raise AttributeError(f"{name}: a stored result is read lazily: use .load() for an in-memory "
                                 "MonteCarloResult (when it fits), or .batches() to read it batch by batch")
        raise AttributeError(name)

    def __repr__(self) -> str:
        state = "" if self.complete else f", partial: {int(self.done.sum())} of {len(self.done)} chunks"
        return (f"<StoredMonteCarloResult {self.path}: {self.accepted} of {self.samples} samples accepted"
                f"{state}, rejected {self.rejected or 'none'}>")


def check_layout(where: str, meta, g) -> None:
    """The store's metadata (`filecheck`'s rules for a Monte Carlo file) and the shapes and
    dtypes of its arrays; ConfigError naming the store and the entry."""
    from . import filecheck
    from .montecarlo import KEEP_MESSAGES
    from .store import NOT_SOLVED

    if not isinstance(meta, dict):
        raise ConfigError(where, "the 'planetmodes' attributes are not a table")
    keys = ("config", "perturbations", "seed", "samples", "parameter_names", "target_labels",
            "nominal_types", "rtol", "chunk_size", "version")
    for key in keys:
        if key not in meta:
            raise ConfigError(where, f"{key}: missing from the store's attributes")
    speed = meta.get("speed")
    if speed is not None and not (isinstance(speed, dict) and set(speed) == {"operating", "torque", "outputs"}):
        raise ConfigError(where, "speed: must be a table of operating, torque and outputs", speed)
    chosen = {k: meta.get(k) for k in ("modes", "max_frequency_hz")}   # absent: every mode
    filecheck.check(where, "montecarlo", {k: meta[k] for k in keys[:-2]} | {"rejected": {}, "failures": []}
                    | chosen | (speed or {}), None)
    chunk = meta["chunk_size"]
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ConfigError(where, "chunk_size: must be an integer >= 1", chunk)
    s, t, k = meta["samples"], len(meta["target_labels"]), len(meta["parameter_names"])
    n = len(meta["nominal_types"])
    try:
        order = g["order"]
    except Exception:
        raise ConfigError(where, "order: missing from the store") from None
    kk = filecheck.tracked_width(filecheck._Checker(where), order, chosen["modes"] or n, n)   # K'
    from .store import TRACKED
    c = -(-s // chunk)
    from .speed import PER_SAMPLE

    shapes = {"target_values": (s, t), "parameters": (s, k), "solver_path": (s,), "error_bound": (s,),
              "status": (s,), "failure_index": (c, KEEP_MESSAGES), "failure_message": (c, KEEP_MESSAGES),
              "nominal_frequencies_hz": (n,), "nominal_multiplicity": (n,), **{a: (s,) for a in PER_SAMPLE}}
    arrays = sample_arrays(speed)
    dtypes = {**arrays, "status": "u1", "failure_index": "i8", "nominal_frequencies_hz": "f8",
              "nominal_multiplicity": "i8"}
    for name in list(arrays) + ["status", "failure_index", "failure_message", "nominal_frequencies_hz",
                                        "nominal_multiplicity"]:
        try:
            a = g[name]
        except Exception:
            raise ConfigError(where, f"{name}: missing from the store") from None
        want = shapes.get(name, (s, kk) if name in TRACKED else (s, n))
        if tuple(a.shape) != want:
            raise ConfigError(where, f"{name}: must have shape {want}", tuple(a.shape))
        if name in dtypes and a.dtype != np.dtype(dtypes[name]):
            raise ConfigError(where, f"{name}: must hold {np.dtype(dtypes[name])}", str(a.dtype))
        if name in dtypes and name not in ("failure_index", "nominal_frequencies_hz", "nominal_multiplicity") \
                and a.chunks[0] != chunk:
            raise ConfigError(where, f"{name}: must be stored in chunks of {chunk} rows", a.chunks)
    if g["status"].fill_value != NOT_SOLVED:
        raise ConfigError(where, f"status: its fill value must be {NOT_SOLVED}", g["status"].fill_value)
    try:
        f0 = g["nominal_frequencies_hz"][:]
        g["nominal_multiplicity"][:]
    except Exception as exc:   # a chunk file that does not decode
        raise ConfigError(where, f"nominal modes: do not decode ({type(exc).__name__}: {exc})") from None
    if not (np.all(np.isfinite(f0)) and np.all(f0 >= 0) and np.all(np.diff(f0) >= 0)):
        raise ConfigError(where, "nominal_frequencies_hz: must be finite, >= 0 and ascending")


def _check_rows(where: str, part: dict, n: int) -> None:
    """The accepted rows of a batch as `filecheck` checks a file's: finite values,
    eigenvalues >= 0 and ascending, order a permutation, codes and fractions in range;
    ConfigError naming the store, the array and the sample otherwise."""
    from .filecheck import _PURITY_TOL

    index = part["sample_index"]

    def fail(name: str, rows, rule: str):
        r = int(np.flatnonzero(rows)[0])
        raise ConfigError(where, f"{name} of sample {int(index[r])}: {rule}")

    def rows_of(mask):
        return mask.reshape(mask.shape[0], -1).any(axis=1)

    with np.errstate(invalid="ignore"):
        for name, a in part.items():
            if name == "sample_index" or a.size == 0:
                continue
            if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
                fail(name, rows_of(~np.isfinite(a)), "must be finite")
            if name == "eigenvalues":
                if np.any(a < 0):
                    fail(name, rows_of(a < 0), "must be >= 0")
                if a.shape[1] > 1 and np.any(np.diff(a, axis=1) < 0):
                    fail(name, rows_of(np.diff(a, axis=1) < 0), "must be ascending")
            elif name == "order":
                bad = np.any(np.sort(a, axis=1) != np.arange(n), axis=1)
                if bad.any():
                    fail(name, bad, "must be a permutation of the modes")
            elif name in ("types", "solver_path"):
                high = 2 if name == "types" else len(PATHS) - 1
                if np.any((a < 0) | (a > high)):
                    fail(name, rows_of((a < 0) | (a > high)), f"must hold codes in [0, {high}]")
            elif name in ("purity", "mac"):
                if np.any((a < 0) | (a > 1 + _PURITY_TOL)):
                    fail(name, rows_of((a < 0) | (a > 1 + _PURITY_TOL)), "must be in [0, 1]")
            elif name == "error_bound" and np.any(a < 0):
                fail(name, a < 0, "must be >= 0")
