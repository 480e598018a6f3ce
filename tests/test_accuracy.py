"""Every mode exact: the factored solve (`_core.solve_factored`) against a 40-digit
reference computed here from the same spring rows (`gear.elements()`, mpmath).

The reference is the eigenvalues of F^T F, F = diag(sqrt k) B M^-1/2 built in 40-digit
arithmetic from the double-precision rows, stiffnesses and masses: exact for the model
as the core evaluates it, to ~1e-40 lambda_max absolute (our gears span less than 1e22).
For a gear with held DOFs (constraints) F keeps the free columns only.

What the reference holds the solve to is the accuracy any solver of the double-precision
factor can have: an entry-wise relative change of eps in F moves an eigenvalue by up to
about n eps kappa(C) relatively, C = D1^-1 F D2^-1 the factor with its rows and columns
scaled to unit norm and kappa(C) its condition on the row space (Demmel-Veselic). A gear's
geometry sets kappa(C): about 4 to 20 for the gears of the paper, so 1e-12; a random
geometry can come near a mechanism (a drawn gear with kappa(C) = 6.5e9 has a mode at
6e-28 lambda_max, which eps changes in F move by 1e-10), and then the tolerance is
n eps kappa(C), computed here in numpy independently of the core.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import planetmodes as pm
from planetmodes import _core
from planetmodes.schema import DOF_NAMES
from gear_strategies import gear_configs

DPS = 40
# a reference eigenvalue of a structural zero mode is below this fraction of the largest:
# the double-precision rows make it ~1e-32 lambda_max, not exactly 0
NULL_FRACTION = 1e-27
# a singular value of the scaled factor C below this fraction of its largest belongs to
# its null space: the rounding of the rows makes it ~1e-16, a real mode's is >= 1/kappa(C)
NULL_SCALED = 1e-13
# the relative accuracy asked of every mode of a well-conditioned gear (kappa(C) <~ 100)
TOL = 1e-12
EPS = np.finfo(float).eps


def factored(gear, vectors=True):
    return _core.solve_factored(gear.planets, gear._counts, gear._params, vectors, gear._held)


def structured(gear, vectors=True):
    """The structured solve as `factored` returns: (eigenvalues, shapes, n_zero, bounds)."""
    lam, q, _types, n_zero, bounds = _core.solve_structured(gear.planets, gear._counts,
                                                            gear._params, vectors)
    return lam, q, n_zero, bounds


def reference(gear) -> list:
    """Eigenvalues of F^T F (ascending, mpf) of the active springs of `gear`, DPS digits;
    F over the free DOFs (the held ones' columns dropped)."""
    with mp.workdps(DPS):
        _, k, bodies, rows = gear.elements()
        m = np.diag(gear.mass_matrix())
        free = np.flatnonzero(~gear.held_dofs())
        column = {int(d): c for c, d in enumerate(free)}
        inv_sqrt_m = [1 / mp.sqrt(mp.mpf(float(x))) for x in m]
        active = [e for e in range(len(k)) if k[e] > 0]
        f = mp.zeros(len(active), len(free))
        for r, e in enumerate(active):
            sk = mp.sqrt(mp.mpf(float(k[e])))
            for side in range(2):
                b = int(bodies[e, side])
                if b < 0:
                    continue
                for d in range(6):
                    if rows[e, side, d] != 0.0 and 6 * b + d in column:
                        dof = 6 * b + d
                        f[r, column[dof]] += sk * mp.mpf(float(rows[e, side, d])) * inv_sqrt_m[dof]
        return sorted(mp.eigsy(f.T * f, eigvals_only=True))


def scaled_factor_spectrum(gear) -> np.ndarray:
    """Singular values (descending) of C = D1^-1 F D2^-1: the factor F of `reference` in
    double precision with its rows, then its columns, scaled to unit Euclidean norm."""
    _, k, bodies, rows = gear.elements()
    m = np.diag(gear.mass_matrix())
    free = np.flatnonzero(~gear.held_dofs())
    column = {int(d): c for c, d in enumerate(free)}
    f = np.zeros((len(k), len(free)))
    for e in np.flatnonzero(k > 0):
        for side in range(2):
            b = int(bodies[e, side])
            for d in range(6) if b >= 0 else ():
                if 6 * b + d in column:
                    f[e, column[6 * b + d]] += math.sqrt(k[e]) * rows[e, side, d] / math.sqrt(m[6 * b + d])
    f = f[np.any(f != 0.0, axis=1)]
    c = f / np.abs(f).max(axis=1)[:, None]   # first by the largest entry: no square underflows
    c /= np.linalg.norm(c, axis=1)[:, None]
    top = np.abs(c).max(axis=0)
    used = top > 0   # a DOF no spring touches: a zero column, a null direction
    c[:, used] /= top[used]
    c[:, used] /= np.linalg.norm(c[:, used], axis=0)
    return np.linalg.svd(c, compute_uv=False)


def hz(lam) -> float:
    return float(mp.sqrt(max(lam, 0))) / (2 * math.pi)


def check_against_reference(gear, tol=TOL, solve=factored):
    """Eigenvalues, zero count, bounds and shapes of the accurate solve `solve` (factored
    or structured) of `gear`: every mode to `tol` relatively, or to n eps kappa(C) when the
    gear's geometry is worse conditioned than that (the module doc)."""
    lam, q, n_zero, bounds = solve(gear)
    ref = reference(gear)
    top = ref[-1]
    s = scaled_factor_spectrum(gear)
    # the structural zeros: the null space of the scaled factor (independent of the core's
    # rank rule on G), and each of them null in the 40-digit reference too
    assert n_zero == len(lam) - np.count_nonzero(s > NULL_SCALED * s[0])
    assert all(r < NULL_FRACTION * top for r in ref[:n_zero])
    if n_zero < len(lam):
        tol = max(tol, len(lam) * EPS * s[0] / s[len(lam) - n_zero - 1])
    assert np.all(lam[:n_zero] == 0.0) and np.all(bounds[:n_zero] == 0.0)
    assert np.all(lam[n_zero:] > 0.0)
    for j in range(n_zero, len(lam)):
        err = float(abs((mp.mpf(float(lam[j])) - ref[j]) / ref[j]))
        assert err <= tol, f"mode {j}: {lam[j]!r} vs {mp.nstr(ref[j], 20)}, relative {err:.2e}"
        assert err <= bounds[j], f"mode {j}: error {err:.2e} above its bound {bounds[j]:.2e}"
    m = np.diag(gear.mass_matrix())
    k = gear.stiffness_matrix()
    held = gear.held_dofs()
    assert q.shape == (gear.n_dof, gear.n_free) and np.all(q[held] == 0.0)
    np.testing.assert_allclose(q.T @ (m[:, None] * q), np.eye(len(lam)), atol=1e-12)
    # the equations of the free DOFs (a held DOF's row is its reaction force)
    residual = (k @ q - (m[:, None] * q) * lam)[~held]
    scale = np.linalg.norm(k) * np.linalg.norm(q, axis=0)
    assert np.all(np.linalg.norm(residual, axis=0) <= 1e-13 * scale)
    return lam, ref


# ---- the gears the fast path gets wrong ---------------------------------------------


def ring_held_gear():
    """Ring held by 5e12 N m/rad bearings, 250 N m/rad carrier shaft: first mode 10.143 Hz."""
    return pm.PlanetaryGear.from_dict(pm.examples.held_ring_config())


def sun_held_gear():
    """5 planets, sun held by 1e13 N/m radial and axial bearings, 10 N m/rad carrier
    shaft: first mode 2.021 Hz."""
    return pm.PlanetaryGear.from_dict(pm.examples.held_sun_config())


@pytest.mark.parametrize("make, first_hz", [(ring_held_gear, 10.143), (sun_held_gear, 2.021)])
def test_graded_gear_keeps_its_lowest_mode(make, first_hz):
    gear = make()
    lam, ref = check_against_reference(gear)
    assert abs(hz(lam[0]) - hz(ref[0])) <= 1e-10 * hz(ref[0])
    assert round(hz(ref[0]), 3) == first_hz
    # the fast path (K formed) reports the same mode as 0 Hz: below its zero threshold
    fast, _ = _core.solve(gear.planets, gear._counts, gear._params, False)
    assert fast[0] == 0.0
    # the public single-gear calls take the accurate path
    for f in (gear.natural_frequencies_hz()[0], gear.modes().frequencies_hz[0]):
        assert abs(f - hz(ref[0])) <= 1e-10 * hz(ref[0])
    assert gear.modes().error_bounds[0] <= 1e-11   # a bound, not the error (checked above)


def test_paper_gear_every_mode_and_table2():
    gear = pm.examples.eritenel_parker_2009(planets=4)
    lam, ref = check_against_reference(gear)
    table2 = [953, 3120, 3120, 3251, 3743, 5426, 5426, 8177, 8537, 8537]
    np.testing.assert_allclose(np.sqrt(lam[:10]) / (2 * math.pi), table2, rtol=1e-3)
    # the fast path resolves its 952 Hz mode only to about eps lambda_max / lambda
    fast = (2 * math.pi * gear.natural_frequencies_hz()) ** 2
    assert abs(fast[0] - float(ref[0])) <= EPS * fast[-1]


def test_values_only_and_free_gear():
    gear = ring_held_gear()
    lam, q, n_zero, bounds = factored(gear, vectors=False)
    assert q is None
    np.testing.assert_array_equal(lam, factored(gear)[0])
    cfg = pm.examples.eritenel_parker_2009_config(planets=3)
    for body in ("ring", "carrier"):
        for b in cfg[body]["bearings"]:
            b["torsional"] = 0.0
    # a differential: two free rotations, whatever the stiffnesses
    lam, q, n_zero, _ = factored(pm.PlanetaryGear.from_dict(cfg))
    assert n_zero == 2 and lam[1] == 0.0 and lam[2] > 1e5
    with pytest.raises(ValueError, match="params"):
        _core.solve_factored(3, [2] * 6, [1.0, 2.0])


# ---- random graded gears --------------------------------------------------------------


@st.composite
def graded_gears(draw, tuned=False):
    """A random gear (gear_strategies) made graded: a member held by very stiff
    bearings or by constraint (``fixed = true``, or some of its DOFs by ``fixed_dofs``),
    a soft shaft, meshes spread over decades; stiffness spread up to 1e13. With `tuned`,
    3 to 6 identical, equally spaced planets held by springs only (the structured
    solver's gears)."""
    cfg = draw(gear_configs(overrides=False) if not tuned else
               gear_configs(min_planets=3, max_planets=6, tuned=True, equal_spacing=True,
                            overrides=False))
    bodies = ("sun", "ring", "carrier", "planet")
    held = draw(st.sampled_from((None,) + bodies[:3]))
    how = "springs" if tuned else draw(st.sampled_from(("springs", "fixed", "fixed_dofs")))
    if held is not None and how == "springs":
        f = 10.0 ** draw(st.floats(2.0, 4.0))
        for b in cfg[held]["bearings"]:
            for key in ("radial", "axial", "tilt"):
                b[key] *= f
            b["torsional"] = draw(st.sampled_from([0.0, 1e13]))
    elif held is not None and how == "fixed":
        cfg[held]["fixed"] = True
    elif held is not None:
        cfg[held]["fixed_dofs"] = draw(st.lists(st.sampled_from(DOF_NAMES), min_size=1, max_size=5,
                                                unique=True))
    soft = draw(st.sampled_from((None,) + bodies[:3]))
    if soft is not None:
        for b in cfg[soft]["bearings"]:
            b["torsional"] = 10.0 ** draw(st.floats(0.0, 3.0))
    for mesh in ("sun_mesh", "ring_mesh"):
        cfg[mesh]["stiffness"] *= 10.0 ** draw(st.floats(-2.0, 1.0))
        cfg[mesh]["tilt_stiffness"] *= 10.0 ** draw(st.floats(-2.0, 2.0))
    return pm.PlanetaryGear.from_dict(cfg)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gear=graded_gears())
def test_random_graded_gears_match_the_reference(gear):
    check_against_reference(gear)


def near_mechanism_config(helix_deg: float) -> dict:
    """A 5-planet gear whose carrier has no bearings, with the sun held axially: in the spur
    limit the carrier and planets float axially (one structural zero); a helix angle beta
    holds them through the meshes' axial components, lambda ~ sin(beta)^2. Drawn once by
    the graded strategy above (kappa(C) ~ 1 / sin(beta)), its values rounded."""
    bearing = lambda pos, r, a, t, tor: {"axial_position": pos, "radial": r, "axial": a, "tilt": t,  # noqa: E731
                                         "torsional": tor}
    return {
        "planets": 5, "planet_angles_deg": [5.0, 65.0, 137.0, 219.0, 285.0],
        "sun_pressure_angle_deg": 17.0, "ring_pressure_angle_deg": 17.0, "helix_angle_deg": helix_deg,
        "sun": {"base_radius": 0.01, "mass": 0.45, "tilt_inertia": 0.0032, "polar_inertia": 0.0074,
                "bearings": [bearing(-6e-8, 7.7e8, 6.6e8, 6e6, 1e6)], "fixed_dofs": ["phi", "theta", "z"]},
        "ring": {"base_radius": 0.03, "mass": 1.9, "tilt_inertia": 1.4e-5, "polar_inertia": 2.7e-5,
                 "mass_center": 0.0089, "bearings": [bearing(0.0, 3.4e8, 3.4e8, 1e8, 62.0)]},
        "carrier": {"mass": 0.3, "tilt_inertia": 0.0066, "polar_inertia": 0.0086, "mass_center": -0.002,
                    "bearings": []},
        "planet": {"base_radius": 0.01, "mass": 0.29, "tilt_inertia": 7.5e-5, "polar_inertia": 1.8e-4,
                   "mass_center": -0.0085,
                   "bearings": [bearing(0.015, 9e8, 4.8e7, 3.3e6, 9e10), bearing(0.0, 1e9, 6.2e8, 1e8, 1e6),
                                bearing(0.04, 7.6e8, 7.1e8, 6.5e7, 9e10)]},
        "sun_mesh": {"stiffness": 1.9e9, "tilt_stiffness": 9600.0},
        "ring_mesh": {"stiffness": 4.5e8, "tilt_stiffness": 2.1e7, "stiffness_center": -0.0092},
    }


def test_near_mechanism_keeps_its_soft_mode_to_the_accuracy_of_its_geometry():
    """A real mode at ~1e-27 lambda_max is not a structural zero: kept, with lambda /
    sin(beta)^2 the same for beta = 5e-8 and 1e-5 deg, and matching the reference to n eps
    kappa(C) (kappa ~ 1 / sin(beta) ~ 1e9: the accuracy any solve of the rounded factor has)."""
    spur = pm.PlanetaryGear.from_dict(near_mechanism_config(0.0))
    assert factored(spur, vectors=False)[2] == 1
    per_sin2 = []
    for beta in (5e-8, 1e-5):
        gear = pm.PlanetaryGear.from_dict(near_mechanism_config(beta))
        lam, _, n_zero, bounds = factored(gear, vectors=False)
        assert n_zero == 0
        per_sin2.append(lam[0] / math.sin(math.radians(beta)) ** 2)
        s = scaled_factor_spectrum(gear)
        assert s[0] / s[-1] > 1.0 / math.sin(math.radians(beta))   # the geometry is near a mechanism
    assert abs(per_sin2[0] / per_sin2[1] - 1.0) <= 1e-8
    lam, ref = check_against_reference(pm.PlanetaryGear.from_dict(near_mechanism_config(5e-8)))
    # kept although below the fraction of lambda_max that a structural zero has in the reference
    assert lam[0] > 0.0 and ref[0] < NULL_FRACTION * ref[-1]


# ---- held DOFs (constraints) ------------------------------------------------------------


def test_graded_gear_held_by_constraint_matches_the_reference():
    """The issue's graded gear with the ring held exactly instead of by 5e12 N m/rad
    springs: every mode of the reduced problem to 1e-12, the first ~10.143 Hz."""
    cfg = pm.examples.eritenel_parker_2009_config(planets=4)
    cfg["ring"].update(polar_inertia=7.9e-3, tilt_inertia=4e-3, fixed=True)
    for b in cfg["carrier"]["bearings"]:
        b["torsional"] = 250.0
    gear = pm.PlanetaryGear.from_dict(cfg)
    lam, ref = check_against_reference(gear)
    assert len(lam) == gear.n_free == 36
    assert round(hz(ref[0]), 3) == 10.143
    # as with the stiff springs (their other ring DOFs on the Table 1 bearings)
    assert abs(hz(lam[0]) - ring_held_gear().natural_frequencies_hz()[0]) < 1e-4 * hz(lam[0])


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gear=graded_gears().filter(lambda g: g.n_free < g.n_dof))
def test_random_gears_held_by_constraint_match_the_reference(gear):
    check_against_reference(gear)


# ---- the structured solver: its factored reduced problems against the same reference ---


@pytest.mark.parametrize("planets", [3, 4, 5, 6, 7])
def test_structured_paper_gear_every_mode(planets):
    gear = pm.examples.eritenel_parker_2009(planets=planets)
    lam, ref = check_against_reference(gear, solve=structured)
    np.testing.assert_array_equal(lam, structured(gear, vectors=False)[0])
    full = factored(gear, vectors=False)[0]
    assert np.all(np.abs(lam - full) <= 1e-12 * full)


@pytest.mark.parametrize("make", [ring_held_gear, sun_held_gear])
def test_structured_graded_gear_keeps_its_lowest_mode(make):
    gear = make()
    assert gear.is_tuned()
    lam, ref = check_against_reference(gear, solve=structured)
    assert abs(hz(lam[0]) - hz(ref[0])) <= 1e-10 * hz(ref[0])


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gear=graded_gears(tuned=True))
def test_structured_random_tuned_graded_gears_match_the_reference(gear):
    assert gear.is_tuned()
    check_against_reference(gear, solve=structured)
