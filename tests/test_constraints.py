"""Held DOFs as constraints (`fixed`, `fixed_dofs`): removed from the eigenproblem.

A member held by `fixed = true` is the limit of ever stiffer bearings; a held DOF is
the limit of a stiff spring on it; shapes come back on the full DOF list with zeros at
the held DOFs; n_free modes everywhere (energies, classification, studies, tables).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

import planetmodes as pm
from planetmodes import _core
from planetmodes.config import ConfigError, validate
from planetmodes.schema import DOF_NAMES

TABLE2 = [953, 3120, 3120, 3251, 3743, 5426, 5426, 8177, 8537, 8537]


def example(planets=4, **tables):
    """The Table 1 gear with `tables` merged into its body tables."""
    cfg = pm.examples.eritenel_parker_2009_config(planets=planets)
    for name, extra in tables.items():
        cfg[name].update(extra)
    return cfg


def graded(ring=None, carrier_torsional=250.0):
    """The graded gear of the accuracy issue: light ring, soft carrier shaft; `ring` keys
    merged into the ring table."""
    cfg = example(ring={"polar_inertia": 7.9e-3, "tilt_inertia": 4e-3, **(ring or {})})
    for b in cfg["carrier"]["bearings"]:
        b["torsional"] = carrier_torsional
    return cfg


def stiffened(cfg, body, k, fields=("radial", "axial", "tilt", "torsional")):
    out = copy.deepcopy(cfg)
    for b in out[body]["bearings"]:
        for f in fields:
            b[f] = k
    return out


def accurate(gear):
    return (2 * math.pi * gear.natural_frequencies_hz()) ** 2


# ---- the constraint is the limit of stiff springs ---------------------------------------


def limit_errors(held_cfg, spring_cfg, body, fields, stiffnesses):
    held = accurate(pm.PlanetaryGear.from_dict(held_cfg))
    errors = []
    for k in stiffnesses:
        lam = accurate(pm.PlanetaryGear.from_dict(stiffened(spring_cfg, body, k, fields)))
        # the springs add their own (stiff) modes on top: the lowest n_free are the limit's
        errors.append(float(np.max(np.abs(lam[:held.size] - held) / held)))
    return held, np.array(errors)


def test_fixed_ring_is_the_limit_of_ever_stiffer_bearings():
    ks = 10.0 ** np.arange(9, 20, 2)            # 1e9 .. 1e19 N/m and N m/rad
    held, err = limit_errors(graded({"fixed": True}), graded(), "ring", ("radial", "axial", "tilt", "torsional"), ks)
    gear = pm.PlanetaryGear.from_dict(graded({"fixed": True}))
    assert gear.n_free == gear.n_dof - 6 == held.size
    assert np.all(np.diff(err) < 0), err         # monotone
    # first order in (mesh stiffness / bearing stiffness): 100 times stiffer, 100 times closer
    rates = err[2:-1] / err[3:]
    np.testing.assert_allclose(rates, 100.0, rtol=0.05)
    assert err[-1] < 1e-8                         # 1e19: the accurate path resolves it
    assert round(math.sqrt(held[0]) / (2 * math.pi), 3) == 10.143


def test_held_carrier_rotation_is_the_limit_of_a_stiff_torsional_bearing():
    # the carrier's rotation about the gear axis (beta) is what its torsional bearing holds
    cfg = graded()
    held, err = limit_errors(graded() | {"carrier": {**cfg["carrier"], "fixed_dofs": ["beta"]}},
                             cfg, "carrier", ("torsional",), 10.0 ** np.arange(9, 20, 2))
    assert held.size == 41
    assert np.all(np.diff(err) < 0), err
    assert err[-1] < 1e-8


def test_graded_gear_of_the_issue_by_constraint():
    # ring held exactly + a 250 N m/rad carrier shaft: the first mode ~10.143 Hz as with the
    # stiff-spring version (ring torsional bearings 5e12 N m/rad, tests/test_accuracy.py)
    gear = pm.PlanetaryGear.from_dict(graded({"fixed": True}))
    springs = pm.PlanetaryGear.from_dict(stiffened(graded(), "ring", 5e12, ("torsional",)))
    f, f_springs = gear.natural_frequencies_hz()[0], springs.natural_frequencies_hz()[0]
    assert round(f, 3) == round(f_springs, 3) == 10.143
    assert abs(f - f_springs) < 1e-4 * f
    modes = gear.modes()
    assert modes.frequencies_hz[0] == pytest.approx(f, rel=1e-12)
    assert modes.error_bounds[0] < 1e-11
    # with the ring removed, K formed in floating point resolves the mode too (the 5e12
    # springs were what drowned it): fast and accurate agree to ~eps lambda_max / lambda
    fast = gear.modes("fast").frequencies_hz
    assert fast[0] == pytest.approx(f, rel=1e-6)


# ---- shapes, counts, energies ---------------------------------------------------------------


@pytest.mark.parametrize("method", ["full", "fast"])
def test_shapes_vanish_at_held_dofs_and_are_m_orthonormal(method):
    cfg = example(ring={"fixed": True}, carrier={"fixed_dofs": ["beta", "z"]})
    cfg["planet_overrides"] = [{"planet": 3, "fixed_dofs": ["x", "y"]}]
    gear = pm.PlanetaryGear.from_dict(cfg)
    mask = gear.held_dofs()
    assert mask.sum() == 10 and gear.n_free == gear.n_dof - 10
    assert gear.fixed_members() == ["ring"]
    assert gear.held_labels() == [f"ring.{d}" for d in DOF_NAMES] + ["carrier.beta", "carrier.z",
                                                                      "planet3.x", "planet3.y"]
    modes = gear.modes(method)
    assert len(modes) == gear.n_free and modes.shapes.shape == (gear.n_dof, gear.n_free)
    assert np.all(modes.shapes[mask] == 0.0)
    m, k = np.diag(gear.mass_matrix()), gear.stiffness_matrix()
    np.testing.assert_allclose(modes.shapes.T @ (m[:, None] * modes.shapes), np.eye(gear.n_free), atol=1e-12)
    free = ~mask
    q, lam = modes.shapes, modes.eigenvalues
    residual = (k @ q - (m[:, None] * q) * lam)[free]
    assert np.all(np.linalg.norm(residual, axis=0) <= 1e-12 * np.linalg.norm(k) * np.linalg.norm(q, axis=0))
    # the constrained eigenproblem is the free block of K and M
    ref = np.linalg.eigvalsh((k[np.ix_(free, free)] / np.sqrt(m[free])[:, None]) / np.sqrt(m[free])[None, :])
    np.testing.assert_allclose(lam, ref, rtol=1e-9)
    ke = modes.kinetic_energy_fractions()
    assert ke.shape == (gear.n_free, gear.planets + 3, 6)
    assert np.all(ke.reshape(gear.n_free, -1)[:, mask] == 0.0)
    np.testing.assert_allclose(ke.sum(axis=(1, 2)), 1.0)
    names, se = modes.strain_energy_fractions()
    assert se.shape == (gear.n_free, len(names))
    np.testing.assert_allclose(se.sum(axis=1), 1.0)
    assert len(gear.dof_labels()) == gear.n_dof
    assert len(modes.rows()) == gear.n_free
    assert len(modes.shape_rows()) == gear.n_free * gear.n_dof


def test_free_motions_of_a_constrained_gear():
    # ring and carrier without torsional bearings: two free rotations (a differential);
    # holding the carrier's rotation leaves one, holding the ring's too leaves none
    cfg = example(planets=3)
    for body in ("ring", "carrier"):
        for b in cfg[body]["bearings"]:
            b["torsional"] = 0.0
    assert pm.PlanetaryGear.from_dict(cfg).free_motions().shape == (36, 2)
    cfg["carrier"]["fixed_dofs"] = ["beta"]
    one = pm.PlanetaryGear.from_dict(cfg)
    q = one.free_motions()
    assert q.shape == (36, 1) and q[one.held_dofs()].max() == 0.0
    assert one.natural_frequencies_hz()[0] == 0.0 and one.natural_frequencies_hz()[1] > 100.0
    cfg["ring"]["fixed_dofs"] = ["beta"]
    assert pm.PlanetaryGear.from_dict(cfg).free_motions().shape == (36, 0)


def test_nothing_held_is_the_unconstrained_gear():
    plain = pm.examples.eritenel_parker_2009(planets=4)
    cfg = example(sun={"fixed": False, "fixed_dofs": []})
    same = pm.PlanetaryGear.from_dict(cfg)
    assert same == plain and same._held is None and same.n_free == same.n_dof
    assert not same.held_dofs().any() and same.held_labels() == []
    np.testing.assert_array_equal(same.natural_frequencies_hz(), plain.natural_frequencies_hz())
    np.testing.assert_allclose(same.natural_frequencies_hz()[:10], TABLE2, rtol=1e-3)
    np.testing.assert_allclose(same.modes("structured").frequencies_hz[:10], TABLE2, rtol=1e-3)


# ---- classification --------------------------------------------------------------------------


def test_classification_with_the_sun_held():
    gear = pm.PlanetaryGear.from_dict(example(sun={"fixed": True}))
    modes = gear.modes()
    types = list(modes.types)
    # the sun's beta, z (RA) and phi, theta, x, y (TT) are gone; the cyclic symmetry is kept
    assert (types.count("rotational-axial"), types.count("translational-tilting"),
            types.count("planet")) == (12 - 2, 24 - 4, 6)
    assert modes.purity.min() > 1.0 - 1e-9
    tt = modes.indices("TT")
    assert np.all(modes.multiplicity[tt] == 2)
    # the batch engine's purity (Rust) classifies the same way
    pm_mass = gear.to_dict()["planet"]["mass"]
    b = pm.solve_batch(gear, ["planet.mass"], [[pm_mass]], purity=True)
    assert [pm.classify.TYPES[t] for t in b.types[0]] == types
    np.testing.assert_allclose(b.purity[0], modes.purity, atol=1e-9)


def test_classification_with_a_planet_held():
    # one planet's axial DOF held: the planet patterns restricted to the free planets
    cfg = example()
    cfg["planet_overrides"] = [{"planet": 2, "fixed_dofs": ["z"]}]
    gear = pm.PlanetaryGear.from_dict(cfg)
    modes = gear.modes()
    assert len(modes) == 41 and all(t in pm.classify.TYPES + ("mixed",) for t in modes.types)
    pur = modes.type_purities()
    assert pur.shape == (41, 3) and np.all((pur >= 0) & (pur <= 1))
    b = pm.solve_batch(gear, ["planet.mass"], [[cfg["planet"]["mass"]]], purity=True)
    best = np.array([pm.classify.TYPES.index(t) for t in modes.best_types])
    single = modes.multiplicity == 1
    np.testing.assert_array_equal(b.types[0][single], best[single])
    np.testing.assert_allclose(b.purity[0][single], modes.purity[single], atol=1e-9)


# ---- studies ----------------------------------------------------------------------------------


def held_gear():
    return pm.PlanetaryGear.from_dict(example(ring={"fixed": True}, carrier={"fixed_dofs": ["z"]}))


def test_monte_carlo_over_a_held_gear():
    gear = held_gear()
    study = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True)],
                          24, seed=3)
    res = study.run(threads=1)
    assert res.frequencies_hz.shape == (24, gear.n_free) == res.order.shape
    assert res.nominal_frequencies_hz.shape == (gear.n_free,)
    assert np.all(np.sort(res.order, axis=1) == np.arange(gear.n_free))
    # a zero spread reproduces the nominal gear
    zero = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.0)], 4, seed=0).run(threads=1)
    np.testing.assert_array_equal(zero.tracked_frequencies_hz[0], gear.modes("fast").frequencies_hz)


def test_sweep_and_batch_over_a_held_gear():
    gear = held_gear()
    sw = pm.sweep(gear, "ring_mesh.stiffness", np.linspace(1e9, 5e9, 4))
    assert sw.frequencies_hz.shape == (4, gear.n_free) and sw.types.shape == (4, gear.n_free)
    mass = gear.to_dict()["planet"]["mass"]
    b = pm.solve_batch(gear, ["planet.mass"], [[mass], [1.1 * mass]], shapes=True)
    assert b.eigenvalues.shape == (2, gear.n_free)
    assert b.shapes.shape == (2, gear.n_dof, gear.n_free)
    assert np.all(b.shapes[:, gear.held_dofs(), :] == 0.0)
    np.testing.assert_array_equal(b.eigenvalues[0], gear.modes("fast").eigenvalues)


def test_core_arguments():
    gear = held_gear()
    args = (gear.planets, gear._counts, gear._params)
    with pytest.raises(ValueError, match="held: expected 42 entries"):
        _core.solve(*args, True, [True] * 3)
    with pytest.raises(ValueError, match="no free DOF"):
        _core.solve_factored(*args, False, [True] * 42)
    lam, q = _core.solve(*args, True, gear._held)
    assert lam.shape == (gear.n_free,) and q.shape == (gear.n_dof, gear.n_free)


# ---- config ------------------------------------------------------------------------------------


def test_toml_round_trip():
    cfg = example(ring={"fixed": True}, carrier={"fixed_dofs": ["z", "beta"]})
    cfg["planet"]["fixed_dofs"] = ["z"]
    cfg["planet_overrides"] = [{"planet": 2, "fixed": False}, {"planet": 3, "fixed": True}]
    gear = pm.PlanetaryGear.from_dict(cfg)
    text = gear.to_toml()
    assert "fixed = true" in text and 'fixed_dofs = ["beta", "z"]' in text
    back = pm.PlanetaryGear.from_dict(pm.config.loads_toml(text))
    assert back == gear and back.to_toml() == text
    np.testing.assert_array_equal(back.held_dofs(), gear.held_dofs())
    # planet 2 released (its fixed = false keeps the [planet] table's fixed_dofs), planet 3 held whole
    assert [lb for lb in gear.held_labels() if lb.startswith("planet")] == \
        ["planet1.z", "planet2.z"] + [f"planet3.{d}" for d in DOF_NAMES] + ["planet4.z"]
    commented = pm.config.dumps_toml(gear.to_dict(), comments=True)
    assert pm.config.loads_toml(commented) == gear.to_dict()


@pytest.mark.parametrize("where, value, path, message", [
    ("ring", {"fixed_dofs": ["beta", "q"]}, "ring.fixed_dofs[1]",
     "ring.fixed_dofs[1]: must be one of phi, theta, beta, x, y, z, got 'q'"),
    ("sun", {"fixed": 1}, "sun.fixed", "sun.fixed: must be true or false, got 1"),
    ("carrier", {"fixed_dofs": "beta"}, "carrier.fixed_dofs", "must be a list of DOF names"),
    ("carrier", {"fixed_dofs": ["z", "z"]}, "carrier.fixed_dofs[1]", "duplicate DOF"),
    ("ring", {"fixed": True, "fixed_dofs": ["z"]}, "ring.fixed_dofs",
     "must be empty or absent when ring.fixed = true"),
    ("planet", {"fixed_dofs": [3]}, "planet.fixed_dofs[0]", "must be one of"),
])
def test_config_errors(where, value, path, message):
    cfg = example()
    cfg[where].update(value)
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    assert info.value.path == path and message in str(info.value)


def test_override_errors_and_everything_held():
    cfg = example()
    cfg["planet_overrides"] = [{"planet": 1, "fixed_dofs": ["w"]}]
    with pytest.raises(ConfigError, match=r"planet_overrides\[0\].fixed_dofs\[0\]: must be one of"):
        validate(cfg)
    cfg = example(planets=3)
    for name in ("sun", "ring", "carrier", "planet"):
        cfg[name]["fixed"] = True
    with pytest.raises(ConfigError, match="every DOF of the gear is held"):
        pm.PlanetaryGear.from_dict(cfg)


def test_structured_refuses_held_dofs():
    gear = pm.PlanetaryGear.from_dict(example(sun={"fixed_dofs": ["beta"]}))
    assert not gear.is_tuned() and "sun.beta" in gear.structured_reason()
    with pytest.raises(ConfigError, match=r"method: the structured solver does not reduce a gear "
                                          r"with held DOFs \(sun.beta\)"):
        gear.modes("structured")
    assert gear.modes().method == "full" and len(gear.modes()) == 41


def test_saved_studies_and_pictures_of_a_held_gear(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    gear = held_gear()
    res = pm.MonteCarlo(gear, [pm.Normal("planet.mass", rel_std=0.02)], 6, seed=1).run(threads=1)
    res.save(tmp_path / "mc.npz")
    back = pm.MonteCarloResult.load(tmp_path / "mc.npz")
    np.testing.assert_array_equal(back.frequencies_hz, res.frequencies_hz)
    assert back.gear(0).n_free == gear.n_free
    sw = pm.sweep(gear, "sun_mesh.stiffness", [5e9, 6e9, 7e9])
    sw.save(tmp_path / "sw.npz")
    assert pm.SweepResult.load(tmp_path / "sw.npz").frequencies_hz.shape == (3, gear.n_free)
    modes = gear.modes()
    for fig in (modes.plot_shape(0), modes.plot_spectrum(), pm.plotting.plot_sweep(sw)):
        assert fig is not None


def test_cli_mode_table_and_report_of_a_held_gear(tmp_path, capsys):
    from planetmodes import cli

    path = tmp_path / "held.toml"
    held_gear().to_toml(path)
    assert cli.main(["modes", str(path), "--count", "3"]) == 0
    out = capsys.readouterr().out
    assert "42 DOFs (7 held: 35 modes)" in out and len(out.strip().splitlines()) == 5
    assert cli.main(["modes", str(path), "--method", "structured"]) == 2
    assert "does not reduce a gear with held DOFs (ring.phi" in capsys.readouterr().err
    assert cli.main(["modes", str(path), "--format", "json"]) == 0
    import json

    assert len(json.loads(capsys.readouterr().out)["modes"]) == 35
    assert cli.main(["report", str(path), "-o", str(tmp_path / "r.html"), "--max-modes", "2"]) == 0
    html = (tmp_path / "r.html").read_text()
    assert "7 held (ring.phi" in html and "35 modes" in html
