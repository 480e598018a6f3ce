"""A fuzzer over everything a user hands planetmodes: mutated configs (dicts and TOML text),
study definitions, `solve_batch` arguments, command lines and saved study files.

The contract checked on every example: the outcome is a valid result (a gear that
solves to finite, ascending, non-negative eigenvalues; a study whose samples all add up;
a command that exits 0) or a `ConfigError` naming a field (its message starts with the
field's path), and for the command line an exit status 2 with one error line: never
another exception, a Rust panic, an abort, a hang (`bounded`) or a NaN.

`make test` runs a few deterministic examples per test (study stores: damaged, foreign and
pickled zarr stores read and resumed, `test_fuzz_study_stores`); `make fuzz` (PLANETMODES_FUZZ=N)
runs N random ones per test. Strategies: tests/fuzz_strategies.py.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import zipfile

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import planetmodes as pm
from fuzz_strategies import (BAD_PATHS, PATHS, batch_values, bounded, cli_arguments, fuzz_settings,
                             hostile, max_frequencies, mode_counts, montecarlo_tables, mutated, nodes,
                             param_path, text_mutations)
from gear_strategies import gear_configs
from planetmodes.config import _TOP_KEYS, dumps_toml, loads_toml

P4 = pm.examples.eritenel_parker_2009_config(4)
_P4_OVERRIDES = {**P4, "planet_overrides": [
    {"planet": 2, "mass": 0.21, "sun_mesh": {"stiffness": 6.5e9},
     "bearings": [{"axial_position": 0.0, "radial": 1e8}]}]}
BASES = [P4, _P4_OVERRIDES, pm.examples.eritenel_parker_2009_config(1),
         pm.examples.eritenel_parker_2009_config(3)]
CONFIG_ROOTS = set(_TOP_KEYS) | {"config"}


def assert_names_field(err: pm.ConfigError, roots=None, exact=()):
    """The error's message starts with its path, and the path is a field under one of
    `roots` (first segment) or one of `exact`."""
    assert err.path and str(err).startswith(err.path + ":"), str(err)
    if err.path in exact:
        return
    if str(err).startswith(err.path + ": unknown key") and "." not in err.path:
        return  # a key at the top level that is not a field: named by itself
    root = err.path.split(".", 1)[0].split("[", 1)[0]
    assert roots is None or root in roots, f"{err.path!r} names no field: {err}"


def check_gear(gear: pm.PlanetaryGear) -> None:
    """A valid gear solves: finite, ascending, non-negative frequencies, M-orthonormal shapes."""
    f = gear.natural_frequencies_hz()
    assert f.shape == (gear.n_dof,) and np.all(np.isfinite(f)) and np.all(f >= 0)
    assert np.all(np.diff(f) >= 0)
    if gear.planets > 8:
        return
    modes = gear.modes()
    m = np.diag(gear.mass_matrix())
    assert np.all(np.isfinite(modes.shapes)) and np.all(np.isfinite(modes.purity))
    assert np.abs(np.einsum("ij,i,ij->j", modes.shapes, m, modes.shapes) - 1).max() < 1e-6
    np.testing.assert_allclose(modes.frequencies_hz, f, rtol=1e-6, atol=1e-6 * f.max())
    assert loads_toml(gear.to_toml()) == gear.to_dict()


def check_config(cfg) -> None:
    try:
        gear = pm.PlanetaryGear(cfg)
    except pm.ConfigError as err:
        assert_names_field(err, CONFIG_ROOTS)
        return
    check_gear(gear)


# ---- configs ------------------------------------------------------------------------------

@fuzz_settings(60)
@given(st.data())
def test_fuzz_config_dicts(data):
    base = data.draw(st.one_of(st.sampled_from(BASES), gear_configs(max_planets=6)))
    cfg = data.draw(mutated(base))
    with bounded():
        check_config(cfg)


@fuzz_settings(15)
@given(hostile)
def test_fuzz_config_not_a_table(value):
    with bounded(), pytest.raises(pm.ConfigError) as err:
        pm.PlanetaryGear(value)
    assert_names_field(err.value, CONFIG_ROOTS)


@fuzz_settings(50)
@given(st.data())
def test_fuzz_toml_text(data):
    text = data.draw(text_mutations(dumps_toml(data.draw(st.sampled_from(BASES)), comments=True)))
    with bounded():
        try:
            cfg = loads_toml(text)
        except pm.ConfigError as err:
            assert_names_field(err, CONFIG_ROOTS, exact=("<string>",))
            return
        check_config(cfg)


# ---- study definitions ---------------------------------------------------------------------

@fuzz_settings(40)
@given(montecarlo_tables())
def test_fuzz_montecarlo_tables(table):
    cfg = {**P4, "montecarlo": table}
    given_paths = {p.get("path") for p in table.get("perturbations", [])
                   if isinstance(p, dict) and isinstance(p.get("path"), str)} \
        if isinstance(table.get("perturbations"), list) else set()
    with bounded():
        try:
            study = pm.MonteCarlo.from_config(cfg)
        except pm.ConfigError as err:
            assert_names_field(err, CONFIG_ROOTS | {"samples", "seed"},
                               exact=given_paths)
            return
        res = study.run(progress=False)
    assert res.accepted + sum(res.rejected.values()) == res.samples == study.samples
    assert np.all(np.isfinite(res.eigenvalues)) and np.all(res.eigenvalues >= 0)
    assert np.all(np.isfinite(res.parameters))
    # modes / max_frequency_hz: K' >= K tracked modes (all without them), every eigenvalue
    assert res.eigenvalues.shape[1] == study.gear.n_free
    assert res.tracked_modes == study.gear.n_free if study.modes is None else \
        study.modes <= res.tracked_modes <= study.gear.n_free
    assert (res.modes, res.max_frequency_hz) == (study.modes, study.max_frequency_hz)
    for row in res.summary():
        assert all(np.isfinite(v) for k, v in row.items() if isinstance(v, float))


@fuzz_settings(40)
@given(st.data())
def test_fuzz_solve_batch(data):
    paths = data.draw(st.one_of(st.lists(st.one_of(st.sampled_from(PATHS), param_path), min_size=1, max_size=3),
                                st.sampled_from(PATHS + BAD_PATHS), hostile))
    columns = max(1, len(paths)) if isinstance(paths, list) else 1
    values = data.draw(batch_values(columns))
    kwargs = data.draw(st.fixed_dictionaries({}, optional={
        "threads": st.one_of(st.sampled_from([None, 1, 2, 10**6]), hostile),
        "purity": st.one_of(st.booleans(), hostile), "shapes": st.one_of(st.booleans(), hostile),
        "modes": mode_counts, "max_frequency_hz": max_frequencies}))
    names = {p for p in (paths if isinstance(paths, list) else [paths]) if isinstance(p, str)}
    with bounded():
        try:
            res = pm.solve_batch(P4, paths, values, **kwargs)
        except pm.ConfigError as err:
            assert_names_field(err, {"paths", "values", "threads", "purity", "shapes", "gear", "path", "modes",
                                     "max_frequency_hz"}, exact=names)
            return
    k = res.modes if res.modes is not None else res.eigenvalues.shape[1]
    assert res.purity is None or res.purity.shape == (len(res.status), k)
    assert set(np.unique(res.status)) <= set(pm.studies.batch.STATUS)
    assert sorted(res.failures) == np.flatnonzero(res.status).tolist()
    assert np.all(np.isfinite(res.eigenvalues)) and np.all(res.eigenvalues >= 0)
    assert np.all(res.eigenvalues[~res.ok] == 0)


# ---- the command line ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Inputs and outputs the command lines refer to."""
    d = tmp_path_factory.mktemp("cli")
    good = d / "gear.toml"
    good.write_text(dumps_toml(P4))
    bad = d / "bad.toml"
    bad.write_text("planets = = 4\n")
    mc = d / "mc.toml"
    mc.write_text(dumps_toml({**P4, "montecarlo": {"samples": 6, "perturbations": [
        {"path": "sun_mesh.stiffness", "distribution": "normal", "rel_std": 0.05, "per_planet": True}]}}))
    gear = pm.PlanetaryGear(P4)
    mc_study = pm.MonteCarlo(gear, [pm.Normal("sun.mass", rel_std=0.05)], 12).run(progress=False).save(d / "mc.npz")
    sweep_study = pm.sweep(gear, "sun.mass", [0.25, 0.3, 0.35]).save(d / "sweep.npz")
    corrupt = d / "corrupt.npz"
    corrupt.write_bytes(mc_study.read_bytes()[: mc_study.stat().st_size // 2])
    out, out_dir = d / "out", d / "out" / "a_dir"
    out_dir.mkdir(parents=True)
    paths = {"good": good, "bad": bad, "mc_config": mc, "missing": d / "nope.toml", "dir": d,
             "devnull": os.devnull, "study": mc_study, "mc_study": mc_study, "sweep_study": sweep_study,
             "corrupt_study": corrupt, "out": out, "out_dir": out_dir, "missing_out": d / "no" / "x.png"}
    if hasattr(os, "mkfifo"):
        os.mkfifo(d / "fifo")
        paths["fifo"] = d / "fifo"
    else:
        paths["fifo"] = d / "nope.toml"
    return {k: str(v) for k, v in paths.items()}


@fuzz_settings(25)
@given(st.data())
def test_fuzz_command_line(files, data):
    from planetmodes.cli import main

    argv = data.draw(cli_arguments(files))
    err, out = io.StringIO(), io.StringIO()
    with bounded(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse: usage errors (2) and --help (0)
            code = exc.code
    stderr = err.getvalue()
    assert code in (0, 2), f"{argv}: exit {code}: {stderr}"
    if code == 2:
        assert "error:" in stderr, f"{argv}: {stderr}"
        assert "Traceback" not in stderr or "--debug" in argv, stderr
        assert "run with --debug" not in stderr, f"{argv}: an unexpected failure: {stderr}"


# ---- saved study files ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    d = tmp_path_factory.mktemp("studies")
    gear = pm.PlanetaryGear(P4)
    mc = pm.MonteCarlo(gear, [pm.Normal("planet.mass", rel_std=0.5, per_planet=True)], 20).run(progress=False)
    low = pm.MonteCarlo(gear, [pm.Normal("planet.mass", rel_std=0.5, per_planet=True)], 20,
                        max_frequency_hz=4000.0).run(progress=False)   # a study of the lowest modes
    return {"montecarlo": mc.save(d / "mc.npz"), "modes": low.save(d / "modes.npz"),
            "sweep": pm.sweep(gear, "ring_mesh.stiffness", np.linspace(1e10, 3e10, 5)).save(d / "sw.npz"),
            "dir": d}


class _Trap:
    """Unpickling it creates a file: proof that a loader unpickled."""

    def __init__(self, flag):
        self.flag = flag

    def __reduce__(self):
        return (open, (self.flag, "w"))


def _json_mutation(data, meta):
    for _ in range(data.draw(st.integers(1, 3))):
        path, node = data.draw(st.sampled_from(nodes(meta)))
        op = data.draw(st.sampled_from(["set", "delete", "add"]))
        value = data.draw(st.one_of(st.none(), st.booleans(), st.integers(-10, 10**20), st.text(max_size=4),
                                    st.floats(allow_nan=False, allow_infinity=False), st.just([]),
                                    st.just({}), st.just([[0, "x"]])))
        if op == "add" and isinstance(node, dict):
            node[data.draw(st.text(max_size=5))] = value
        elif op == "delete" and path:
            parent = meta
            for k in path[:-1]:
                parent = parent[k]
            parent.pop(path[-1])
        elif path:
            parent = meta
            for k in path[:-1]:
                parent = parent[k]
            parent[path[-1]] = value
    return meta


@fuzz_settings(40)
@given(st.data())
def test_fuzz_study_files(studies, data):
    kind = data.draw(st.sampled_from(["montecarlo", "sweep", "modes"]))
    src = studies[kind]
    path = studies["dir"] / f"fuzzed_{kind}.npz"
    flag = str(studies["dir"] / "unpickled")
    how = data.draw(st.sampled_from(["bytes", "meta", "array", "pickle", "foreign"]))
    if how == "bytes":
        raw = bytearray(src.read_bytes())
        for _ in range(data.draw(st.integers(1, 4))):
            i = data.draw(st.integers(0, len(raw) - 1))
            op = data.draw(st.sampled_from(["flip", "cut", "insert", "zero"]))
            if op == "flip":
                raw[i] ^= data.draw(st.integers(1, 255))
            elif op == "cut":
                del raw[i:]
                if not raw:
                    break
            elif op == "insert":
                raw[i:i] = data.draw(st.binary(min_size=1, max_size=16))
            else:
                raw[i:i + 32] = bytes(len(raw[i:i + 32]))
        path.write_bytes(bytes(raw))
    else:
        with np.load(src, allow_pickle=False) as z:
            meta, arrays = json.loads(str(z["meta"])), {k: z[k] for k in z.files if k != "meta"}
        if how == "meta":
            meta = _json_mutation(data, meta)
        elif how == "array":
            name = data.draw(st.sampled_from(sorted(arrays)))
            a = arrays[name]
            op = data.draw(st.sampled_from(["value", "dtype", "shape", "drop"]))
            if op == "value" and a.size:
                a = a.astype(float)
                a.flat[data.draw(st.integers(0, a.size - 1))] = data.draw(st.sampled_from(
                    [np.nan, np.inf, -1.0, 1e30, 999.0, -0.0, 0.5]))
            elif op == "dtype":
                with np.errstate(invalid="ignore", over="ignore"):
                    a = a.astype(data.draw(st.sampled_from([np.int8, np.float32, bool, np.uint64, str])))
            elif op == "shape":
                a = a.reshape(-1)[: max(0, a.size - data.draw(st.integers(0, 3)))]
            if op == "drop":
                del arrays[name]
            else:
                arrays[name] = a
        elif how == "pickle":
            arrays[data.draw(st.sampled_from(sorted(arrays)))] = np.array([_Trap(flag)], dtype=object)
        if how == "foreign":
            with zipfile.ZipFile(path, "w") as zf:
                zf.writestr(data.draw(st.sampled_from(["meta.npy", "x.txt", "../evil.npy"])),
                            data.draw(st.binary(max_size=64)))
        else:
            np.savez(path, meta=np.array(json.dumps(meta)), **arrays)
    loader = data.draw(st.sampled_from([pm.MonteCarloResult.load, pm.SweepResult.load]))
    with bounded():
        try:
            res = loader(path)
        except pm.ConfigError as err:
            assert str(err).startswith(str(path)), str(err)
            return
        finally:
            assert not os.path.exists(flag), "a loader unpickled"
    assert np.all(np.isfinite(res.eigenvalues)) and np.all(res.eigenvalues >= 0)
    if isinstance(res, pm.MonteCarloResult):
        res.summary(), res.pair_splitting()
        assert np.all(np.isfinite(res.tracked_frequencies_hz))
    else:
        assert np.all(np.isfinite(res.tracked_frequencies_hz))


# ---- study stores (zarr) -------------------------------------------------------------------

@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """Stores of every kind: a Monte Carlo run's (of every mode, and of the 5 lowest), a
    sweep run's (complete and partial), a saved sweep, a Campbell diagram's."""
    d = tmp_path_factory.mktemp("stores")
    gear = pm.PlanetaryGear(P4)
    study = pm.MonteCarlo(gear, [pm.Normal("planet.mass", rel_std=0.5, per_planet=True)], 24, chunk_size=8)
    study.run(progress=False, store=d / "mc.zarr")
    low = pm.MonteCarlo(gear, [pm.Normal("planet.mass", rel_std=0.5, per_planet=True)], 24, chunk_size=8, modes=5)
    low.run(progress=False, store=d / "modes.zarr")
    values = np.linspace(1e10, 3e10, 7)
    pm.sweep(gear, "ring_mesh.stiffness", values, store=d / "sw.zarr", chunk_size=3)
    from planetmodes.studies import sweep_store

    real, count = sweep_store._save_state, []

    def stop_after_two(*args):
        if len(count) == 2:
            raise KeyboardInterrupt
        count.append(1)
        real(*args)

    sweep_store._save_state = stop_after_two
    try:
        with contextlib.redirect_stderr(io.StringIO()), pytest.raises(KeyboardInterrupt):
            pm.sweep(gear, "ring_mesh.stiffness", values, store=d / "part.zarr", chunk_size=3)
    finally:
        sweep_store._save_state = real
    pm.sweep(gear, "ring_mesh.stiffness", values[:4]).save(d / "saved.zarr")
    pm.campbell(gear, [0.0, 2000.0, 4000.0]).save(d / "cb.zarr")
    return {"montecarlo": d / "mc.zarr", "sweep": d / "sw.zarr", "partial": d / "part.zarr",
            "saved": d / "saved.zarr", "campbell": d / "cb.zarr", "modes": d / "modes.zarr", "dir": d, "gear": gear,
            "study": study, "low": low, "values": values}


def _store_files(root) -> list:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


def _write_pickle_array(path, name: str, flag: str, v2: bool) -> None:
    """An array whose chunk is a pickle (of an object that opens `flag` when unpickled),
    declared with a pickle codec: as a zarr v3 codec, or as a zarr v2 object codec."""
    import pickle
    import shutil

    shutil.rmtree(path / name, ignore_errors=True)
    (path / name / "c").mkdir(parents=True)
    blob = pickle.dumps(np.array([_Trap(flag)], dtype=object))
    if v2:
        (path / ".zgroup").write_text(json.dumps({"zarr_format": 2}))
        try:
            attrs = json.loads((path / "zarr.json").read_text()).get("attributes", {})
            (path / ".zattrs").write_text(json.dumps(attrs))
        except (OSError, ValueError, AttributeError):
            pass
        (path / "zarr.json").unlink(missing_ok=True)
        (path / name / ".zarray").write_text(json.dumps(
            {"zarr_format": 2, "shape": [1], "chunks": [1], "dtype": "|O", "compressor": None, "fill_value": None,
             "filters": [{"id": "pickle", "protocol": 5}], "order": "C"}))
        (path / name / "0").write_bytes(blob)
        return
    (path / name / "zarr.json").write_text(json.dumps(
        {"shape": [1], "data_type": "float64", "zarr_format": 3, "node_type": "array",
         "chunk_grid": {"name": "regular", "configuration": {"chunk_shape": [1]}},
         "chunk_key_encoding": {"name": "default", "configuration": {"separator": "/"}},
         "fill_value": 0.0, "codecs": [{"name": "numcodecs.pickle", "configuration": {"protocol": 5}},
                                       {"name": "bytes"}], "attributes": {}}))
    (path / name / "c" / "0").write_bytes(blob)


def _mutate_store(data, path, flag) -> None:
    """One to three damages of the store at `path` (a copy): bytes of a chunk or metadata
    file, its attributes, an array's metadata (dtype, shape, codecs), an array's content
    (values, dtype, shape, dropped), a pickled array, or a foreign store in its place."""
    import shutil

    import zarr

    how = data.draw(st.sampled_from(["bytes", "attrs", "array_meta", "array", "pickle", "foreign"]))
    files = _store_files(path)
    arrays = [f[:-len("/zarr.json")] for f in files if f.endswith("/zarr.json")
              and b'"array"' in (path / f).read_bytes()]
    if not files or (how in ("array_meta", "array", "pickle") and not arrays):
        return
    if how == "bytes":
        name = data.draw(st.sampled_from(files))
        raw = bytearray((path / name).read_bytes())
        op = data.draw(st.sampled_from(["truncate", "flip", "insert", "empty"]))
        if op == "truncate" and raw:
            del raw[data.draw(st.integers(0, len(raw) - 1)):]
        elif op == "flip" and raw:
            raw[data.draw(st.integers(0, len(raw) - 1))] ^= data.draw(st.integers(1, 255))
        elif op == "insert":
            at = data.draw(st.integers(0, len(raw)))
            raw[at:at] = data.draw(st.binary(min_size=1, max_size=16))
        else:
            raw = bytearray()
        (path / name).write_bytes(bytes(raw))
    elif how == "attrs":
        try:
            meta = json.loads((path / "zarr.json").read_text())
        except (OSError, ValueError):
            return
        meta["attributes"] = _json_mutation(data, meta.get("attributes", {}))
        (path / "zarr.json").write_text(json.dumps(meta))
    elif how in ("array_meta", "array", "pickle"):
        name = data.draw(st.sampled_from(arrays))
        if how == "pickle":
            _write_pickle_array(path, name, flag, v2=data.draw(st.booleans()))
        elif how == "array_meta":
            try:
                meta = json.loads((path / name / "zarr.json").read_text())
            except (OSError, ValueError):
                return
            key = data.draw(st.sampled_from(["data_type", "shape", "codecs", "fill_value", "chunk_grid"]))
            meta[key] = data.draw(st.sampled_from({
                "data_type": ["int8", "float32", "bool", "uint64", "string", "complex128", "foo", 3],
                "shape": [[], [0], [1], [10**12], [3, 2, 1], "x"],
                "codecs": [[], [{"name": "bytes"}], [{"name": "numcodecs.pickle"}], [{"name": "gzip"}], None],
                "fill_value": ["NaN", "Infinity", "x", None, 10**30],
                "chunk_grid": [{"name": "regular", "configuration": {"chunk_shape": [1]}}, {}, None]}[key]))
            (path / name / "zarr.json").write_text(json.dumps(meta))
        else:
            try:   # the store may be damaged already: then this mutation does nothing
                g = zarr.open_group(str(path), mode="r+")
                a = np.asarray(g[name][...])
            except Exception:
                return
            op = data.draw(st.sampled_from(["value", "dtype", "shape", "drop"]))
            if op == "value" and a.size and a.dtype.kind in "biuf":
                a = a.astype(float)
                a.flat[data.draw(st.integers(0, a.size - 1))] = data.draw(st.sampled_from(
                    [np.nan, np.inf, -1.0, 1e30, 999.0, -0.0, 0.5, 255.0]))
            elif op == "dtype" and a.dtype.kind in "biuf":
                with np.errstate(invalid="ignore", over="ignore"):
                    a = a.astype(data.draw(st.sampled_from([np.int8, np.float32, bool, np.uint64, np.int64])))
            elif op == "shape":
                a = a.reshape(-1)[: max(0, a.size - data.draw(st.integers(0, 3)))]
            del g[name]
            if op != "drop":
                g.create_array(name, data=a)
    else:
        shutil.rmtree(path)
        kind = data.draw(st.sampled_from(["zarr", "files", "empty", "v2"]))
        if kind == "zarr":
            g = zarr.open_group(str(path), mode="w")
            g.create_array("eigenvalues", data=np.arange(6.0).reshape(2, 3))
            g.attrs["planetmodes"] = data.draw(st.sampled_from(
                [{"kind": "sweep"}, {"kind": "montecarlo", "format": 1}, {"kind": "campbell", "format": 1}, 3,
                 None]))
        elif kind == "files":
            path.mkdir()
            (path / "zarr.json").write_bytes(data.draw(st.binary(max_size=64)))
        elif kind == "empty":
            path.mkdir()
        else:
            path.mkdir()
            (path / ".zgroup").write_text(json.dumps({"zarr_format": 2}))
            (path / ".zattrs").write_text(json.dumps({"planetmodes": {"kind": "sweep", "format": 1}}))


def _check_outcome(kind: str, res) -> None:
    if isinstance(res, pm.CampbellResult):
        assert np.all(np.isfinite(res.frequencies_hz)) and np.all(np.isfinite(res.growth_rates))
        res.records("modes")
    elif isinstance(res, pm.SweepResult):
        assert np.all(np.isfinite(res.eigenvalues)) and np.all(res.eigenvalues >= 0)
        assert np.all(np.isfinite(res.tracked_frequencies_hz))
    elif isinstance(res, pm.MonteCarloResult):
        res.summary(), res.pair_splitting()
        assert np.all(np.isfinite(res.tracked_frequencies_hz))
    else:   # a stored Monte Carlo result, read lazily
        s = res.summary()
        assert s is not None


@fuzz_settings(30)
@given(st.data())
def test_fuzz_study_stores(stores, data):
    """Damaged, foreign and pickled stores: read (lazily, whole) or resumed, every outcome a
    valid result or a ConfigError naming the store; a pickle is never unpickled."""
    import shutil

    kind = data.draw(st.sampled_from(["montecarlo", "sweep", "partial", "saved", "campbell", "modes"]))
    path = stores["dir"] / "fuzzed.zarr"
    shutil.rmtree(path, ignore_errors=True)
    shutil.copytree(stores[kind], path)
    flag = str(stores["dir"] / "unpickled")
    for _ in range(data.draw(st.integers(1, 3))):
        if path.exists():
            _mutate_store(data, path, flag)
    gear, values = stores["gear"], stores["values"]
    loaders = {"open": pm.MonteCarloResult.open, "load": pm.MonteCarloResult.load, "sweep": pm.SweepResult.load,
               "campbell": pm.CampbellResult.load,
               "resume_sweep": lambda p: pm.sweep(gear, "ring_mesh.stiffness", values, store=p, chunk_size=3),
               "resume_mc": lambda p: stores["study"].run(progress=False, store=p),
               "resume_modes": lambda p: stores["low"].run(progress=False, store=p)}
    loader = loaders[data.draw(st.sampled_from(sorted(loaders)))]
    with bounded():
        try:
            res = loader(path)
            _check_outcome(kind, res)
        except pm.ConfigError as err:
            assert str(err).startswith(str(path)), str(err)
            return
        finally:
            assert not os.path.exists(flag), "a loader unpickled"
