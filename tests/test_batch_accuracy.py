"""Batches choose their solver per sample: the fast path where its error bound meets the
study's rtol, the accurate factored path elsewhere, and record which ran."""

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.schema import BATCH_RTOL
from planetmodes.studies.batch import PATHS, fast_bound

FAST, ACCURATE = 0, 1
CARRIER_SHAFT = "carrier.bearings[*].torsional"


def ring_held_config(shaft=None):
    """The ring held by 5e12 N m/rad bearings; the carrier's shaft stiffness is swept (by
    default the example gear's own)."""
    stock = pm.examples.eritenel_parker_2009_config()["carrier"]["bearings"][0]["torsional"]
    return pm.examples.held_ring_config(shaft_torsional=stock if shaft is None else shaft)


@pytest.fixture(scope="module")
def held():
    return pm.PlanetaryGear.from_dict(ring_held_config())


def _gear_with_shaft(k):
    cfg = ring_held_config()
    for b in cfg["carrier"]["bearings"]:
        b["torsional"] = k
    return pm.PlanetaryGear.from_dict(cfg)


def test_paths_are_named_once():
    assert PATHS == {FAST: "fast", ACCURATE: "accurate"}
    assert BATCH_RTOL == 1e-6


def test_soft_shaft_samples_are_solved_accurately_and_stiff_ones_fast(held):
    shafts = np.array([250.0, 1e5, 1e8])
    res = pm.solve_batch(held, CARRIER_SHAFT, shafts)
    assert np.all(res.ok)
    # the 250 N m/rad shaft gives a 10.14 Hz mode the fast path cannot resolve (bound ~1e-2)
    assert res.solver_path.tolist() == [ACCURATE, FAST, FAST]
    assert res.path_counts() == {"fast": 2, "accurate": 1}
    assert np.all(res.error_bound <= BATCH_RTOL) and np.all(res.error_bound > 0)
    for row, k in enumerate(shafts):
        exact = _gear_with_shaft(k).modes().frequencies_hz   # the accurate single solve
        # each sample within its recorded bound of the accurate answer (lambda: f doubles it)
        rel = np.abs(res.frequencies_hz[row] - exact) / exact
        assert np.all(rel <= res.error_bound[row] + 1e-12), (k, rel.max(), res.error_bound[row])
    assert abs(res.frequencies_hz[0, 0] - 10.143) < 5e-4


def test_a_tighter_rtol_moves_samples_to_the_accurate_path(held):
    res = pm.solve_batch(held, CARRIER_SHAFT, [1e5, 1e8], rtol=1e-14)
    assert res.solver_path.tolist() == [ACCURATE, ACCURATE]
    assert np.all(res.error_bound <= 1e-10)
    # a 1e4 N m/rad shaft: a 64 Hz mode the fast path resolves to ~1e-5 only
    assert pm.solve_batch(held, CARRIER_SHAFT, [1e4]).solver_path.tolist() == [ACCURATE]
    loose = pm.solve_batch(held, CARRIER_SHAFT, [1e4], rtol=1e-3)
    # a loose bound lets the fast path stand: its bound is recorded
    assert loose.solver_path.tolist() == [FAST] and loose.error_bound[0] > 1e-6
    np.testing.assert_allclose(loose.error_bound, fast_bound(loose.eigenvalues))


@pytest.mark.parametrize("bad", [0.0, -1e-6, 1.0, float("nan"), "1e-6", True])
def test_rtol_must_be_a_relative_bound(held, bad):
    with pytest.raises(pm.ConfigError, match="rtol"):
        pm.solve_batch(held, CARRIER_SHAFT, [250.0], rtol=bad)
    with pytest.raises(pm.ConfigError, match="rtol"):
        pm.MonteCarlo(held, [pm.Normal("sun_mesh.stiffness", rel_std=0.01)], 4, rtol=bad)


def test_zero_count_comes_from_structure_not_from_a_threshold():
    # no carrier torsional support at all: exactly one free rotation, an exact zero, in
    # every sample; the accurate path gives the same count
    res = pm.solve_batch(_gear_with_shaft(0.0), "sun_mesh.stiffness", [5e8, 6.19e8], rtol=1e-14)
    assert res.solver_path.tolist() == [ACCURATE, ACCURATE]
    assert np.all((res.eigenvalues == 0).sum(axis=1) == 1)
    fast = pm.solve_batch(_gear_with_shaft(0.0), "sun_mesh.stiffness", [5e8, 6.19e8])
    assert fast.solver_path.tolist() == [FAST, FAST]
    assert np.all((fast.eigenvalues == 0).sum(axis=1) == 1)
    assert np.all(fast.eigenvalues[:, 1:] > 0)


def test_monte_carlo_records_the_path_of_every_sample_and_keeps_it_in_its_file(held, tmp_path):
    # shafts spread over decades around 1e4 N m/rad (a lognormal of sigma 2)
    spread = [pm.Lognormal(CARRIER_SHAFT, sigma=2.0, per_planet=False)]
    study = pm.MonteCarlo(_gear_with_shaft(1e4), spread, 40, seed=3)
    res = study.run()
    assert res.accepted == 40 and res.rtol == BATCH_RTOL
    assert res.solver_path.shape == res.error_bound.shape == (40,)
    counts = res.path_counts()
    assert counts.get("accurate", 0) > 0 and counts.get("fast", 0) > 0, counts
    assert np.all(res.error_bound <= BATCH_RTOL)
    # the soft shafts are the accurate ones: the fast bound grows as the shaft softens
    shaft = res.parameters[:, 0]
    assert shaft[res.solver_path == ACCURATE].max() < shaft[res.solver_path == FAST].min()
    back = pm.MonteCarloResult.load(res.save(tmp_path / "mc.npz"))
    assert np.array_equal(back.solver_path, res.solver_path)
    assert np.array_equal(back.error_bound, res.error_bound) and back.rtol == res.rtol
    strict = pm.MonteCarlo(_gear_with_shaft(1e4), spread, 8, seed=3, rtol=1e-13).run()
    assert strict.path_counts() == {"accurate": 8} and strict.rtol == 1e-13


def test_monte_carlo_rtol_in_the_config():
    cfg = ring_held_config()
    cfg["montecarlo"] = {"samples": 4, "seed": 1, "rtol": 1e-13,
                         "perturbations": [{"path": "sun_mesh.stiffness", "distribution": "normal",
                                            "rel_std": 0.01}]}
    assert pm.MonteCarlo.from_config(cfg).rtol == 1e-13
    cfg["montecarlo"]["rtol"] = 2.0
    with pytest.raises(pm.ConfigError, match="montecarlo.rtol"):
        pm.MonteCarlo.from_config(cfg)


def test_sweep_records_the_path_of_every_point(held, tmp_path):
    res = pm.sweep(held, CARRIER_SHAFT, np.geomspace(10.0, 1e8, 8))
    assert res.solver_path.shape == (8,)
    assert res.solver_path[0] == ACCURATE and res.solver_path[-1] == FAST
    assert np.all(res.error_bound <= BATCH_RTOL)
    first = res.frequencies_hz[:, 0]
    exact = np.array([_gear_with_shaft(k).modes().frequencies_hz[0] for k in res.values[:, 0]])
    np.testing.assert_allclose(first, exact, rtol=2e-6)
    back = pm.SweepResult.load(res.save(tmp_path / "sweep.npz"))
    assert np.array_equal(back.solver_path, res.solver_path) and back.rtol == res.rtol


def test_cli_takes_the_rtol(tmp_path, capsys):
    from planetmodes.cli import main

    cfg = tmp_path / "gear.toml"
    cfg.write_text(pm.PlanetaryGear.from_dict(ring_held_config()).to_toml())
    out = tmp_path / "s.npz"
    assert main(["sweep", str(cfg), "--path", CARRIER_SHAFT, "--values", "100", "1e6", "3",
                 "--rtol", "1e-13", "--out", str(out)]) == 0
    res = pm.SweepResult.load(out)
    assert res.rtol == 1e-13 and res.solver_path.tolist() == [ACCURATE] * 3
