"""Chunked study stores (`MonteCarlo.run(store=...)`, `MonteCarloResult.open`, `.save("x.zarr")`):
the same samples as an in-memory run, lazy summaries equal to in-memory ones, chunk-size
independence, studies of another identity refused, streaming quantiles exact."""

import time

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.studies import store as stores
from planetmodes.studies import stored, streaming
from result_checks import assert_same_result

zarr = pytest.importorskip("zarr")


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(4)


def _study(gear, seed=3, chunk_size=300, samples=1300, **kw):
    return pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                pm.Normal("ring_mesh.stiffness@2", rel_std=0.5),  # some rejected
                                pm.Uniform("planet.mass", rel=0.02, per_planet=True),
                                pm.Lognormal("carrier.bearings[0].tilt", sigma=0.3)],
                         samples, seed=seed, chunk_size=chunk_size, **kw)


@pytest.fixture(scope="module")
def local(gear):
    return _study(gear).run(progress=False)


@pytest.fixture(scope="module")
def stored_run(gear, tmp_path_factory):
    return _study(gear).run(store=tmp_path_factory.mktemp("s") / "study.zarr", progress=False)


def _arrays(path):
    g = zarr.open_group(str(path), mode="r")
    return {name: g[name][:] for name in list(stores.SAMPLE_ARRAYS) + ["status", "failure_index",
                                                                        "failure_message"]}


def assert_same_store(a, b):
    """Two stores hold the same study: every array bit for bit and the same metadata."""
    x, y = _arrays(a), _arrays(b)
    for k in x:
        assert x[k].dtype == y[k].dtype and np.array_equal(x[k], y[k]), k
    ma = dict(zarr.open_group(str(a), mode="r").attrs)
    mb = dict(zarr.open_group(str(b), mode="r").attrs)
    assert ma == mb


def test_store_run_is_the_in_memory_run(local, stored_run):
    assert stored_run.complete and stored_run.samples_done == 1300
    assert local.rejected.get("invalid parameter", 0) > 0   # rejected rows are in the store too
    assert stored_run.accepted == local.accepted and stored_run.rejected == local.rejected
    assert stored_run.failures == local.failures
    assert_same_result(stored_run.load(), local)


def _close_rows(lazy, mem, approx=("mean_hz", "std_hz", "purity_mean", "mean", "std")):
    """Equal rows; means and standard deviations to round-off of the values' size (a mode
    barely moved by the perturbations has std / mean ~ 1e-11: its std is defined to ~1e-5
    relative only)."""
    assert len(lazy) == len(mem)
    for a, b in zip(lazy, mem):
        assert a.keys() == b.keys()
        scale = 1.0 if "mean" in a else a["nominal_hz"]
        for k in a:
            if k in approx:
                assert a[k] == pytest.approx(b[k], rel=1e-12, abs=1e-12 * scale), k
            else:
                assert a[k] == b[k], k


def test_lazy_summaries_equal_in_memory(local, stored_run, monkeypatch):
    monkeypatch.setattr(stored, "READ_BYTES", 1)   # one storage chunk per batch: 5 batches
    qs = (0.0, 0.05, 0.333, 0.5, 0.95, 1.0)
    _close_rows(stored_run.summary(quantiles=qs), local.summary(quantiles=qs))
    _close_rows(stored_run.pair_splitting(), local.pair_splitting())
    assert stored_run.path_counts() == local.path_counts()
    monkeypatch.setattr(streaming, "COLLECT", 8)   # force radix refinement passes
    _close_rows(stored_run.summary(), local.summary())
    assert stored_run.records("splitting") == stored_run.pair_splitting()


def test_save_writes_the_run_store_format_quickly(local, stored_run, tmp_path):
    t = time.perf_counter()
    path = local.save(tmp_path / "saved.zarr")
    assert time.perf_counter() - t < 2.0
    back = pm.MonteCarloResult.open(path)
    assert_same_result(back.load(), local)
    assert_same_result(pm.MonteCarloResult.load(path), local)
    # the same per-sample rows as the run's store (chunked in SAVE_CHUNK rows)
    x, y = _arrays(path), _arrays(stored_run.path)
    for k in list(stores.SAMPLE_ARRAYS) + ["status"]:
        assert np.array_equal(x[k], y[k]), k


def test_npz_files_still_load_and_resave(local, tmp_path):
    back = pm.MonteCarloResult.load(local.save(tmp_path / "mc.npz"))
    assert_same_result(back, local)
    assert back._status is None if hasattr(back, "_status") else True
    # one rejection reason: the per-sample status is rebuilt
    assert set(back.rejected) == {"invalid parameter"}
    assert_same_result(pm.MonteCarloResult.open(back.save(tmp_path / "re.zarr")).load(), local)


def test_results_do_not_depend_on_the_chunk_size(gear, stored_run, tmp_path):
    for chunk in (128, 1000, 4096):
        res = _study(gear, chunk_size=chunk).run(store=tmp_path / f"c{chunk}.zarr", progress=False)
        assert res.chunk_size == chunk
        assert_same_result(res.load(), stored_run.load())


def test_rerun_of_a_complete_store_solves_nothing(gear, stored_run, monkeypatch):
    def boom(*a, **k):
        raise AssertionError("solved again")
    monkeypatch.setattr(stores, "solve_rows", boom)
    again = _study(gear).run(store=stored_run.path, progress=False)
    assert again.complete and again.accepted == stored_run.accepted


def test_resume_after_lost_chunks_gives_the_same_store(gear, stored_run, tmp_path):
    import shutil
    path = tmp_path / "partial.zarr"
    shutil.copytree(stored_run.path, path)
    g = zarr.open_group(str(path), mode="r+")
    g["status"][300:600] = np.full(300, stores.NOT_SOLVED, dtype=np.uint8)   # chunk 1 not done
    g["eigenvalues"][300:600] = 0.0
    for f in (path / "status" / "c").iterdir():
        if f.name == "4":
            f.unlink()            # the last chunk never written
    part = pm.MonteCarloResult.open(path)
    assert not part.complete and part.samples_done == 1300 - 300 - 100
    assert "partial: 3 of 5 chunks" in repr(part)
    assert len(part.summary()) == 42
    _study(gear).run(store=path, progress=False)
    assert_same_store(path, stored_run.path)


@pytest.mark.parametrize("change, field", [
    (dict(seed=4), "seed"), (dict(samples=1301), "samples"), (dict(chunk_size=299), "chunk_size"),
    (dict(rtol=1e-7), "rtol")])
def test_a_store_of_another_study_is_refused(gear, stored_run, change, field):
    with pytest.raises(pm.ConfigError, match=f"another study: {field} is"):
        _study(gear, **change).run(store=stored_run.path, progress=False)


def test_a_store_of_another_gear_or_version_is_refused(gear, stored_run, monkeypatch):
    other = gear.replace({"sun.mass": gear.to_dict()["sun"]["mass"] * 1.1})
    with pytest.raises(pm.ConfigError, match=r"another study: config\.sun\.mass is"):
        _study(other).run(store=stored_run.path, progress=False)
    monkeypatch.setattr(pm, "__version__", "9.9.9")
    with pytest.raises(pm.ConfigError, match="another study: version is '0.1.0' in the store, '9.9.9'"):
        _study(gear).run(store=stored_run.path, progress=False)


def test_foreign_paths_are_not_stores(gear, tmp_path):
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(pm.ConfigError, match="not a planetmodes study store"):
        pm.MonteCarloResult.open(tmp_path / "x.txt")
    zarr.open_group(str(tmp_path / "foreign.zarr"), mode="w").attrs["other"] = 1
    with pytest.raises(pm.ConfigError, match="not a planetmodes study store"):
        pm.MonteCarloResult.open(tmp_path / "foreign.zarr")
    with pytest.raises(pm.ConfigError, match="not a planetmodes study store"):
        _study(gear, samples=10).run(store=tmp_path / "foreign.zarr", progress=False)


def test_stored_gear_and_plots(local, stored_run):
    i = int(local.sample_index[7])
    assert stored_run.gear(i).to_dict() == local.gear(i).to_dict()
    rejected = int(np.setdiff1d(np.arange(1300), local.sample_index)[0])
    with pytest.raises(pm.ConfigError, match="rejected"):
        stored_run.gear(rejected)
    import matplotlib
    matplotlib.use("Agg")
    for plot in (stored_run.plot_distributions, stored_run.plot_pair_splitting, stored_run.plot_correlation):
        assert plot() is not None


@pytest.mark.parametrize("collect, bits", [(1 << 16, 12), (5, 3), (1, 2)])
def test_streaming_quantiles_are_numpys(collect, bits, monkeypatch):
    monkeypatch.setattr(streaming, "COLLECT", collect)
    monkeypatch.setattr(streaming, "RADIX_BITS", bits)
    rng = np.random.default_rng(1)
    x = np.column_stack([rng.normal(100, 5, 5000), rng.integers(0, 3, 5000).astype(float),
                         np.full(5000, 7.5), -rng.exponential(1, 5000)])
    for data in (x, x[:1], x[:2]):
        k = streaming.keys_of(data)
        wanted = [(c, q) for c in range(4) for q in (0, 0.05, 0.123456, 0.5, 0.95, 1)]
        got = streaming.exact_quantiles(lambda: (data[i:i + 777] for i in range(0, len(data), 777)),
                                        len(data), k.min(axis=0), k.max(axis=0), wanted)
        assert got == [float(np.quantile(data[:, c], q)) for c, q in wanted]


def test_cli_montecarlo_writes_resumes_plots_and_exports_a_store(tmp_path, capsys):
    from planetmodes.cli import main
    from planetmodes.toml import dumps_toml

    cfg = pm.examples.eritenel_parker_2009(3).to_dict()
    cfg["montecarlo"] = {"samples": 300, "seed": 2, "chunk_size": 128, "perturbations": [
        {"path": "sun_mesh.stiffness", "distribution": "normal", "rel_std": 0.05, "per_planet": True}]}
    toml = tmp_path / "mc.toml"
    toml.write_text(dumps_toml(cfg))
    out = tmp_path / "cli.zarr"
    assert main(["montecarlo", str(toml), "--out", str(out), "--quiet"]) == 0
    first = capsys.readouterr().out
    assert "300 of 300 samples accepted" in first
    assert main(["montecarlo", str(toml), "--out", str(out), "--quiet"]) == 0   # complete: nothing to do
    assert capsys.readouterr().out == first
    assert main(["montecarlo", str(toml), "--out", str(out), "--quiet", "--seed", "3"]) == 2
    assert "seed is 2 in the store, 3 in this study" in capsys.readouterr().err
    assert main(["plot-study", str(out), "-o", str(tmp_path / "f.png")]) == 0
    assert (tmp_path / "f.png").stat().st_size > 0
    capsys.readouterr()
    assert main(["export", str(out), "--table", "parameters", "--format", "csv"]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 301


def _corrupt_copy(src, dst, change):
    import shutil
    shutil.copytree(src, dst)
    change(zarr.open_group(str(dst), mode="r+"), dst)
    return dst


def _set_meta(key, value):
    def change(g, _):
        meta = dict(g.attrs)["planetmodes"]
        if value is KeyError:
            del meta[key]
        else:
            meta[key] = value
        g.attrs["planetmodes"] = meta
    return change


def _truncate_chunk(name, chunk):
    def change(g, path):
        f = path / name / "c" / str(chunk) / "0" if name not in ("status", "solver_path", "error_bound") \
            else path / name / "c" / str(chunk)
        f.write_bytes(f.read_bytes()[:20])
    return change


def _write(name, rows, value):
    def change(g, _):
        a = g[name][rows]
        a[...] = value
        g[name][rows] = a
    return change


@pytest.mark.parametrize("change, message", [
    (_set_meta("seed", -1), "seed: must be an integer"),
    (_set_meta("config", {"planets": "four"}), "config"),
    (_set_meta("chunk_size", 0), "chunk_size: must be an integer >= 1"),
    (_set_meta("samples", 5), "must have shape"),
    (_set_meta("target_labels", ["x"]), "target_labels: do not match"),
    (_set_meta("nominal_types", KeyError), "nominal_types: missing"),
    (_set_meta("format", 99), "store format 99"),
    (_truncate_chunk("eigenvalues", 2), "eigenvalues: the rows .* do not decode"),
    (_write("eigenvalues", slice(0, 3), np.nan), "eigenvalues of sample 0: must be finite"),
    (_write("order", slice(5, 6), 0), "order of sample 5: must be a permutation"),
    (_write("purity", slice(7, 8), 1.5), r"purity of sample 7: must be in \[0, 1\]"),
    (_write("status", slice(9, 10), 7), "status: holds the code 7"),
])
def test_corrupted_stores_are_a_config_error(stored_run, tmp_path, change, message):
    path = _corrupt_copy(stored_run.path, tmp_path / "bad.zarr", change)
    with pytest.raises(pm.ConfigError, match=message):
        pm.MonteCarloResult.open(path).summary()


def test_a_truncated_status_chunk_is_an_incomplete_chunk_and_is_redone(gear, stored_run, tmp_path):
    path = _corrupt_copy(stored_run.path, tmp_path / "torn.zarr", _truncate_chunk("status", 1))
    part = pm.MonteCarloResult.open(path)
    assert part.done.tolist() == [True, False, True, True, True]
    _study(gear).run(store=path, progress=False)
    assert_same_store(path, stored_run.path)


def test_a_store_whose_creation_was_cut_short_is_created_again(gear, stored_run, tmp_path):
    path = tmp_path / "cut.zarr"
    g = zarr.open_group(str(path), mode="w")
    g.create_array("target_values", shape=(3, 2), dtype="f8")   # killed before the attributes
    _study(gear).run(store=path, progress=False)
    assert_same_store(path, stored_run.path)


def test_stored_results_point_to_load_for_in_memory_arrays(stored_run):
    with pytest.raises(AttributeError, match=r"use \.load\(\)"):
        stored_run.frequencies_hz
    assert stores.is_store("x.zarr") and stores.is_store("s3://b/x.zarr") and not stores.is_store("x.npz")


def test_a_loaded_store_saves_back_with_its_status(stored_run, tmp_path):
    res = stored_run.load()
    assert np.array_equal(res._status, _arrays(stored_run.path)["status"])
    x, y = _arrays(res.save(tmp_path / "back.zarr")), _arrays(stored_run.path)
    for k in list(stores.SAMPLE_ARRAYS) + ["status"]:
        assert np.array_equal(x[k], y[k]), k


def test_sweeps_save_to_and_load_from_a_zarr_store(gear, tmp_path, stored_run):
    sw = pm.sweep(gear, "ring_mesh.stiffness", np.linspace(1e10, 3e10, 7))
    back = pm.SweepResult.load(sw.save(tmp_path / "sweep.zarr"))
    assert_same_result(back, sw)
    from planetmodes.cli import main
    assert main(["plot-study", str(tmp_path / "sweep.zarr"), "-o", str(tmp_path / "ok.png")]) == 0
    with pytest.raises(pm.ConfigError, match="not a sweep result store"):
        pm.SweepResult.load(stored_run.path)
    g = zarr.open_group(str(tmp_path / "sweep.zarr"), mode="r+")
    g["order"][0, 0] = g["order"][0, 1]
    with pytest.raises(pm.ConfigError, match=r"order\[0\]: must be a permutation"):
        pm.SweepResult.load(tmp_path / "sweep.zarr")
    assert main(["plot-study", str(tmp_path / "sweep.zarr"), "-o", str(tmp_path / "s.png")]) == 2
