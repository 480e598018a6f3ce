"""`gear.modes()` through one core call (`_core.gear_modes`): the same modes, bit for bit,
as the separate solve followed by the canonical basis of `classify.canonical_modes`, the
solver chosen by the documented rule, and the numpy type split where a group is of
several types."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import planetmodes as pm
from gear_strategies import gear_configs
from planetmodes import _core
from planetmodes.classify import DEFAULT_RTOL
from planetmodes.modes import NORM_TOL, Modes


def _separate(gear, method):
    """The modes by the separate calls: the solver's raw shapes, then `Modes` canonicalizing them."""
    if method == "structured":
        lam, shapes, _types, _n_zero, bounds = _core.solve_structured(gear.planets, gear._counts, gear._params, True)
    else:
        lam, shapes, _n_zero, bounds = _core.solve_factored(gear.planets, gear._counts, gear._params, True,
                                                            gear._held)
    return Modes(gear, lam, shapes, method, error_bounds=bounds)


def _assert_identical(got, want):
    assert got.method == want.method
    for name in ("eigenvalues", "shapes", "multiplicity", "error_bounds"):
        a, b = getattr(got, name), getattr(want, name)
        assert a.shape == b.shape and np.array_equal(a, b), name
    assert np.array_equal(got.type_purities(), want.type_purities())
    assert got.types == want.types and got.best_types == want.best_types


@settings(max_examples=15, deadline=None)
@given(gear_configs(min_planets=1, max_planets=8, tuned=False, equal_spacing=False, overrides=True))
def test_one_call_equals_the_separate_solve_and_canonical_basis(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    method = "structured" if gear.is_tuned() else "full"
    _assert_identical(gear.modes(), _separate(gear, method))
    _assert_identical(gear.modes("full"), _separate(gear, "full"))


@pytest.mark.parametrize("planets", [3, 4, 6])
def test_tuned_gears_solve_structured_on_auto_and_match(planets):
    gear = pm.examples.eritenel_parker_2009(planets)
    got = gear.modes()
    assert got.method == "structured"
    _assert_identical(got, _separate(gear, "structured"))
    _assert_identical(gear.modes("structured"), _separate(gear, "structured"))


def test_held_gears_solve_full_on_auto():
    gear = pm.PlanetaryGear.from_dict(pm.examples.held_ring_config(fixed=True))
    assert gear.held_dofs().any()
    got = gear.modes()
    assert got.method == "full" and len(got) == gear.n_free < gear.n_dof
    _assert_identical(got, _separate(gear, "full"))
    with pytest.raises(pm.ConfigError, match="method"):
        gear.modes("structured")
    # held by its bearings only (no DOF held): the rule of `is_tuned`
    gear = pm.PlanetaryGear.from_dict(pm.examples.held_sun_config())
    method = "structured" if gear.is_tuned() else "full"
    _assert_identical(gear.modes(), _separate(gear, method))


def test_a_group_of_several_types_takes_the_numpy_split():
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["helix_angle_deg"] = 0.0            # spur: RA and P modes share eigenvalues
    gear = pm.PlanetaryGear.from_dict(cfg)
    out = _core.gear_modes(gear.planets, gear._counts, gear._params, "full", None, DEFAULT_RTOL, NORM_TOL)
    assert out[0] == "full" and out[3] is None and out[4] is None   # the core declines it
    _assert_identical(gear.modes("full"), _separate(gear, "full"))


def test_the_norm_report_is_the_worst_mode():
    gear = pm.examples.eritenel_parker_2009(4)
    method, lam, shapes, mult, pur, bounds, (bad, norm) = _core.gear_modes(
        gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, NORM_TOL)
    norms = np.einsum("ij,i,ij->j", shapes, np.diag(gear.mass_matrix()), shapes)
    assert abs(norm - 1.0) == pytest.approx(np.abs(norms - 1.0).max(), abs=1e-15)
    assert abs(norm - 1.0) <= NORM_TOL
    # a tolerance no shape meets: the solver's shapes come back, not canonicalized
    out = _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, -1.0)
    assert out[3] is None and out[4] is None


def test_bad_arguments_name_themselves():
    gear = pm.examples.eritenel_parker_2009(4)
    with pytest.raises(ValueError, match="method: must be"):
        _core.gear_modes(gear.planets, gear._counts, gear._params, "fast", None, DEFAULT_RTOL, NORM_TOL)
    with pytest.raises(ValueError, match="rtol: must be >= 0, got -1"):
        _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, -1.0, NORM_TOL)
    with pytest.raises(ValueError, match="method: must be"):
        gear.modes("dense")
