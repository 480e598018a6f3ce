"""The structured solver (Section 3.3: three small problems, each factored) against the
full solves.

Eigenvalues: the structured and the full accurate solve agree to 1e-12 relatively
(`assert_same_eigenvalues`; tests/test_accuracy.py checks both against a 40-digit
reference). Shapes: a mode is resolved to about its eigenvalue error over its gap, so
the shape comparisons carry the allowance of a dense solve, 1e-13 max|lambda| / gap, on
top of their tolerance ("where conditioning allows").
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings

import planetmodes as pm
from planetmodes import _core
from planetmodes.classify import TYPES, degenerate_groups
from gear_strategies import gear_configs
from test_classify import assert_eigenpairs, asymmetric_tuned_configs

EPS_DENSE = 1e-13
# the structured and the full accurate solve: the same eigenvalues to this, relatively
ACCURATE_RTOL = 1e-12


def _conditioning(lam, rtol):
    """Per-mode 1e-13 max|lambda| / (gap to the nearest eigenvalue outside its group)."""
    lam_max = np.abs(lam).max()
    cond = np.zeros(lam.size)
    for g in degenerate_groups(lam, rtol):
        others = np.setdiff1d(np.arange(lam.size), g)
        gap = np.min(np.abs(lam[others] - lam[g[0]])) if others.size else np.inf
        cond[g] = EPS_DENSE * lam_max / gap
    return cond


def _assert_frequencies_close(la, lb, rtol=1e-10):
    """|df| <= rtol f + what an absolute 1e-13 max|lambda| eigenvalue error makes of f."""
    lam_max = max(np.abs(la).max(), np.abs(lb).max())
    fa, fb = np.sqrt(la) / (2 * math.pi), np.sqrt(lb) / (2 * math.pi)
    dlam = EPS_DENSE * lam_max
    root = np.sqrt(la) + np.sqrt(lb)
    df_abs = np.where(root > 0, dlam / (2 * math.pi * np.where(root > 0, root, 1.0)),
                      math.sqrt(dlam) / (2 * math.pi))
    bad = np.abs(fa - fb) > rtol * fb + df_abs
    assert not bad.any(), (np.flatnonzero(bad), fa[bad], fb[bad])


@settings(max_examples=35, deadline=None)
@given(asymmetric_tuned_configs())
def test_structured_equals_full(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    full, struct = gear.modes(method="full"), gear.modes(method="structured")
    assert full.method == "full" and struct.method == "structured"
    la, lb = full.eigenvalues, struct.eigenvalues
    assert np.all(np.diff(lb) >= 0) and np.all(lb >= 0)
    _assert_frequencies_close(la, lb)
    # same groups, same labels
    assert np.array_equal(full.multiplicity, struct.multiplicity)
    assert full.types == struct.types
    m = np.diag(gear.mass_matrix())
    sm = np.sqrt(m)[:, None]
    cond = _conditioning(lb, struct.rtol)
    for g in degenerate_groups(lb, struct.rtol):
        a, b = sm * full.shapes[:, g], sm * struct.shapes[:, g]
        if len(g) > 1:
            # the same subspace ...
            angle = np.max(scipy.linalg.subspace_angles(a, b))
            assert angle <= 1e-8 + cond[g[0]], (g, angle, cond[g[0]])
        # ... and the same canonical vectors in it (signs included), where the group is
        # well conditioned: the pivot DOF of the canonical basis is chosen among entries
        # that tie by symmetry, and a subspace perturbed by `cond` can move that choice
        if cond[g[0]] < 1e-7:
            err = np.linalg.norm(a - b, axis=0)
            assert np.all(err <= 1e-7 + 10 * cond[g[0]]), (g, err, cond[g[0]])


@settings(max_examples=30, deadline=None)
@given(asymmetric_tuned_configs())
def test_structured_shapes_are_m_orthonormal_eigenvectors(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    assert_eigenpairs(gear, gear.modes(method="structured"), atol=1e-12)


def test_structured_raw_types_agree_with_classification():
    # the Rust solver reports a type per mode; the Python classification must agree
    for planets in (3, 4, 5, 7):
        gear = pm.examples.eritenel_parker_2009(planets)
        lam, _, codes, _, _ = _core.solve_structured(gear.planets, gear._counts, gear._params, True)
        modes = gear.modes("structured")
        np.testing.assert_array_equal(lam, modes.eigenvalues)
        assert [TYPES[c] for c in codes] == modes.types
        assert list(codes).count(0) == 12 and list(codes).count(1) == 24
        assert list(codes).count(2) == 6 * (planets - 3)


def assert_same_eigenvalues(a, b, rtol=ACCURATE_RTOL):
    """Two accurate solves of one gear (`Modes`): the same structural zeros, every other
    eigenvalue equal to `rtol` relatively and within the sum of the two error bounds."""
    la, lb = a.eigenvalues, b.eigenvalues
    zero = lb == 0.0
    np.testing.assert_array_equal(la == 0.0, zero)
    rel = np.abs(la[~zero] - lb[~zero]) / lb[~zero]
    assert np.all(rel <= rtol), (np.flatnonzero(rel > rtol), rel.max())
    assert np.all(rel <= a.error_bounds[~zero] + b.error_bounds[~zero])


@pytest.mark.parametrize("planets", [3, 4, 5, 6, 7])
def test_auto_takes_the_structured_solver_and_agrees_with_full(planets):
    gear = pm.examples.eritenel_parker_2009(planets)
    assert gear.is_tuned()
    auto = gear.modes()
    assert auto.method == "structured"
    full = gear.modes("full")
    assert full.method == "full"
    # the accurate paths: every eigenvalue to 1e-12, zero counts, bounds filled
    assert_same_eigenvalues(auto, full)
    assert np.all(auto.error_bounds > 0) and np.all(auto.error_bounds < 1e-11)
    assert auto.types == full.types
    np.testing.assert_array_equal(auto.multiplicity, full.multiplicity)
    # the printed tables are the same (format_hz: 6 significant digits, at most 0.1 Hz)
    assert auto.table() == full.table()
    hz = gear.natural_frequencies_hz()
    np.testing.assert_array_equal(hz, auto.frequencies_hz)
    np.testing.assert_allclose(hz, full.frequencies_hz, rtol=ACCURATE_RTOL, atol=0)
    # the structured (accurate) eigenvalues against the fast path: within its bound
    fast = gear.modes("fast")
    rel = np.abs(fast.eigenvalues - auto.eigenvalues) / auto.eigenvalues
    assert np.all(rel <= 4 * len(rel) * fast.error_bounds)


def test_paper_gear_first_mode_is_the_same_in_both_solvers():
    # 952.7743975 Hz structured against 952.77435685 Hz full, while the structured
    # solver formed its reduced K: the 8th digit showed in printed tables
    gear = pm.examples.eritenel_parker_2009(4)
    f_struct = gear.modes("structured").frequencies_hz[0]
    f_full = gear.modes("full").frequencies_hz[0]
    assert round(f_full, 3) == 952.774
    assert abs(f_struct - f_full) <= 1e-12 * f_full, (f_struct, f_full)
    assert gear.natural_frequencies_hz()[0] == f_struct


@settings(max_examples=25, deadline=None)
@given(gear_configs(min_planets=3, max_planets=12, tuned=True, equal_spacing=True, overrides=False))
def test_structured_equals_full_to_1e12_on_random_tuned_gears(cfg):
    # random bearings (0 to 3 per member: free members give structural zeros, in TT pairs too)
    gear = pm.PlanetaryGear.from_dict(cfg)
    assert gear.is_tuned()
    struct, full = gear.modes("structured"), gear.modes("full")
    assert_same_eigenvalues(struct, full)
    lam, _, codes, n_zero, bounds = _core.solve_structured(gear.planets, gear._counts,
                                                           gear._params, False)
    _, _, n_zero_full, _ = _core.solve_factored(gear.planets, gear._counts, gear._params, False)
    assert n_zero == n_zero_full and np.all(lam[:n_zero] == 0.0) and np.all(bounds[:n_zero] == 0)
    np.testing.assert_array_equal(lam, struct.eigenvalues)
    np.testing.assert_array_equal(bounds, struct.error_bounds)
    # every TT eigenvalue exactly twice
    tt = np.sort(lam[codes == 1])
    assert np.all(tt[0::2] == tt[1::2])


def test_auto_takes_full_for_a_gear_spaced_off_by_more_than_the_tolerance():
    # one planet 1e-10 rad off: the structured answer would be 1e-10 away from the model's
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["planet_angles_deg"] = [0.0, 90.0 + math.degrees(1e-10), 180.0, 270.0]
    gear = pm.PlanetaryGear.from_dict(cfg)
    assert not gear.is_tuned()
    assert gear.modes().method == "full"
    cfg["planet_angles_deg"] = [0.0, 90.0 + math.degrees(1e-14), 180.0, 270.0]
    assert pm.PlanetaryGear.from_dict(cfg).is_tuned()


def _variant(planets, change):
    cfg = pm.examples.eritenel_parker_2009_config(planets)
    change(cfg)
    return pm.PlanetaryGear.from_dict(cfg)


NOT_TUNED = {
    "mistuned mass": lambda c: c.update(planet_overrides=[{"planet": 2, "mass": 0.21}]),
    "mistuned mesh": lambda c: c.update(planet_overrides=[{"planet": 3, "sun_mesh": {"stiffness": 6.2e9}}]),
    "unequal spacing": lambda c: c.update(planet_angles_deg=[0.0, 91.0, 180.0, 270.0]),
    "planet bearings": lambda c: c.update(planet_overrides=[{"planet": 1, "bearings": c["planet"]["bearings"][:1]}]),
}


@pytest.mark.parametrize("name", sorted(NOT_TUNED))
def test_structured_refuses_gears_it_does_not_apply_to(name):
    gear = _variant(4, NOT_TUNED[name])
    assert not gear.is_tuned()
    with pytest.raises(pm.SolveError, match='method="full"'):
        gear.modes("structured")
    modes = gear.modes()
    assert modes.method == "full"


@pytest.mark.parametrize("planets", [1, 2])
def test_structured_needs_three_planets(planets):
    gear = pm.examples.eritenel_parker_2009(planets)
    assert not gear.is_tuned()
    with pytest.raises(pm.SolveError, match="3 planets"):
        gear.modes("structured")
    assert gear.modes().method == "full"


def test_tiny_mistuning_within_tuned_tolerance_still_structured():
    cfg = pm.examples.eritenel_parker_2009_config(4)
    k = cfg["sun_mesh"]["stiffness"]
    cfg["planet_overrides"] = [{"planet": 2, "sun_mesh": {"stiffness": k * (1 + 1e-14)}}]
    assert pm.PlanetaryGear.from_dict(cfg).is_tuned()
    cfg["planet_overrides"] = [{"planet": 2, "sun_mesh": {"stiffness": k * (1 + 1e-9)}}]
    assert not pm.PlanetaryGear.from_dict(cfg).is_tuned()


def test_invalid_method():
    gear = pm.examples.eritenel_parker_2009(4)
    with pytest.raises(ValueError, match="method"):
        gear.modes("dense")


@pytest.mark.parametrize("planets", [4, 6])
def test_structured_rotation_of_whole_gear_changes_nothing(planets):
    # turning every planet by the same offset is a rigid relabelling of the set
    base = pm.examples.eritenel_parker_2009(planets).modes("structured")
    cfg = pm.examples.eritenel_parker_2009_config(planets)
    cfg["planet_angles_deg"] = [37.0 + 360.0 * i / planets for i in range(planets)]
    turned = pm.PlanetaryGear.from_dict(copy.deepcopy(cfg)).modes("structured")
    _assert_frequencies_close(turned.eigenvalues, base.eigenvalues)
    assert turned.types == base.types
