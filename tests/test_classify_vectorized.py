"""The classification at solver speed equals its readable definition.

`classify.canonical_shapes` (all groups at once, purities from the batch engine's Rust
code) against `classify.canonical_shapes_reference` (one group, one vector at a time) and
`classify.type_purities` (Rust) against `classify.type_purities_reference` (numpy), on
tuned, mistuned, unequally spaced, spur (accidental degeneracies across types) and held
gears; and the single-gear path against the batch path: one rule, the same types and
purities.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planetmodes as pm
from gear_strategies import gear_configs
from planetmodes import classify
from planetmodes.schema import SPLIT_TOL, TYPES
from planetmodes.studies.paths import nominal_value, resolve_path


def _shuffled_basis(modes, rng):
    """The modes' shapes with every degenerate group turned by a random rotation and every
    column's sign flipped at random: the same eigenspaces in another basis."""
    q = modes.shapes.copy()
    for g in classify.degenerate_groups(modes.eigenvalues, modes.rtol):
        rot, _ = np.linalg.qr(rng.standard_normal((len(g), len(g))))
        q[:, g] = q[:, g] @ rot
    return q * rng.choice([-1.0, 1.0], q.shape[1])


def _assert_same_as_reference(gear, modes, seed):
    rng = np.random.default_rng(seed)
    q = _shuffled_basis(modes, rng)
    got, mult = classify.canonical_shapes(gear, modes.eigenvalues, q)
    want, mult_ref = classify.canonical_shapes_reference(gear, modes.eigenvalues, q)
    assert np.array_equal(mult, mult_ref)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.abs(want).max())
    # the two pseudo-inverses of the pattern Grams (an eigen-decomposition in Rust, an SVD
    # in numpy) round differently where a Gram is nearly singular (two planets nearly
    # opposite: the TT pattern [cos, sin] nearly of rank 1), by about eps times its
    # condition number
    tol = _pattern_tol(gear)
    pur = classify.type_purities(gear, got)
    np.testing.assert_allclose(pur, classify.type_purities_reference(gear, got), rtol=0, atol=tol)
    # what Modes keeps is what classify would compute from its shapes
    np.testing.assert_allclose(modes.type_purities(), classify.type_purities_reference(gear, modes.shapes),
                               rtol=0, atol=tol)


def _pattern_tol(gear) -> float:
    """1e-10, or 100 eps times the condition number of the TT pattern Gram B^T B
    (B = [cos a_i, sin a_i], its eigenvalues above the pseudo-inverse's cutoff) when larger."""
    a = np.asarray(gear.planet_angles_rad)
    b = np.stack([np.cos(a), np.sin(a)], axis=1)
    s = np.linalg.eigvalsh(b.T @ b)
    kept = s[s > 1e-12 * s.max()]
    return max(1e-10, 100 * np.finfo(float).eps * s.max() / kept.min())


@settings(max_examples=25, deadline=None)
@given(gear_configs(min_planets=1, max_planets=8, tuned=False, equal_spacing=False, overrides=True),
       st.integers(0, 2**32 - 1))
def test_mistuned_gears_match_the_reference(cfg, seed):
    gear = pm.PlanetaryGear.from_dict(cfg)
    _assert_same_as_reference(gear, gear.modes(), seed)


@settings(max_examples=20, deadline=None)
@given(gear_configs(min_planets=3, max_planets=9, tuned=True, equal_spacing=True), st.integers(0, 2**32 - 1))
def test_tuned_gears_match_the_reference(cfg, seed):
    gear = pm.PlanetaryGear.from_dict(cfg)
    for method in ("full", "structured"):
        _assert_same_as_reference(gear, gear.modes(method), seed)


@pytest.mark.parametrize("planets", [4, 5, 6])
def test_groups_of_several_types_match_the_reference(planets):
    cfg = pm.examples.eritenel_parker_2009_config(planets)
    cfg["helix_angle_deg"] = 0.0            # spur: RA and P modes share eigenvalues
    gear = pm.PlanetaryGear.from_dict(cfg)
    modes = gear.modes("full")
    mixed = [g for g in classify.degenerate_groups(modes.eigenvalues)
             if len({modes.types[i] for i in g}) > 1]
    assert mixed, "expected an accidental degeneracy across types"
    for seed in range(3):
        _assert_same_as_reference(gear, modes, seed)


def test_held_gears_match_the_reference():
    for cfg in (pm.examples.held_ring_config(fixed=True), pm.examples.held_sun_config()):
        gear = pm.PlanetaryGear.from_dict(cfg)
        _assert_same_as_reference(gear, gear.modes(), 7)


@settings(max_examples=20, deadline=None)
@given(st.one_of(gear_configs(min_planets=3, max_planets=9, tuned=True, equal_spacing=True),
                 gear_configs(min_planets=1, max_planets=9, tuned=False, equal_spacing=False, overrides=True)),
       st.integers(0, 2**32 - 1))
def test_core_and_numpy_canonical_bases_agree(cfg, seed):
    # the core's canonical basis (`_core.canonical_modes`) and the numpy path (all groups
    # together) on the same shuffled input: same shapes, multiplicities and purities
    gear = pm.PlanetaryGear.from_dict(cfg)
    modes = gear.modes()
    q = _shuffled_basis(modes, np.random.default_rng(seed))
    core = pm._core.canonical_modes(gear.planet_angles_rad, classify._free_masses(gear), modes.eigenvalues,
                                    q, modes.rtol)
    ref = classify._canonical_modes_numpy(gear, modes.eigenvalues, q, modes.rtol)
    if core is None:   # a group not wholly of one type (by its summed purities, a basis
        # invariant: the core's rule): the numpy path's type split
        pur = classify.type_purities_reference(gear, q)
        assert any(len(g) > 1 and not (pur[g].sum(axis=0) >= len(g) - 0.5 * SPLIT_TOL).any()
                   for g in classify.degenerate_groups(modes.eigenvalues, modes.rtol))
        return
    np.testing.assert_allclose(core[0], ref[0], rtol=0, atol=1e-9 * np.abs(ref[0]).max())
    assert np.array_equal(core[1], ref[1])
    np.testing.assert_allclose(core[2], ref[2], rtol=0, atol=1e-10)


def test_core_canonical_basis_declines_groups_of_several_types():
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["helix_angle_deg"] = 0.0            # spur: RA and P modes share eigenvalues
    gear = pm.PlanetaryGear.from_dict(cfg)
    modes = gear.modes("full")
    assert pm._core.canonical_modes(gear.planet_angles_rad, classify._free_masses(gear), modes.eigenvalues,
                                    modes.shapes, modes.rtol) is None
    # ... and classify takes the numpy path's type split for it
    got = classify.canonical_modes(gear, modes.eigenvalues, modes.shapes)
    want = classify._canonical_modes_numpy(gear, modes.eigenvalues, modes.shapes)
    for a, b in zip(got, want):
        np.testing.assert_array_equal(a, b)


def test_canonical_modes_reject_mismatched_shapes():
    gear = pm.examples.eritenel_parker_2009(4)
    modes = gear.modes()
    with pytest.raises(ValueError, match=r"shapes: expected a \(42, 42\)"):
        pm._core.canonical_modes(gear.planet_angles_rad, classify._free_masses(gear), modes.eigenvalues,
                                 modes.shapes[:, :41], modes.rtol)


def test_type_purities_reject_a_wrong_row_count():
    gear = pm.examples.eritenel_parker_2009(4)
    with pytest.raises(ValueError, match="shapes: expected 42 rows"):
        classify.type_purities(gear, np.zeros((41, 3)))


@settings(max_examples=15, deadline=None)
@given(gear_configs(min_planets=3, max_planets=6, tuned=False, equal_spacing=False, overrides=True))
def test_single_gear_and_batch_give_the_same_types_and_purities(cfg):
    # one rule: the Modes of a gear and the batch engine's row for the same parameters
    gear = pm.PlanetaryGear.from_dict(cfg)
    single = gear.modes(method="fast")
    path = "sun_mesh.stiffness@1"
    value = nominal_value(gear, resolve_path(gear, path)[0])
    res = pm.solve_batch(gear, path, [[value]], purity=True)
    assert np.array_equal(res.eigenvalues[0], single.eigenvalues)
    for g in classify.degenerate_groups(single.eigenvalues, single.rtol):
        if len(g) == 1:   # a lone mode's purity does not depend on the basis
            assert TYPES[res.types[0][g[0]]] == single.best_types[g[0]]
            assert abs(res.purity[0][g[0]] - single.purity[g[0]]) <= 1e-9
        else:             # a group's summed best purity is basis independent when of one type
            # (trace of the type's projector over the group): the batch keeps the solver's
            # basis, Modes the canonical one, so the single vectors' purities may differ
            if len({single.best_types[i] for i in g}) == 1 and single.purity[g].min() > 1 - 1e-9:
                assert {TYPES[c] for c in res.types[0][g]} == {single.best_types[g[0]]}
                assert abs(res.purity[0][g].sum() - single.purity[g].sum()) <= 1e-12 * len(g)
