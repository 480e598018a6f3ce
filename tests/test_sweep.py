"""Parameter sweeps: continuous tracking, types per point, veering / crossing detection,
two-parameter grids, files and bad input."""

import copy

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.classify import TYPES, degenerate_groups
from planetmodes.tracking import mac_matrix

K_RING = 22.3e9
K_SUN = 6.19e9


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(4)


def _with(path_setter, value):
    cfg = copy.deepcopy(pm.examples.eritenel_parker_2009_config(4))
    path_setter(cfg, value)
    return pm.PlanetaryGear.from_dict(cfg)


def _ring_k(cfg, v):
    cfg["ring_mesh"]["stiffness"] = v


def _sun_k(cfg, v):
    cfg["sun_mesh"]["stiffness"] = v


def _carrier_tilt(cfg, v):
    cfg["carrier"]["bearings"][0]["tilt"] = v


@pytest.fixture(scope="module")
def ring_sweep(gear):
    k = K_RING * np.linspace(0.5, 2.0, 31)
    return k, pm.sweep(gear, "ring_mesh.stiffness", k)


# ---- one parameter ----------------------------------------------------------------------

def test_points_equal_single_solves(ring_sweep):
    k, res = ring_sweep
    assert res.paths == ["ring_mesh.stiffness"] and res.shape == (31,)
    assert np.array_equal(res.values[:, 0], k)
    for i in (0, 7, 30):
        single = _with(_ring_k, k[i]).modes(method="fast")
        assert np.array_equal(res.frequencies_hz[i], single.frequencies_hz)


def test_order_rows_are_permutations_and_the_first_point_is_the_reference(ring_sweep):
    _, res = ring_sweep
    n = res.order.shape[1]
    assert np.array_equal(res.order[0], np.arange(n))
    assert np.array_equal(np.sort(res.order, axis=1), np.tile(np.arange(n), (31, 1)))
    assert np.array_equal(np.sort(res.tracked_frequencies_hz, axis=1), res.frequencies_hz)


def test_tracked_frequencies_are_continuous_and_obey_the_stiffness_bound(ring_sweep):
    """K = K0 + k K1 with K0, K1 >= 0: along a branch 0 <= d(lambda)/dk <= lambda / k, so between
    neighbouring points every tracked frequency grows by a factor in [1, sqrt(k2 / k1)]."""
    k, res = ring_sweep
    f = res.tracked_frequencies_hz
    ratio = f[1:] / f[:-1]
    bound = np.sqrt(k[1:] / k[:-1])[:, None]
    assert ratio.min() > 1 - 1e-12
    assert np.all(ratio <= bound * (1 + 1e-12))
    # so a step of x in k moves no tracked mode by more than x / 2
    assert np.all(ratio - 1 <= 0.5 * (k[1:] / k[:-1] - 1)[:, None])


def test_types_per_point_of_a_tuned_sweep(gear, ring_sweep):
    k, res = ring_sweep
    # the sweep keeps the gear tuned: every tracked mode stays pure and keeps its type
    assert res.purity.min() > 1 - 1e-9
    nominal = np.array([TYPES.index(t) for t in _with(_ring_k, k[0]).modes().types])
    assert np.array_equal(res.types, np.tile(nominal, (31, 1)))
    assert list(res.type_names[0]) == [TYPES[c] for c in nominal]
    # types per point match single solves of that point (tracked columns)
    i = 17
    single = _with(_ring_k, k[i]).modes(method="fast")
    assert [TYPES[c] for c in res.types[i]] == [single.best_types[j] for j in res.order[i]]


def test_no_events_inside_degenerate_pairs(gear):
    """TT pairs are degenerate all along a tuned sweep: their round-off gap must not read as
    crossings (it did: 83 spurious 'crossing' events on this sweep before the fix)."""
    res = pm.sweep(gear, "ring_mesh.stiffness", K_RING * np.linspace(0.9, 1.1, 11))
    assert res.veering == []


@pytest.fixture(scope="module")
def crossing_sweep(gear):
    return pm.sweep(gear, "sun_mesh.stiffness", np.geomspace(2e8, 6e8, 21))


def test_crossing_of_an_ra_mode_and_a_tt_pair(crossing_sweep):
    """Mode 2 (RA) rises through the TT pair 3-4 near k_sp = 3.2e8 N/m. RA and TT modes of a tuned
    gear are uncoupled (orthogonal type subspaces, Section 3), so the curves truly cross."""
    res = crossing_sweep
    f = res.tracked_frequencies_hz
    assert res.types[0, 1] == 0 and np.all(res.types[0, 2:4] == 1)
    # ground truth: pure, uncoupled modes whose tracked order swaps between points 8 and 9
    assert np.all(res.types[:, 1] == 0) and np.all(res.types[:, 2] == 1)
    assert res.purity[:, 1:4].min() > 1 - 1e-9
    d = f[:, 2] - f[:, 1]
    assert np.all(d[:9] > 0) and np.all(d[9:] < 0)
    events = [e for e in res.veering if e["modes"] == [2, 3]]
    assert len(events) == 1
    e = events[0]
    assert e["kind"] == "crossing" and e["point"] == 9 + 1     # points count from 1
    assert e["value"] == res.values[9, 0] and 3.1e8 < e["value"] < 3.3e8
    assert e["gap_hz"] == pytest.approx(abs(d[9]))


def test_every_event_of_the_tuned_crossing_sweep_is_between_different_types(crossing_sweep):
    res = crossing_sweep
    assert res.veering
    for e in res.veering:
        a, b = (m - 1 for m in e["modes"])
        assert e["kind"] == "crossing"
        assert res.types[0, a] != res.types[0, b], e


@pytest.fixture(scope="module")
def veering_sweep(gear):
    x = np.geomspace(5e6, 1.2e8, 25)
    return x, pm.sweep(gear, "carrier.bearings[0].tilt", x)


def test_veering_of_two_tt_pairs(veering_sweep):
    """With the carrier tilt stiffness of bearing 1 the TT pair 19-20 rises towards the TT pair
    21-22 (~22.6 kHz), they approach to ~450 Hz near 2.4e7 N m/rad and repel; the shapes exchange.
    Modes of the same type interact: a veering, not a crossing."""
    x, res = veering_sweep
    f = res.tracked_frequencies_hz
    assert np.all(res.types[:, 18:22] == 1) and res.purity[:, 18:22].min() > 1 - 1e-9
    d = f[:, 20] - f[:, 19]
    k = int(np.argmin(d))
    assert 0 < k < len(x) - 1 and np.all(d > 0)
    assert 300 < d[k] < 600 and d[k] < 0.3 * min(d[0], d[-1])
    # the lower pair flattens, the upper one takes over the rise
    assert f[-1, 19] - f[k, 19] < 0.02 * f[k, 19] and f[-1, 20] > 1.4 * f[0, 20]
    # shape exchange: the lower pair at the start is the upper pair at the end (subspace MAC)
    lo = _with(_carrier_tilt, x[0]).modes(method="fast").shapes
    hi = _with(_carrier_tilt, x[-1]).modes(method="fast").shapes
    mac = mac_matrix(lo[:, 18:22], hi[:, 18:22], np.diag(pm.examples.eritenel_parker_2009(4).mass_matrix()))
    assert mac[0:2, 2:4].sum() / 2 > 0.9 and mac[2:4, 0:2].sum() / 2 > 0.9
    # one event per pair of degenerate groups: TT pair 19-20 against TT pair 21-22
    events = [e for e in res.veering if e["groups"] == [[19, 20], [21, 22]]]
    assert events and events[0]["modes"] == [19, 21] and events[0]["same_type"]
    assert len(events) == 1
    e = events[0]
    assert e["kind"] == "veering" and e["point"] == k + 1     # points count from 1
    assert e["value"] == x[k] and 2e7 < e["value"] < 3e7
    assert e["gap_hz"] == pytest.approx(d[k])


def test_veering_is_found_at_any_resolution(gear):
    for n in (21, 61):
        x = np.geomspace(1e6, 1e8, n)
        events = [e for e in pm.sweep(gear, "carrier.bearings[0].tilt", x).veering if e["groups"] == [[19, 20], [21, 22]]]
        assert len(events) == 1 and events[0]["kind"] == "veering" and 2e7 < events[0]["value"] < 3e7


def test_different_pure_types_never_veer(gear):
    """Over a wide ring mesh sweep a P mode and an RA mode approach (~680 Hz) and separate again;
    pure modes of different types are uncoupled, so no veering may be reported between them."""
    res = pm.sweep(gear, "ring_mesh.stiffness", np.geomspace(1e9, 1e11, 41))
    for e in res.veering:
        a, b = (m - 1 for m in e["modes"])
        if e["kind"] == "veering":
            assert res.types[e["point"] - 1, a] == res.types[e["point"] - 1, b], e


def test_events_never_pair_members_of_a_degenerate_group(gear, veering_sweep, crossing_sweep):
    for res in (veering_sweep[1], crossing_sweep):
        lam0 = res.eigenvalues[0][res.order[0]]
        group = np.empty(len(lam0), dtype=int)
        for g, idx in enumerate(degenerate_groups(lam0)):
            group[idx] = g
        for e in res.veering:
            assert group[e["modes"][0] - 1] != group[e["modes"][1] - 1], e


# ---- two parameters ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def grid(gear):
    v1 = K_SUN * np.linspace(0.6, 1.6, 6)
    v2 = K_RING * np.linspace(0.6, 1.6, 5)
    return v1, v2, pm.sweep(gear, ("sun_mesh.stiffness", "ring_mesh.stiffness"), (v1, v2))


def test_grid_shape_and_values(grid):
    v1, v2, res = grid
    assert res.shape == (6, 5)
    assert res.values.shape == (30, 2) and res.frequencies_hz.shape == (30, 42)
    assert res.types.shape == res.purity.shape == res.order.shape == (30, 42)
    assert np.array_equal(res.values[:, 0].reshape(res.shape), np.repeat(v1[:, None], 5, axis=1))
    assert np.array_equal(res.values[:, 1].reshape(res.shape), np.repeat(v2[None, :], 6, axis=0))
    assert res.veering == []


def test_grid_points_equal_single_solves(grid):
    v1, v2, res = grid
    for i, j in [(0, 0), (2, 3), (5, 4)]:
        cfg = copy.deepcopy(pm.examples.eritenel_parker_2009_config(4))
        cfg["sun_mesh"]["stiffness"], cfg["ring_mesh"]["stiffness"] = v1[i], v2[j]
        single = pm.PlanetaryGear.from_dict(cfg).modes(method="fast")
        assert np.array_equal(res.frequencies_hz[i * 5 + j], single.frequencies_hz)


def test_grid_tracking_is_continuous_along_both_axes(grid):
    v1, v2, res = grid
    f = res.tracked_frequencies_hz.reshape(6, 5, -1)
    r0 = f[1:] / f[:-1]
    r1 = f[:, 1:] / f[:, :-1]
    assert r0.min() > 1 - 1e-12 and np.all(r0 <= np.sqrt(v1[1:] / v1[:-1])[:, None, None] * (1 + 1e-12))
    assert r1.min() > 1 - 1e-12 and np.all(r1 <= np.sqrt(v2[1:] / v2[:-1])[None, :, None] * (1 + 1e-12))
    assert res.purity.min() > 1 - 1e-9
    assert np.all(res.types == res.types[0])


# ---- files and bad input ------------------------------------------------------------------

@pytest.mark.parametrize("which", ["veering", "grid"])
def test_save_load_round_trip(tmp_path, which, veering_sweep, grid):
    res = veering_sweep[1] if which == "veering" else grid[2]
    path = tmp_path / "sweep.npz"
    res.save(path)
    back = pm.SweepResult.load(path)
    assert back.paths == res.paths and back.shape == res.shape and back.config == res.config
    assert back.veering == res.veering
    for name in ("values", "eigenvalues", "order", "types", "purity", "frequencies_hz", "tracked_frequencies_hz"):
        a, b = getattr(back, name), getattr(res, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name


def test_loading_a_study_file_as_a_sweep_fails(tmp_path, gear):
    path = tmp_path / "mc.npz"
    pm.MonteCarlo(gear, [pm.Normal("sun.mass", rel_std=0.01)], 5).run().save(path)
    with pytest.raises(pm.ConfigError, match="not a sweep result"):
        pm.SweepResult.load(path)


@pytest.mark.parametrize("paths, values, field", [
    ("sun.colour", [1.0, 2.0], "sun.colour"),
    ("sun_mesh.stiffness@9", [1.0, 2.0], "sun_mesh.stiffness@9"),
    ("sun_mesh.stiffness", [1e9, -1.0, 2e9], "values[1]"),
    ("sun_mesh.stiffness", [], "values[sun_mesh.stiffness]"),
    ("sun_mesh.stiffness", [[1e9, 2e9]], "values[sun_mesh.stiffness]"),
    (("sun.mass", "ring.mass", "carrier.mass"), ([1.0], [1.0], [1.0]), "paths"),
    (("sun.mass", "ring.mass"), ([1.0],), "paths"),
])
def test_bad_sweeps_raise_config_error(gear, paths, values, field):
    with pytest.raises(pm.ConfigError) as err:
        pm.sweep(gear, paths, values)
    assert err.value.path == field


@pytest.mark.parametrize("grid_shape", [None, (5, 7)])
def test_tracking_does_not_depend_on_how_the_points_are_split_into_calls(gear, monkeypatch, grid_shape):
    # the chain tracking of one call per point (a call boundary at every point, the
    # previous point and a grid row's first point kept between calls) equals one call
    from planetmodes.studies import sweep as sweep_module

    if grid_shape is None:
        args = ("ring_mesh.stiffness", np.linspace(1e9, 4e10, 23))
    else:
        args = (["ring_mesh.stiffness", "sun_mesh.stiffness"],
                [np.linspace(1e9, 4e10, grid_shape[0]), np.linspace(2e9, 9e9, grid_shape[1])])
    whole = pm.sweep(gear, *args)
    for per_call in (1, 3):
        monkeypatch.setattr(sweep_module, "CALL_BYTES", per_call * 8 * gear.n_dof * gear.n_free)
        split = pm.sweep(gear, *args)
        assert np.array_equal(split.order, whole.order)
        assert np.array_equal(split.eigenvalues, whole.eigenvalues)
        assert split.veering == whole.veering


# ---- the veering and crossing rule, one pair at a time (the readable definition) --------
# `sweep._veering` finds the same events with every pair's gaps and signs in one array.
from planetmodes.studies.sweep import DEGENERATE_RTOL, PURE, VEER_RATIO, _veering  # noqa: E402


def _veering_reference(f: np.ndarray, x: np.ndarray, types=None, purity=None) -> list[dict]:
    """The events of `sweep._veering` (its docstring states the rule), found one pair of
    modes at a time."""
    events = []
    pts = f.shape[0]
    if pts < 3:
        return events
    rank0 = np.argsort(np.argsort(f[0], kind="stable"), kind="stable")  # order at the first point
    # degenerate groups of the first point move together: one event per pair of groups
    group_of = np.empty(f.shape[1], dtype=int)
    groups = degenerate_groups(np.sort(f[0]) ** 2)
    for gi, g in enumerate(groups):
        group_of[np.argsort(f[0], kind="stable")[g]] = gi
    members = [sorted(int(c) + 1 for c in np.flatnonzero(group_of == gi)) for gi in range(len(groups))]
    lead = np.array([min(np.flatnonzero(group_of == gi), key=lambda c: rank0[c]) for gi in range(len(groups))])
    reps = lead[np.unique(group_of)]
    by_f = reps[np.argsort(f[:, reps], axis=1, kind="stable")]      # (points, groups)
    lo, hi = by_f[:, :-1].ravel(), by_f[:, 1:].ravel()                 # neighbours in frequency
    swap = rank0[lo] > rank0[hi]
    n = f.shape[1]
    codes = np.unique(np.where(swap, hi, lo) * n + np.where(swap, lo, hi))
    pairs = {(int(c // n), int(c % n)) for c in codes}
    tol = lambda a, b: DEGENERATE_RTOL * np.maximum(np.abs(f[:, a]), np.abs(f[:, b]))  # noqa: E731
    for a, b in sorted(pairs, key=lambda ab: (rank0[ab[0]], rank0[ab[1]])):
        if np.all(f[:, a] == 0):
            continue
        d = f[:, b] - f[:, a]
        # a gap within round-off of zero (the two modes of a degenerate pair) has no sign:
        # its noise must not read as crossings
        sign = np.where(np.abs(d) > tol(a, b), np.sign(d), 0.0)
        if not sign.any():
            continue
        same = (lambda k: bool(types[k, a] == types[k, b])) if types is not None else (lambda k: None)
        nz = np.flatnonzero(sign)
        flips = nz[1:][sign[nz[1:]] != sign[nz[:-1]]]
        for k in flips:
            events.append({"modes": [int(a) + 1, int(b) + 1], "kind": "crossing", "point": int(k) + 1,
                           "value": float(x[k]), "gap_hz": float(abs(d[k])), "same_type": same(k),
                           "groups": [members[group_of[a]], members[group_of[b]]]})
        if flips.size or sign[0] == 0 or sign[-1] == 0:
            continue
        g = d * sign[0]
        k = int(np.argmin(g[1:-1])) + 1
        if types is not None and types[k, a] != types[k, b] and min(purity[k, a], purity[k, b]) > PURE:
            continue
        lo, hi = sorted((f[k, a], f[k, b]))
        between = (f[k] > lo * (1 + DEGENERATE_RTOL)) & (f[k] < hi * (1 - DEGENERATE_RTOL))
        if between.any():
            continue  # not neighbours where they come closest
        if g[k] < VEER_RATIO * min(g[0], g[-1]) and g[k] <= g[k - 1] and g[k] <= g[k + 1]:
            events.append({"modes": [int(a) + 1, int(b) + 1], "kind": "veering", "point": k + 1,
                           "value": float(x[k]), "gap_hz": float(g[k]), "same_type": same(k),
                           "groups": [members[group_of[a]], members[group_of[b]]]})
    events.sort(key=lambda e: (e["point"], e["modes"]))
    return events


@pytest.mark.parametrize("which", ["ring", "crossing", "veering", "mistuned"])
def test_veering_events_equal_the_one_pair_at_a_time_rule(gear, which, ring_sweep, crossing_sweep, veering_sweep):
    if which == "mistuned":
        x = np.linspace(4e9, 8e9, 60)
        out = pm.sweep(gear, "sun_mesh.stiffness@1", x)
    else:
        out = {"ring": ring_sweep[1], "crossing": crossing_sweep, "veering": veering_sweep[1]}[which]
    f = out.tracked_frequencies_hz
    x = out.values[:, 0]
    want = _veering_reference(f, x, out.types, out.purity)
    assert want, "expected events"
    assert _veering(f, x, out.types, out.purity) == want
    assert _veering(f, x) == _veering_reference(f, x)


def test_veering_events_with_exact_coincidences_equal_the_one_pair_at_a_time_rule():
    # gaps exactly zero at some points (no sign there): a crossing through an exact
    # coincidence, a touch without a crossing, a degenerate pair, and a veering
    x = np.linspace(0.0, 1.0, 21)
    f = np.column_stack([
        10.0 + 10.0 * x,                        # crosses column 1 exactly at x = 0.5
        20.0 - 10.0 * x,
        30.0 + 0.0 * x,                         # touches column 3 at x = 0.25, x = 0.75
        30.0 + 40.0 * (x - 0.25) ** 2 * (x - 0.75) ** 2 * 16.0,
        50.0 + 0.0 * x, 50.0 + 0.0 * x,         # a degenerate pair: never signed
        60.0 + 4.0 * np.abs(x - 0.4), 70.0 - 4.0 * np.abs(x - 0.4),   # a veering at x = 0.4
    ])
    types = np.zeros(f.shape, dtype=np.int8)
    purity = np.full(f.shape, 0.5)
    want = _veering_reference(f, x, types, purity)
    assert {e["kind"] for e in want} == {"crossing", "veering"}
    assert _veering(f, x, types, purity) == want
    assert _veering(f, x) == _veering_reference(f, x)
