"""Physics of K: symmetry, positive semi-definiteness, rigid-body motions."""

import numpy as np
from hypothesis import given, settings
from gear_strategies import gear_configs

import planetmodes as pm


def _rigid_motion(gear, t0, w):
    """q of a rigid motion of the whole set: translation t0 plus small rotation w about the origin."""
    rg = gear.resolved
    q = []
    r_s = rg.bodies[0]["base_radius"]
    for b, body in enumerate(rg.bodies):
        if b < 3:
            basis, centre = np.eye(3), np.array([0.0, 0.0, body["mass_center"]])
        else:
            a = rg.alpha[b - 3]
            basis = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
            d = r_s + body["base_radius"]
            centre = basis @ np.array([d * np.tan(rg.phi_sp), -d, 0.0]) + [0, 0, body["mass_center"]]
        t = t0 + np.cross(w, centre)
        q += list(basis.T @ w) + list(basis.T @ t)
    return np.array(q)


def _without_bearings(cfg):
    for body in ("sun", "ring", "carrier", "planet"):
        cfg[body]["bearings"] = []
    for ov in cfg.get("planet_overrides", []):
        ov.pop("bearings", None)
    return cfg


@settings(max_examples=40, deadline=None)
@given(gear_configs())
def test_k_symmetric_psd(cfg):
    K = pm.PlanetaryGear.from_dict(cfg).stiffness_matrix()
    assert np.array_equal(K, K.T)
    w = np.linalg.eigvalsh(K)
    assert w.min() >= -1e-12 * w.max()


@settings(max_examples=40, deadline=None)
@given(gear_configs())
def test_rigid_translation_has_no_strain_energy(cfg):
    gear = pm.PlanetaryGear.from_dict(_without_bearings(cfg))
    K = gear.stiffness_matrix()
    for t0 in np.eye(3):
        q = _rigid_motion(gear, t0, np.zeros(3))
        assert abs(q @ K @ q) <= 1e-12 * np.abs(K).max() * (q @ q)


@settings(max_examples=40, deadline=None)
@given(gear_configs(tuned=True))
def test_rigid_rotation_has_no_strain_energy(cfg):
    # tuned=True keeps the radii consistent: (r_s + r_p)/cos Phi_sp = (r_r - r_p)/cos Phi_rp
    gear = pm.PlanetaryGear.from_dict(_without_bearings(cfg))
    K = gear.stiffness_matrix()
    for w in np.eye(3):
        q = _rigid_motion(gear, np.zeros(3), w)
        assert abs(q @ K @ q) <= 1e-12 * np.abs(K).max() * (q @ q)


def test_free_gear_reports_rigid_modes_as_exactly_zero():
    # no central bearings: rigid motions, the free mechanism and the sun/ring screw
    # motions of helical meshes all cost no strain energy
    cfg = pm.examples.eritenel_parker_2009_config(planets=4)
    for body in ("sun", "ring", "carrier"):
        cfg[body]["bearings"] = []
    gear = pm.PlanetaryGear.from_dict(cfg)
    modes = gear.modes(method="full")
    K, m = gear.stiffness_matrix(), np.diag(gear.mass_matrix())
    lam_np = np.linalg.eigvalsh(K / np.sqrt(np.outer(m, m)))
    expected = np.count_nonzero(np.abs(lam_np) <= 1e-11 * lam_np.max())
    assert expected >= 7
    assert np.count_nonzero(modes.eigenvalues == 0.0) == expected
    assert np.all(modes.frequencies_hz[:expected] == 0.0) and np.all(modes.frequencies_hz[expected:] > 100.0)
    assert not np.any(np.isnan(modes.frequencies_hz))


def test_free_carrier_gives_one_mechanism_mode():
    # ring held, sun and carrier free in torsion: the planetary mechanism turns freely
    cfg = pm.examples.eritenel_parker_2009_config(planets=3)
    for br in cfg["carrier"]["bearings"]:
        br["torsional"] = 0.0
    f = pm.PlanetaryGear.from_dict(cfg).modes(method="full").frequencies_hz
    assert f[0] == 0.0 and f[1] > 100.0
