"""`max_frequency_hz=` of `MonteCarlo` and `solve_batch` (K = the nominal modes up to F, a
degenerate group closed, at least 1; then exactly `modes=K`), and `modes` /
`max_frequency_hz` in a study file's ``[montecarlo]`` table and on the command line."""

import math

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.classify import degenerate_groups
from planetmodes.studies.selection import closed, modes_up_to
from result_checks import assert_same_result


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(4)


@pytest.fixture(scope="module")
def nominal(gear):
    return gear.modes(method="fast")


PERT = [pm.Uniform("sun_mesh.stiffness", rel=0.05, per_planet=True),
        pm.Uniform("ring_mesh.stiffness", rel=0.05, per_planet=True)]


def test_max_frequency_counts_the_nominal_modes_up_to_it(gear, nominal):
    f = nominal.frequencies_hz
    groups = degenerate_groups(nominal.eigenvalues, nominal.rtol)
    for j in range(len(f)):
        k = modes_up_to(gear, float(f[j]))
        # every nominal mode <= F, whole groups, nothing above the group of the last one
        assert k >= j + 1 and np.all(f[:k] <= f[j] * (1 + 1e-9))
        assert not any(min(g) < k <= max(g) for g in groups)
    assert modes_up_to(gear, 0.5 * f[0]) == 1          # at least one mode
    assert modes_up_to(gear, 1e300) == gear.n_free     # every mode
    # F between the two members of a pair (their round-off apart): the pair stays whole
    pair = next(g for g in groups if len(g) == 2)
    assert modes_up_to(gear, float(f[pair[0]])) == pair[1] + 1
    assert closed(nominal.eigenvalues, nominal.rtol, pair[0] + 1) == pair[1] + 1


def test_a_study_with_max_frequency_is_the_study_with_its_modes(gear, nominal):
    fmax = float(nominal.frequencies_hz[8]) * 1.0001   # modes 9 and 10 are a pair: K = 10
    by_f = pm.MonteCarlo(gear, PERT, samples=200, seed=5, chunk_size=128, max_frequency_hz=fmax)
    assert (by_f.modes, by_f.max_frequency_hz) == (10, fmax)
    a = by_f.run(threads=2, progress=False)
    b = pm.MonteCarlo(gear, PERT, samples=200, seed=5, chunk_size=128, modes=10).run(threads=2, progress=False)
    assert (a.modes, a.max_frequency_hz, b.max_frequency_hz) == (10, fmax, None)
    b.max_frequency_hz = fmax
    assert_same_result(a, b)
    assert [r["mode"] for r in a.summary()] == list(range(1, 11))
    assert all(r["nominal_hz"] <= fmax for r in a.summary())


def test_solve_batch_with_max_frequency_records_both(gear, nominal):
    values = np.array([[1.0], [1.05], [0.95]]) * gear.to_dict()["sun"]["mass"]
    fmax = float(nominal.frequencies_hz[3])
    res = pm.solve_batch(gear, "sun.mass", values, purity=True, shapes=True, max_frequency_hz=fmax)
    k = modes_up_to(gear, fmax)
    assert (res.modes, res.max_frequency_hz) == (k, fmax)
    assert res.purity.shape == (3, k) and res.shapes.shape == (3, gear.n_dof, k)
    assert res.eigenvalues.shape == (3, gear.n_free)
    same = pm.solve_batch(gear, "sun.mass", values, purity=True, shapes=True, modes=k)
    assert same.modes == k and same.max_frequency_hz is None
    np.testing.assert_array_equal(res.purity, same.purity)
    assert pm.solve_batch(gear, "sun.mass", values).modes is None


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, -math.inf, True, "5000", [1.0]])
def test_max_frequency_must_be_a_finite_positive_number(gear, bad):
    for make in (lambda: pm.MonteCarlo(gear, PERT, samples=10, max_frequency_hz=bad),
                 lambda: pm.solve_batch(gear, "sun.mass", [[0.3]], max_frequency_hz=bad)):
        with pytest.raises(pm.ConfigError) as err:
            make()
        assert err.value.path == "max_frequency_hz" and "got" in str(err.value)


def test_modes_and_max_frequency_together_are_refused_naming_both(gear):
    for make in (lambda: pm.MonteCarlo(gear, PERT, samples=10, modes=4, max_frequency_hz=5000.0),
                 lambda: pm.solve_batch(gear, "sun.mass", [[0.3]], modes=4, max_frequency_hz=5000.0)):
        with pytest.raises(pm.ConfigError, match=r"^max_frequency_hz: cannot be given with modes \(= 4\)"):
            make()


def test_max_frequency_is_refused_at_speed(gear):
    op = pm.OperatingPoint(fixed="ring", input="sun", speed_rpm=1000.0)
    with pytest.raises(pm.ConfigError, match="^max_frequency_hz: is not available at speed"):
        pm.MonteCarlo(gear, PERT, samples=10, max_frequency_hz=5000.0, operating=op)


def _config(**table):
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["montecarlo"] = {"samples": 40, "seed": 3, "perturbations": [
        {"path": "sun_mesh.stiffness", "distribution": "uniform", "rel": 0.05, "per_planet": True}], **table}
    return cfg


def test_study_files_take_modes_and_max_frequency(gear, nominal):
    assert pm.MonteCarlo.from_config(_config(modes=9)).modes == 9
    study = pm.MonteCarlo.from_config(_config(max_frequency_hz=4000.0))
    assert (study.modes, study.max_frequency_hz) == (modes_up_to(gear, 4000.0), 4000.0)
    # the command line's choice replaces the table's
    over = pm.MonteCarlo.from_config(_config(max_frequency_hz=4000.0), modes=3)
    assert (over.modes, over.max_frequency_hz) == (3, None)
    assert pm.MonteCarlo.from_config(_config(), max_frequency_hz=1e9).modes == gear.n_free
    res = pm.MonteCarlo.from_config(_config(modes=3)).run(progress=False)
    assert res.modes == 3 and res.tracked_modes == 3


@pytest.mark.parametrize("table, field", [
    (dict(modes=0), "montecarlo.modes"), (dict(modes=43), "montecarlo.modes"), (dict(modes=True), "montecarlo.modes"),
    (dict(modes="4"), "montecarlo.modes"), (dict(modes=2.5), "montecarlo.modes"),
    (dict(modes=10**30), "montecarlo.modes"),
    (dict(max_frequency_hz=math.nan), "montecarlo.max_frequency_hz"),
    (dict(max_frequency_hz=0), "montecarlo.max_frequency_hz"),
    (dict(max_frequency_hz="3 kHz"), "montecarlo.max_frequency_hz"),
    (dict(max_frequency_hz=False), "montecarlo.max_frequency_hz"),
    (dict(max_frequency_hz=math.inf), "montecarlo.max_frequency_hz"),
    (dict(modes=4, max_frequency_hz=5000.0), "montecarlo.max_frequency_hz"),
    (dict(modes=4, operating={"fixed": "ring", "input": "sun", "speed_rpm": 1000.0}), "montecarlo.modes"),
])
def test_bad_modes_in_a_study_file_name_the_key(table, field):
    with pytest.raises(pm.ConfigError) as err:
        pm.MonteCarlo.from_config(_config(**table))
    assert err.value.path == field and str(err.value).startswith(field + ":")


@pytest.mark.parametrize("table, field", [
    (dict(modes="4"), "montecarlo.modes"), (dict(modes=4, max_frequency_hz=5000.0), "montecarlo.max_frequency_hz"),
])
def test_bad_modes_in_a_study_file_name_the_key_when_overridden(table, field):
    # the command line's choice replaces the table's keys; a bad table is still refused
    with pytest.raises(pm.ConfigError) as err:
        pm.MonteCarlo.from_config(_config(**table), modes=3)
    assert err.value.path == field


def test_cli_montecarlo_modes_and_max_frequency(tmp_path, capsys):
    from planetmodes.cli import main
    from planetmodes.toml import dumps_toml

    toml = tmp_path / "mc.toml"
    toml.write_text(dumps_toml(_config(max_frequency_hz=4000.0)))
    assert main(["montecarlo", str(toml), "--out", str(tmp_path / "f.zarr"), "--quiet"]) == 0
    out = capsys.readouterr().out
    k = pm.MonteCarloResult.open(tmp_path / "f.zarr").tracked_modes
    assert f"tracked: the {k} lowest of 42 modes" in out and "up to 4000 Hz" in out
    assert main(["montecarlo", str(toml), "--out", str(tmp_path / "m.npz"), "--quiet", "--modes", "3"]) == 0
    res = pm.MonteCarloResult.load(tmp_path / "m.npz")
    assert (res.modes, res.max_frequency_hz, res.tracked_modes) == (3, None, 3)
    capsys.readouterr()
    # the store of F refuses another choice, naming it
    assert main(["montecarlo", str(toml), "--out", str(tmp_path / "f.zarr"), "--quiet", "--modes", "3"]) == 2
    assert "modes is " in capsys.readouterr().err
    argv = ["montecarlo", str(toml), "--out", str(tmp_path / "x.npz"), "--quiet"]
    assert main(argv + ["--modes", "3", "--max-frequency-hz", "100"]) == 2
    assert "max_frequency_hz: cannot be given with modes" in capsys.readouterr().err
    assert main(argv + ["--modes", "99"]) == 2
    assert "modes" in capsys.readouterr().err
    for bad in ("nan", "0", "-5", "x"):
        assert main(argv + ["--max-frequency-hz", bad]) == 2
        assert "--max-frequency-hz" in capsys.readouterr().err
