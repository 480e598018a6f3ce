"""The Rust tracking (`_core.track`, behind `track_modes` and the sweep, and the batch
engine's tracking behind the Monte Carlo) against the scipy-based reference
(`reference_tracking.py`): the same total subspace score always, and the same permutation
where the optimum is unique; the Monte Carlo order equals `track_modes` on the same samples."""

import copy
import itertools
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

import planetmodes as pm
from planetmodes import _core
from planetmodes.studies.batch import solve_slots
from planetmodes.studies.montecarlo import _tracking_nominal
from planetmodes.studies.paths import resolve_path
from planetmodes.tracking import group_labels, mac_matrix, track_modes
from reference_tracking import reference_track


def _random_case(rng, n_modes, dofs, na=None):
    """Random shapes (not orthogonal), masses, and eigenvalues of b with repeated values."""
    na = n_modes if na is None else na
    qa = rng.standard_normal((dofs, na))
    qb = rng.standard_normal((dofs, n_modes))
    m = rng.uniform(0.5, 2.0, dofs)
    # a few distinct values, so that b has groups of several sizes, in shuffled order
    lam = rng.choice(rng.uniform(1.0, 10.0, max(1, n_modes // 2)), n_modes)
    return qa, qb, m, lam


def _total(score, perm):
    return float(score[np.arange(len(perm)), perm].sum())


def _unique_optimum(score, mac, labels):
    """The optimal permutation if it is unique by a margin of 1e-9 (both stages), else None."""
    n = score.shape[0]
    perms = np.array(list(itertools.permutations(range(n))))
    totals = score[np.arange(n), perms].sum(axis=1)
    near = perms[totals >= totals.max() - 1e-9]
    groups = labels[near]
    if not np.all(groups == groups[0]):
        return None  # two group assignments are (nearly) optimal
    macs = mac[np.arange(n), near].sum(axis=1)
    best = near[macs >= macs.max() - 1e-9]
    return best[0] if len(best) == 1 else None


def test_small_random_cases_match_the_reference_and_brute_force():
    rng = np.random.default_rng(2024)
    unique = 0
    for case in range(200):
        n = 1 + case % 6
        qa, qb, m, lam = _random_case(rng, n, n + case % 3)
        labels = group_labels(lam)
        perm, mac = _core.track(qa, qb, m, labels)
        ref, ref_mac, score = reference_track(qa, qb, m, lam)
        assert np.array_equal(np.sort(perm), np.arange(n))
        assert _total(score, perm) == pytest.approx(_total(score, ref), rel=1e-12, abs=1e-12), f"case {case}"
        np.testing.assert_allclose(np.sort(mac), np.sort(ref_mac), atol=1e-12)
        want = _unique_optimum(score, mac_matrix(qa, qb, m), np.asarray(labels))
        if want is not None:
            unique += 1
            assert np.array_equal(perm, want), f"case {case}: {perm} vs brute force {want}"
            assert np.array_equal(perm, ref), f"case {case}: {perm} vs reference {ref}"
    assert unique > 100


@pytest.mark.parametrize("seed", range(6))
def test_larger_random_cases_match_the_reference(seed):
    # continuous random data: the optimum is unique (no ties) for these fixed seeds
    rng = np.random.default_rng(seed)
    n = 10 + 7 * seed
    qa, qb, m, lam = _random_case(rng, n, n + 3)
    perm, mac = _core.track(qa, qb, m, group_labels(lam))
    ref, ref_mac, score = reference_track(qa, qb, m, lam)
    assert _total(score, perm) == pytest.approx(_total(score, ref), rel=1e-12)
    assert np.array_equal(perm, ref)
    np.testing.assert_allclose(mac, ref_mac, atol=1e-12)


def test_rectangular_cases_reach_the_reference_total():
    # fewer modes than targets: the same total subspace score (which member of a group a
    # mode gets may differ: the reference only reorders the members its first stage took)
    rng = np.random.default_rng(7)
    for case in range(40):
        nb = 2 + case % 8
        na = 1 + case % nb
        qa, qb, m, lam = _random_case(rng, nb, nb + 1, na=na)
        perm, mac = _core.track(qa, qb, m, group_labels(lam))
        ref, ref_mac, score = reference_track(qa, qb, m, lam)
        assert len(set(perm.tolist())) == na
        assert _total(score, perm) == pytest.approx(_total(score, ref), rel=1e-12, abs=1e-12)


def _gear_modes(planets, scale=None, mistune=None):
    cfg = copy.deepcopy(pm.examples.eritenel_parker_2009_config(planets))
    if scale is not None:
        table, key, factor = scale
        cfg[table][key] *= factor
    if mistune is not None:
        cfg["planet_overrides"] = [{"planet": 2, "sun_mesh": {"stiffness": cfg["sun_mesh"]["stiffness"] * mistune}}]
    return pm.PlanetaryGear.from_dict(cfg).modes()


@pytest.mark.parametrize("planets, scale, mistune", [
    (3, ("ring_mesh", "stiffness", 1.3), None),
    (4, None, 1.1),
    (5, ("sun_mesh", "stiffness", 0.7), 1.3),
    (6, None, 2.0),
    (7, ("ring_mesh", "stiffness", 3.0), None),
])
def test_gear_cases_match_the_reference(planets, scale, mistune):
    # nominal modes (degenerate groups) against perturbed gears, in both directions,
    # through the public track_modes
    a = _gear_modes(planets)
    b = _gear_modes(planets, scale, mistune)
    for x, y in ((a, b), (b, a)):
        res = track_modes(x, y)
        m = 0.5 * (np.diag(x.gear.mass_matrix()) + np.diag(y.gear.mass_matrix()))
        ref, ref_mac, score = reference_track(x.shapes, y.shapes, m, y.eigenvalues)
        assert _total(score, res.permutation) == pytest.approx(_total(score, ref), rel=1e-12)
        assert np.array_equal(res.permutation, ref)
        np.testing.assert_allclose(res.mac, ref_mac, atol=1e-12)


def test_sweep_tracking_matches_the_reference_chain():
    # the sweep's point-to-point chain, redone with the reference
    gear = pm.examples.eritenel_parker_2009(4)
    k = 22.3e9 * np.linspace(0.5, 2.0, 9)
    res = pm.sweep(gear, "ring_mesh.stiffness", k)
    targets = resolve_path(gear, "ring_mesh.stiffness")  # one per planet
    raw = solve_slots(gear, targets, np.repeat(k[:, None], len(targets), axis=1), shapes=True)
    m = np.diag(gear.mass_matrix())
    order = np.arange(gear.n_dof)
    for p in range(1, len(k)):
        perm, _, _ = reference_track(raw.shapes[p - 1], raw.shapes[p], m, raw.eigenvalues[p])
        order = perm[order]
        assert np.array_equal(res.order[p], order), f"point {p}"


@pytest.mark.parametrize("planets", [4, 5])
def test_monte_carlo_order_is_track_modes_on_the_same_samples(planets):
    # mistuned meshes (split pairs, modes leaving their groups) and one exact copy of the
    # nominal gear: the batch engine's order is track_modes of each sample (its raw
    # solver shapes) against the nominal the Monte Carlo tracks against (stiffness only:
    # one mass matrix, so both use the same MAC)
    gear = pm.examples.eritenel_parker_2009(planets)
    study = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                 pm.Normal("ring_mesh.stiffness", rel_std=0.3, per_planet=True)], 40, seed=3)
    res = study.run(threads=2, progress=False)
    values = study.draw(0, study.samples)[res.sample_index]
    values = np.vstack([values, study.nominal_values])
    raw = solve_slots(gear, study.targets, values, shapes=True)
    nominal = _tracking_nominal(study)
    nominal_modes = SimpleNamespace(gear=gear, shapes=nominal.shapes, eigenvalues=nominal.eigenvalues)
    batch = solve_slots(gear, study.targets, values, track=nominal)
    assert np.array_equal(batch.order[:-1], res.order)
    moved = 0
    for s in range(len(values)):
        sample = SimpleNamespace(gear=gear, shapes=raw.shapes[s], eigenvalues=raw.eigenvalues[s])
        t = track_modes(sample, nominal_modes)
        assert np.array_equal(batch.order[s], np.argsort(t.permutation)), f"sample {s}"
        np.testing.assert_allclose(batch.mac[s], t.mac[batch.order[s]], atol=1e-12)
        moved += int(np.any(t.permutation != np.arange(gear.n_dof)))
    assert moved > 10, "the mistuning reorders modes"
    assert np.array_equal(batch.order[-1], np.arange(gear.n_dof))


def test_tracking_needs_no_scipy_optimize():
    # a fresh interpreter in which scipy.optimize cannot be imported
    code = (
        "import sys; sys.modules['scipy.optimize'] = None\n"
        "import numpy as np, planetmodes as pm\n"
        "a = pm.examples.eritenel_parker_2009(4).modes()\n"
        "assert np.array_equal(pm.track_modes(a, a).permutation, np.arange(len(a)))\n"
        "r = pm.sweep(pm.examples.eritenel_parker_2009(4), 'ring_mesh.stiffness', [2e10, 2.2e10, 2.4e10])\n"
        "assert r.order.shape == (3, len(a))\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_core_track_errors_name_the_argument():
    q = np.eye(3)
    with pytest.raises(ValueError, match=r"shapes_b: expected 3 rows"):
        _core.track(q, np.eye(4), np.ones(3), [0, 1, 2, 3])
    with pytest.raises(ValueError, match=r"mass: expected a \(3,\)"):
        _core.track(q, q, np.ones(2), [0, 1, 2])
    with pytest.raises(ValueError, match=r"shapes_a: 3 modes cannot each get a distinct one of the 2"):
        _core.track(q, q[:, :2], np.ones(3), [0, 1])
    with pytest.raises(_core.SolveError, match=r"shapes_a\[1, 2\]"):
        bad = q.copy()
        bad[1, 2] = np.nan
        _core.track(bad, q, np.ones(3), [0, 1, 2])
    with pytest.raises(ValueError, match=r"group_of\[2\]: must be below 3, got 3"):
        _core.track(q, q, np.ones(3), [0, 1, 3])
    # any memory order and dtype; empty input
    perm, mac = _core.track(np.asfortranarray(q[:, ::-1]), q.astype(np.float32), [1, 2, 3], [0, 1, 2])
    assert perm.tolist() == [2, 1, 0] and perm.dtype == np.int64
    np.testing.assert_allclose(mac, 1.0)
    perm, mac = _core.track(np.zeros((3, 0)), q, np.ones(3), [0, 1, 2])
    assert perm.shape == (0,) and mac.shape == (0,)


def test_group_labels_follow_sorted_eigenvalues():
    lam = np.array([5.0, 1.0, 5.0 * (1 + 1e-12), 3.0, 1.0])
    assert group_labels(lam) == [2, 0, 2, 1, 0]
    assert group_labels(lam, rtol=0.0) == [2, 0, 3, 1, 0]
    assert group_labels([]) == []
    # track_modes uses them: a shuffled copy of b with its groups
    modes = pm.examples.eritenel_parker_2009(4).modes()
    perm = np.random.default_rng(0).permutation(len(modes))
    other = SimpleNamespace(gear=modes.gear, shapes=modes.shapes[:, perm], eigenvalues=modes.eigenvalues[perm])
    assert np.array_equal(track_modes(modes, other).permutation, np.argsort(perm))
