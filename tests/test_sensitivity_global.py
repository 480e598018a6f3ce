"""Global sensitivity (first-order indices by binning) from Monte Carlo results."""

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.studies.global_sensitivity import first_order_indices


def test_binning_recovers_known_indices():
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (20000, 3))
    # y1 = x0 only; y2 = x0 + x1 with equal variance shares; y3: x2 has no effect
    y = np.column_stack([x[:, 0], x[:, 0] + x[:, 1], x[:, 0] + 0.0 * x[:, 2]])
    s = first_order_indices(x, y)
    assert s.shape == (3, 3)
    assert abs(s[0, 0] - 1) < 0.01 and abs(s[1, 0]) < 0.01 and abs(s[2, 0]) < 0.01
    assert abs(s[0, 1] - 0.5) < 0.02 and abs(s[1, 1] - 0.5) < 0.02
    with pytest.raises(ValueError, match="bins"):
        first_order_indices(x[:10], y[:10], bins=8)


def test_one_driving_parameter_explains_the_rotational_axial_spread():
    """On a tuned gear the rotational-axial modes do not depend on the central radial
    bearings (a structural zero); the tied ring mesh stiffness drives them."""
    gear = pm.examples.eritenel_parker_2009(planets=4)
    study = pm.MonteCarlo(gear, [pm.Normal("ring_mesh.stiffness", rel_std=0.05),
                                 pm.Normal("sun.bearings[*].radial", rel_std=0.2)], samples=1500, seed=3)
    res = study.run(progress=False)
    ind = res.sensitivity_indices()
    assert ind.first_order.shape == (len(res.nominal_types), 2)
    ra = [i for i, t in enumerate(res.nominal_types) if t == "rotational-axial"]
    moving = [i for i in ra if res.tracked_frequencies_hz[:, i].std() > 1e-9 * res.nominal_frequencies_hz[i]]
    assert moving
    s = ind.first_order[moving]
    assert np.all(s[:, 0] > 0.95) and np.all(np.abs(s[:, 1]) < 0.03), s
    assert len(ind.records()) == 2 * len(res.nominal_types)
    fig = ind.plot()
    assert fig.axes[0].images[0].get_array().shape == (2, min(20, len(res.nominal_types)))
    with pytest.raises(ValueError, match="modes"):
        res.sensitivity_indices(modes=[0])


def test_first_order_monte_carlo_predicts_small_mistuning():
    gear = pm.examples.eritenel_parker_2009(planets=4)
    study = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.01, per_planet=True),
                                 pm.Normal("planet.mass", rel_std=0.01, per_planet=True)], samples=300, seed=2)
    ex = study.run(progress=False)
    exact = ex.tracked_frequencies_hz.copy()
    for second in (False, True):
        fo = study.run_first_order(second_order=second)
        assert fo.frequencies_hz.shape == (300, len(ex.nominal_types))
        for g in fo.groups:
            exact[:, g] = np.sort(exact[:, g], axis=1)
        nz = fo.nominal_frequencies_hz > 0
        err = np.abs(fo.frequencies_hz[ex.sample_index][:, nz] - exact[:, nz]) / exact[:, nz]
        assert np.median(err) < (1e-5 if not second else 2e-6)
        assert np.all(fo.error_hz >= 0) and np.isfinite(fo.error_hz).all()
    # the second-order term is the better prediction
    assert np.median(err) < 1e-6
    np.testing.assert_allclose(fo.parameters, ex.parameters[np.argsort(ex.sample_index)], rtol=0, atol=0)
