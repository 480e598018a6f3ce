"""`modes=` of `pm.solve_batch` and `pm.MonteCarlo`: the shapes, purity and tracking of the
K lowest modes only (eigenvectors by inverse iteration), equal to the full run's first K
entries to round-off; validation names the field."""

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.classify import degenerate_groups
from planetmodes.studies.paths import nominal_value, resolve_path


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(4)


def _values(gear, samples=40, seed=3):
    rng = np.random.default_rng(seed)
    paths = [f"sun_mesh.stiffness@{i + 1}" for i in range(gear.planets)] + \
            [f"ring_mesh.stiffness@{i + 1}" for i in range(gear.planets)]
    k0 = [nominal_value(gear, t) for p in paths for t in resolve_path(gear, p)]
    return paths, np.asarray(k0) * rng.uniform(0.95, 1.05, size=(samples, len(paths)))


def test_solve_batch_modes_equal_the_full_run(gear):
    paths, values = _values(gear)
    full = pm.solve_batch(gear, paths, values, shapes=True, purity=True)
    low = pm.solve_batch(gear, paths, values, shapes=True, purity=True, modes=10)
    n = gear.n_free
    assert low.eigenvalues.shape == (len(values), n)
    assert low.shapes.shape == (len(values), gear.n_dof, 10)
    assert low.types.shape == low.purity.shape == (len(values), 10)
    top = full.eigenvalues[:, -1:]
    assert np.all(np.abs(low.eigenvalues - full.eigenvalues) <= 1e-12 * top)
    np.testing.assert_array_equal(low.types, full.types[:, :10])
    np.testing.assert_allclose(low.purity, full.purity[:, :10], rtol=0, atol=1e-8)
    # mistuned: every mode simple, the same vectors (sign rule)
    np.testing.assert_allclose(low.shapes, full.shapes[:, :, :10], rtol=0,
                               atol=1e-6 * np.abs(full.shapes).max())


@pytest.mark.parametrize("bad", [0, 43, -1, 2.0, True, "3"])
def test_modes_must_be_a_mode_count(gear, bad):
    paths, values = _values(gear, 2)
    with pytest.raises(pm.ConfigError, match="modes"):
        pm.solve_batch(gear, paths, values, purity=True, modes=bad)
    pert = [pm.Uniform("sun_mesh.stiffness", rel=0.05, per_planet=True)]
    with pytest.raises(pm.ConfigError, match="modes"):
        pm.MonteCarlo(gear, pert, samples=10, modes=bad)


def test_montecarlo_modes_equal_the_full_run(gear, tmp_path):
    pert = [pm.Uniform("sun_mesh.stiffness", rel=0.05, per_planet=True),
            pm.Uniform("ring_mesh.stiffness", rel=0.05, per_planet=True)]
    full = pm.MonteCarlo(gear, pert, samples=300, seed=5, chunk_size=128).run(threads=2, progress=False)
    low = pm.MonteCarlo(gear, pert, samples=300, seed=5, chunk_size=128, modes=9).run(threads=2, progress=False)
    k = low.order.shape[1]
    # 9 lowest: mode 9 (index 8) starts a degenerate pair of the nominal gear, closed to 10
    groups = degenerate_groups((2 * np.pi * full.nominal_frequencies_hz) ** 2)
    assert k >= 9 and not any(min(g) < k <= max(g) for g in groups)
    np.testing.assert_array_equal(low.sample_index, full.sample_index)
    # the eigenvalues-only iteration against QL/QR with vectors: the same to eps lambda_max
    assert np.all(np.abs(low.eigenvalues - full.eigenvalues) <= 1e-12 * full.eigenvalues[:, -1:])
    np.testing.assert_array_equal(low.order, full.order[:, :k])
    np.testing.assert_array_equal(low.types, full.types[:, :k])
    np.testing.assert_allclose(low.purity, full.purity[:, :k], atol=1e-8)
    np.testing.assert_allclose(low.mac, full.mac[:, :k], atol=1e-6)
    rows_low, rows_full = low.summary(), full.summary()
    assert len(rows_low) == k
    for a, b in zip(rows_low, rows_full):
        assert a["mode"] == b["mode"] and a["mean_hz"] == pytest.approx(b["mean_hz"], rel=1e-9)
        assert a["purity_mean"] == pytest.approx(b["purity_mean"], abs=1e-8)
    assert [r["modes"] for r in low.pair_splitting()] == [r["modes"] for r in full.pair_splitting() if max(r["modes"]) <= k]
    # a store holds the same K' columns (tests/test_store_modes.py)
    st = pm.MonteCarlo(gear, pert, samples=10, modes=9).run(store=str(tmp_path / "s.zarr"), progress=False)
    assert st.tracked_modes == k and st.load().order.shape == (st.accepted, k)
