"""Speed kinematics, the [operating] / [teeth] tables, and the speed terms G, C, c:
the Rust matrices against the numpy reference, and the reference against a numerical
linearization of the exact kinetic energy of a spinning rigid body."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from gear_strategies import gear_configs

import planetmodes as pm
from planetmodes import reference
from planetmodes.operating import RPM, TEETH_RTOL, held_mask

TABLE1 = pm.examples.eritenel_parker_2009


def _with(cfg, **tables):
    cfg = dict(cfg)
    cfg.update(tables)
    return pm.PlanetaryGear.from_dict(cfg)


# ---- kinematics -------------------------------------------------------------------------

def test_ring_held_carrier_input_ratios():
    g = TABLE1(planets=4)
    s = g.speeds(pm.OperatingPoint(fixed="ring", input="carrier", speed_rpm=3000.0))
    wc = 3000.0 * RPM
    assert s.carrier == pytest.approx(wc, rel=1e-15) and s.ring == 0.0
    assert s.sun == pytest.approx(80.0 / 24.0 * wc, rel=1e-14)   # 3.333 Omega_c
    assert s.planet == pytest.approx(-2.5 * wc, rel=1e-14)
    assert s.ratio == pytest.approx(0.3, rel=1e-14) and s.output == "sun"
    assert s.mesh_frequency_hz is None
    np.testing.assert_array_equal(s.bodies, [s.sun, s.ring, s.carrier] + [s.planet] * 4)


@pytest.mark.parametrize("fixed,inp", [("ring", "sun"), ("sun", "carrier"), ("carrier", "sun"),
                                       ("sun", "ring"), ("carrier", "ring"), ("ring", "carrier")])
def test_rolling_without_slip(fixed, inp):
    g = TABLE1(planets=3)
    r_s, r_r, r_p = 0.024, 0.056, 0.016
    s = g.speeds(pm.OperatingPoint(fixed, inp, -1234.0))
    w = {"sun": s.sun, "ring": s.ring, "carrier": s.carrier}
    assert w[fixed] == 0.0 and w[inp] == pytest.approx(-1234.0 * RPM)
    assert (s.sun - s.carrier) * r_s == pytest.approx(-(s.planet - s.carrier) * r_p, abs=1e-9)
    assert (s.ring - s.carrier) * r_r == pytest.approx((s.planet - s.carrier) * r_p, abs=1e-9)


def test_teeth_give_ratios_and_mesh_frequency():
    cfg = TABLE1(planets=4).to_dict()
    g = _with(cfg, teeth={"sun": 30, "ring": 70, "planet": 20})
    s = g.speeds(pm.OperatingPoint("ring", "carrier", 3000.0))
    # z_p |Omega_p - Omega_c| / 2 pi = z_r * carrier rev/s for a held ring
    assert s.mesh_frequency_hz == pytest.approx(70 * 50.0, rel=1e-14)
    assert s.sun == pytest.approx(100.0 / 30.0 * s.carrier, rel=1e-14)


def test_teeth_and_operating_round_trip_through_toml():
    cfg = TABLE1(planets=4).to_dict()
    g = _with(cfg, teeth={"sun": 30, "ring": 70, "planet": 20},
              operating={"fixed": "ring", "input": "carrier", "speed_rpm": 3000})
    assert pm.PlanetaryGear.from_dict(pm.config.loads_toml(g.to_toml())) == g
    assert g.operating_point() == pm.OperatingPoint("ring", "carrier", 3000.0)
    assert TABLE1(planets=4).operating_point() is None


@pytest.mark.parametrize("teeth,field", [
    ({"sun": 31, "ring": 70, "planet": 20}, "teeth.sun, sun.base_radius"),
    ({"sun": 30, "ring": 75, "planet": 20}, "teeth.ring, ring.base_radius"),
    ({"sun": 0, "ring": 70, "planet": 20}, "teeth.sun"),
    ({"sun": 30.5, "ring": 70, "planet": 20}, "teeth.sun"),
    ({"sun": 30, "ring": 70}, "teeth.planet"),
    ({"sun": 30, "ring": 70, "planet": 20, "moon": 1}, "teeth.moon"),
])
def test_bad_teeth(teeth, field):
    with pytest.raises(pm.ConfigError) as e:
        _with(TABLE1(planets=4).to_dict(), teeth=teeth)
    assert e.value.path == field


def test_teeth_within_tolerance_are_accepted():
    # 30 / 20 = 1.5 exactly; 1.5 (1 + TEETH_RTOL / 2) is within the tolerance
    cfg = TABLE1(planets=4).to_dict()
    cfg["sun"]["base_radius"] = 0.024 / (1 + TEETH_RTOL / 2)
    _with(cfg, teeth={"sun": 30, "ring": 70, "planet": 20})


@pytest.mark.parametrize("kw,field", [
    ({"fixed": "ring", "input": "ring"}, "operating.input"),
    ({"fixed": "moon", "input": "sun"}, "operating.fixed"),
    ({"fixed": "ring", "input": "planet"}, "operating.input"),
    ({"fixed": "ring", "input": "sun", "speed_rpm": float("nan")}, "operating.speed_rpm"),
    ({"fixed": "ring", "input": "sun", "speed_rpm": "fast"}, "operating.speed_rpm"),
])
def test_bad_operating_point(kw, field):
    with pytest.raises(pm.ConfigError) as e:
        pm.OperatingPoint(**kw)
    assert e.value.path == field
    with pytest.raises(pm.ConfigError) as e:
        _with(TABLE1(planets=3).to_dict(), operating={"speed_rpm": 1.0, **kw})
    assert e.value.path == field


def test_operating_table_needs_every_field():
    with pytest.raises(pm.ConfigError, match="operating.speed_rpm: required"):
        _with(TABLE1(planets=3).to_dict(), operating={"fixed": "ring", "input": "sun"})


def test_held_member_rotation_is_held():
    g = TABLE1(planets=3)
    mask = held_mask(g, pm.OperatingPoint("sun", "carrier", 10.0))
    assert [lb for lb, h in zip(g.dof_labels(), mask) if h] == ["sun.beta"]


# ---- matrices ----------------------------------------------------------------------------

@settings(max_examples=25, deadline=None)
@given(gear_configs(), st.floats(-2e4, 2e4), st.sampled_from(["ring", "sun", "carrier"]),
       st.sampled_from(["ring", "sun", "carrier"]))
def test_speed_matrices_match_reference(cfg, rpm, fixed, inp):
    if fixed == inp:
        inp = {"ring": "sun", "sun": "carrier", "carrier": "ring"}[fixed]
    g = pm.PlanetaryGear.from_dict(cfg)
    op = pm.OperatingPoint(fixed, inp, rpm)
    s = g.speeds(op)
    rg = g.resolved
    G, C, c = g.gyroscopic_matrix(op), g.centripetal_stiffness_matrix(op), g.centripetal_force(op)
    Gr = reference.gyroscopic_matrix(rg, s.bodies, s.carrier)
    Cr = reference.centripetal_stiffness_matrix(rg, s.bodies, s.carrier)
    cr = reference.centripetal_force(rg, s.bodies, s.carrier)
    for a, b in ((G, Gr), (C, Cr), (c, cr)):
        scale = max(np.abs(b).max(), 1e-300)
        assert np.abs(a - b).max() <= 1e-12 * scale
    np.testing.assert_array_equal(G, -G.T)
    assert np.count_nonzero(C - np.diag(np.diag(C))) == 0


def test_planet_load_is_outward_along_the_planet_centre():
    g = TABLE1(planets=4)
    op = pm.OperatingPoint("ring", "carrier", 3000.0)
    c = g.centripetal_force(op).reshape(-1, 6)
    wc = g.speeds(op).carrier
    d = 0.024 + 0.016
    for i in range(4):
        np.testing.assert_allclose(c[3 + i, 3:5], 0.2 * wc**2 * np.array([d * math.tan(math.radians(21.3)), -d]),
                                   rtol=1e-14)
    assert not c[:3].any() and not c[:, [0, 1, 2, 5]].any()


# ---- the derivation: numerical linearization of the exact kinetic energy ------------------

def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _kinetic(q, qd, jd, jp, m, wc, wb, x0):
    """Exact kinetic energy of an axisymmetric body: orientation Rz(wc t) Rx(phi) Ry(theta)
    Rz((wb - wc) t + beta), centre Rz(wc t) (x0 + (x, y, z)), at t = 0 (the energy does not
    depend on t)."""
    phi, theta, beta, *t = q
    dphi, dtheta, dbeta, *dt = qd
    A = _rx(phi) @ _ry(theta)
    # body angular velocity of Rx(phi) Ry(theta): Ry^T (dphi e1) + dtheta e2
    w_a = _ry(theta).T @ np.array([dphi, 0, 0]) + np.array([0, dtheta, 0])
    w = A.T @ np.array([0, 0, wc]) + w_a + np.array([0, 0, wb - wc + dbeta])
    rot = 0.5 * (jd * (w[0]**2 + w[1]**2) + jp * w[2]**2)
    v = np.array(dt) + np.cross([0, 0, wc], x0 + np.array(t))
    return rot + 0.5 * m * v @ v


def test_speed_terms_are_the_linearized_kinetic_energy():
    jd, jp, m = 3e-3, 5e-3, 0.7
    wc, wb = 40.0, -95.0
    x0 = np.array([0.03, -0.05, 0.01])
    h = 1e-4
    e = np.eye(6)

    def T(q, qd):
        return _kinetic(q, qd, jd, jp, m, wc, wb, x0)

    z = np.zeros(6)
    N, P = np.zeros((6, 6)), np.zeros((6, 6))
    for i in range(6):
        for j in range(6):
            # N_ij = d2T / dqd_i dq_j, P_ij = d2T / dq_i dq_j (central differences)
            N[i, j] = (T(h * e[j], h * e[i]) - T(-h * e[j], h * e[i]) - T(h * e[j], -h * e[i])
                       + T(-h * e[j], -h * e[i])) / (4 * h * h)
            P[i, j] = (T(h * e[i] + h * e[j], z) - T(h * e[i] - h * e[j], z) - T(-h * e[i] + h * e[j], z)
                       + T(-h * e[i] - h * e[j], z)) / (4 * h * h)
    force = np.array([(T(h * e[i], z) - T(-h * e[i], z)) / (2 * h) for i in range(6)])
    # EOM of L = T - V: M q'' + (N - N^T) q' + (K - P) q = dT/dq(0)
    cfg = TABLE1(planets=3).to_dict()
    cfg["planet"].update(tilt_inertia=jd, polar_inertia=jp, mass=m, mass_center=x0[2])
    rg = pm.PlanetaryGear.from_dict(cfg).resolved
    speeds = np.full(6, wb)
    # the reference's planet 1 sits at x0 = its centre in E^1 (alpha_1 = 0): compare there
    b = 3
    G = reference.gyroscopic_matrix(rg, speeds, wc)[6 * b:6 * b + 6, 6 * b:6 * b + 6]
    C = reference.centripetal_stiffness_matrix(rg, speeds, wc)[6 * b:6 * b + 6, 6 * b:6 * b + 6]
    c = reference.centripetal_force(rg, speeds, wc)[6 * b:6 * b + 6]
    centre = np.array([0.04 * math.tan(math.radians(21.3)), -0.04, x0[2]])
    force_here = np.array([(_kinetic(h * e[i], z, jd, jp, m, wc, wb, centre) -
                            _kinetic(-h * e[i], z, jd, jp, m, wc, wb, centre)) / (2 * h) for i in range(6)])
    scale = max(jd, jp, m) * max(abs(wc), abs(wb))
    np.testing.assert_allclose(G, N - N.T, atol=1e-6 * scale)
    np.testing.assert_allclose(C, P, atol=1e-6 * scale * abs(wc))
    np.testing.assert_allclose(c[[0, 1, 2, 5]], 0, atol=0)
    np.testing.assert_allclose(c[3:5], force_here[3:5], rtol=1e-7)
    assert force[3] == pytest.approx(m * wc**2 * x0[0], rel=1e-7)   # outward
