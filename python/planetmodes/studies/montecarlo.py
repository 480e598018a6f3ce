"""Monte Carlo mistuning studies on top of the Rust batch engine.

Reproducibility: samples are drawn in fixed blocks of `BLOCK` samples, block b
from ``SeedSequence(seed, spawn_key=(b,))``, so sample i is the same whatever
the chunk size, thread count or backend. A chunk is one Rust call.

Rejection rule: a sample whose drawn values break a physical bound (a stiffness
< 0; a mass, inertia or radius <= 0; a non-finite value; a value outside its field's
representable range, `schema.QUANTITIES`), whose planets overlap
(pitch circles intersect), or whose solve finds a clearly negative eigenvalue is
not used; it is counted by reason in `MonteCarloResult.rejected` and the first
messages are kept in `failures`. Use truncated distributions (``Normal(low=...)``)
or `Lognormal` to keep draws physical instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from collections.abc import Mapping

from ..classify import DEFAULT_RTOL, degenerate_groups
from ..config import ConfigError, boolean, integer, number, validate
from ..export import TableExport
from ..schema import BATCH_RTOL, MAX_SAMPLES, TYPES, UNIT_QUANTITIES, field_unit
from . import distributions as dist
from . import studyfile
from .batch import PATHS, STATUS, TrackNominal, as_gear, check_memory, fast_bound, rtol_arg, solve_slots, threads_arg
from .paths import nominal_value, resolve_path, set_config_value

__all__ = ["MonteCarlo", "MonteCarloResult", "BLOCK"]

BLOCK = 1024
"""Samples per random-number block (fixed: part of the reproducibility contract)."""
KEEP_MESSAGES = 20
"""Failure messages kept per study (all failures are counted)."""


class MonteCarlo:
    """A study: perturb `gear` `samples` times and solve every sample.

    gear: a `PlanetaryGear` or a config dict.
    perturbations: list of `Normal`, `Uniform`, `Lognormal` (or dicts for `distributions.from_dict`).
    samples: 1 to `schema.MAX_SAMPLES` (the result must also fit in memory: checked by `run`).
    chunk_size: samples per Rust call (bounds memory: shapes are never kept).
    rtol: the relative error bound asked of every eigenvalue of every sample (default
        `schema.BATCH_RTOL`, 1e-6): a sample's fast solve stands when its bound is within
        it, otherwise the accurate path solves it (`MonteCarloResult.solver_path`).
    operating: an `OperatingPoint`: every sample solved at speed (`studies.speed`: frequencies
        in the carrier frame, growth rates, stability); torque (N m on the input) with
        outputs=["load_sharing"]: the load-sharing factor of every sample.
    modes: None (all modes) or K in [1, gear.n_free]: purity and tracking of the K lowest
        modes only (raised to close a degenerate group of the nominal modes), their
        eigenvectors by inverse iteration: much faster when K is well below n_free. The
        result's types, purity, order and mac then have K' columns (K' >= K, the nominal
        modes 0..K'-1; a sample mode above them is not tracked), the eigenvalues all modes;
        the entries are the full run's first K' (to round-off). A store (`run(store=...)`)
        holds the same arrays. Not at speed.
    max_frequency_hz: instead of modes, F in Hz (finite, > 0): modes = K, the nominal modes
        up to F (a degenerate group closed, at least 1: `studies.selection`); the study and
        its result record both (`modes` K, `max_frequency_hz` F).
    """

    def __init__(self, gear, perturbations, samples: int, seed: int = 0, chunk_size: int = 4096,
                 rtol: float = BATCH_RTOL, modes: int | None = None, *, max_frequency_hz: float | None = None,
                 operating=None, torque=None, outputs=None):
        from .selection import check_choice, modes_up_to

        self.rtol = rtol_arg(rtol)
        _integer(samples, "samples", 1, MAX_SAMPLES)
        _integer(chunk_size, "chunk_size", 1)
        _integer(seed, "seed", 0)
        self.gear = gear = as_gear(gear)
        self.modes, self.max_frequency_hz = check_choice(gear, modes, max_frequency_hz)
        if isinstance(perturbations, (dist.Perturbation, Mapping)):
            perturbations = [perturbations]
        if not isinstance(perturbations, (list, tuple)):
            raise ConfigError("perturbations", "must be a list of perturbations", perturbations)
        self.perturbations = [p if isinstance(p, dist.Perturbation) else dist.from_dict(p, f"perturbations[{i}]")
                              for i, p in enumerate(perturbations)]
        if not self.perturbations:
            raise ConfigError("perturbations", "needs at least one perturbation", [])
        self.samples, self.seed, self.chunk_size = int(samples), int(seed), int(chunk_size)
        self.targets, self._groups, self.parameter_names = [], [], []
        for p in self.perturbations:
            ts = resolve_path(gear, p.path)
            _check_units(p, ts)
            self._groups.append(slice(len(self.targets), len(self.targets) + len(ts)))
            self.targets += ts
            self.parameter_names += [t.label for t in ts] if p.per_planet else [p.path]
        self.nominal_values = np.array([nominal_value(gear, t) for t in self.targets])
        from .speed import speed_spec

        self.speed = speed_spec(gear, operating, torque, outputs)
        if self.speed and (self.modes is not None or self.max_frequency_hz is not None):
            name = "modes" if self.modes is not None else "max_frequency_hz"
            raise ConfigError(name, "is not available at speed (operating=): a study at speed "
                              "tracks every mode", modes if self.modes is not None else max_frequency_hz)
        if self.max_frequency_hz is not None:
            self.modes = modes_up_to(gear, self.max_frequency_hz)

    @classmethod
    def from_config(cls, cfg: dict, samples: int | None = None, seed: int | None = None,
                    rtol: float | None = None, modes: int | None = None, max_frequency_hz: float | None = None):
        """A study from a config dict with a ``[montecarlo]`` table (`studies.montecarlo_config`)::

            [montecarlo]
            samples = 100000
            seed = 7
            rtol = 1e-6        # optional: the relative error bound of every eigenvalue
            modes = 12         # optional: track the 12 lowest modes (or max_frequency_hz = 9000.0)
            [[montecarlo.perturbations]]
            path = "sun_mesh.stiffness"
            distribution = "normal"
            rel_std = 0.05
            per_planet = true

        samples, seed, rtol, modes, max_frequency_hz: override the table's (the command line's).
        """
        from .montecarlo_config import from_config

        return from_config(cls, cfg, samples, seed, rtol, modes, max_frequency_hz)

    # ---- sampling ------------------------------------------------------------------
    def draw(self, start: int, stop: int) -> np.ndarray:
        """Target values of samples start..stop-1, shape (stop - start, targets), config units."""
        out = np.empty((stop - start, len(self.targets)))
        for b in range(start // BLOCK, (stop - 1) // BLOCK + 1):
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(b,)))
            block = np.empty((BLOCK, len(self.targets)))
            for p, g in zip(self.perturbations, self._groups):
                # an overflow is a non-finite draw: a sample rejected as invalid, not a warning
                with np.errstate(over="ignore", invalid="ignore"):
                    block[:, g] = p.draw(rng, self.nominal_values[g], BLOCK)
            lo, hi = max(start, b * BLOCK), min(stop, (b + 1) * BLOCK)
            out[lo - start:hi - start] = block[lo - b * BLOCK:hi - b * BLOCK]
        return out

    def parameters_of(self, values: np.ndarray) -> np.ndarray:
        """The named parameter columns of target values (first target of a shared draw)."""
        cols = []
        for p, g in zip(self.perturbations, self._groups):
            cols.append(values[:, g] if p.per_planet else values[:, g.start:g.start + 1])
        return np.concatenate(cols, axis=1)

    # ---- running -------------------------------------------------------------------
    def run(self, backend: str = "local", client=None, threads: int | None = None,
            progress: bool | None = None, store=None):
        """Run the study: backend "local" (all cores, or `threads`) or "dask" (chunks on `client`).

        threads: 1 or more, capped at the machine's cores. progress: a tqdm bar (default: on
        when stderr is a terminal). Ctrl-C stops a local run within one sample's solve.
        store: a path ("study.zarr") or fsspec URL of a chunked store (`studies.store`): every
        chunk is written as it completes (by the dask task that solved it, with the dask
        backend), memory is bounded by the chunk size, a rerun resumes from the complete
        chunks, and the result is read lazily (`stored.StoredMonteCarloResult`). Without it
        the result is an in-memory `MonteCarloResult`.
        Raises ConfigError for a bad argument, a store of another study, or when an
        in-memory result would not fit in memory.
        """
        if backend not in ("local", "dask"):
            raise ConfigError("backend", "must be 'local' or 'dask'", backend)
        if backend == "dask" and client is None:
            raise ConfigError("client", "the dask backend needs a distributed.Client", None)
        if backend == "dask" and not callable(getattr(client, "submit", None)):
            raise ConfigError("client", "must be a distributed.Client (it has no submit method)",
                              type(client).__name__)
        threads = threads_arg(threads)
        progress = None if progress is None else boolean(progress, "progress")
        if self.speed is not None:   # at an operating point: studies.speed
            from . import speed

            return speed.run(self, backend, client, threads, progress, store)
        if store is not None:
            from . import store as stores

            return stores.run(self, store, backend, client, threads, progress)
        check_memory("samples", self.samples * self._bytes_per_sample(), self.samples)
        # the same (full) solver as the samples: a zero spread reproduces the nominal exactly
        nominal = self.gear.modes(method="fast")  # the samples' solver
        chunks = ((s, min(s + self.chunk_size, self.samples)) for s in range(0, self.samples, self.chunk_size))
        if backend == "local":
            track = _tracking_nominal(self, nominal.rtol)
            parts = (_solve_chunk(self, track, a, b, threads) for a, b in chunks)
        else:
            futures = [client.submit(_dask_chunk, self._spec(), a, b, threads, pure=False) for a, b in chunks]
            parts = (f.result() for f in futures)
        results = _collect(parts, progress, self.samples)
        res = MonteCarloResult._assemble(self, nominal, results)
        res._status = np.concatenate([p["codes"] for p in results])  # per sample, for save(".zarr")
        return res

    def run_first_order(self, second_order: bool = True):
        """Predict the samples from the nominal modes and their exact sensitivities (fast,
        for small mistuning), with a per-sample error estimate; the exact `run` stays the
        reference. `studies.first_order.run_first_order`."""
        from .first_order import run_first_order

        return run_first_order(self, second_order)

    def _bytes_per_sample(self) -> int:
        """Memory of one accepted sample in the result: eigenvalues and purity (float64),
        types (int8), order (int16), MAC (float32), index, solver path and bound, and the
        sampled values."""
        n = self.gear.n_free  # modes per sample
        k = n if self.modes is None else self.modes  # classified and tracked (before closing groups)
        return n * 8 + k * (8 + 1 + 2 + 4) + 8 + 9 + 8 * (len(self.targets) + len(self.parameter_names))

    def _spec(self) -> dict:
        return {"gear": self.gear.to_dict(), "perturbations": [p.to_dict() for p in self.perturbations],
                "samples": self.samples, "seed": self.seed, "chunk_size": self.chunk_size, "rtol": self.rtol,
                "modes": self.modes, "max_frequency_hz": self.max_frequency_hz, **({"speed": self.speed.to_dict()} if self.speed else {})}


_ABSOLUTE = ("std", "half_width")
"""Spreads in the parameter's own unit (the others are relative)."""


def _check_units(p, targets) -> None:
    """Tied paths of different units can only share a relative draw."""
    units = sorted({field_unit(t.path) for t in targets})
    if len(units) > 1 and any(getattr(p, a, None) is not None for a in _ABSOLUTE):
        raise ConfigError(p.path, "tied paths of different units ("
                          + ", ".join(f"{u}: {UNIT_QUANTITIES.get(u, u)}" for u in units)
                          + ") need a relative spread (rel_std, rel or a lognormal sigma)", p.path)


def _integer(value, path: str, low: int, high: int | None = None) -> int:
    """An integer in [low, high] (bools rejected), or ConfigError naming `path` (`config.integer`)."""
    return integer(value, path, low, high)


def _progress(progress, total, unit: str = "samples"):
    import sys

    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, unit=unit, desc="montecarlo")


def _collect(parts, progress, total: int) -> list:
    """The chunk results of `parts` (an iterable of dicts with a "count"), in order, with a
    progress bar over `total` samples."""
    bar = _progress(progress, total)
    results = []
    for part in parts:
        results.append(part)
        if bar is not None:
            bar.update(part["count"])
    if bar is not None:
        bar.close()
    return results


def _tracking_nominal(study: MonteCarlo, rtol: float = DEFAULT_RTOL) -> TrackNominal:
    """The nominal modes the samples are tracked against (`solve_slots(track=...)`): the
    nominal gear solved by the batch engine as one more sample (same `rtol`, so the same
    solver path as a sample equal to it), so in the samples' own solver basis inside every
    degenerate group. Tracking matches members of a group by
    their individual MACs (stage 2, ``rust/modal/tracking.rs``), which between two
    different bases of one degenerate subspace are arbitrary; in the same basis a sample
    equal to the nominal maps every mode to itself. The reported nominal classification
    stays that of `gear.modes(method="fast")` (canonical bases)."""
    res = solve_slots(study.gear, study.targets, study.nominal_values[None, :], shapes=True,
                      rtol=study.rtol)
    if not res.ok[0]:
        raise ConfigError("gear", f"the nominal gear does not solve: {res.failures[0]}")
    return TrackNominal(res.eigenvalues[0], res.shapes[0], rtol)


def _solve_chunk(study: MonteCarlo, track, start: int, stop: int, threads) -> dict:
    """Samples [start, stop) solved, classified and tracked against `track`
    (`_tracking_nominal`); the accepted ones' arrays, status counts and messages."""
    values = study.draw(start, stop)
    res = solve_slots(study.gear, study.targets, values, purity=True, track=track, threads=threads,
                      rtol=study.rtol, modes=getattr(study, "modes", None))
    ok = res.status == 0
    failures = sorted(res.failures.items())[:KEEP_MESSAGES]   # in the user's paths (batch.user_message)
    return {"count": stop - start, "index": np.arange(start, stop)[ok], "values": values[ok],
            "eigenvalues": res.eigenvalues[ok], "types": res.types[ok], "purity": res.purity[ok],
            "order": res.order[ok].astype(np.int16), "mac": res.mac[ok].astype(np.float32),
            "solver_path": res.solver_path[ok], "error_bound": res.error_bound[ok],
            "status": np.bincount(res.status, minlength=len(STATUS)), "codes": res.status.astype(np.uint8),
            "failures": [(start + i, m) for i, m in failures]}


def _dask_chunk(spec: dict, start: int, stop: int, threads) -> dict:
    """One chunk on a dask worker: rebuild the study from plain data, then as local."""
    from ..gear import PlanetaryGear

    study = MonteCarlo(PlanetaryGear.from_dict(spec["gear"]), spec["perturbations"], spec["samples"],
                       spec["seed"], spec["chunk_size"], spec.get("rtol", BATCH_RTOL), spec.get("modes"))
    return _solve_chunk(study, _tracking_nominal(study), start, stop, threads)


@dataclass
class MonteCarloResult(TableExport):
    """Results of a `MonteCarlo` study; rows are the accepted samples.

    frequencies_hz (S_ok, n): natural frequencies of each sample, each row ascending (Hz).
    order (S_ok, n): order[s, j] = column of frequencies_hz tracked to nominal mode j (MAC).
    mac (S_ok, n): the (subspace) MAC of that match; purity, types (S_ok, n): best-type
    purity and type code (0 RA, 1 TT, 2 P; `type_names` the names) of each sorted mode.
    parameters (S_ok, k): the sampled values, columns `parameter_names` (config units).
    sample_index (S_ok,): 0-based sample number of each row (as `gear(i)` and `failures`
    take it); rejected: {reason: count}. solver_path (S_ok,): int8 codes into
    `studies.batch.PATHS` (0 fast, 1 accurate), which solver each sample's result comes
    from; error_bound (S_ok,): the largest relative error bound of its eigenvalues (within
    `rtol`, the study's bound); `path_counts()` counts them. modes: None, or K of a study
    run with `modes=` (or chosen by `max_frequency_hz`, then also recorded): types, purity,
    order and mac then have K' = `tracked_modes` columns (K' >= K, a degenerate group
    closed), the eigenvalues all n.

    Tables (`records`, `to_csv`, `to_json`, `to_pandas`): "summary" (per nominal mode, as
    `summary()`), "splitting" (per degenerate group, as `pair_splitting()`), "samples"
    (long form: sample_index, mode 1-based nominal mode, frequency_hz, type and purity of the
    sample mode tracked to it, mac) and "parameters" (sample_index and one column per
    parameter, config units).
    """

    TABLES = ("summary", "splitting", "samples", "parameters")
    _INDEX = {"summary": "mode"}

    config: dict
    perturbations: list
    seed: int
    samples: int
    parameter_names: list
    target_labels: list
    sample_index: np.ndarray
    target_values: np.ndarray
    parameters: np.ndarray
    eigenvalues: np.ndarray
    types: np.ndarray
    purity: np.ndarray
    order: np.ndarray
    mac: np.ndarray
    nominal_frequencies_hz: np.ndarray
    nominal_types: list
    nominal_multiplicity: np.ndarray
    rejected: dict = field(default_factory=dict)
    failures: list = field(default_factory=list)
    solver_path: np.ndarray | None = None
    error_bound: np.ndarray | None = None
    rtol: float = BATCH_RTOL
    modes: int | None = None
    max_frequency_hz: float | None = None

    def __post_init__(self):
        # results written before the per-sample path choice came from the fast path
        if self.solver_path is None:
            self.solver_path = np.zeros(len(self.sample_index), dtype=np.int8)
        if self.error_bound is None:
            self.error_bound = fast_bound(self.eigenvalues) if len(self.sample_index) \
                else np.zeros(0)

    @classmethod
    def _assemble(cls, study: MonteCarlo, nominal, parts: list) -> "MonteCarloResult":
        cat = lambda key: np.concatenate([p[key] for p in parts])  # noqa: E731
        counts = sum(p["status"] for p in parts)
        values = cat("values")
        return cls(
            config=study.gear.to_dict(), perturbations=[p.to_dict() for p in study.perturbations],
            seed=study.seed, samples=study.samples, parameter_names=list(study.parameter_names),
            target_labels=[t.label for t in study.targets], sample_index=cat("index"),
            target_values=values, parameters=study.parameters_of(values), eigenvalues=cat("eigenvalues"),
            types=cat("types"), purity=cat("purity"), order=cat("order"), mac=cat("mac"),
            nominal_frequencies_hz=nominal.frequencies_hz, nominal_types=list(nominal.types),
            nominal_multiplicity=nominal.multiplicity,
            solver_path=cat("solver_path").astype(np.int8), error_bound=cat("error_bound"), rtol=study.rtol,
            modes=study.modes, max_frequency_hz=study.max_frequency_hz,
            rejected={STATUS[c]: int(k) for c, k in enumerate(counts) if c != 0 and k},
            failures=[f for p in parts for f in p["failures"]][:KEEP_MESSAGES])

    # ---- views ---------------------------------------------------------------------
    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(self.eigenvalues) / (2.0 * math.pi)

    @property
    def accepted(self) -> int:
        return int(self.sample_index.size)

    @property
    def tracked_modes(self) -> int:
        """K': the nominal modes tracked (the columns of types, purity, order and mac)."""
        return int(self.order.shape[1])

    def path_counts(self) -> dict:
        """Accepted samples per solver path name (`studies.batch.PATHS`): {"fast": k, ...}."""
        codes, k = np.unique(self.solver_path, return_counts=True)
        return {PATHS[int(c)]: int(m) for c, m in zip(codes, k)}

    @property
    def tracked_frequencies_hz(self) -> np.ndarray:
        """(S_ok, n): column j is the frequency of the sample mode tracked to nominal mode j."""
        return np.take_along_axis(self.frequencies_hz, self.order.astype(np.intp), axis=1)

    @property
    def tracked_purity(self) -> np.ndarray:
        return np.take_along_axis(self.purity, self.order.astype(np.intp), axis=1)

    @property
    def type_names(self) -> np.ndarray:
        """(S_ok, n) object array: the type names of `types` (each sorted sample mode)."""
        return np.array(TYPES, dtype=object)[self.types]

    def _records(self, table: str) -> list[dict]:
        if table == "summary":
            return self.summary()
        if table == "splitting":
            return self.pair_splitting()
        index = self.sample_index.tolist()
        if table == "parameters":
            return [{"sample_index": s_, **{name: float(v) for name, v in zip(self.parameter_names, row)}}
                    for s_, row in zip(index, self.parameters)]
        f, order = self.tracked_frequencies_hz, self.order.astype(np.intp)
        names = np.take_along_axis(self.type_names, order, axis=1)
        purity, mac = self.tracked_purity, self.mac
        return [{"sample_index": s_, "mode": j + 1, "frequency_hz": float(f[r, j]), "type": names[r, j],
                 "purity": float(purity[r, j]), "mac": float(mac[r, j])}
                for r, s_ in enumerate(index) for j in range(f.shape[1])]

    def summary(self, quantiles=(0.05, 0.5, 0.95), ambiguous_mac: float = 0.8) -> list[dict]:
        """Per nominal mode: nominal Hz, type, mean, std and quantiles of the tracked frequency,
        mean and min purity, and the fraction of samples whose tracking MAC < `ambiguous_mac`.

        quantiles: numbers in [0, 1]; quantile q is the column "q<100 q>_hz" ("q05_hz",
        "q50_hz"; "q05_1_hz" for 0.051). Two quantiles with the same column are an error."""
        names = _quantile_names(quantiles)
        ambiguous_mac = number(ambiguous_mac, "ambiguous_mac")
        f, pur = self.tracked_frequencies_hz, self.tracked_purity
        rows = []
        # the tracked nominal modes: all, or the lowest ones of a study with modes=
        for j, f0 in enumerate(self.nominal_frequencies_hz[:self.tracked_modes]):
            col = f[:, j]
            row = {"mode": j + 1, "nominal_hz": float(f0), "type": self.nominal_types[j],
                   "multiplicity": int(self.nominal_multiplicity[j]), "samples": int(col.size)}
            if col.size:
                row.update(mean_hz=float(col.mean()), std_hz=float(col.std()),
                           **{name: float(np.quantile(col, q)) for name, q in names.items()},
                           purity_mean=float(pur[:, j].mean()), purity_min=float(pur[:, j].min()),
                           ambiguous=float(np.mean(self.mac[:, j] < ambiguous_mac)))
            rows.append(row)
        return rows

    def pair_splitting(self) -> list[dict]:
        """Per nominal degenerate group (TT pairs, planet groups): relative splitting
        (max - min of the tracked frequencies in the group) / nominal frequency, statistics."""
        f = self.tracked_frequencies_hz
        rows = []
        lam0 = (2 * math.pi * self.nominal_frequencies_hz) ** 2
        for g in degenerate_groups(lam0):
            if len(g) < 2 or self.nominal_frequencies_hz[g[0]] == 0.0 or max(g) >= self.tracked_modes:
                continue
            f0 = float(self.nominal_frequencies_hz[g[0]])
            split = (f[:, g].max(axis=1) - f[:, g].min(axis=1)) / f0 if f.size else np.zeros(0)
            row = {"modes": [int(i) + 1 for i in g], "type": self.nominal_types[g[0]], "nominal_hz": f0,
                   "samples": int(split.size)}
            if split.size:
                row.update(mean=float(split.mean()), std=float(split.std()), max=float(split.max()),
                           q50=float(np.quantile(split, 0.5)), q95=float(np.quantile(split, 0.95)))
            rows.append(row)
        return rows

    def relative_splitting(self) -> tuple[list[list[int]], np.ndarray]:
        """(groups as 1-based mode lists, splitting (S_ok, groups)) for plots."""
        f = self.tracked_frequencies_hz
        lam0 = (2 * math.pi * self.nominal_frequencies_hz) ** 2
        groups = [g for g in degenerate_groups(lam0) if len(g) > 1 and self.nominal_frequencies_hz[g[0]] > 0
                  and max(g) < self.tracked_modes]
        split = np.stack([(f[:, g].max(axis=1) - f[:, g].min(axis=1)) / self.nominal_frequencies_hz[g[0]]
                          for g in groups], axis=1) if groups else np.zeros((len(f), 0))
        return [[int(i) + 1 for i in g] for g in groups], split

    def gear(self, i: int):
        """The PlanetaryGear of sample number `i` (0-based sample index, accepted samples only)."""
        from ..gear import PlanetaryGear

        i = integer(i, "sample")
        rows = np.flatnonzero(self.sample_index == i)
        if rows.size == 0:
            why = "was rejected" if 0 <= i < self.samples else "does not exist"
            raise ConfigError("sample", f"sample {why} (see rejected)", i)
        base = PlanetaryGear.from_dict(self.config)
        cfg = validate(self.config)
        for label, v in zip(self.target_labels, self.target_values[rows[0]]):
            for t in resolve_path(base, label):
                set_config_value(cfg, t, v, base.resolved)
        return PlanetaryGear.from_dict(cfg)

    # ---- pictures (see planetmodes.plotting) -------------------------------------------
    def plot_distributions(self, **kwargs):
        """Figure: per tracked mode, the frequency distribution against the nominal value."""
        from ..plotting import plot_study_distributions

        return plot_study_distributions(self, **kwargs)

    def plot_pair_splitting(self, **kwargs):
        """Figure: splitting of the degenerate pairs against the perturbation size."""
        from ..plotting import plot_pair_splitting

        return plot_pair_splitting(self, **kwargs)

    def plot_correlation(self, **kwargs):
        """Figure: correlation of the sampled parameters with the tracked frequencies."""
        from ..plotting import plot_correlation

        return plot_correlation(self, **kwargs)

    def sensitivity_indices(self, modes=None, bins: int | None = None):
        """First-order indices of the sampled parameters for the tracked frequencies
        (binning); `studies.global_sensitivity.sensitivity_indices`."""
        from .global_sensitivity import sensitivity_indices

        return sensitivity_indices(self, modes, bins)

    # ---- files ---------------------------------------------------------------------
    def save(self, path):
        """Write the result: to a chunked store (`studies.store`, fast) when `path` ends with
        ".zarr", else to a .npz file (arrays + JSON metadata); see `load`. Returns the
        path written (".npz" is added to another name without it)."""
        from . import store as stores

        if stores.is_store(path):
            return stores.save(self, path)
        meta = {"config": self.config, "perturbations": self.perturbations,
                "seed": self.seed, "samples": self.samples, "parameter_names": self.parameter_names,
                "target_labels": self.target_labels, "nominal_types": self.nominal_types,
                "rejected": self.rejected, "failures": self.failures, "rtol": self.rtol,
                "modes": self.modes, "max_frequency_hz": self.max_frequency_hz}
        arrays = {k: getattr(self, k) for k in ("sample_index", "target_values", "parameters", "eigenvalues",
                                                 "types", "purity", "order", "mac", "nominal_frequencies_hz",
                                                 "nominal_multiplicity", "solver_path", "error_bound")}
        return studyfile.save(path, "montecarlo", meta, arrays)

    @classmethod
    def load(cls, path) -> "MonteCarloResult":
        """Read a result written by `save`; its content is checked (`studies.filecheck`) and any
        problem is a ConfigError naming the file and the entry. A store (".zarr", see `open`)
        is read whole into memory."""
        from . import store as stores

        if stores.is_store(path):
            return cls.open(path).load()
        meta, arrays = studyfile.load(path, "montecarlo", "Monte Carlo")
        meta["failures"] = [tuple(f) for f in meta["failures"]]
        if "operating" in meta:   # a study at speed
            from .speed import SpeedMonteCarloResult as cls
        return cls(**meta, **arrays)

    @staticmethod
    def open(path):
        """A result in a chunked store (a run's `store=` or `save("x.zarr")`), read lazily:
        a `stored.StoredMonteCarloResult` (summaries chunk by chunk; `load()` into memory)."""
        from .stored import StoredMonteCarloResult

        return StoredMonteCarloResult(path)

    def __repr__(self) -> str:
        return (f"<MonteCarloResult: {self.accepted} of {self.samples} samples accepted, "
                f"{len(self.parameter_names)} parameters, rejected {self.rejected or 'none'}>")



def _quantile_names(quantiles) -> dict:
    """{column name: q} of summary quantiles (ConfigError for a bad or duplicate one)."""
    if isinstance(quantiles, (str, bytes)) or not hasattr(quantiles, "__iter__"):
        raise ConfigError("quantiles", "must be a list of numbers in [0, 1]", quantiles)
    names: dict = {}
    for i, q in enumerate(quantiles):
        q = number(q, f"quantiles[{i}]")
        if not 0.0 <= q <= 1.0:
            raise ConfigError(f"quantiles[{i}]", "must be in [0, 1]", q)
        pct = 100.0 * q
        if abs(pct - round(pct)) < 1e-9:
            name = f"q{int(round(pct)):02d}_hz"
        else:
            whole, frac = f"{pct:.10f}".rstrip("0").split(".")
            name = f"q{int(whole):02d}_{frac}_hz"
        if name in names:
            raise ConfigError(f"quantiles[{i}]", f"gives the same column {name!r} as {names[name]!r}", q)
        names[name] = q
    return names
