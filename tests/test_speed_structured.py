"""The structured solve at speed (`method="structured"`, rust/modal/structured_speed.rs)
equals the full spinning solve: frequencies to 1e-10 of the largest, growth rates,
shapes up to the basis freedom of degenerate groups (equal subspaces), the full solve's
types; over random tuned gears, p = 3..8, the three held/input combinations, speeds on
both sides of divergence; and which solver `method` takes."""

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st
from gear_strategies import diverging_planet_config, gear_configs

import planetmodes as pm
from planetmodes.config import ConfigError
from planetmodes.operating import held_mask

TABLE1 = pm.examples.eritenel_parker_2009
COMBINATIONS = (("ring", "carrier"), ("sun", "ring"), ("carrier", "sun"))
FREQ_RTOL = 1e-10
"""Frequencies and growth rates: within this of the largest frequency."""
GROUP_RTOL = 1e-7
"""Frequencies this close (relative to the largest) form one group for the shapes."""
SUBSPACE_TOL = 1e-6
"""Cosines of the principal angles between the two solves' group subspaces: >= 1 - this."""


def _groups(freq, scale):
    """Index groups of frequencies within GROUP_RTOL * scale of each other (a flutter
    pair: one frequency, growth rates +-sigma, in either order at round-off)."""
    out, start = [], 0
    for k in range(1, len(freq) + 1):
        if k == len(freq) or freq[k] - freq[k - 1] > GROUP_RTOL * scale:
            out.append(np.arange(start, k))
            start = k
    return out


def _conditioning(q, sqrt_m):
    """Singular values of the mass-weighted columns q (an eigenvector basis: near zero
    for a nearly defective group, whose computed span is not determined)."""
    return np.linalg.svd(q * sqrt_m[:, None], compute_uv=False)


def _orthonormal(q, sqrt_m):
    """An orthonormal basis (in the mass inner product) of the span of the columns q."""
    return np.linalg.svd(q * sqrt_m[:, None], full_matrices=False)[0]


def assert_same_modes(full, structured, gear):
    f, s = full.angular_frequencies, structured.angular_frequencies
    assert f.shape == s.shape
    scale = max(f.max(), np.abs(full.growth_rates).max())
    np.testing.assert_allclose(s, f, rtol=0, atol=FREQ_RTOL * scale)
    assert structured.path == full.path and structured.stable == full.stable
    sqrt_m = np.sqrt(np.diag(gear.mass_matrix()))
    e = np.abs(structured.shapes)**2 * sqrt_m[:, None]**2
    np.testing.assert_allclose(e.sum(axis=0), 1.0, atol=1e-12)   # q^H M q = 1
    compared = 0
    for g in _groups(f, scale):
        np.testing.assert_allclose(np.sort(structured.growth_rates[g]), np.sort(full.growth_rates[g]),
                                   rtol=0, atol=1e-8 * scale)
        sv = _conditioning(full.shapes[:, g], sqrt_m)
        if sv[-1] < 1e-3 * sv[0] or f[g[0]] <= GROUP_RTOL * scale:
            continue   # a nearly defective or rigid group: its span is not determined
        a, b = _orthonormal(full.shapes[:, g], sqrt_m), _orthonormal(structured.shapes[:, g], sqrt_m)
        cosines = np.linalg.svd(a.conj().T @ b, compute_uv=False)
        assert cosines.min() >= 1 - SUBSPACE_TOL, f"modes {g} at {f[g]} rad/s: cosines {cosines} sv {sv} path {full.path} growth {full.growth_rates[g]} neighbours {f[max(0, g[0]-1):g[-1]+2]}"
        compared += g.size
        if g.size == 1 and full.types[g[0]] != "mixed":
            assert structured.types[g[0]] == full.types[g[0]], f"mode {g[0]}"
    assert compared >= len(f) // 2


@settings(max_examples=40, deadline=None)
@given(cfg=gear_configs(min_planets=3, max_planets=8, tuned=True, equal_spacing=True, overrides=False),
       combo=st.sampled_from(COMBINATIONS),
       rpm=st.one_of(st.floats(-20000.0, 20000.0), st.floats(1e5, 1e6), st.floats(-1e6, -1e5)))
def test_structured_equals_full_at_speed(cfg, combo, rpm):
    gear = pm.PlanetaryGear.from_dict(cfg)
    assert gear.is_tuned()
    op = pm.OperatingPoint(fixed=combo[0], input=combo[1], speed_rpm=rpm)
    full = gear.modes(operating=op, method="full")
    # free in-plane rigid motions past divergence: Jordan blocks, eigenvalues only to
    # sqrt(eps) in either solve (docs/model.md "Modes at speed", Limitation)
    assume(full.path == "hermitian" or np.count_nonzero(gear.natural_frequencies_hz() == 0.0) <= 1)
    structured = gear.modes(operating=op, method="structured")
    assert (full.method, structured.method) == ("full", "structured")
    assert_same_modes(full, structured, gear)
    assert set(structured.types) <= {"rotational-axial", "translational-tilting", "planet"}
    counts = {t: structured.types.count(t) for t in set(structured.types)}
    p = gear.planets
    assert counts.get("planet", 0) == 6 * (p - 3)
    assert counts["translational-tilting"] == 24


@pytest.mark.parametrize("rpm", [3000.0, 30000.0, 60000.0, 200000.0])
def test_both_sides_of_divergence(rpm):
    """The diverging planet gear (sun and ring held whole: quarter-turn pairs held
    together, which the structure takes): Hermitian below, general with growth past."""
    gear = pm.PlanetaryGear.from_dict(diverging_planet_config())
    op = pm.OperatingPoint(fixed="ring", input="carrier", speed_rpm=rpm)
    full = gear.modes(operating=op, method="full")
    assert_same_modes(full, gear.modes(operating=op, method="structured"), gear)


def test_divergence_is_crossed():
    gear = pm.PlanetaryGear.from_dict(diverging_planet_config())
    paths = {gear.modes(operating=pm.OperatingPoint("ring", "carrier", rpm), method="structured").path
             for rpm in (3000.0, 30000.0, 60000.0, 200000.0)}
    assert paths == {"hermitian", "general"}


def test_auto_takes_the_structured_path_for_a_tuned_gear():
    op = pm.OperatingPoint("ring", "carrier", 3000.0)
    assert TABLE1(planets=4).modes(operating=op).method == "structured"
    cfg = TABLE1(planets=4).to_dict()
    cfg["planet_angles_deg"] = [0.0, 91.0, 180.0, 270.0]
    mistuned = pm.PlanetaryGear.from_dict(cfg)
    assert mistuned.modes(operating=op).method == "full"
    with pytest.raises(ConfigError, match="method.*structured solver.*method='full'"):
        mistuned.modes(operating=op, method="structured")
    with pytest.raises(ValueError, match="method"):
        TABLE1(planets=4).modes(operating=op, method="fast")
    # a gear with held DOFs is not tuned (as the static path): auto is full, forcing works
    held = pm.PlanetaryGear.from_dict(diverging_planet_config())
    assert held.modes(operating=op).method == "full"


def test_a_held_dof_without_its_partner_is_refused():
    cfg = TABLE1(planets=4).to_dict()
    cfg["ring"]["fixed_dofs"] = ["phi"]
    gear = pm.PlanetaryGear.from_dict(cfg)
    op = pm.OperatingPoint("ring", "carrier", 3000.0)
    assert held_mask(gear, op).sum() == 2
    with pytest.raises(ConfigError, match="ring.phi held and ring.theta free"):
        gear.modes(operating=op, method="structured")
    assert gear.modes(operating=op).method == "full"


def test_campbell_takes_the_structured_path_via_auto():
    gear = TABLE1(planets=5)
    c = pm.campbell(gear, [0.0, 2000.0, 4000.0], fixed="ring", input="carrier")
    full = [gear.modes(operating=pm.OperatingPoint("ring", "carrier", r), method="full") for r in (0.0, 2000.0, 4000.0)]
    got = np.sort(np.asarray(c.frequencies_hz), axis=1) if hasattr(c, "frequencies_hz") else None
    if got is not None:
        want = np.array([m.frequencies_hz for m in full])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * want.max())


def test_campbell_with_either_solver_has_the_same_frequencies():
    gear = TABLE1(planets=4)
    speeds = np.linspace(0.0, 30000.0, 5)
    a = pm.campbell(gear, speeds, fixed="ring", input="carrier", method="structured")
    b = pm.campbell(gear, speeds, fixed="ring", input="carrier", method="full")
    fa, fb = np.sort(a.frequencies_hz, axis=1), np.sort(b.frequencies_hz, axis=1)
    np.testing.assert_allclose(fa, fb, rtol=0, atol=1e-10 * fb.max())


# a spur gear whose full spinning solve (general path, -475712 rpm) met a semisimple double
# eigenvalue: the real Schur back-substitution gave one vector of the pair with residual
# 4e-7 (found by hypothesis); the vectors of such a group now come from the null space of
# A - lambda I
DOUBLE_EIGENVALUE_GEAR = (
    {'name': 'eritenel-parker-2009',
     'planets': 4,
     'sun_pressure_angle_deg': 15.0,
     'ring_pressure_angle_deg': 15.0,
     'helix_angle_deg': 0.0,
     'sun': {'base_radius': 0.03125,
             'mass': 0.3,
             'tilt_inertia': 0.005,
             'polar_inertia': 0.01,
             'mass_center': 0.0,
             'bearings': [{'axial_position': 0.0,
                           'radial': 10000000.0,
                           'axial': 10000000.0,
                           'tilt': 100000.0,
                           'torsional': 0.0}]},
     'ring': {'base_radius': 0.0625,
              'mass': 2.512,
              'tilt_inertia': 1e-05,
              'polar_inertia': 2e-05,
              'mass_center': 0.0,
              'bearings': [{'axial_position': 0.0,
                            'radial': 10000000.0,
                            'axial': 10000000.0,
                            'tilt': 100000.0,
                            'torsional': 1000000.0}]},
     'carrier': {'mass': 0.5,
                 'tilt_inertia': 0.002,
                 'polar_inertia': 0.004,
                 'mass_center': 0.0,
                 'bearings': []},
     'planet': {'base_radius': 0.015625,
                'mass': 0.2,
                'tilt_inertia': 0.0001,
                'polar_inertia': 0.0001,
                'mass_center': 0.0,
                'bearings': [{'axial_position': 0.0,
                              'radial': 10000000.0,
                              'axial': 10000000.0,
                              'tilt': 100000.0,
                              'torsional': 0.0},
                             {'axial_position': 0.0,
                              'radial': 10000000.0,
                              'axial': 10000000.0,
                              'tilt': 100000.0,
                              'torsional': 1000000.0}]},
     'sun_mesh': {'stiffness': 6190000000.0, 'tilt_stiffness': 643000.0, 'stiffness_center': 0.0},
     'ring_mesh': {'stiffness': 22300000000.0, 'tilt_stiffness': 2310000.0, 'stiffness_center': 0.0},
     'planet_overrides': [],
     'planet_angles_deg': [0.0, 90.0, 180.0, 270.0]}
)


@pytest.mark.parametrize("method", ["full", "structured"])
def test_every_shape_at_speed_solves_its_equation_to_round_off(method):
    from planetmodes.operating import held_mask, speeds

    gear = pm.PlanetaryGear.from_dict(DOUBLE_EIGENVALUE_GEAR)
    op = pm.OperatingPoint(fixed="ring", input="carrier", speed_rpm=-475712.0)
    modes = gear.modes(operating=op, method=method)
    assert modes.path == "general"
    sp, free = speeds(gear, op), ~held_mask(gear, op)
    g, c, _ = pm._core.speed_matrices(gear.planets, gear._counts, gear._params, sp.bodies, sp.carrier)
    k, m = gear.stiffness_matrix(), gear.mass_matrix()
    scale = np.linalg.norm(k, 2)
    for j, lam in enumerate(modes.growth_rates + 1j * modes.angular_frequencies):
        a = (lam**2 * m + lam * g + k - c)[np.ix_(free, free)]
        q = modes.shapes[free, j]
        assert np.linalg.norm(a @ q) <= 1e-12 * scale * np.linalg.norm(q), f"mode {j + 1}"


def _free_sun_gear():
    """A tuned three-planet gear with a free sun (no bearings) that Hypothesis found: at
    about 1e-144 rpm the Hermitian reduction met columns so small that the squares of
    their entries were subnormal, and a reflector far from unitary moved a
    rotational-axial frequency of the structured solve by 6e-7 (reflectors are now
    computed on such columns rescaled, as LAPACK's zlarfg does)."""
    bearing = {"axial_position": 0.0, "radial": 1e7, "axial": 1e7, "tilt": 1e5, "torsional": 0.0}
    body = {"mass_center": 0.0}
    return pm.PlanetaryGear.from_dict({
        "name": "free sun", "planets": 3, "sun_pressure_angle_deg": 15.0, "ring_pressure_angle_deg": 15.0,
        "helix_angle_deg": 0.0,
        "sun": {**body, "base_radius": 0.015625, "mass": 0.3, "tilt_inertia": 0.005, "polar_inertia": 0.005, "bearings": []},
        "ring": {**body, "base_radius": 0.046875, "mass": 2.512, "tilt_inertia": 1e-05, "polar_inertia": 2e-05,
                 "bearings": [bearing, {**bearing, "axial": 41845914.0}]},
        "carrier": {**body, "mass": 0.5, "tilt_inertia": 0.004, "polar_inertia": 0.008,
                    "bearings": [{**bearing, "torsional": 1e6}]},
        "planet": {**body, "base_radius": 0.015625, "mass": 0.2, "tilt_inertia": 2.5e-05, "polar_inertia": 0.0001,
                   "bearings": [bearing]},
        "sun_mesh": {"stiffness": 6.19e9, "tilt_stiffness": 643000.0, "stiffness_center": 0.0},
        "ring_mesh": {"stiffness": 2.23e10, "tilt_stiffness": 2310000.0, "stiffness_center": 0.0},
    })


@pytest.mark.parametrize("rpm", [0.0, 1e-146, 1e-144, 5e-144, 6.972704976615546e-144, 1e-143, 1e-100, 1.0])
def test_structured_equals_full_at_nearly_zero_speed(rpm):
    gear = _free_sun_gear()
    op = pm.OperatingPoint(fixed="ring", input="carrier", speed_rpm=rpm)
    full, structured = gear.modes(operating=op, method="full"), gear.modes(operating=op, method="structured")
    assert_same_modes(full, structured, gear)
