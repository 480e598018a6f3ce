"""The structured solver (Section 3.3: three small problems) against the dense solve.

A dense solve resolves eigenvalues to about 1e-13 max|lambda| (absolute) and a mode
to about 1e-13 max|lambda| / gap, so every comparison carries that allowance on top
of its relative tolerance ("where conditioning allows").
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
from test_classify import assert_eigenpairs, asymmetric_tuned_configs

EPS_DENSE = 1e-13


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
        lam, _, codes = _core.solve_structured(gear.planets, gear._counts, gear._params, True)
        modes = gear.modes("structured")
        np.testing.assert_array_equal(lam, modes.eigenvalues)
        assert [TYPES[c] for c in codes] == modes.types
        assert list(codes).count(0) == 12 and list(codes).count(1) == 24
        assert list(codes).count(2) == 6 * (planets - 3)


@pytest.mark.parametrize("planets", [3, 4, 5, 7])
def test_auto_is_the_accurate_path_and_structured_agrees_within_its_bound(planets):
    gear = pm.examples.eritenel_parker_2009(planets)
    assert gear.is_tuned()
    auto = gear.modes()
    assert auto.method == "full"
    struct = gear.modes("structured")
    assert struct.method == "structured"
    np.testing.assert_allclose(struct.frequencies_hz, auto.frequencies_hz, rtol=1e-10,
                               atol=1e-9 * auto.frequencies_hz.max())
    # the structured (fast-path) eigenvalues are within their stated bound of the accurate ones
    rel = np.abs(struct.eigenvalues - auto.eigenvalues) / auto.eigenvalues
    assert np.all(rel <= 4 * len(rel) * struct.error_bounds)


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
