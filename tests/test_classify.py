"""Mode types of Section 3 (Eqs. 32-37, 83): counts, purity, canonical bases, labels.

The property tests run on random tuned, equally spaced gears with forced axial
asymmetry (Section 3.4: unequal bearings at the two ends, a single bearing, both
bearings on one side, mass centres and mesh centres off the gear plane): the
paper proves the three mode types hold whatever the axial parameters.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planetmodes as pm
from gear_strategies import gear_configs
from planetmodes.classify import (SHORT_CODES, TYPES, canonical_shapes, canonical_type,
                                  classify, degenerate_groups, type_purities)

RA, TT, P = TYPES
PURE = 1.0 - 1e-9
LAYOUTS = ("unequal_ends", "single", "one_side")
CENTRAL = ("sun", "ring", "carrier")

# ---------------------------------------------------------------------------
# strategies: random axial asymmetry on top of gear_configs(tuned, equally spaced)
# ---------------------------------------------------------------------------


def _signed(lo, hi):
    return st.tuples(st.floats(lo, hi), st.sampled_from([-1.0, 1.0])).map(lambda t: t[0] * t[1])


@st.composite
def _bearing(draw, position):
    return {"axial_position": position, "radial": draw(st.floats(1e7, 1e9)),
            "axial": draw(st.floats(1e7, 1e9)), "tilt": draw(st.floats(1e5, 1e8)),
            "torsional": draw(st.sampled_from([0.0, 1e6, 9e10]))}


@st.composite
def bearing_layout(draw, layout):
    """Bearings of one body: "unequal_ends" (one each side of the gear plane, different
    distances and stiffnesses), "single", or "one_side" (two, same side of the plane)."""
    if layout == "unequal_ends":
        la = draw(st.floats(0.005, 0.05))
        a = draw(_bearing(-la))
        b = draw(_bearing(la * draw(st.floats(1.3, 3.0))))
        factor = draw(st.floats(1.5, 4.0))
        for key in ("radial", "axial", "tilt"):
            b[key] = a[key] * factor
        out = [a, b]
    elif layout == "single":
        out = [draw(_bearing(draw(_signed(0.002, 0.05))))]
    else:
        z1 = draw(st.floats(0.005, 0.04))
        z2 = z1 + draw(st.floats(0.005, 0.03))
        side = draw(st.sampled_from([-1.0, 1.0]))
        out = [draw(_bearing(side * z1)), draw(_bearing(side * z2))]
    return out if draw(st.booleans()) else out[::-1]


@st.composite
def asymmetric_tuned_configs(draw, min_planets=3, max_planets=12):
    """A tuned, equally spaced gear whose central members use all three bearing layouts
    (in a random order), planets one of them, and every e and c is non-zero."""
    cfg = draw(gear_configs(min_planets=min_planets, max_planets=max_planets, tuned=True,
                            equal_spacing=True, overrides=False))
    for body, layout in zip(CENTRAL, draw(st.permutations(LAYOUTS))):
        cfg[body]["bearings"] = draw(bearing_layout(layout))
    cfg["planet"]["bearings"] = draw(bearing_layout(draw(st.sampled_from(LAYOUTS))))
    for body in (*CENTRAL, "planet"):
        cfg[body]["mass_center"] = draw(_signed(0.001, 0.01))
    for mesh in ("sun_mesh", "ring_mesh"):
        cfg[mesh]["stiffness_center"] = draw(_signed(0.001, 0.01))
    return copy.deepcopy(cfg)


def _layout_of(bearings):
    z = [b["axial_position"] for b in bearings]
    if len(z) == 1:
        return "single"
    if len(z) == 2 and z[0] * z[1] < 0 and abs(abs(z[0]) - abs(z[1])) > 1e-4:
        stiff = [(b["radial"], b["axial"], b["tilt"]) for b in bearings]
        return "unequal_ends" if stiff[0] != stiff[1] else "other"
    if len(z) == 2 and z[0] * z[1] > 0:
        return "one_side"
    return "other"


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def _rot(v):
    """R of Eq. (34) on the tilt/translation DOFs: (phi, theta, x, y) -> (theta, -phi, y, -x)."""
    return np.array([v[1], -v[0], 0.0, v[4], -v[3], 0.0])


def _tt_pairs(modes):
    """Index pairs (i, i+1) of TT modes forming the only TT pair of their degenerate group."""
    out = []
    for g in degenerate_groups(modes.eigenvalues, modes.rtol):
        tt = [i for i in g if modes.types[i] == TT]
        if len(tt) == 2 and tt[1] == tt[0] + 1:
            out.append((tt[0], tt[1]))
    return out


def assert_eigenpairs(gear, modes, atol=1e-11):
    """Columns are M-orthonormal eigenvectors: the M^-1/2-scaled residual of mode i and
    its Rayleigh quotient are within the spread of its group's eigenvalues (a group
    holds eigenvalues equal to `rtol`) plus `atol` max|lambda|."""
    K, m = gear.stiffness_matrix(), np.diag(gear.mass_matrix())
    Q, lam = modes.shapes, modes.eigenvalues
    np.testing.assert_allclose(Q.T @ (m[:, None] * Q), np.eye(len(lam)), atol=1e-10)
    spread = np.zeros(lam.size)
    for g in degenerate_groups(lam, modes.rtol):
        spread[g] = lam[g].max() - lam[g].min()
    tol = spread + atol * np.abs(lam).max()
    resid = (K @ Q - (m[:, None] * Q) * lam) / np.sqrt(m)[:, None]
    assert np.all(np.linalg.norm(resid, axis=0) <= tol)
    assert np.all(np.abs(np.einsum("ij,ik,kj->j", Q, K, Q) - lam) <= tol)


def _both(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    return gear, [gear.modes(method="full"), gear.modes(method="structured")]


def _runs_of_equal(lam, size, lam_max):
    """True if sorted `lam` splits into consecutive runs of `size` equal values."""
    lam = np.sort(lam)
    if lam.size % size:
        return False
    runs = lam.reshape(-1, size)
    tol = 1e-8 * np.abs(runs).max(axis=1) + 1e-12 * lam_max
    return bool(np.all(runs.max(axis=1) - runs.min(axis=1) <= tol))


# ---------------------------------------------------------------------------
# the strategy really produces the asymmetric cases
# ---------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(asymmetric_tuned_configs())
def test_strategy_forces_axial_asymmetry(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    assert gear.is_tuned()
    layouts = sorted(_layout_of(cfg[b]["bearings"]) for b in CENTRAL)
    assert layouts == sorted(LAYOUTS)
    assert _layout_of(cfg["planet"]["bearings"]) in LAYOUTS
    for body in (*CENTRAL, "planet"):
        assert abs(cfg[body]["mass_center"]) >= 1e-3
    for mesh in ("sun_mesh", "ring_mesh"):
        assert abs(cfg[mesh]["stiffness_center"]) >= 1e-3
    # the resolved gear (what the solver sees) keeps them
    rg = gear.resolved
    assert all(abs(b["mass_center"]) >= 1e-3 for b in rg.bodies)
    assert all(abs(m["stiffness_center"]) >= 1e-3 for m in rg.sun_meshes + rg.ring_meshes)


# ---------------------------------------------------------------------------
# claim 1: counts, multiplicities, purity (both solvers)
# ---------------------------------------------------------------------------


@settings(max_examples=35, deadline=None)
@given(asymmetric_tuned_configs())
def test_three_mode_types_counts_multiplicity_and_purity(cfg):
    gear, both = _both(cfg)
    p = gear.planets
    for modes in both:
        types = modes.types
        assert "mixed" not in types
        assert types == modes.best_types
        assert np.all(modes.purity > PURE), (modes.method, modes.purity.min())
        # pure modes have (almost) no energy in the other two subspaces
        pur = modes.type_purities()
        assert np.all(pur.sum(axis=1) <= 1.0 + 1e-9)
        assert types.count(RA) == 12
        assert types.count(TT) == 24
        assert types.count(P) == 6 * (p - 3)
        lam = modes.eigenvalues
        lam_max = np.abs(lam).max()
        idx = {t: np.array([i for i, x in enumerate(types) if x == t], dtype=int) for t in TYPES}
        # TT: 12 pairs of equal eigenvalues; P: 6 frequencies of multiplicity p - 3
        assert _runs_of_equal(lam[idx[TT]], 2, lam_max)
        if p > 3:
            assert _runs_of_equal(lam[idx[P]], p - 3, lam_max)
        # RA: distinct (rigid-body zeros aside)
        ra = np.sort(lam[idx[RA]])
        ra = ra[ra > 0]
        assert np.all(np.diff(ra) > 1e-8 * ra[1:] + 1e-12 * lam_max)
        # the reported multiplicity is the size of the degenerate group, whose
        # composition is a whole number of each type's multiplet
        for g in degenerate_groups(lam, modes.rtol):
            assert np.all(modes.multiplicity[g] == len(g))
            in_group = [types[i] for i in g]
            assert in_group.count(TT) % 2 == 0
            if p > 3:
                assert in_group.count(P) % (p - 3) == 0
            # modes of a group are ordered RA, TT, P
            ranks = [TYPES.index(t) for t in in_group]
            assert ranks == sorted(ranks)
        single_type = [g for g in degenerate_groups(lam, modes.rtol)
                       if len({types[i] for i in g}) == 1]
        for g in single_type:
            expected = {RA: 1, TT: 2, P: max(p - 3, 1)}[types[g[0]]]
            if lam[g[0]] > 0:
                assert len(g) == expected


@settings(max_examples=30, deadline=None)
@given(asymmetric_tuned_configs())
def test_canonical_shapes_are_m_orthonormal_eigenvectors(cfg):
    gear, both = _both(cfg)
    for modes in both:
        assert_eigenpairs(gear, modes)


# ---------------------------------------------------------------------------
# claim 4: structure of the canonical bases (Eqs. 32-37, 83)
# ---------------------------------------------------------------------------


def _scaled(gear, q):
    """(p + 3, 6) view of one mode scaled by sqrt(m): M-normalized modes have norm 1."""
    m = np.diag(gear.mass_matrix())
    return (np.sqrt(m) * np.asarray(q)).reshape(gear.planets + 3, 6)


def _tol(modes):
    """Per-mode shape tolerance (M-norm): a dense solve resolves a mode only to about
    1e-13 max|lambda| / (gap to the nearest eigenvalue outside its group)."""
    lam = modes.eigenvalues
    lam_max = np.abs(lam).max()
    tol = np.full(lam.size, 1e-9)
    for g in degenerate_groups(lam, modes.rtol):
        others = np.setdiff1d(np.arange(lam.size), g)
        gap = np.min(np.abs(lam[others] - lam[g[0]])) if others.size else np.inf
        tol[g] += 10.0 * 1e-13 * lam_max / gap
    return tol


@settings(max_examples=30, deadline=None)
@given(asymmetric_tuned_configs())
def test_rotational_axial_modes_eq32_eq33(cfg):
    gear, both = _both(cfg)
    for modes in both:
        tol = _tol(modes)
        for i in modes.indices("RA"):
            b = _scaled(gear, modes.shapes[:, i])
            # central members: no tilt, no in-plane translation (Eq. 32)
            assert np.linalg.norm(b[:3][:, [0, 1, 3, 4]]) <= tol[i]
            # all planets move alike (Eq. 33)
            assert np.linalg.norm(b[3:] - b[3]) <= tol[i]


@settings(max_examples=30, deadline=None)
@given(asymmetric_tuned_configs())
def test_translational_tilting_pairs_eq34_eq35(cfg):
    gear, both = _both(cfg)
    alpha = gear.planet_angles_rad
    for modes in both:
        tol = _tol(modes)
        pairs = _tt_pairs(modes)
        assert len(pairs) >= 1
        for i, j in pairs:
            v, w = _scaled(gear, modes.shapes[:, i]), _scaled(gear, modes.shapes[:, j])
            # central members: tilt and translate only, w_h = R v_h (Eq. 34)
            assert np.linalg.norm(v[:3][:, [2, 5]]) <= tol[i]
            assert np.linalg.norm(w[:3] - np.array([_rot(x) for x in v[:3]])) <= tol[i]
            # planets: Eq. (35), relative to planet 1
            d = alpha - alpha[0]
            c, s = np.cos(d)[:, None], np.sin(d)[:, None]
            assert np.linalg.norm(v[3:] - (c * v[3] + s * w[3])) <= tol[i]
            assert np.linalg.norm(w[3:] - (-s * v[3] + c * w[3])) <= tol[i]


@settings(max_examples=30, deadline=None)
@given(asymmetric_tuned_configs(min_planets=4))
def test_planet_modes_eq36_eq37_eq83(cfg):
    gear, both = _both(cfg)
    alpha = gear.planet_angles_rad
    for modes in both:
        tol = _tol(modes)
        idx = modes.indices("P")
        assert len(idx) == 6 * (gear.planets - 3)
        for i in idx:
            b = _scaled(gear, modes.shapes[:, i])
            assert np.linalg.norm(b[:3]) <= tol[i]              # Eq. (36)
            u, s, _ = np.linalg.svd(b[3:])
            assert np.linalg.norm(s[1:]) <= tol[i]              # Eq. (37): v_i = w_i v
            w = u[:, 0] * s[0]
            for basis in (np.ones_like(alpha), np.cos(alpha), np.sin(alpha)):
                assert abs(w @ basis) <= tol[i] * np.linalg.norm(basis)   # Eq. (83)
        # the planet weights of a P group span the (p - 3)-dim solution space of Eq. (83)
        for g in degenerate_groups(modes.eigenvalues, modes.rtol):
            gp = [i for i in g if modes.types[i] == P]
            if not gp:
                continue
            weights = [np.linalg.svd(_scaled(gear, modes.shapes[:, i])[3:])[0][:, 0] for i in gp]
            assert np.linalg.matrix_rank(np.array(weights), tol=1e-6) == len(gp)


def _random_group_rotation(modes, rng):
    """The same modes in another M-orthonormal basis inside each degenerate group,
    with random signs (at least one flipped)."""
    q = modes.shapes.copy()
    for g in degenerate_groups(modes.eigenvalues, modes.rtol):
        o, _ = np.linalg.qr(rng.standard_normal((len(g), len(g))))
        q[:, g] = q[:, g] @ o            # orthogonal o: still M-orthonormal
    signs = rng.choice([-1.0, 1.0], size=q.shape[1])
    signs[rng.integers(q.shape[1])] = -1.0
    return q * signs


@settings(max_examples=30, deadline=None)
@given(asymmetric_tuned_configs(), st.integers(0, 2**32 - 1))
def test_canonical_shapes_independent_of_input_basis(cfg, seed):
    gear, both = _both(cfg)
    rng = np.random.default_rng(seed)
    for modes in both:
        lam = modes.eigenvalues
        # idempotent
        again, mult = canonical_shapes(gear, lam, modes.shapes)
        np.testing.assert_allclose(again, modes.shapes, rtol=0, atol=1e-10 * np.abs(modes.shapes).max())
        assert np.array_equal(mult, modes.multiplicity)
        # any basis inside the groups (and any signs) gives the same canonical shapes
        for _ in range(2):
            rotated = _random_group_rotation(modes, rng)
            assert np.abs(rotated - modes.shapes).max() > 1e-3   # the input really changed
            out, mult = canonical_shapes(gear, lam, rotated)
            assert np.array_equal(mult, modes.multiplicity)
            np.testing.assert_allclose(out, modes.shapes, rtol=0,
                                       atol=1e-9 * np.abs(modes.shapes).max())


def test_same_gear_same_shapes_bitwise():
    gear = pm.examples.eritenel_parker_2009(5)
    for method in ("full", "structured"):
        a, b = gear.modes(method), pm.examples.eritenel_parker_2009(5).modes(method)
        assert np.array_equal(a.shapes, b.shapes)
        assert np.array_equal(a.eigenvalues, b.eigenvalues)
        assert a.types == b.types and np.array_equal(a.purity, b.purity)


# ---------------------------------------------------------------------------
# accidental degeneracies across types (spur gears): groups split by type
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("planets", [4, 5, 6])
def test_spur_gear_groups_holding_several_types_split_cleanly(planets):
    # psi = 0: some planet-local out-of-plane modes load no central member, so an RA
    # (and for some, a TT pair) mode shares its eigenvalue with a planet mode
    cfg = pm.examples.eritenel_parker_2009_config(planets)
    cfg["helix_angle_deg"] = 0.0
    gear = pm.PlanetaryGear.from_dict(cfg)
    for method in ("full", "structured"):
        modes = gear.modes(method)
        mixed_groups = [g for g in degenerate_groups(modes.eigenvalues)
                        if len({modes.types[i] for i in g}) > 1]
        assert mixed_groups, "expected an accidental degeneracy across types"
        assert "mixed" not in modes.types
        assert np.all(modes.purity > PURE)
        assert modes.types.count(RA) == 12 and modes.types.count(TT) == 24
        assert modes.types.count(P) == 6 * (planets - 3)
        assert_eigenpairs(gear, modes)


# ---------------------------------------------------------------------------
# claim 2: Table 2 types and short codes
# ---------------------------------------------------------------------------

TABLE2_TYPES = {
    4: ["R-A", "T-T", "T-T", "R-A", "R-A", "T-T", "T-T", "P", "T-T", "T-T"],
    5: ["R-A", "T-T", "T-T", "R-A", "R-A", "T-T", "T-T", "P", "P", "R-A"],
}


@pytest.mark.parametrize("planets", [4, 5])
@pytest.mark.parametrize("method", ["auto", "full", "structured"])
def test_table2_types(planets, method):
    modes = pm.examples.eritenel_parker_2009(planets).modes(method)
    assert modes.types[:10] == [canonical_type(t.replace("-", "")) for t in TABLE2_TYPES[planets]]
    assert modes.types[:10] == [canonical_type(t) for t in TABLE2_TYPES[planets]]
    # the table prints the paper's codes
    lines = modes.table(10).splitlines()[1:]
    assert [line.split()[2] for line in lines] == TABLE2_TYPES[planets]


def test_canonical_type_codes():
    assert canonical_type("RA") == "rotational-axial"
    assert canonical_type("TT") == "translational-tilting"
    assert canonical_type("P") == "planet"
    assert canonical_type("R-A") == "rotational-axial" and canonical_type("T-T") == "translational-tilting"
    assert canonical_type("ra") == "rotational-axial"
    for full in TYPES:
        assert canonical_type(full) == full
    assert canonical_type("mixed") == "mixed"
    assert SHORT_CODES == {"RA": RA, "TT": TT, "P": P}
    for bad in ("X", "", "rotational", "RAT"):
        with pytest.raises(ValueError, match="type"):
            canonical_type(bad)


def test_indices_accept_short_codes():
    modes = pm.examples.eritenel_parker_2009(5).modes()
    for code, full in SHORT_CODES.items():
        idx = modes.indices(code)
        assert np.array_equal(idx, modes.indices(full))
        assert all(modes.types[i] == full for i in idx)
    assert np.array_equal(modes.indices("R-A"), modes.indices("RA"))
    allidx = np.sort(np.concatenate([modes.indices(c) for c in SHORT_CODES]))
    assert np.array_equal(allidx, np.arange(len(modes)))
    assert modes.indices("mixed").size == 0
    with pytest.raises(ValueError):
        modes.indices("Q")


def test_classify_contract():
    gear = pm.examples.eritenel_parker_2009(4)
    modes = gear.modes()
    types, purity, best = classify(gear, modes.shapes)
    assert types == modes.types and best == modes.best_types
    # a tuned gear solves structured: its modes' purities are the exact unit purities of
    # their types, of which classify's dense evaluation of the same shapes is round-off
    np.testing.assert_allclose(purity, modes.purity, rtol=0, atol=1e-14)
    pur = type_purities(gear, modes.shapes)
    assert pur.shape == (len(modes), 3) and np.all((pur >= 0) & (pur <= 1))
    # purity is a property of the direction: scale and sign do not matter
    np.testing.assert_allclose(type_purities(gear, -3.0 * modes.shapes), pur, atol=1e-14)
    # a 1-D shape is one mode
    np.testing.assert_allclose(type_purities(gear, modes.shapes[:, 0]), pur[:1], atol=1e-15)
    # an even mix of an RA and a TT mode is "mixed" at the default threshold, RA/TT below 0.5
    ra, tt = modes.indices("RA")[0], modes.indices("TT")[0]
    q = (modes.shapes[:, ra] + modes.shapes[:, tt])[:, None]
    t, pu, b = classify(gear, q)
    assert t == ["mixed"] and b[0] in (RA, TT) and abs(pu[0] - 0.5) < 1e-9
    np.testing.assert_allclose(type_purities(gear, q)[0], [0.5, 0.5, 0.0], atol=1e-9)
    assert classify(gear, q, min_purity=0.49)[0] == b
    # 3:1 in energy: TT with purity 0.75
    q = (modes.shapes[:, ra] + np.sqrt(3.0) * modes.shapes[:, tt])[:, None]
    t, pu, b = classify(gear, q, min_purity=0.7)
    assert t == [TT] and b == [TT] and abs(pu[0] - 0.75) < 1e-9
    with pytest.raises(ValueError, match="min_purity"):
        classify(gear, q, min_purity=1.5)
    with pytest.raises(ValueError, match="shapes"):
        type_purities(gear, np.ones((5, 2)))


def test_degenerate_groups_contract():
    assert degenerate_groups([]) == []
    groups = degenerate_groups([0.0, 0.0, 1.0, 2.0, 2.0 * (1 + 1e-10), 3.0])
    assert [list(g) for g in groups] == [[0, 1], [2], [3, 4], [5]]
    groups = degenerate_groups([1.0, 1.0 + 1e-6])
    assert [list(g) for g in groups] == [[0], [1]]


# ---------------------------------------------------------------------------
# claim 3: mistuned and unequally spaced gears
# ---------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(gear_configs(min_planets=1, max_planets=8, tuned=False, equal_spacing=False, overrides=True))
def test_labels_deterministic_for_mistuned_unequally_spaced(cfg):
    a = pm.PlanetaryGear.from_dict(cfg).modes()
    b = pm.PlanetaryGear.from_dict(copy.deepcopy(cfg)).modes()
    assert a.types == b.types and a.best_types == b.best_types
    assert np.array_equal(a.purity, b.purity)
    assert np.array_equal(a.shapes, b.shapes)
    assert np.array_equal(a.multiplicity, b.multiplicity)
    assert np.array_equal(a.type_purities(), b.type_purities())
    assert np.all(np.isfinite(a.purity)) and np.all((a.purity >= 0) & (a.purity <= 1))


def _mistuned(planets, eps):
    cfg = pm.examples.eritenel_parker_2009_config(planets)
    k = cfg["sun_mesh"]["stiffness"]
    cfg["planet_overrides"] = [{"planet": 2, "sun_mesh": {"stiffness": k * (1 + eps)}}]
    return pm.PlanetaryGear.from_dict(cfg)


@pytest.mark.parametrize("planets", [4, 5])
def test_purity_decreases_continuously_with_mistuning(planets):
    from planetmodes.tracking import track_modes

    tuned = pm.examples.eritenel_parker_2009(planets).modes("full")
    eps_grid = np.geomspace(1e-4, 1e-2, 5)
    gears = [_mistuned(planets, e) for e in eps_grid]
    assert not any(g.is_tuned() for g in gears)
    series = [g.modes() for g in gears]
    assert all(s.method == "full" for s in series)
    # no reordering over the grid (small steps): every tuned group maps onto itself
    for s in series:
        perm = track_modes(tuned, s).permutation
        for g in degenerate_groups(tuned.eigenvalues):
            assert np.array_equal(np.sort(perm[g]), g)
    # eps = 0 (the same config with a no-op override) is pure
    assert np.all(_mistuned(planets, 0.0).modes().purity > PURE)
    single = [i for i in range(len(tuned)) if tuned.multiplicity[i] == 1]
    impurity = np.array([1.0 - s.purity for s in series])  # (eps, modes)
    imp_single = impurity[:, single]
    assert np.all(np.diff(imp_single, axis=0) >= -1e-13)     # monotone in eps
    assert imp_single[-1].max() > 1e-6                         # and it does move
    # continuous, -> 0 like eps^2 (first-order mixing): 100x eps -> ~1e4x impurity
    top = imp_single.max(axis=1)
    assert top[0] < 1e-7
    assert 3e3 < top[-1] / top[0] < 3e4
    # TT pairs: the pair's TT energy (basis independent inside a pair) falls monotonically
    pairs = _tt_pairs(tuned)
    assert pairs
    tt_deficit = np.array([[2.0 - s.type_purities()[[i, j], 1].sum() for i, j in pairs] for s in series])
    assert np.all(np.diff(tt_deficit, axis=0) >= -1e-13)
    assert tt_deficit[0].max() < 1e-7
    assert 3e3 < tt_deficit[-1].max() / tt_deficit[0].max() < 3e4
    # all modes keep their tuned label at these small steps
    assert all(s.types == tuned.types for s in series)


@pytest.mark.parametrize("planets", [3, 4])
def test_tt_pairs_split_under_mistuning(planets):
    tuned = pm.examples.eritenel_parker_2009(planets).modes("full")
    pairs = _tt_pairs(tuned)
    assert len(pairs) == 12
    eps_grid = [1e-3, 3e-3, 1e-2, 3e-2, 1e-1]
    splits = []
    for eps in eps_grid:
        f = _mistuned(planets, eps).modes().frequencies_hz
        splits.append([f[j] - f[i] for i, j in pairs])
    splits = np.array(splits)
    f_tuned = tuned.frequencies_hz
    assert np.all(np.abs([f_tuned[j] - f_tuned[i] for i, j in pairs]) <= 1e-7 * f_tuned[[j for _, j in pairs]])
    assert np.all(splits > 0)
    assert np.all(np.diff(splits, axis=0) > 0)                 # growing with eps
    ratio = splits[1:] / splits[:-1]                            # ~ linear in eps (x3.33, x3)
    assert np.all((ratio > 2.0) & (ratio < 5.0))
    big = _mistuned(planets, 0.1).modes()
    tt = [k for pair in pairs for k in pair]
    assert np.all(big.multiplicity[tt] == 1)
    assert all(big.types[k] == TT for k in tt)
