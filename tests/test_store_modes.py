"""Stores of studies with `modes=` / `max_frequency_hz=`: types, purity, order and mac K'
wide, the eigenvalues n wide; equal to the in-memory run (lazy summaries too), independent
of the chunk size, resumed after a kill, written by dask tasks, refused for another choice
of modes (naming it); `.save` / `.open` / `.npz` round trips."""

import shutil
import signal
import textwrap

import numpy as np
import pytest

import planetmodes as pm
from child_process import SLOW_STUDY_RUN, start_and_stop
from planetmodes.studies import store as stores
from planetmodes.studies import stored
from result_checks import assert_same_result
from test_store import _close_rows, assert_same_store

zarr = pytest.importorskip("zarr")

MODES = 9   # mode 9 starts a degenerate pair of the nominal gear: K' = 10
STUDY = textwrap.dedent("""
    import planetmodes as pm

    def study(chunk_size=200, **kw):
        gear = pm.examples.eritenel_parker_2009(4)
        kw = kw or {"modes": 9}
        return pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                    pm.Normal("ring_mesh.stiffness@2", rel_std=0.5)],   # some rejected
                             samples=1100, seed=11, chunk_size=chunk_size, **kw)
""")


def _study(**kw):
    ns = {}
    exec(STUDY, ns)
    return ns["study"](**kw)


@pytest.fixture(scope="module")
def local():
    return _study().run(progress=False)


@pytest.fixture(scope="module")
def stored_run(tmp_path_factory):
    return _study().run(store=tmp_path_factory.mktemp("m") / "modes.zarr", progress=False)


def test_the_store_holds_the_tracked_modes_and_every_eigenvalue(local, stored_run):
    g = zarr.open_group(stored_run.path, mode="r")
    n = local.eigenvalues.shape[1]
    assert local.modes == MODES and local.tracked_modes == 10 < n
    assert g["eigenvalues"].shape == (1100, n)
    for name in stores.TRACKED:
        assert g[name].shape == (1100, 10), name
    meta = dict(g.attrs)["planetmodes"]
    assert meta["modes"] == MODES and meta["max_frequency_hz"] is None
    assert (stored_run.modes, stored_run.tracked_modes) == (MODES, 10)
    assert local.rejected.get("invalid parameter", 0) > 0


def test_a_store_with_modes_is_the_in_memory_run(local, stored_run):
    assert stored_run.complete and stored_run.accepted == local.accepted
    assert stored_run.rejected == local.rejected and stored_run.failures == local.failures
    assert_same_result(stored_run.load(), local)


def test_lazy_summaries_with_modes_equal_in_memory(local, stored_run, monkeypatch):
    monkeypatch.setattr(stored, "READ_BYTES", 1)   # one storage chunk per batch
    qs = (0.0, 0.05, 0.5, 0.95, 1.0)
    rows = stored_run.summary(quantiles=qs)
    assert [r["mode"] for r in rows] == list(range(1, 11))
    _close_rows(rows, local.summary(quantiles=qs))
    split = stored_run.pair_splitting()
    assert split and all(max(r["modes"]) <= 10 for r in split)
    _close_rows(split, local.pair_splitting())
    assert stored_run.path_counts() == local.path_counts()


def test_the_same_study_of_every_mode_agrees_on_the_tracked_ones(local, tmp_path):
    full = _study(modes=None, max_frequency_hz=None).run(store=tmp_path / "all.zarr", progress=False).load()
    k = local.tracked_modes
    np.testing.assert_array_equal(local.sample_index, full.sample_index)
    np.testing.assert_array_equal(local.order, full.order[:, :k])
    np.testing.assert_array_equal(local.types, full.types[:, :k])
    assert np.all(np.abs(local.eigenvalues - full.eigenvalues) <= 1e-12 * full.eigenvalues[:, -1:])


@pytest.mark.parametrize("chunk", [128, 1100, 4096])
def test_a_store_with_modes_does_not_depend_on_the_chunk_size(stored_run, tmp_path, chunk):
    res = _study(chunk_size=chunk).run(store=tmp_path / f"c{chunk}.zarr", progress=False)
    assert res.chunk_size == chunk and res.tracked_modes == 10
    assert_same_result(res.load(), stored_run.load())


def test_save_open_and_npz_keep_the_modes(local, stored_run, tmp_path):
    saved = local.save(tmp_path / "saved.zarr")
    assert_same_result(pm.MonteCarloResult.open(saved).load(), local)
    assert_same_result(pm.MonteCarloResult.load(saved), local)
    g, h = zarr.open_group(str(saved), mode="r"), zarr.open_group(stored_run.path, mode="r")
    for name in list(stores.SAMPLE_ARRAYS) + ["status"]:
        assert np.array_equal(g[name][:], h[name][:]), name
    back = pm.MonteCarloResult.load(local.save(tmp_path / "mc.npz"))
    assert_same_result(back, local)
    assert (back.modes, back.tracked_modes) == (MODES, 10)
    assert_same_result(pm.MonteCarloResult.open(stored_run.load().save(tmp_path / "re.zarr")).load(), local)


def test_plots_and_gear_of_a_store_with_modes(local, stored_run):
    import matplotlib
    matplotlib.use("Agg")
    for plot in (stored_run.plot_distributions, stored_run.plot_pair_splitting, stored_run.plot_correlation):
        assert plot() is not None
    i = int(local.sample_index[3])
    assert stored_run.gear(i).to_dict() == local.gear(i).to_dict()


def test_resume_after_lost_chunks_with_modes(stored_run, tmp_path):
    path = tmp_path / "partial.zarr"
    shutil.copytree(stored_run.path, path)
    g = zarr.open_group(str(path), mode="r+")
    g["status"][200:400] = np.full(200, stores.NOT_SOLVED, dtype=np.uint8)
    g["order"][200:400] = 0
    part = pm.MonteCarloResult.open(path)
    assert not part.complete and len(part.summary()) == 10
    _study().run(store=path, progress=False)
    assert_same_store(path, stored_run.path)


CHILD = STUDY + SLOW_STUDY_RUN


def test_a_killed_run_with_modes_resumes_to_the_same_store(stored_run, tmp_path):
    path = tmp_path / "killed.zarr"

    def complete(path) -> int:
        try:
            return int(stores.complete_chunks(zarr.open_group(str(path), mode="r")).sum())
        except Exception:
            return 0
    code, out, _ = start_and_stop(CHILD, path, complete, 2, signal.SIGKILL, tmp_path)
    assert code == -signal.SIGKILL and "finished" not in out
    part = pm.MonteCarloResult.open(path)
    assert not part.complete and part.tracked_modes == 10
    assert _study().run(store=path, progress=False).complete
    assert_same_store(path, stored_run.path)


def test_dask_tasks_write_a_store_with_modes(stored_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                           dashboard_address=":0", silence_logs=50)
    try:
        with distributed.Client(cluster) as c:
            res = _study().run(backend="dask", client=c, store=tmp_path / "dask.zarr", progress=False)
    finally:
        cluster.close()
    assert res.complete
    assert_same_store(tmp_path / "dask.zarr", stored_run.path)


@pytest.mark.parametrize("change, message", [
    (dict(modes=12), "modes is 9 in the store, 12 in this study"),
    (dict(modes=None, max_frequency_hz=None), "modes is 9 in the store, None in this study"),
    (dict(max_frequency_hz=8540.0), "modes is 9 in the store, 10 in this study"),
])
def test_a_store_of_another_choice_of_modes_is_refused(stored_run, change, message):
    with pytest.raises(pm.ConfigError, match=f"another study: {message}"):
        _study(**change).run(store=stored_run.path, progress=False)


def test_a_store_written_before_modes_holds_every_mode(tmp_path):
    study = _study(modes=None, max_frequency_hz=None, chunk_size=550)
    path = tmp_path / "old.zarr"
    study.run(store=path, progress=False)
    g = zarr.open_group(str(path), mode="r+")
    meta = dict(g.attrs)["planetmodes"]
    del meta["modes"], meta["max_frequency_hz"]
    g.attrs["planetmodes"] = meta
    old = pm.MonteCarloResult.open(path)
    assert old.modes is None and old.tracked_modes == old.nominal_frequencies_hz.size
    assert study.run(store=path, progress=False).complete   # the same study: resumed, nothing to do
    with pytest.raises(pm.ConfigError, match="modes is None in the store, 9 in this study"):
        _study(chunk_size=550).run(store=path, progress=False)


def _edit(path, change):
    g = zarr.open_group(str(path), mode="r+")
    change(g)


@pytest.mark.parametrize("change, message", [
    (lambda g: g.attrs.update(planetmodes={**dict(g.attrs)["planetmodes"], "modes": 11}),
     r"order: must have 11 to 42 columns"),
    (lambda g: g.attrs.update(planetmodes={**dict(g.attrs)["planetmodes"], "modes": None}),
     r"order: must have 42 columns"),
    (lambda g: g.attrs.update(planetmodes={**dict(g.attrs)["planetmodes"], "modes": 0}), "modes: must be an integer"),
    (lambda g: g.attrs.update(planetmodes={**dict(g.attrs)["planetmodes"], "max_frequency_hz": float("nan")}),
     "max_frequency_hz: must be null or a finite number"),
    (lambda g: g.create_array("purity", shape=(1100, 11), chunks=(200, 11), dtype="f8", overwrite=True),
     r"purity: must have shape \(1100, 10\)"),
])
def test_a_store_with_inconsistent_modes_is_a_config_error(stored_run, tmp_path, change, message):
    path = tmp_path / "bad.zarr"
    shutil.copytree(stored_run.path, path)
    _edit(path, change)
    with pytest.raises(pm.ConfigError, match=message):
        pm.MonteCarloResult.open(path).summary()
