"""`gear.modes()` through one core call (`_core.gear_modes`): the same modes as the separate
solve followed by the canonical basis of `classify.canonical_modes` (bit for bit on the
full path; on the structured path, whose canonical basis is computed on the solve's
factors, the same eigenvalues, bounds, multiplicities and types bit for bit and the shapes
and purities to round-off), the solver chosen by the documented rule, and the numpy type
split where a group is of several types."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import planetmodes as pm
from gear_strategies import gear_configs
from planetmodes import _core, classify
from planetmodes.classify import CLASS_NAMES, DEFAULT_MIN_PURITY, DEFAULT_RTOL
from planetmodes.modes import NORM_TOL, Modes


def _separate(gear, method):
    """The modes by the separate calls: the solver's raw shapes, then `Modes` canonicalizing them."""
    if method == "structured":
        lam, shapes, _types, _n_zero, bounds = _core.solve_structured(gear.planets, gear._counts, gear._params, True)
    else:
        lam, shapes, _n_zero, bounds = _core.solve_factored(gear.planets, gear._counts, gear._params, True,
                                                            gear._held)
    return Modes(gear, lam, shapes, method, error_bounds=bounds)


# The structured path's canonical basis on the solve's factors against the dense rule on
# the expanded shapes: the same arithmetic up to the order of its sums (shapes, relative
# to the largest entry) and the unit purities of whole eigenspaces against their dense
# evaluation (round-off: the dense one is 1 - O(eps), the others O(eps^2)).
SHAPES_RTOL = 1e-12
PURITY_ATOL = 1e-13


def _assert_identical(got, want):
    assert got.method == want.method
    for name in ("eigenvalues", "multiplicity", "error_bounds"):
        a, b = getattr(got, name), getattr(want, name)
        assert a.shape == b.shape and np.array_equal(a, b), name
    assert got.shapes.shape == want.shapes.shape
    if got.method == "structured":
        scale = np.abs(want.shapes).max(initial=0.0)
        np.testing.assert_allclose(got.shapes, want.shapes, rtol=0, atol=SHAPES_RTOL * scale)
        np.testing.assert_allclose(got.type_purities(), want.type_purities(), rtol=0, atol=PURITY_ATOL)
    else:
        assert np.array_equal(got.shapes, want.shapes)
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
    method, lam, shapes, mult, pur, bounds, (bad, norm), classes = _core.gear_modes(
        gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, NORM_TOL)
    norms = np.einsum("ij,i,ij->j", shapes, np.diag(gear.mass_matrix()), shapes)
    assert abs(norm - 1.0) == pytest.approx(np.abs(norms - 1.0).max(), abs=1e-15)
    assert abs(norm - 1.0) <= NORM_TOL
    # a tolerance no shape meets: the solver's shapes come back, not canonicalized
    assert classes is None   # not asked for
    assert not pur.flags.writeable and not gear.modes()._purities.flags.writeable   # kept by Modes as they are
    out = _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, -1.0,
                           (DEFAULT_MIN_PURITY, CLASS_NAMES))
    assert out[3] is None and out[4] is None and out[7] is None


def _m_norm2_fixed_order(x, m):
    """The core's squared M-norm of one column: eight partial sums over chunks of eight
    rows (the remainder into the first lanes), combined as ((0+4)+(1+5))+((2+6)+(3+7))."""
    acc = np.zeros(8)
    body = len(x) - len(x) % 8
    for at in range(0, body, 8):
        acc = acc + (x[at:at + 8] * x[at:at + 8]) * m[at:at + 8]
    rest = len(x) - body
    acc[:rest] = acc[:rest] + (x[body:] * x[body:]) * m[body:]
    return ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))


@pytest.mark.parametrize("planets, mistune", [(4, False), (4, True), (5, False), (12, False)])
def test_the_norm_report_is_the_fixed_order_rule_bit_for_bit(planets, mistune):
    # the worst mode and its squared M-norm are those of the documented sums (the core
    # forms four columns' sums side by side: the same bits as one column at a time), on
    # the solver's shapes (norm_tol -1: not canonicalized)
    gear = pm.examples.eritenel_parker_2009(min(planets, 4))
    if planets > 4:
        cfg = gear.to_dict()
        cfg["planets"] = planets
        cfg.pop("planet_angles_deg", None)
        cfg["sun"]["base_radius"] *= 2.5
        cfg["ring"]["base_radius"] = cfg["sun"]["base_radius"] + 0.032
        gear = pm.PlanetaryGear.from_dict(cfg)
    if mistune:
        gear = gear.replace({"sun_mesh.stiffness@1": 1.3 * gear.to_dict()["sun_mesh"]["stiffness"]})
    out = _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, -1.0)
    shapes, (bad, norm) = out[2], out[6]
    assert out[0] == ("full" if mistune else "structured") and out[3] is None
    m = _core.mass_diagonal(gear.planets, gear._counts, gear._params)
    norms = [_m_norm2_fixed_order(shapes[:, j], m) for j in range(shapes.shape[1])]
    want = (0, 1.0)
    for j, v in enumerate(norms):
        if abs(v - 1.0) > abs(want[1] - 1.0):
            want = (j, v)
    assert bad == want[0] and norm == want[1]
    assert abs(norm - 1.0) <= NORM_TOL


@pytest.mark.parametrize("mistune", [False, True])
@pytest.mark.parametrize("min_purity", [0.0, 0.9, 0.999999, 1.0])
def test_the_cores_types_are_classify_of_its_purities(mistune, min_purity):
    # the types `Modes` takes from the core are `classify.classify` (the readable numpy
    # rule) of the purities it returns, at every threshold (1.0: the mistuned gear's modes,
    # of purities below 1, "mixed"; the tuned gear's structured purities are exactly 1)
    gear = pm.examples.eritenel_parker_2009(4)
    if mistune:
        gear = gear.replace({"sun_mesh.stiffness@1": 1.3 * gear.to_dict()["sun_mesh"]["stiffness"]})
    out = _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, NORM_TOL,
                           (min_purity, CLASS_NAMES))
    types, purity, best = out[7]
    want = classify.classify(gear, out[2], min_purity, out[4])
    assert types == want[0] and best == want[2]
    assert purity.dtype == np.float64 and np.array_equal(purity, want[1])
    # the strings are the schema's own objects (one source of the names)
    assert all(any(t is name for name in CLASS_NAMES) for t in types + best)
    if min_purity == 1.0:
        assert ("mixed" in types) == mistune
    # and the Modes of the default path carry the default threshold's
    if min_purity == DEFAULT_MIN_PURITY:
        modes = gear.modes()
        assert modes.types == types and modes.best_types == best and np.array_equal(modes.purity, purity)


def test_bad_arguments_name_themselves():
    gear = pm.examples.eritenel_parker_2009(4)
    with pytest.raises(ValueError, match="method: must be"):
        _core.gear_modes(gear.planets, gear._counts, gear._params, "fast", None, DEFAULT_RTOL, NORM_TOL)
    with pytest.raises(ValueError, match="rtol: must be >= 0, got -1"):
        _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, -1.0, NORM_TOL)
    with pytest.raises(ValueError, match=r"min_purity: must be in \[0, 1\], got 1.5"):
        _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, NORM_TOL,
                         (1.5, CLASS_NAMES))
    with pytest.raises(ValueError, match="names: expected 4 type names"):
        _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, NORM_TOL,
                         (0.9, CLASS_NAMES[:3]))
    with pytest.raises(ValueError, match="method: must be"):
        gear.modes("dense")


def _equally_spaced(planets, **edits):
    """The example gear with `planets` equally spaced planets (sun and ring widened beyond
    the example's room, as the benches do), with `edits` applied to its config."""
    cfg = pm.examples.eritenel_parker_2009_config(planets=min(planets, pm.examples.max_planets()))
    cfg["planets"] = planets
    cfg.pop("planet_angles_deg", None)
    if planets > pm.examples.max_planets():
        rp = 0.016
        rs = 1.15 * rp * (1.0 / np.sin(np.pi / planets) - 1.0)
        cfg["sun"]["base_radius"] = rs
        cfg["ring"]["base_radius"] = rs + 2 * rp
    cfg.update(edits)
    return pm.PlanetaryGear.from_dict(cfg)


@pytest.mark.parametrize("planets", [4, 5, 8, 12])
def test_structured_canonical_basis_is_the_numpy_rule(planets):
    # the canonical basis on the structured solve's factors (planet-mode groups of p - 3
    # modes pivoted on their pattern block, unit purities) against the readable numpy
    # definitions on the expanded shapes of the same solve
    gear = _equally_spaced(planets)
    got = gear.modes()
    assert got.method == "structured"
    lam, shapes, *_ = _core.solve_structured(gear.planets, gear._counts, gear._params, True)
    q, mult = classify.canonical_shapes_reference(gear, lam, shapes)
    assert np.array_equal(got.multiplicity, mult)
    assert (mult == max(planets - 3, 2)).any()
    np.testing.assert_allclose(got.shapes, q, rtol=0, atol=SHAPES_RTOL * np.abs(q).max())
    np.testing.assert_allclose(got.type_purities(), classify.type_purities_reference(gear, q), rtol=0,
                               atol=PURITY_ATOL)
    # M-orthonormal, and each mode of one type
    m = np.diag(gear.mass_matrix())
    np.testing.assert_allclose(got.shapes.T @ (m[:, None] * got.shapes), np.eye(len(lam)), rtol=0, atol=1e-12)
    assert set(np.unique(got.type_purities())) <= {0.0, 1.0}


def test_structured_groups_of_several_types_are_declined():
    # a spur gear: RA and planet-mode eigenvalues coincide (groups of several types), so
    # the one call declines them (q unchanged) and Python's type split runs, as on the
    # full path
    gear = _equally_spaced(5, helix_angle_deg=0.0)
    got = gear.modes()
    assert got.method == "structured"
    out = _core.gear_modes(gear.planets, gear._counts, gear._params, "auto", None, DEFAULT_RTOL, NORM_TOL)
    assert out[0] == "structured" and out[3] is None and out[4] is None
    # declined: the solver's shapes come back as the separate solve gives them
    lam, shapes, *_ = _core.solve_structured(gear.planets, gear._counts, gear._params, True)
    assert np.array_equal(out[1], lam) and np.array_equal(out[2], shapes)
    _assert_identical(got, _separate(gear, "structured"))
