"""The dask backend writing a store: each task writes its own chunk (local path or fsspec
URL), only status counts come back; a worker process killed mid-study costs a retried
task and the finished store equals the local run's."""

import os
import signal
import threading
import time
import warnings

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.studies import store as stores
from result_checks import assert_same_result
from test_store import assert_same_store

distributed = pytest.importorskip("distributed")
zarr = pytest.importorskip("zarr")


def _study(samples=2000, chunk_size=200):
    gear = pm.examples.eritenel_parker_2009(4)
    return pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                pm.Normal("ring_mesh.stiffness@2", rel_std=0.5)],
                         samples, seed=5, chunk_size=chunk_size)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "local.zarr"
    _study().run(store=path, progress=False)
    return path


def _cluster(processes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=processes,
                                        dashboard_address=":0", silence_logs=50)


def test_tasks_write_their_chunks_and_return_only_status(tmp_path):
    study = _study(samples=300, chunk_size=200)
    path = tmp_path / "direct.zarr"
    g = stores.create(path, study, study.gear.modes(method="fast"))
    counts = stores._dask_task(study._spec(), str(path), 1, 1)
    assert counts == np.bincount(g["status"][200:300], minlength=len(pm.studies.batch.STATUS)).tolist()
    assert stores.complete_chunks(g).tolist() == [False, True]


def test_dask_store_in_memory_filesystem_url(reference):
    """An fsspec URL: the in-process cluster's workers share the memory:// filesystem."""
    pytest.importorskip("fsspec")
    cluster = _cluster(processes=False)
    try:
        with distributed.Client(cluster) as c:
            res = _study().run(backend="dask", client=c, store="memory://planetmodes-test/study.zarr",
                               progress=False)
    finally:
        cluster.close()
    assert res.complete
    assert_same_result(res.load(), pm.MonteCarloResult.open(reference).load())


def test_a_killed_worker_costs_only_a_retried_task(reference, tmp_path):
    path = tmp_path / "cluster.zarr"
    cluster = _cluster(processes=True)
    try:
        with distributed.Client(cluster) as c:
            def slow():   # on each worker: a chunk takes at least 0.3 s, so the study lasts
                from planetmodes.studies import store
                write = store.write_chunk

                def slow_write(*a):
                    time.sleep(0.3)
                    write(*a)
                store.write_chunk = slow_write
                return os.getpid()

            pids = list(c.run(slow).values())
            killed = []

            def killer():
                deadline = time.monotonic() + 120
                while time.monotonic() < deadline:
                    try:
                        n = int(stores.complete_chunks(zarr.open_group(str(path), mode="r")).sum())
                    except Exception:
                        n = 0
                    if n >= 2:
                        os.kill(pids[0], signal.SIGKILL)
                        killed.append(n)
                        return
                    time.sleep(0.02)

            t = threading.Thread(target=killer)
            t.start()
            res = _study().run(backend="dask", client=c, store=path, progress=False)
            t.join()
    finally:
        cluster.close()
    assert killed and killed[0] < 10   # killed mid-study
    assert res.complete
    assert_same_store(path, reference)
