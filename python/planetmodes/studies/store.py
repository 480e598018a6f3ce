"""Chunked study stores (zarr v3): a Monte Carlo study written chunk by chunk as it runs,
resumed after a crash or Ctrl-C, written by dask workers directly, read lazily
(`stored.StoredMonteCarloResult`).

Layout (a zarr v3 group). Every per-sample array has one row per sample, rejected samples
included, in storage chunks of the study's `chunk_size` rows (one Rust call each):

* attribute "planetmodes": kind "montecarlo", format `FORMAT`, version (the package's),
  config, perturbations, seed, samples, chunk_size, rtol, modes (K or null: every mode),
  max_frequency_hz (F or null: the F that chose K), parameter_names, target_labels,
  nominal_types; a store without modes and max_frequency_hz (written before them) holds
  every mode;
* target_values (S, t), parameters (S, k): the drawn values, config units (float64);
* eigenvalues (S, n) rad^2/s^2 float64, types (S, n') int8, purity (S, n') float64, order
  (S, n') int16, mac (S, n') float32, solver_path (S,) int8, error_bound (S,) float64: as in
  `MonteCarloResult`, zeros in rejected rows; n' = n, or with `modes` K (a study run with
  ``modes=`` or ``max_frequency_hz=``, `studies.selection`) K' = `MonteCarloResult.tracked_modes`,
  K raised to close a degenerate group of the nominal modes (the eigenvalues stay n wide);
* status (S,) uint8: the `batch.STATUS` code, `NOT_SOLVED` (the fill value) until solved;
* failure_index, failure_message (chunks, KEEP_MESSAGES): the first failure messages of
  each chunk (index -1 and "" for none);
* nominal_frequencies_hz, nominal_multiplicity (n,): the nominal modes.

A study at speed (`studies.speed`) has the attribute "speed" (operating point, torque,
outputs: part of its identity), n the modes of the spinning solve, eigenvalues holding
omega^2, and the arrays of `speed.store_arrays`: growth_rates (S, n) float64, stable (S,)
uint8, spin_path (S,) int8 and, with that output, load_sharing (S,) float64.

Compression: Blosc LZ4 with byte shuffle (fast to write and read; `CODEC`).

Completeness and resume: a chunk's arrays are written one after the other, status last,
and zarr writes each chunk file whole (on a local disk a temporary file renamed into
place), so a chunk is complete exactly when none of its status rows is `NOT_SOLVED` (a
chunk file that cannot be decoded counts as not written). A rerun with the same store
solves only the chunks that are not complete. Samples are drawn in fixed blocks
(`montecarlo.BLOCK`) from (seed, block), so a chunk's content depends on the study only,
never on which process or run wrote it: a resumed or retried store equals an
uninterrupted one. A store written by another study (config, perturbations, seed,
samples, chunk_size, rtol, modes, max_frequency_hz or package version) is refused with a
ConfigError naming the first difference.
"""

from __future__ import annotations

import os
import sys
from types import SimpleNamespace

import numpy as np

from ..config import ConfigError
from .batch import STATUS, solve_slots

__all__ = ["FORMAT", "NOT_SOLVED", "run", "save", "open_group", "complete_chunks", "solve_rows"]

FORMAT = 1
"""Version of the store layout above."""
NOT_SOLVED = 255
"""Status of a sample whose chunk is not written yet (the fill value of `status`)."""
ATTR = "planetmodes"
SAMPLE_ARRAYS = {"target_values": "f8", "parameters": "f8", "eigenvalues": "f8", "types": "i1",
                 "purity": "f8", "order": "i2", "mac": "f4", "solver_path": "i1", "error_bound": "f8"}
"""The per-sample arrays besides status, with their dtypes (status is written last)."""
SAVE_CHUNK = 4096
"""Storage chunk (rows) of a store written by `MonteCarloResult.save`."""
_IDENTITY = ("kind", "format", "version", "config", "perturbations", "seed", "samples", "chunk_size", "rtol",
             "modes", "max_frequency_hz")
_NONE_WHEN_ABSENT = ("modes", "max_frequency_hz")
"""Identity entries a store written before them lacks (it holds every mode: None)."""


def _zarr():
    try:
        import zarr
    except ImportError:  # pragma: no cover - zarr is a dependency (Python >= 3.11)
        raise ConfigError("store", "chunked stores need the zarr package (>= 3): pip install 'zarr>=3'") from None
    return zarr


def codec():
    """The compressor of every array (`CODEC` in the module doc)."""
    from zarr.codecs import BloscCodec

    return BloscCodec(cname="lz4", clevel=5, shuffle="shuffle")


def location(path) -> str:
    """A store path as zarr takes it: an fsspec URL ("s3://...", "file://...") as given, a
    local path made absolute (dask workers may run elsewhere)."""
    if isinstance(path, (str, os.PathLike)):
        text = os.fspath(path)
        return text if "://" in text else os.path.abspath(text)
    raise ConfigError("store", "must be a path or an fsspec URL", type(path).__name__)


def is_store(path) -> bool:
    """True when `path` names a zarr store: a name ending with ".zarr", a directory with
    zarr.json, or a URL (not ending with ".npz")."""
    text = os.fspath(path) if isinstance(path, (str, os.PathLike)) else ""
    if not text or text.endswith(".npz"):
        return False
    return "://" in text or text.rstrip("/").endswith(".zarr") or os.path.isfile(os.path.join(text, "zarr.json"))


SAFE_CODECS = ("bytes", "blosc", "zstd", "gzip", "crc32c", "transpose", "vlen-utf8")
"""The codecs a store's arrays may declare (those zarr writes for planetmodes' arrays, and
plain compressors); any other (a pickle codec, say) is refused before anything is decoded,
and stores are opened as zarr v3 only (no v2 object codecs)."""


def group(where: str, mode: str = "r"):
    """The zarr v3 group at `where` (zarr's errors as they come)."""
    return _zarr().open_group(store=where, mode=mode, zarr_format=3)


def check_codecs(g, where: str) -> None:
    """ConfigError naming the array when one of `g`'s arrays does not open or declares a
    codec outside `SAFE_CODECS`."""
    try:
        names = sorted(g.array_keys())
    except Exception as exc:
        raise ConfigError(where, f"not a readable zarr group ({type(exc).__name__}: {exc})") from None
    for name in names:
        try:
            codecs = [c.to_dict()["name"] for c in g[name].metadata.codecs]
        except Exception as exc:
            raise ConfigError(where, f"{name}: not a readable array ({type(exc).__name__}: {exc})") from None
        bad = [c for c in codecs if c not in SAFE_CODECS]
        if bad:
            raise ConfigError(where, f"{name}: codec {bad[0]!r} is not one planetmodes reads "
                              f"({', '.join(SAFE_CODECS)})")


def open_group(path, mode: str = "r"):
    """The zarr group of a store; ConfigError naming the path when it is not a planetmodes store."""
    _zarr()
    where = location(path)
    try:
        g = group(where, mode=mode)
        meta = dict(g.attrs).get(ATTR)
    except (FileNotFoundError, KeyError, ValueError, TypeError, OSError) as exc:
        raise ConfigError(where, f"not a planetmodes study store ({type(exc).__name__}: {exc})") from None
    except Exception as exc:  # zarr's own errors for a missing or foreign group
        raise ConfigError(where, f"not a planetmodes study store ({type(exc).__name__}: {exc})") from None
    if not isinstance(meta, dict) or meta.get("kind") != "montecarlo":
        raise ConfigError(where, "not a planetmodes study store (no 'planetmodes' attributes of kind "
                          "'montecarlo')")
    if meta.get("format") != FORMAT:
        raise ConfigError(where, f"store format {meta.get('format')!r}, this version reads {FORMAT}")
    check_codecs(g, where)
    return g


def identity(study) -> dict:
    """What makes two runs the same study (compared on resume)."""
    from .. import __version__

    out = {"kind": "montecarlo", "format": FORMAT, "version": __version__, "config": study.gear.to_dict(),
           "perturbations": [p.to_dict() for p in study.perturbations], "seed": study.seed,
           "samples": study.samples, "chunk_size": study.chunk_size, "rtol": study.rtol,
           "modes": study.modes, "max_frequency_hz": study.max_frequency_hz}
    if study.speed is not None:
        out["speed"] = study.speed.to_dict()
    return out


def sample_arrays(speed: dict | None) -> dict:
    """`SAMPLE_ARRAYS` and, at speed (`speed`: the "speed" attribute), `speed.store_arrays`."""
    from .speed import store_arrays

    return {**SAMPLE_ARRAYS, **store_arrays(speed)}


def _difference(old, new, where: str):
    """The first path (dotted / indexed) at which two JSON-like values differ, or None."""
    if isinstance(old, dict) and isinstance(new, dict):
        for k in list(old) + [k for k in new if k not in old]:
            if k not in old or k not in new:
                return f"{where}.{k}".lstrip("."), old.get(k, "(absent)"), new.get(k, "(absent)")
            d = _difference(old[k], new[k], f"{where}.{k}")
            if d:
                return d
        return None
    if isinstance(old, (list, tuple)) and isinstance(new, (list, tuple)):
        if len(old) != len(new):
            return where.lstrip(".") + " (length)", len(old), len(new)
        for i, (a, b) in enumerate(zip(old, new)):
            d = _difference(a, b, f"{where}[{i}]")
            if d:
                return d
        return None
    return None if old == new else (where.lstrip("."), old, new)


def check_same(where: str, meta: dict, study) -> None:
    """ConfigError naming the first difference between a store's study and `study`."""
    mine = identity(study)
    for key in _IDENTITY + ("speed",):
        absent = None if key in _NONE_WHEN_ABSENT else "(absent)"
        d = _difference(meta.get(key, absent), mine.get(key, absent), key)
        if d:
            field, old, new = d
            raise ConfigError(where, f"the store holds another study: {field} is {old!r} in the store, "
                              f"{new!r} in this study; give another store path (or delete it) to start "
                              "afresh")


def tracked_modes(study, track) -> int | None:
    """K' of a study with `modes` K (`track`: the nominal it is tracked against,
    `montecarlo._tracking_nominal`): K closed over its degenerate groups, as the core closes
    it; None for a study of every mode."""
    from .selection import closed

    return None if study.modes is None else closed(track.eigenvalues, track.rtol, study.modes)


TRACKED = ("types", "purity", "order", "mac")
"""The per-mode arrays of the tracked modes (K' columns with `modes`; the others n)."""


def create(path, study, nominal, chunk_size: int | None = None, tracked: int | None = None):
    """A new store for `study` (its nominal `Modes`), every chunk not solved yet; `tracked`
    K' (`tracked_modes`) for a study with `modes`."""
    from .speed import PER_SAMPLE, mode_count

    where = location(path)
    g = group(where, mode="w")
    s, chunk = study.samples, chunk_size or study.chunk_size
    n = study.gear.n_free if study.speed is None else mode_count(study.gear, study.speed.operating)
    widths = {"target_values": len(study.targets), "parameters": len(study.parameter_names)}
    speed = study.speed.to_dict() if study.speed is not None else None
    for name, dtype in sample_arrays(speed).items():
        width = widths.get(name, None if name in ("solver_path", "error_bound") + PER_SAMPLE else
                           tracked if tracked is not None and name in TRACKED else n)
        shape, chunks = ((s,), (chunk,)) if width is None else ((s, width), (chunk, width))
        g.create_array(name, shape=shape, chunks=chunks, dtype=dtype, fill_value=0, compressors=codec())
    g.create_array("status", shape=(s,), chunks=(chunk,), dtype="u1", fill_value=NOT_SOLVED,
                   compressors=codec())
    from .montecarlo import KEEP_MESSAGES

    c = -(-s // chunk)
    g.create_array("failure_index", shape=(c, KEEP_MESSAGES), chunks=(1, KEEP_MESSAGES), dtype="i8",
                   fill_value=-1, compressors=codec())
    g.create_array("failure_message", shape=(c, KEEP_MESSAGES), chunks=(1, KEEP_MESSAGES), dtype=str,
                   fill_value="")
    g.create_array("nominal_frequencies_hz", data=np.asarray(nominal.frequencies_hz, dtype=float))
    g.create_array("nominal_multiplicity", data=np.asarray(nominal.multiplicity, dtype=np.int64))
    meta = identity(study)
    meta.update(chunk_size=chunk, parameter_names=list(study.parameter_names),
                target_labels=[t.label for t in study.targets], nominal_types=list(nominal.types))
    g.attrs[ATTR] = meta
    return g


def prepare(path, study, nominal, tracked: int | None = None):
    """The store of a run: a new one, or an existing one of the same study (resume)."""
    where = location(path)
    try:
        g = open_group(where, mode="r+")
    except ConfigError:
        if _exists(where) and not _unfinished_create(where):
            raise
        return create(where, study, nominal, tracked=tracked)
    meta = dict(g.attrs)[ATTR]
    check_same(where, meta, study)
    from .stored import check_layout

    check_layout(where, meta, g)   # every array there, of its shape, dtype and chunks
    width = g["order"].shape[1]
    if tracked is not None and width != tracked:
        raise ConfigError(where, f"order: the store tracks {width} modes, this study {tracked}: give another "
                          "store path (or delete it) to start afresh")
    return g


def _unfinished_create(where: str) -> bool:
    """A group that `create` left without its attributes (killed while creating it): only
    arrays of the layout, no attributes; it is created again."""
    try:
        g = group(where)
        names = set(g.array_keys()) | set(g.group_keys())
        from .speed import store_arrays

        every = set(SAMPLE_ARRAYS) | set(store_arrays({"outputs": ["load_sharing"]}))
        return not dict(g.attrs) and names <= every | {
            "status", "failure_index", "failure_message", "nominal_frequencies_hz", "nominal_multiplicity"}
    except Exception:
        return False


def _exists(where: str) -> bool:
    if "://" in where and not where.startswith("file://"):
        import fsspec

        fs, p = fsspec.core.url_to_fs(where)
        return fs.exists(p) and bool(fs.ls(p))
    p = where[len("file://"):] if where.startswith("file://") else where
    return os.path.exists(p) and (not os.path.isdir(p) or bool(os.listdir(p)))


def complete_chunks(g) -> np.ndarray:
    """(chunks,) bool: which storage chunks of a store are complete (see the module doc)."""
    status = g["status"]
    s, chunk = status.shape[0], status.chunks[0]
    c = -(-s // chunk)
    done = np.zeros(c, dtype=bool)
    per_read = max(1, (1 << 24) // chunk)   # status rows read at once: about 16 MB
    for k0 in range(0, c, per_read):
        k1 = min(c, k0 + per_read)
        try:
            rows = status[k0 * chunk:min(s, k1 * chunk)]
        except Exception:  # a chunk file that does not decode: look at them one by one
            for k in range(k0, k1):
                try:
                    done[k] = bool(np.all(status[k * chunk:min(s, (k + 1) * chunk)] != NOT_SOLVED))
                except Exception:
                    done[k] = False
            continue
        pad = np.full((k1 - k0) * chunk, NOT_SOLVED, dtype=np.uint8)
        pad[:rows.size] = rows
        pad[rows.size:] = 0   # the rows past the last sample
        done[k0:k1] = np.all(pad.reshape(k1 - k0, chunk) != NOT_SOLVED, axis=1)
    return done


def solve_rows(study, track, start: int, stop: int, threads) -> dict:
    """Samples [start, stop) solved, classified and tracked: every row (rejected ones with
    zeros and their status), the arrays of `SAMPLE_ARRAYS` and status, and the chunk's first
    failure messages."""
    from .montecarlo import KEEP_MESSAGES

    if study.speed is not None:
        from .speed import store_rows

        return store_rows(study, track, start, stop, threads)
    values = study.draw(start, stop)
    res = solve_slots(study.gear, study.targets, values, purity=True, track=track, threads=threads,
                      rtol=study.rtol, modes=study.modes)
    failures = sorted(res.failures.items())[:KEEP_MESSAGES]
    return {"target_values": values, "parameters": study.parameters_of(values), "eigenvalues": res.eigenvalues,
            "types": res.types, "purity": res.purity, "order": res.order.astype(np.int16),
            "mac": res.mac.astype(np.float32), "solver_path": res.solver_path, "error_bound": res.error_bound,
            "status": res.status.astype(np.uint8), "failures": [(start + i, m) for i, m in failures]}


def write_chunk(g, k: int, start: int, rows: dict) -> None:
    """Chunk `k` (rows from `start`) into the store, its status last."""
    from .montecarlo import KEEP_MESSAGES

    stop = start + len(rows["status"])
    for name in rows:
        if name not in ("status", "failures"):
            want = g[name].shape[1:]
            if np.shape(rows[name])[1:] != want:   # the store's layout is fixed at creation
                raise RuntimeError(f"the store's chunk {k} has {name} of shape {np.shape(rows[name])}, "
                                   f"the store holds rows of shape {want}")
            g[name][start:stop] = rows[name]
    if rows["failures"]:   # none: the fill values stand (no file written)
        index = np.full((1, KEEP_MESSAGES), -1, dtype=np.int64)
        message = np.full((1, KEEP_MESSAGES), "", dtype=object)
        for j, (i, m) in enumerate(rows["failures"][:KEEP_MESSAGES]):
            index[0, j], message[0, j] = i, m
        g["failure_message"][k:k + 1] = message.astype(str)
        g["failure_index"][k:k + 1] = index
    g["status"][start:stop] = rows["status"]


def chunk_bounds(samples: int, chunk: int, k: int) -> tuple[int, int]:
    return k * chunk, min(samples, (k + 1) * chunk)


def run(study, path, backend: str, client, threads, progress):
    """`MonteCarlo.run(store=path)`: solve the chunks the store lacks, write each as it
    completes (locally, or by the dask task that solved it), return the stored result."""
    from .montecarlo import _progress, _tracking_nominal
    from .stored import StoredMonteCarloResult

    at_speed = study.speed is not None
    nominal = study.gear.modes(operating=study.speed.operating) if at_speed else study.gear.modes(method="fast")
    where = location(path)
    track = None if at_speed else _tracking_nominal(study, nominal.rtol)   # one solve: cheap
    g = prepare(where, study, nominal, None if at_speed else tracked_modes(study, track))
    done = complete_chunks(g)
    todo = [int(k) for k in np.flatnonzero(~done)]
    bar = _progress(progress, len(done), unit="chunks")
    if bar is not None:
        bar.update(int(done.sum()))
    try:
        if backend == "local" and todo:
            if at_speed:
                from .speed import tracking_nominal

                track = tracking_nominal(study, nominal.rtol)
            for k in todo:
                a, b = chunk_bounds(study.samples, study.chunk_size, k)
                write_chunk(g, k, a, solve_rows(study, track, a, b, threads))
                if bar is not None:
                    bar.update(1)
        elif todo:
            _run_dask(study, where, client, threads, todo, bar)
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
        left = int((~complete_chunks(g)).sum())
        msg = (f"interrupted: {len(done) - left} of {len(done)} chunks are complete in {where}; run the same "
               f"study with store={where!r} again to resume (the complete chunks are kept)")
        print(msg, file=sys.stderr)
        raise KeyboardInterrupt(msg) from None
    if bar is not None:
        bar.close()
    return StoredMonteCarloResult(where)


def _run_dask(study, where: str, client, threads, todo: list[int], bar) -> None:
    """Each chunk a task that solves and writes it; only its status counts come back."""
    from distributed import as_completed

    import uuid

    spec, run_id = study._spec(), uuid.uuid4().hex[:12]
    futures = [client.submit(_dask_task, spec, where, k, threads, pure=False, key=f"planetmodes-chunk-{k}-{run_id}")
               for k in todo]
    try:
        for f in as_completed(futures):
            f.result()   # raises the task's error (a killed worker's task is retried by the scheduler)
            if bar is not None:
                bar.update(1)
    except BaseException:
        client.cancel(futures)
        raise


def _dask_task(spec: dict, where: str, k: int, threads) -> list[int]:
    """One chunk on a dask worker: rebuild the study, solve chunk `k`, write it to the store;
    returns its status counts."""
    from ..gear import PlanetaryGear
    from .montecarlo import MonteCarlo, _tracking_nominal

    study = MonteCarlo(PlanetaryGear.from_dict(spec["gear"]), spec["perturbations"], spec["samples"],
                       spec["seed"], spec["chunk_size"], spec["rtol"], spec.get("modes"), **spec.get("speed", {}))
    study.max_frequency_hz = spec.get("max_frequency_hz")   # the F that chose modes (not solved again)
    g = open_group(where, mode="r+")
    a, b = chunk_bounds(study.samples, study.chunk_size, k)
    if study.speed is not None:
        from .speed import tracking_nominal

        track = tracking_nominal(study)
    else:
        track = _tracking_nominal(study)
    rows = solve_rows(study, track, a, b, threads)
    write_chunk(g, k, a, rows)
    return np.bincount(rows["status"], minlength=len(STATUS)).tolist()


def save(result, path):
    """An in-memory `MonteCarloResult` written as a complete store (the layout of a run's
    store, storage chunks of `SAVE_CHUNK` rows); rejected rows get their drawn values back
    (the draws are reproducible) and their status. Returns the path."""
    from .montecarlo import KEEP_MESSAGES, MonteCarlo

    from .speed import study_kwargs

    where = location(path)
    speed = {"operating": result.operating, "torque": result.torque, "outputs": result.outputs} \
        if getattr(result, "operating", None) else None
    study = MonteCarlo(result.config, result.perturbations, result.samples, result.seed,
                       chunk_size=SAVE_CHUNK, rtol=result.rtol, modes=result.modes, **study_kwargs(speed))
    study.max_frequency_hz = result.max_frequency_hz   # the F that chose modes (not solved again)
    status = _status_of(result)
    nominal = SimpleNamespace(frequencies_hz=result.nominal_frequencies_hz,
                              multiplicity=result.nominal_multiplicity, types=result.nominal_types)
    g = create(where, study, nominal, tracked=None if result.modes is None else result.tracked_modes)
    s = result.samples
    for name in sample_arrays(speed):
        if name in ("target_values", "parameters"):
            continue
        a = getattr(result, name)
        full = np.zeros((s,) + a.shape[1:], dtype=g[name].dtype)
        full[result.sample_index] = a
        g[name][:] = full
    values = study.draw(0, s)
    g["target_values"][:] = values
    g["parameters"][:] = study.parameters_of(values)
    c = g["failure_index"].shape[0]
    index = np.full((c, KEEP_MESSAGES), -1, dtype=np.int64)
    message = np.full((c, KEEP_MESSAGES), "", dtype=object)
    used = np.zeros(c, dtype=int)
    for i, m in result.failures:
        k = int(i) // SAVE_CHUNK
        index[k, used[k]], message[k, used[k]] = int(i), m
        used[k] += 1
    g["failure_index"][:] = index
    g["failure_message"][:] = message.astype(str)
    g["status"][:] = status
    return path


def _status_of(result) -> np.ndarray:
    """(samples,) status codes of an in-memory result: recorded by its run; for a result
    read from an older .npz file, rebuilt when its rejections have a single reason."""
    status = getattr(result, "_status", None)
    if status is not None:
        return np.asarray(status, dtype=np.uint8)
    codes = {name: c for c, name in STATUS.items()}
    reasons = [r for r, k in result.rejected.items() if k]
    if len(reasons) > 1:
        raise ConfigError("status", "this result (read from an older .npz file) has no per-sample "
                          f"rejection reasons and several of them ({', '.join(reasons)}): save it as .npz")
    status = np.full(result.samples, codes[reasons[0]] if reasons else 0, dtype=np.uint8)
    status[result.sample_index] = 0
    return status
