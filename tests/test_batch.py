"""The batch engine `pm.solve_batch`: rows equal single solves, Rust purity equals
`classify`, status codes (rejection rule) and bad input."""

import copy
import math

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.classify import TYPES, classify, degenerate_groups, type_purities_reference
from planetmodes.config import validate
from planetmodes.studies.batch import STATUS, solve_slots
from planetmodes.studies.paths import resolve_path, set_config_value


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(4)


def _cfg(planets=4):
    return copy.deepcopy(pm.examples.eritenel_parker_2009_config(planets))


def _override(cfg, planet, **fields):
    ovs = cfg.setdefault("planet_overrides", [])
    ov = next((o for o in ovs if o["planet"] == planet), None)
    if ov is None:
        ov = {"planet": planet}
        ovs.append(ov)
    for k, v in fields.items():
        if isinstance(v, dict):
            ov.setdefault(k, {}).update(v)
        else:
            ov[k] = v


# ---- rows equal single solves -------------------------------------------------------

PATHS = ["sun_mesh.stiffness@2", "planet.mass@3", "planet_angles_deg@4", "ring.bearings[1].tilt",
         "helix_angle_deg", "ring_mesh.tilt_stiffness@1"]
VALUES = np.array([
    [5.0e9, 0.21, 271.0, 40e6, 28.0, 2.0e6],
    [7.0e9, 0.19, 269.5, 60e6, 29.5, 2.6e6],
    [6.19e9, 0.2, 270.0, 50e6, 28.5, 2.31e6],  # the nominal gear
    [0.0, 0.35, 265.0, 0.0, 10.0, 0.0],         # zero stiffnesses are allowed
])


def _gear_by_hand(row):
    """The gear of one row of VALUES, built by writing the values into the config."""
    k, m, a, tilt, helix, kt = row
    cfg = _cfg()
    _override(cfg, 2, sun_mesh={"stiffness": k})
    _override(cfg, 3, mass=m)
    _override(cfg, 1, ring_mesh={"tilt_stiffness": kt})
    cfg["planet_angles_deg"][3] = a
    cfg["ring"]["bearings"][1]["tilt"] = tilt
    cfg["helix_angle_deg"] = helix
    return pm.PlanetaryGear.from_dict(cfg)


def test_rows_equal_single_solves_of_gears_built_from_the_config(gear):
    res = pm.solve_batch(gear, PATHS, VALUES, shapes=True, purity=True)
    assert res.status.tolist() == [0] * len(VALUES)
    assert res.failures == {}
    n = gear.n_dof
    assert res.eigenvalues.shape == (len(VALUES), n) and res.shapes.shape == (len(VALUES), n, n)
    for r, row in enumerate(VALUES):
        single = _gear_by_hand(row).modes(method="fast")
        # the same flat parameters reach the same dense solver: bit for bit
        assert np.array_equal(res.eigenvalues[r], single.eigenvalues), r
        assert np.array_equal(res.frequencies_hz[r], single.frequencies_hz), r


def test_shapes_are_mass_orthonormal_eigenvectors(gear):
    res = pm.solve_batch(gear, PATHS, VALUES[:2], shapes=True)
    for r, row in enumerate(VALUES[:2]):
        g = _gear_by_hand(row)
        m, k = np.diag(g.mass_matrix()), g.stiffness_matrix()
        q, lam = res.shapes[r], res.eigenvalues[r]
        assert np.allclose(q.T @ (m[:, None] * q), np.eye(g.n_dof), atol=1e-12)
        resid = k @ q - (m[:, None] * q) * lam
        assert np.max(np.abs(resid)) < 1e-9 * np.max(np.abs(k))


def test_planet_path_without_index_sets_every_planet(gear):
    values = np.array([[5.0e9], [8.0e9]])
    res = pm.solve_batch(gear, "sun_mesh.stiffness", values, purity=True)
    for r, v in enumerate(values[:, 0]):
        cfg = _cfg()
        cfg["sun_mesh"]["stiffness"] = v
        single = pm.PlanetaryGear.from_dict(cfg).modes(method="fast")
        assert np.array_equal(res.eigenvalues[r], single.eigenvalues)
    # still a tuned, equally spaced gear: every mode is pure
    assert res.purity.min() > 1 - 1e-9


def test_one_dimensional_values_for_one_path(gear):
    a = pm.solve_batch(gear, "ring_mesh.stiffness", np.array([20e9, 25e9]))
    b = pm.solve_batch(gear, ["ring_mesh.stiffness"], np.array([[20e9], [25e9]]))
    assert np.array_equal(a.eigenvalues, b.eigenvalues)


def test_thread_count_does_not_change_any_output(gear):
    rng = np.random.default_rng(3)
    values = 6.19e9 * (1 + 0.1 * rng.standard_normal((70, 4)))
    paths = [f"sun_mesh.stiffness@{i}" for i in range(1, 5)]
    one = pm.solve_batch(gear, paths, values, shapes=True, purity=True, threads=1)
    two = pm.solve_batch(gear, paths, values, shapes=True, purity=True, threads=2)
    for name in ("eigenvalues", "shapes", "types", "purity", "status"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name


# ---- Rust purity == classify ---------------------------------------------------------

@pytest.mark.parametrize("planets", [3, 4, 5])
def test_rust_purity_and_best_type_equal_classify(planets):
    g = pm.examples.eritenel_parker_2009(planets)
    study = pm.MonteCarlo(g, [pm.Normal("sun_mesh.stiffness", rel_std=0.3, per_planet=True, low=0.0),
                              pm.Normal("planet.mass", rel_std=0.2, per_planet=True, low=0.01),
                              pm.Normal("planet_angles_deg", std=2.0)], 12, seed=planets)
    values = study.draw(0, 12)
    res = solve_slots(g, study.targets, values, shapes=True, purity=True)
    assert res.ok.all()
    seen_types = set()
    for r in range(len(values)):
        cfg = validate(g.to_dict())
        for t, v in zip(study.targets, values[r]):
            set_config_value(cfg, t, v, g.resolved)
        gi = pm.PlanetaryGear.from_dict(cfg)
        _, purity, best = classify(gi, res.shapes[r])
        assert np.max(np.abs(purity - res.purity[r])) < 1e-10
        pur = np.sort(type_purities_reference(gi, res.shapes[r]), axis=1)
        clear = pur[:, -1] - pur[:, -2] > 1e-9  # a near tie may go either way in round-off
        best_codes = np.array([TYPES.index(b) for b in best])
        assert np.array_equal(best_codes[clear], res.types[r][clear])
        seen_types.update(res.types[r].tolist())
    # the check covers every type the gear has (P modes need p >= 4)
    assert seen_types == ({0, 1, 2} if planets >= 4 else {0, 1})


def test_tuned_gear_modes_are_pure_and_typed_like_modes(gear):
    nominal = gear.modes(method="fast")
    res = pm.solve_batch(gear, "sun_mesh.stiffness", [[6.19e9]], purity=True)
    assert np.array_equal(res.eigenvalues[0], nominal.eigenvalues)
    assert res.purity.min() > 1 - 1e-9
    assert [TYPES[c] for c in res.types[0]] == list(nominal.best_types)


# ---- status codes / rejection rule ---------------------------------------------------

def test_invalid_samples_are_flagged_with_a_message_naming_the_slot(gear):
    values = np.array([[6.0e9, 0.2], [-1.0, 0.2], [6.0e9, 0.0], [6.0e9, -0.1], [np.nan, 0.2], [6.5e9, 0.25]])
    res = pm.solve_batch(gear, ["sun_mesh.stiffness@2", "planet.mass@1"], values, purity=True)
    assert res.status.tolist() == [0, 1, 1, 1, 1, 0]
    assert res.counts() == {"ok": 2, "invalid parameter": 4}
    assert sorted(res.failures) == [1, 2, 3, 4]
    # the messages name the paths as the user wrote them, values in config units
    assert "sun_mesh.stiffness@2: must be >= 0, got -1.0" in res.failures[1]
    assert "planet.mass@1: must be > 0, got 0.0" in res.failures[2]
    assert "planet.mass@1: must be > 0, got -0.1" in res.failures[3]
    assert "sun_mesh.stiffness@2: must be finite" in res.failures[4]
    # failed rows are zeros, never NaN; good rows are solved
    bad = ~res.ok
    assert not np.isnan(res.frequencies_hz).any()
    assert np.all(res.eigenvalues[bad] == 0) and np.all(res.purity[bad] == 0)
    assert np.all(res.eigenvalues[res.ok] > 0)


def _overlap_angle_deg(gear):
    """Smallest angle between two equal planets whose pitch circles do not intersect."""
    rg = gear.resolved
    r_s, r_p = rg.bodies[0]["base_radius"], rg.bodies[3]["base_radius"]
    # centres at (r_s + r_p)/cos(phi) from the axis, pitch radii r_p/cos(phi):
    # 2 (r_s + r_p) sin(gap/2) >= 2 r_p
    return math.degrees(2 * math.asin(r_p / (r_s + r_p)))


def test_overlapping_planets_are_rejected_exactly_past_the_geometric_limit(gear):
    limit = _overlap_angle_deg(gear)  # 47.16 deg for this gear
    assert 40 < limit < 50
    values = np.array([[limit - 0.01], [limit + 0.01], [90.0], [1.0]])
    res = pm.solve_batch(gear, "planet_angles_deg@2", values)
    assert res.status.tolist() == [2, 0, 0, 2]
    assert STATUS[2] == "planets overlap"
    assert "planets 1 and 2 overlap" in res.failures[0]


def test_counts_cover_every_sample(gear):
    rng = np.random.default_rng(0)
    values = np.column_stack([6.19e9 * (1 + rng.standard_normal(300)), rng.normal(90.0, 25.0, 300)])
    res = pm.solve_batch(gear, ["sun_mesh.stiffness@1", "planet_angles_deg@2"], values)
    counts = res.counts()
    assert sum(counts.values()) == 300
    invalid = values[:, 0] < 0
    overlap = ~invalid & ((values[:, 1] < _overlap_angle_deg(gear)) | (values[:, 1] > 180 - _overlap_angle_deg(gear)))
    assert counts.get("invalid parameter", 0) == invalid.sum() > 0
    assert counts.get("planets overlap", 0) == overlap.sum() > 0
    assert np.array_equal(res.ok, ~invalid & ~overlap)


def test_non_positive_base_radius_is_invalid(gear):
    res = pm.solve_batch(gear, "planet.base_radius@2", [[-0.005], [0.0]])
    assert res.status.tolist() == [1, 1]


def test_pressure_angle_outside_the_config_range_is_invalid(gear):
    res = pm.solve_batch(gear, "sun_pressure_angle_deg", [[90.0], [-10.0], [95.0]])
    assert res.status.tolist() == [1, 1, 1]


# ---- bad input ------------------------------------------------------------------------

@pytest.mark.parametrize("path, field", [
    ("sun.colour", "sun.colour"),
    ("sun.bearings[5].radial", "sun.bearings[5].radial"),
    ("planet.bearings[2].tilt", "planet.bearings[2].tilt"),
    ("sun_mesh.stiffness@7", "sun_mesh.stiffness@7"),
    ("sun_mesh.stiffness@0", "sun_mesh.stiffness@0"),
    ("ring_mesh.colour", "ring_mesh.colour"),
    ("helix_angle_deg@2", "helix_angle_deg@2"),
    ("carrier.base_radius", "carrier.base_radius"),
])
def test_bad_paths_raise_config_error_naming_the_path(gear, path, field):
    with pytest.raises(pm.ConfigError) as err:
        pm.solve_batch(gear, [path], [[1.0]])
    assert err.value.path == field and field in str(err.value)
    with pytest.raises(pm.ConfigError):
        resolve_path(gear, path)


def test_bad_values_raise_config_error(gear):
    with pytest.raises(pm.ConfigError, match="values"):
        pm.solve_batch(gear, ["sun.mass"], np.zeros((0, 1)))
    with pytest.raises(pm.ConfigError, match=r"values: expected shape \(samples, 2\)"):
        pm.solve_batch(gear, ["sun.mass", "ring.mass"], np.ones((3, 3)))


def test_no_paths_is_an_error_not_an_empty_result(gear):
    # the core cannot count samples of zero columns: it used to return 0 rows for 3 samples
    with pytest.raises(pm.ConfigError, match="^paths:"):
        pm.solve_batch(gear, [], np.zeros((3, 0)))


@pytest.mark.parametrize("planets", [4, 5, 6])
def test_batch_types_split_accidental_degeneracies_like_modes(planets):
    """Spur gears (psi = 0) have degenerate groups holding modes of several types; the batch
    engine labels them as `Modes` does (split RA, TT, P, purity 1), not as mixed vectors."""
    cfg = pm.examples.eritenel_parker_2009_config(planets)
    cfg["helix_angle_deg"] = 0.0
    g = pm.PlanetaryGear.from_dict(cfg)
    modes = g.modes(method="fast")
    groups = [grp for grp in degenerate_groups(modes.eigenvalues) if len(grp) > 1]
    assert any(len({modes.types[i] for i in grp}) > 1 for grp in groups), "no mixed-type group to test"
    r = pm.solve_batch(g, ["ring_mesh.stiffness"], [[cfg["ring_mesh"]["stiffness"]]], purity=True)
    codes = np.array([TYPES.index(t) for t in modes.types])
    assert np.array_equal(r.types[0], codes)
    assert r.purity.min() > 1 - 1e-9
