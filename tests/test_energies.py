"""Kinetic and strain energy distributions of the modes (`Modes.*_energy_fractions`)
and the mode table."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings

import planetmodes as pm
from gear_strategies import gear_configs
from planetmodes.classify import degenerate_groups
from test_classify import _tol, _tt_pairs, asymmetric_tuned_configs

DOFS = ("phi", "theta", "beta", "x", "y", "z")


def _element_energies(gear, modes):
    """k_e delta_e^2 per mode and element, from `gear.elements()` (E, rows (E, 2, 6))."""
    names, k, bodies, rows = gear.elements()
    q = modes.shapes.T.reshape(len(modes), gear.planets + 3, 6)
    delta = np.zeros((len(modes), len(k)))
    for e in range(len(k)):
        for side in range(2):
            b = bodies[e, side]
            if b >= 0:
                delta[:, e] += q[:, b, :] @ rows[e, side]
    return list(names), k * delta**2


def _k_from_elements(gear):
    _, k, bodies, rows = gear.elements()
    K = np.zeros((gear.n_dof, gear.n_dof))
    for e in range(len(k)):
        a = np.zeros(gear.n_dof)
        for side in range(2):
            b = bodies[e, side]
            if b >= 0:
                a[6 * b:6 * b + 6] += rows[e, side]
        K += k[e] * np.outer(a, a)
    return K


# ---------------------------------------------------------------------------
# kinetic energy
# ---------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(gear_configs(min_planets=1, max_planets=8))
def test_kinetic_energy_fractions(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    modes = gear.modes()
    ke = modes.kinetic_energy_fractions()
    n, p = len(modes), gear.planets
    assert ke.shape == (n, p + 3, 6)
    assert np.all(np.isfinite(ke)) and np.all(ke >= 0)
    np.testing.assert_allclose(ke.sum(axis=(1, 2)), 1.0, atol=1e-12)
    # by hand: m_d q_d^2 over the total (the total is 1 for M-normalized modes)
    m = np.diag(gear.mass_matrix())
    by_hand = (m[:, None] * modes.shapes**2).T
    np.testing.assert_allclose(by_hand.sum(axis=1), 1.0, atol=1e-10)
    np.testing.assert_allclose(ke, by_hand.reshape(n, p + 3, 6), rtol=1e-10, atol=1e-15)
    # axis 1 follows body_names, axis 2 the DOF order of dof_labels
    labels = np.array(gear.dof_labels()).reshape(p + 3, 6)
    for b, body in enumerate(gear.body_names()):
        assert list(labels[b]) == [f"{body}.{d}" for d in DOFS]


# ---------------------------------------------------------------------------
# strain energy
# ---------------------------------------------------------------------------


def test_strain_energy_element_names():
    gear = pm.examples.eritenel_parker_2009(4)
    names, frac = gear.modes().strain_energy_fractions()
    assert names == list(gear.elements()[0])
    assert frac.shape == (gear.n_dof, len(names))
    for required in ("sun_mesh.planet1", "ring_mesh.planet1.tilt", "sun.bearings[0].x",
                     "ring.bearings[1].beta", "carrier.bearings[0].theta", "planet3.bearings[1].z"):
        assert required in names
    expected = set()
    for body in gear.body_names():
        nb = 2  # every body of the example has two bearings
        expected |= {f"{body}.bearings[{k}].{d}" for k in range(nb) for d in ("x", "y", "z", "phi", "theta", "beta")}
    for i in range(1, 5):
        expected |= {f"sun_mesh.planet{i}", f"sun_mesh.planet{i}.tilt",
                     f"ring_mesh.planet{i}", f"ring_mesh.planet{i}.tilt"}
    assert set(names) == expected and len(names) == len(expected)


def test_strain_energy_names_follow_the_bearing_counts():
    cfg = pm.examples.eritenel_parker_2009_config(3)
    cfg["ring"]["bearings"] = cfg["ring"]["bearings"][:1]
    cfg["carrier"]["bearings"] = []
    cfg["planet_overrides"] = [{"planet": 2, "bearings": cfg["planet"]["bearings"][:1]}]
    gear = pm.PlanetaryGear.from_dict(cfg)
    names, _ = gear.modes().strain_energy_fractions()
    assert "ring.bearings[0].x" in names and "ring.bearings[1].x" not in names
    assert not any(n.startswith("carrier.") for n in names)
    assert "planet2.bearings[0].z" in names and "planet2.bearings[1].z" not in names
    assert "planet1.bearings[1].z" in names
    assert len(names) == 6 * (2 + 1 + 0 + 2 + 1 + 2) + 4 * 3


@settings(max_examples=30, deadline=None)
@given(gear_configs(min_planets=1, max_planets=8))
def test_strain_energy_adds_up_to_the_eigenvalue(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    modes = gear.modes()
    lam = modes.eigenvalues
    lam_max = np.abs(lam).max()
    K = gear.stiffness_matrix()
    # the elements are the whole of K
    np.testing.assert_allclose(_k_from_elements(gear), K, rtol=0, atol=1e-12 * np.abs(K).max())
    # q^T K q = lambda for mass-normalized modes (inside a degenerate group, whose
    # eigenvalues agree to rtol, to the group's spread) ...
    spread = np.zeros(lam.size)
    for g in degenerate_groups(lam, modes.rtol):
        spread[g] = lam[g].max() - lam[g].min()
    tol = spread + 1e-11 * lam_max
    quad = np.einsum("ij,ik,kj->j", modes.shapes, K, modes.shapes)
    assert np.all(np.abs(quad - lam) <= tol)
    # ... and the element energies add up to it
    names, energy = _element_energies(gear, modes)
    np.testing.assert_allclose(energy.sum(axis=1), quad, rtol=1e-10, atol=1e-13 * lam_max)
    assert np.all(np.abs(energy.sum(axis=1) - lam) <= tol)
    # the fractions are those energies over their sum
    got_names, frac = modes.strain_energy_fractions()
    assert got_names == names
    assert np.all(np.isfinite(frac)) and np.all((frac >= 0) & (frac <= 1 + 1e-12))
    total = energy.sum(axis=1)
    elastic = total > 1e-11 * lam_max
    np.testing.assert_allclose(frac[elastic].sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(frac[elastic] * total[elastic, None], energy[elastic],
                               rtol=1e-9, atol=1e-12 * lam_max)


def test_central_bearing_energies_by_hand():
    # Eqs. (5), (6), (9): a bearing at axial position z_b deflects by t + w x rho with
    # rho = (0, 0, z_b - e): x + theta (z_b - e), y - phi (z_b - e), z; tilts phi, theta; beta
    cfg = pm.examples.eritenel_parker_2009_config(4)
    e = 0.004
    cfg["sun"]["mass_center"] = e
    cfg["sun"]["bearings"] = [
        {"axial_position": -0.02, "radial": 3e8, "axial": 2e8, "tilt": 4e6, "torsional": 1e5},
        {"axial_position": 0.035, "radial": 5e8, "axial": 1e8, "tilt": 2e6, "torsional": 0.0},
    ]
    gear = pm.PlanetaryGear.from_dict(cfg)
    modes = gear.modes()
    names, frac = modes.strain_energy_fractions()
    phi, theta, beta, x, y, z = modes.shapes[:6]
    lam = modes.eigenvalues
    for k, br in enumerate(cfg["sun"]["bearings"]):
        d = br["axial_position"] - e
        expect = {
            "x": br["radial"] * (x + theta * d) ** 2,
            "y": br["radial"] * (y - phi * d) ** 2,
            "z": br["axial"] * z**2,
            "phi": br["tilt"] * phi**2,
            "theta": br["tilt"] * theta**2,
            "beta": br["torsional"] * beta**2,
        }
        for dof, value in expect.items():
            got = frac[:, names.index(f"sun.bearings[{k}].{dof}")] * lam
            np.testing.assert_allclose(got, value, rtol=1e-8, atol=1e-12 * lam.max())


@settings(max_examples=30, deadline=None)
@given(asymmetric_tuned_configs())
def test_strain_energy_symmetry_of_tuned_gears(cfg):
    # RA modes: every planet's elements carry the same energy; TT pairs: the pair's
    # energy per planet is the same for all planets; P modes: planet i's share is
    # proportional to w_i^2 (Eq. 37, central members still)
    gear = pm.PlanetaryGear.from_dict(cfg)
    p = gear.planets
    for modes in (gear.modes("full"), gear.modes("structured")):
        names, frac = modes.strain_energy_fractions()
        tol = 1e-8 + 10 * _tol(modes)
        kinds = sorted({re.sub(r"planet1(?=\.|$)", "planet{}", n) for n in names
                        if re.search(r"planet1(\.|$)", n)})
        assert "sun_mesh.planet{}" in kinds and "ring_mesh.planet{}.tilt" in kinds
        cols = np.array([[names.index(kind.format(i)) for i in range(1, p + 1)] for kind in kinds])
        per_planet = frac[:, cols]  # (modes, kinds, planets)
        elastic = modes.eigenvalues > 0
        for i in modes.indices("RA")[elastic[modes.indices("RA")]]:
            spread = per_planet[i].max(axis=1) - per_planet[i].min(axis=1)
            assert np.all(spread <= tol[i]), (i, spread.max())
        for i, j in _tt_pairs(modes):
            if not elastic[i]:
                continue
            pair = per_planet[i] + per_planet[j]
            assert np.all(pair.max(axis=1) - pair.min(axis=1) <= 2 * tol[i])
        m = np.sqrt(np.diag(gear.mass_matrix()))
        for i in modes.indices("P")[elastic[modes.indices("P")]]:
            b = (m * modes.shapes[:, i]).reshape(p + 3, 6)[3:]
            w2 = np.linalg.svd(b)[0][:, 0] ** 2
            share = per_planet[i].sum(axis=0)
            np.testing.assert_allclose(share, w2 * share.sum(), atol=tol[i])


@pytest.mark.parametrize("planets", [3, 4])
def test_sun_mesh_energy_equal_for_ra_modes_of_the_example(planets):
    modes = pm.examples.eritenel_parker_2009(planets).modes()
    names, frac = modes.strain_energy_fractions()
    cols = [names.index(f"sun_mesh.planet{i}") for i in range(1, planets + 1)]
    ra = modes.indices("RA")
    sun = frac[np.ix_(ra, cols)]
    assert np.any(sun.max(axis=1) > 0.05)  # some RA modes do load the sun meshes
    np.testing.assert_allclose(sun, sun[:, :1] * np.ones(planets), rtol=1e-7, atol=1e-12)


def _free_gear():
    cfg = pm.examples.eritenel_parker_2009_config(4)
    for body in ("sun", "ring", "carrier"):
        cfg[body]["bearings"] = []
    return pm.PlanetaryGear.from_dict(cfg)


@pytest.mark.parametrize("method", ["full", "structured"])
def test_rigid_body_modes_energies_are_finite(method):
    gear = _free_gear()
    modes = gear.modes(method)
    rigid = modes.eigenvalues == 0.0
    assert rigid.sum() >= 7
    _, frac = modes.strain_energy_fractions()
    assert np.all(np.isfinite(frac)) and np.all(frac >= 0)
    np.testing.assert_allclose(frac[~rigid].sum(axis=1), 1.0, atol=1e-12)
    ke = modes.kinetic_energy_fractions()
    assert np.all(np.isfinite(ke))
    np.testing.assert_allclose(ke.sum(axis=(1, 2)), 1.0, atol=1e-12)
    # the rigid modes really are strain free: q^T K q = 0 to round-off
    _, energy = _element_energies(gear, modes)
    assert energy[rigid].sum(axis=1).max() <= 1e-20 * modes.eigenvalues.max()


@pytest.mark.parametrize("method", ["full", "structured"])
def test_rigid_body_modes_have_all_zero_strain_fractions(method):
    # their strain energy is round-off (~1e-29 max lambda), which must not be
    # normalized to fractions summing to 1
    modes = _free_gear().modes(method)
    rigid = modes.eigenvalues == 0.0
    assert rigid.sum() >= 7
    _, frac = modes.strain_energy_fractions()
    assert np.all(frac[rigid] == 0.0)


# ---------------------------------------------------------------------------
# the mode table (claim 7)
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("planets", [3, 4, 5])
def test_table_and_rows(planets):
    modes = pm.examples.eritenel_parker_2009(planets).modes()
    n = len(modes)
    lines = modes.table().splitlines()
    assert len(lines) == n + 1
    assert lines[0].split() == ["mode", "frequency", "(Hz)", "type", "mult", "purity"]
    short = {"rotational-axial": "R-A", "translational-tilting": "T-T", "planet": "P"}
    for i, line in enumerate(lines[1:]):
        idx, freq, code, mult, pur = line.split()
        assert int(idx) == i + 1
        assert float(freq) == pytest.approx(modes.frequencies_hz[i], abs=0.051)
        assert code == short[modes.types[i]]
        assert int(mult) == modes.multiplicity[i]
        assert float(pur) == pytest.approx(modes.purity[i], abs=1e-6)
    codes = [line.split()[2] for line in lines[1:]]
    assert codes.count("R-A") == 12 and codes.count("T-T") == 24 and codes.count("P") == 6 * (planets - 3)
    assert set(int(line.split()[3]) for line in lines[1:] if line.split()[2] == "T-T") == {2}
    assert len(modes.table(10).splitlines()) == 11
    assert len(modes.table(0).splitlines()) == 1
    assert len(modes.table(10 * n).splitlines()) == n + 1
    rows = modes.rows()
    assert len(rows) == n
    assert set(rows[0]) == {"mode", "frequency_hz", "type", "multiplicity", "purity"}
    for i, r in enumerate(rows):
        assert r["mode"] == i + 1
        assert r["frequency_hz"] == modes.frequencies_hz[i]
        assert r["type"] == modes.types[i]
        assert r["multiplicity"] == modes.multiplicity[i] and isinstance(r["multiplicity"], int)
        assert r["purity"] == modes.purity[i] and isinstance(r["purity"], float)
    assert modes.rows(3) == rows[:3]
    assert modes.rows(-1) == []


def test_table_marks_mixed_modes():
    # a strongly mistuned, unequally spaced gear has modes that fit no type
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["planet_angles_deg"] = [0.0, 70.0, 200.0, 290.0]
    cfg["planet_overrides"] = [{"planet": 2, "mass": 0.4, "sun_mesh": {"stiffness": 12e9}}]
    modes = pm.PlanetaryGear.from_dict(cfg).modes()
    assert "mixed" in modes.types
    lines = modes.table().splitlines()[1:]
    for i in np.flatnonzero(np.array(modes.types) == "mixed"):
        assert lines[i].split()[2] == "mixed"
        assert modes.purity[i] < modes.min_purity
    assert all(modes.multiplicity[i] == len(g) for g in degenerate_groups(modes.eigenvalues) for i in g)


def test_to_pandas_is_the_table_or_a_clear_import_error(monkeypatch):
    modes = pm.examples.eritenel_parker_2009(4).modes()
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match=r"pip install planetmodes\[pandas\]"):
            modes.to_pandas()
        # and with a stand-in pandas, the frame is built from rows()
        import sys
        import types

        captured = {}

        class Frame:
            def __init__(self, rows):
                captured["rows"] = rows

            def set_index(self, key):
                captured["index"] = key
                return self

        monkeypatch.setitem(sys.modules, "pandas", types.SimpleNamespace(DataFrame=Frame))
        assert isinstance(modes.to_pandas(), Frame)
        assert captured["rows"] == modes.rows() and captured["index"] == "mode"
    else:
        df = modes.to_pandas()
        assert list(df.columns) == ["frequency_hz", "type", "multiplicity", "purity"]
        assert len(df) == len(modes)
