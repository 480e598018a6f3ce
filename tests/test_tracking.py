"""Mode tracking by the mass-weighted MAC (`planetmodes.tracking`)."""

from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planetmodes as pm
from gear_strategies import gear_configs
from planetmodes.classify import degenerate_groups
from planetmodes.tracking import AMBIGUOUS_MAC, TrackResult, mac_matrix, track_modes


def _shuffled(modes, perm, shapes=None):
    """A modes-like object whose mode j is mode perm[j] of `modes` (no re-sorting,
    no canonicalization: `Modes` itself would sort and re-canonicalize)."""
    q = modes.shapes if shapes is None else shapes
    return SimpleNamespace(gear=modes.gear, shapes=q[:, perm], eigenvalues=modes.eigenvalues[perm])


def _rotate_in_groups(modes, rng):
    q = modes.shapes.copy()
    for g in degenerate_groups(modes.eigenvalues, modes.rtol):
        o, _ = np.linalg.qr(rng.standard_normal((len(g), len(g))))
        q[:, g] = q[:, g] @ o
    return q


@settings(max_examples=30, deadline=None)
@given(gear_configs(min_planets=1, max_planets=8), st.integers(0, 2**32 - 1))
def test_shuffled_copy_is_matched_back_exactly(cfg, seed):
    modes = pm.PlanetaryGear.from_dict(cfg).modes()
    n = len(modes)
    perm = np.random.default_rng(seed).permutation(n)
    shuffled = _shuffled(modes, perm)
    # sorted -> shuffled: mode i of `modes` sits at position argsort(perm)[i]
    res = track_modes(modes, shuffled)
    assert isinstance(res, TrackResult)
    assert np.array_equal(res.permutation, np.argsort(perm))
    np.testing.assert_allclose(res.mac, 1.0, atol=1e-9)
    assert not res.ambiguous.any()
    # shuffled -> sorted: position j holds mode perm[j] (degenerate members included)
    back = track_modes(shuffled, modes)
    assert np.array_equal(back.permutation, perm)
    np.testing.assert_allclose(back.mac, 1.0, atol=1e-9)
    # identity
    assert np.array_equal(track_modes(modes, modes).permutation, np.arange(n))


@settings(max_examples=25, deadline=None)
@given(gear_configs(min_planets=3, max_planets=9, tuned=True, equal_spacing=True, overrides=False),
       st.integers(0, 2**32 - 1))
def test_rotated_and_shuffled_groups_match_as_subspaces(cfg, seed):
    # another basis inside every degenerate group and a shuffled order: every mode still
    # lands in its own group with subspace MAC 1 (groups found on sorted eigenvalues)
    modes = pm.PlanetaryGear.from_dict(cfg).modes()
    rng = np.random.default_rng(seed)
    perm = rng.permutation(len(modes))
    other = _shuffled(modes, perm, shapes=_rotate_in_groups(modes, rng))
    res = track_modes(modes, other)
    position = np.argsort(perm)
    for g in degenerate_groups(modes.eigenvalues, modes.rtol):
        assert np.array_equal(np.sort(res.permutation[g]), np.sort(position[g]))
    np.testing.assert_allclose(res.mac, 1.0, atol=1e-9)
    assert not res.ambiguous.any()
    assert np.array_equal(np.sort(res.permutation), np.arange(len(modes)))


def _stepped(planets, path_scale):
    cfg = pm.examples.eritenel_parker_2009_config(planets)
    a = pm.PlanetaryGear.from_dict(copy.deepcopy(cfg)).modes()
    table, key, factor = path_scale
    cfg[table][key] *= factor
    return a, pm.PlanetaryGear.from_dict(cfg).modes()


@pytest.mark.parametrize("planets", [3, 4, 5, 7])
def test_small_step_tracks_through_tt_pairs(planets):
    a, b = _stepped(planets, ("ring_mesh", "stiffness", 1.001))
    assert not np.array_equal(a.eigenvalues, b.eigenvalues)
    res = track_modes(a, b)
    assert np.all(res.mac > 0.999) and not res.ambiguous.any()
    pairs = [g for g in degenerate_groups(a.eigenvalues) if all(a.types[i] == "translational-tilting" for i in g)]
    assert len(pairs) == 12 and all(len(g) == 2 for g in pairs)
    for g in degenerate_groups(a.eigenvalues):
        # both members of a pair (any group) map into the corresponding group of b
        assert np.array_equal(np.sort(res.permutation[g]), g)
        assert all(b.types[j] == a.types[i] for i, j in zip(g, res.permutation[g]))
    # the tracked modes are close in frequency
    f_a, f_b = a.frequencies_hz, b.frequencies_hz[res.permutation]
    assert np.all(np.abs(f_b - f_a) <= 1e-3 * f_a + 1e-9)


@pytest.mark.parametrize("planets", [3, 4])
def test_tuned_pair_tracks_onto_its_split_pair(planets):
    # mistuning splits each TT pair: both members of a tuned pair go to the two split
    # modes, and their MACs with those two modes add up to ~1
    a = pm.examples.eritenel_parker_2009(planets).modes()
    cfg = pm.examples.eritenel_parker_2009_config(planets)
    cfg["planet_overrides"] = [{"planet": 2, "sun_mesh": {"stiffness": cfg["sun_mesh"]["stiffness"] * 1.1}}]
    b = pm.PlanetaryGear.from_dict(cfg).modes()
    res = track_modes(a, b)
    mac = mac_matrix(a.shapes, b.shapes, np.diag(a.gear.mass_matrix()))
    for g in degenerate_groups(a.eigenvalues):
        if a.types[g[0]] != "translational-tilting":
            continue
        assert np.array_equal(np.sort(res.permutation[g]), g)
        assert np.all(b.multiplicity[g] == 1)
        np.testing.assert_allclose(mac[np.ix_(g, g)].sum(axis=1), 1.0, atol=0.05)


def test_mac_matrix_properties():
    modes = pm.examples.eritenel_parker_2009(4).modes()
    m = np.diag(modes.gear.mass_matrix())
    q = modes.shapes
    mac = mac_matrix(q, q, m)
    assert mac.shape == (len(modes), len(modes))
    np.testing.assert_allclose(mac, np.eye(len(modes)), atol=1e-12)   # M-orthonormal
    # scale and sign invariant, values in [0, 1], symmetric in its arguments
    scaled = mac_matrix(-3.0 * q[:, :5], 0.5 * q[:, 3:9], m)
    np.testing.assert_allclose(scaled, mac[:5, 3:9], atol=1e-12)
    rng = np.random.default_rng(0)
    x, y = rng.standard_normal((len(m), 4)), rng.standard_normal((len(m), 6))
    r = mac_matrix(x, y, m)
    assert np.all((r >= 0) & (r <= 1 + 1e-12))
    np.testing.assert_allclose(r, mac_matrix(y, x, m).T)
    # by hand
    i, j = 1, 2
    expect = (x[:, i] @ (m * y[:, j])) ** 2 / ((x[:, i] @ (m * x[:, i])) * (y[:, j] @ (m * y[:, j])))
    assert r[i, j] == pytest.approx(expect, rel=1e-12)
    # a zero column gives 0, not NaN
    z = mac_matrix(np.zeros((len(m), 1)), y, m)
    assert np.all(z == 0)


def test_ambiguous_flag_for_an_unrelated_basis():
    # tracking against a random (M-orthonormal) basis: low MACs get flagged
    modes = pm.examples.eritenel_parker_2009(4).modes()
    m = np.diag(modes.gear.mass_matrix())
    rng = np.random.default_rng(1)
    o, _ = np.linalg.qr(rng.standard_normal((len(m), len(m))))
    other = SimpleNamespace(gear=modes.gear, shapes=modes.shapes @ o, eigenvalues=modes.eigenvalues)
    res = track_modes(modes, other)
    assert np.array_equal(np.sort(res.permutation), np.arange(len(m)))
    assert res.ambiguous.any()
    assert np.array_equal(res.ambiguous, res.mac < AMBIGUOUS_MAC)
    assert np.all((res.mac >= 0) & (res.mac <= 1))


def test_dof_mismatch_raises():
    a = pm.examples.eritenel_parker_2009(4).modes()
    b = pm.examples.eritenel_parker_2009(5).modes()
    with pytest.raises(ValueError, match="modes_b"):
        track_modes(a, b)


def test_track_stack_equals_track_pair_by_pair():
    from planetmodes.classify import group_ids

    gear = pm.examples.eritenel_parker_2009(4)
    res = pm.solve_batch(gear, "sun_mesh.stiffness@1", np.linspace(3e9, 9e9, 6)[:, None], shapes=True)
    m = np.diag(gear.mass_matrix())
    a, b = res.shapes[:-1], res.shapes[1:]
    labels = group_ids(res.eigenvalues[1:])
    rows = lambda q: np.ascontiguousarray(q.transpose(0, 2, 1))  # noqa: E731  each mode a row
    perm, mac = pm._core.track_stack(rows(a), rows(b), m, labels, threads=2)
    for s in range(len(a)):
        p, c = pm._core.track(a[s], b[s], m, labels[s].tolist())
        assert np.array_equal(perm[s], p) and np.array_equal(mac[s], c)
    with pytest.raises(ValueError, match="group_of: expected shape"):
        pm._core.track_stack(rows(a), rows(b), m, labels[:2])
    bad = labels.copy()
    bad[2, 0] = 99
    with pytest.raises(ValueError, match="pair 2 of the stack"):
        pm._core.track_stack(rows(a), rows(b), m, bad)
