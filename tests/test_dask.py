"""The dask backend of `MonteCarlo.run`: the same samples and results as the local backend,
bit for bit, whatever the chunking."""

import warnings

import numpy as np
import pytest

import planetmodes as pm
from result_checks import assert_same_result

distributed = pytest.importorskip("distributed")


def _cluster(processes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # port / resource warnings of a local cluster
        return distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=processes,
                                        dashboard_address=":0", silence_logs=40)


@pytest.fixture(scope="module")
def client():
    cluster = _cluster(processes=False)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(4)


def _study(gear, seed=3, chunk_size=300, samples=1300):
    return pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                pm.Normal("ring_mesh.stiffness@2", rel_std=0.5),  # some rejected
                                pm.Uniform("planet.mass", rel=0.02, per_planet=True),
                                pm.Normal("planet_angles_deg", std=0.1, low=-360.0),
                                pm.Lognormal("carrier.bearings[0].tilt", sigma=0.3)],
                         samples, seed=seed, chunk_size=chunk_size)


@pytest.fixture(scope="module")
def local(gear):
    return _study(gear).run()


def test_local_reference_has_rejections(local):
    assert local.rejected.get("invalid parameter", 0) > 0
    assert local.accepted + sum(local.rejected.values()) == 1300


@pytest.mark.parametrize("chunk_size", [300, 7 * 64, 4096])
def test_dask_equals_local_bit_for_bit(gear, client, local, chunk_size):
    res = _study(gear, chunk_size=chunk_size).run(backend="dask", client=client)
    assert_same_result(res, local)


def test_dask_with_threads_equals_local(gear, client, local):
    assert_same_result(_study(gear).run(backend="dask", client=client, threads=1), local)


def test_dask_different_seed_gives_different_samples(gear, client, local):
    res = _study(gear, seed=4).run(backend="dask", client=client)
    assert res.samples == 1300
    n = min(res.accepted, local.accepted)
    assert not np.array_equal(res.sample_index, local.sample_index)
    assert not np.any(res.parameters[:n, 0] == local.parameters[:n, 0])


def test_dask_with_worker_processes_equals_local(gear, local):
    """Workers in other processes rebuild the study from plain data (config + perturbation dicts)."""
    cluster = _cluster(processes=True)
    try:
        with distributed.Client(cluster) as c:
            res = _study(gear, chunk_size=650).run(backend="dask", client=c)
    finally:
        cluster.close()
    assert_same_result(res, local)


def test_dask_backend_needs_a_client(gear):
    with pytest.raises(pm.ConfigError, match="^client:"):
        _study(gear, samples=10).run(backend="dask")
