"""Monte Carlo mistuning studies: reproducibility, correctness against single solves,
physics of mistuning, tracking, the rejection rule, bad input, files and configs."""

import copy
import math

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.classify import TYPES, degenerate_groups
from planetmodes.config import dumps_toml, load_toml
from planetmodes.studies.montecarlo import BLOCK
from result_checks import assert_same_result

ARRAYS = ("sample_index", "target_values", "parameters", "eigenvalues", "types", "purity", "order", "mac",
          "nominal_frequencies_hz", "nominal_multiplicity")


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(4)


def _mixed(gear, rel=0.05):
    """Perturbations of every kind, with some rejected samples (negative stiffness)."""
    return [pm.Normal("sun_mesh.stiffness", rel_std=rel, per_planet=True),
            pm.Normal("ring_mesh.stiffness@3", rel_std=0.45),
            pm.Uniform("planet.mass", rel=0.02, per_planet=True),
            pm.Normal("planet_angles_deg", std=0.2),
            pm.Lognormal("carrier.bearings[1].tilt", sigma=0.2),
            pm.Normal("helix_angle_deg", std=0.3)]


@pytest.fixture(scope="module")
def mixed_run(gear):
    """1100 samples (crosses a block boundary) in chunks of 1000."""
    return pm.MonteCarlo(gear, _mixed(gear), 1100, seed=11, chunk_size=1000).run()


# ---- reproducibility ------------------------------------------------------------------

def test_mixed_run_has_rejections_and_crosses_a_block(mixed_run):
    assert mixed_run.samples > BLOCK
    assert mixed_run.rejected.get("invalid parameter", 0) > 0
    assert mixed_run.sample_index.max() >= BLOCK


@pytest.mark.parametrize("chunk_size", [1, 7, 1024, 4096])
def test_chunk_size_does_not_change_results(gear, mixed_run, chunk_size):
    res = pm.MonteCarlo(gear, _mixed(gear), 1100, seed=11, chunk_size=chunk_size).run()
    assert_same_result(res, mixed_run)


def test_thread_count_does_not_change_results(gear):
    study = pm.MonteCarlo(gear, _mixed(gear), 400, seed=5, chunk_size=150)
    assert_same_result(study.run(threads=1), study.run(threads=2))


def test_sample_stream_does_not_depend_on_the_range_drawn(gear):
    study = pm.MonteCarlo(gear, _mixed(gear), 3 * BLOCK, seed=2)
    full = study.draw(0, 3 * BLOCK)
    for start, stop in [(0, 1), (5, 12), (BLOCK - 3, BLOCK + 4), (1000, 2 * BLOCK + 17), (3 * BLOCK - 1, 3 * BLOCK)]:
        assert np.array_equal(study.draw(start, stop), full[start:stop])
    # a study with more samples has the same first samples
    longer = pm.MonteCarlo(gear, _mixed(gear), 5 * BLOCK, seed=2)
    assert np.array_equal(longer.draw(0, 3 * BLOCK), full)


def test_different_seeds_give_different_samples(gear, mixed_run):
    other = pm.MonteCarlo(gear, _mixed(gear), 1100, seed=12, chunk_size=1000).run()
    a = pm.MonteCarlo(gear, _mixed(gear), 1100, seed=11).draw(0, 1100)
    b = pm.MonteCarlo(gear, _mixed(gear), 1100, seed=12).draw(0, 1100)
    # every column of every sample differs (continuous distributions)
    assert np.all(a != b)
    assert not np.array_equal(other.sample_index, mixed_run.sample_index)
    # blocks are independent streams too
    assert not np.any(a[:BLOCK][:76] == a[BLOCK:])


def test_seed_changes_results_and_same_seed_repeats(gear):
    st = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True)], 50, seed=3)
    assert_same_result(st.run(), st.run())
    other = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True)], 50, seed=4).run()
    assert not np.any(other.frequencies_hz[:, 0] == st.run().frequencies_hz[:, 0])


# ---- correctness ------------------------------------------------------------------------

def test_rows_equal_single_solves_of_the_sample_gears(mixed_run):
    rows = np.arange(0, mixed_run.accepted, 37)
    for row in rows:
        i = int(mixed_run.sample_index[row])
        g = mixed_run.gear(i)
        single = g.modes(method="fast")
        # bit for bit: the same flat parameters reach the same dense solver
        assert np.array_equal(single.frequencies_hz, mixed_run.frequencies_hz[row]), i
        assert np.array_equal(single.eigenvalues, mixed_run.eigenvalues[row]), i


def test_parameters_are_the_drawn_values(gear, mixed_run):
    study = pm.MonteCarlo(gear, _mixed(gear), 1100, seed=11)
    drawn = study.draw(0, 1100)
    assert np.array_equal(mixed_run.target_values, drawn[mixed_run.sample_index])
    names = mixed_run.parameter_names
    assert names[:4] == [f"sun_mesh.stiffness@{i}" for i in range(1, 5)]
    assert names[4] == "ring_mesh.stiffness@3" and names[5] == "planet.mass@1"
    assert len(names) == mixed_run.parameters.shape[1] == 4 + 1 + 4 + 4 + 1 + 1
    # the sample gear carries the drawn values
    row = 3
    g = mixed_run.gear(int(mixed_run.sample_index[row]))
    cfg = g.to_dict()
    assert cfg["planet_angles_deg"] == mixed_run.parameters[row, 9:13].tolist()
    assert cfg["helix_angle_deg"] == mixed_run.parameters[row, 14]
    assert g.resolved.sun_meshes[1]["stiffness"] == mixed_run.parameters[row, 1]


def test_zero_spread_reproduces_the_nominal_gear(gear):
    res = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.0, per_planet=True),
                               pm.Normal("planet.mass", std=0.0), pm.Uniform("ring.mass", rel=0.0),
                               pm.Lognormal("planet_angles_deg", sigma=0.0)], 40, seed=1).run()
    full = gear.modes(method="fast")
    assert res.accepted == 40
    assert np.array_equal(res.frequencies_hz, np.tile(full.frequencies_hz, (40, 1)))
    # tracked against the nominal modes (same full solver): every mode to itself
    assert np.array_equal(res.order, np.tile(np.arange(gear.n_dof), (40, 1)))
    assert res.mac.min() > 1 - 1e-6  # float32
    assert np.array_equal(res.tracked_frequencies_hz, np.tile(res.nominal_frequencies_hz, (40, 1)))
    assert res.purity.min() > 1 - 1e-9
    assert all(row["std_hz"] < 1e-9 * row["nominal_hz"] for row in res.summary())


# ---- physics ----------------------------------------------------------------------------

def _tt_pairs(res):
    return [p for p in res.pair_splitting() if p["type"] == "translational-tilting"]


def test_planet_common_perturbations_keep_pairs_degenerate_and_modes_pure(gear):
    res = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05),
                               pm.Normal("planet.mass", rel_std=0.05),
                               pm.Normal("ring_mesh.tilt_stiffness", rel_std=0.1, per_planet=False),
                               pm.Normal("planet.bearings[0].radial", rel_std=0.1)], 300, seed=2).run()
    assert res.accepted == 300
    pairs = _tt_pairs(res)
    assert len(pairs) == 12  # p = 4: 12 TT pairs of 42 modes
    for p in pairs:
        assert p["max"] < 1e-9, p
    assert res.purity.min() > 1 - 1e-9
    # the frequencies did move
    assert all(row["std_hz"] > 1e-6 * row["nominal_hz"] for row in res.summary()[:5])


def test_per_planet_mesh_mistuning_splits_pairs_in_proportion_to_the_spread(gear):
    def run(rel):
        return pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=rel, per_planet=True),
                                    pm.Normal("ring_mesh.stiffness", rel_std=rel, per_planet=True)],
                             300, seed=2).run()

    small, large = _tt_pairs(run(0.01)), _tt_pairs(run(0.05))
    assert len(small) == len(large) == 12
    for s, b in zip(small, large):
        assert s["modes"] == b["modes"]
        assert s["mean"] > 1e-7  # split, well above round-off
        # first-order perturbation: splitting is linear in the spread (same draws, x5)
        assert 4.0 < b["mean"] / s["mean"] < 6.0, (s, b)


def test_equal_spacing_matters_angle_errors_split_pairs(gear):
    res = pm.MonteCarlo(gear, [pm.Normal("planet_angles_deg", std=0.5)], 200, seed=4).run()
    assert res.accepted == 200
    assert min(p["mean"] for p in _tt_pairs(res)) > 1e-7


# ---- tracking ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def small_spread(gear):
    return pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.01, per_planet=True),
                                pm.Normal("ring_mesh.stiffness", rel_std=0.01, per_planet=True),
                                pm.Normal("planet.mass", rel_std=0.01, per_planet=True)], 500, seed=9).run()


def test_order_rows_are_permutations(small_spread, mixed_run):
    for res in (small_spread, mixed_run):
        n = res.order.shape[1]
        assert np.array_equal(np.sort(res.order, axis=1), np.tile(np.arange(n), (res.accepted, 1)))


def test_summary_has_one_row_per_nominal_mode_with_statistics(gear, small_spread):
    nominal = gear.modes(method="fast")  # the study's nominal: the samples' solver
    summary = small_spread.summary()
    assert len(summary) == gear.n_dof
    f = small_spread.tracked_frequencies_hz
    for j, row in enumerate(summary):
        assert row["mode"] == j + 1
        assert row["nominal_hz"] == nominal.frequencies_hz[j]
        assert row["type"] == nominal.types[j] and row["multiplicity"] == nominal.multiplicity[j]
        assert row["samples"] == 500
        assert row["mean_hz"] == pytest.approx(f[:, j].mean(), rel=1e-14)
        assert row["std_hz"] == pytest.approx(f[:, j].std(), rel=1e-12)
        assert row["q05_hz"] <= row["q50_hz"] <= row["q95_hz"]
        assert row["q50_hz"] == pytest.approx(np.median(f[:, j]), rel=1e-14)
        assert 0.0 < row["purity_min"] <= row["purity_mean"] <= 1.0
        # small spreads: the tracked mean stays at the nominal frequency
        assert abs(row["mean_hz"] - row["nominal_hz"]) < 2e-3 * row["nominal_hz"]
        assert 0 < row["std_hz"] < 0.02 * row["nominal_hz"]


def _separated(f0, gap=0.02):
    """Nominal modes whose degenerate group is more than `gap` (relative) from the next groups."""
    groups = degenerate_groups((2 * math.pi * f0) ** 2)
    out = []
    for k, g in enumerate(groups):
        lo = f0[groups[k - 1][0]] if k > 0 else 0.0
        hi = f0[groups[k + 1][0]] if k + 1 < len(groups) else np.inf
        if min(f0[g[0]] - lo, hi - f0[g[0]]) > gap * f0[g[0]]:
            out.extend(g.tolist())
    return np.array(out)


def test_well_separated_modes_are_never_ambiguous_and_stay_pure(small_spread):
    sep = _separated(small_spread.nominal_frequencies_hz)
    assert len(sep) > 20
    summary = small_spread.summary()
    for j in sep:
        assert summary[j]["ambiguous"] == 0.0, summary[j]
        assert summary[j]["purity_min"] > 0.9, summary[j]
    # the close TT pair / RA mode at 8538 / 8550 Hz (0.13 % apart) does mix under 1 % mistuning
    assert 8 not in sep and summary[10]["purity_min"] < 0.9


def test_tracked_well_separated_modes_keep_their_nominal_type(small_spread):
    sep = _separated(small_spread.nominal_frequencies_hz)
    tracked_types = np.take_along_axis(small_spread.types, small_spread.order.astype(np.intp), axis=1)
    nominal = np.array([TYPES.index(t) for t in small_spread.nominal_types])
    assert np.array_equal(tracked_types[:, sep], np.tile(nominal[sep], (small_spread.accepted, 1)))


def test_frequency_rows_are_ascending(mixed_run):
    assert np.all(np.diff(mixed_run.frequencies_hz, axis=1) >= 0)


# ---- rejection --------------------------------------------------------------------------

def test_negative_draws_are_counted_as_invalid_never_dropped(gear):
    study = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=1.0, per_planet=True),
                                 pm.Normal("planet.mass", rel_std=0.05)], 1000, seed=2, chunk_size=300)
    res = study.run()
    drawn = study.draw(0, 1000)
    bad = (drawn < 0).any(axis=1)
    assert 0 < bad.sum() < 1000
    assert res.rejected == {"invalid parameter": int(bad.sum())}
    assert res.accepted + sum(res.rejected.values()) == res.samples == 1000
    assert np.array_equal(res.sample_index, np.flatnonzero(~bad))
    for name in ("eigenvalues", "purity", "mac", "parameters", "target_values"):
        assert np.isfinite(getattr(res, name)).all(), name
    assert np.isfinite(res.frequencies_hz).all() and res.frequencies_hz.min() > 0
    for row in res.summary():
        assert all(np.isfinite(v) for v in row.values() if isinstance(v, float))
    # messages name the sample and the slot; all failures are counted, the first kept
    assert 0 < len(res.failures) <= 20
    for i, msg in res.failures:
        # the path of the first negative draw, as the study names it
        first = study.targets[np.flatnonzero(drawn[i] < 0)[0]].label
        assert bad[i] and f"{first}: must be >= 0, got -" in msg and first.startswith("sun_mesh.stiffness@")
    with pytest.raises(pm.ConfigError, match="rejected"):
        res.gear(int(res.failures[0][0]))
    with pytest.raises(pm.ConfigError, match="does not exist"):
        res.gear(1000)


def _overlaps(gear, angles_deg):
    """Pitch circles of equal planets at these angles (rows) intersect."""
    rg = gear.resolved
    r_s, r_p = rg.bodies[0]["base_radius"], rg.bodies[3]["base_radius"]
    a = np.radians(angles_deg)
    gap = a[:, :, None] - a[:, None, :]
    dist2 = 2 * (r_s + r_p) * np.abs(np.sin(gap / 2))  # centre distance x cos(phi_sp)
    iu = np.triu_indices(a.shape[1], 1)
    return (dist2[:, iu[0], iu[1]] < 2 * r_p).any(axis=1)


def test_planet_overlap_is_counted_as_its_own_reason(gear):
    study = pm.MonteCarlo(gear, [pm.Normal("planet_angles_deg", std=15.0)], 600, seed=2)
    res = study.run()
    overlap = _overlaps(gear, study.draw(0, 600))
    assert 0 < overlap.sum() < 600
    assert res.rejected == {"planets overlap": int(overlap.sum())}
    assert np.array_equal(res.sample_index, np.flatnonzero(~overlap))
    assert all("overlap" in msg for _, msg in res.failures)


def test_truncated_normal_rejects_nothing(gear):
    st = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=1.0, per_planet=True, low=0.0),
                              pm.Normal("planet.mass", rel_std=2.0, per_planet=True, low=0.01, high=1.0)],
                       1000, seed=2)
    res = st.run()
    assert res.rejected == {} and res.accepted == 1000
    p = res.parameters
    assert p[:, :4].min() >= 0 and p[:, 4:].min() >= 0.01 and p[:, 4:].max() <= 1.0
    # truncated, not clipped: no pile-up at the bound, and the spread is still wide
    assert np.mean(p[:, :4] == 0.0) == 0 and p[:, :4].std() > 0.3 * 6.19e9


def test_lognormal_draws_stay_positive(gear):
    res = pm.MonteCarlo(gear, [pm.Lognormal("sun_mesh.stiffness", sigma=1.5, per_planet=True)], 300, seed=1).run()
    assert res.rejected == {} and res.parameters.min() > 0
    # median at the nominal
    assert np.median(res.parameters) == pytest.approx(6.19e9, rel=0.2)


def test_non_positive_radius_draws_are_rejected(gear):
    study = pm.MonteCarlo(gear, [pm.Normal("planet.base_radius", rel_std=1.5, per_planet=True)], 200, seed=2)
    res = study.run()
    assert (res.target_values > 0).all()


# ---- bad input ---------------------------------------------------------------------------

@pytest.mark.parametrize("make, field", [
    (lambda g: pm.MonteCarlo(g, [pm.Normal("sun.colour", std=1)], 10), "sun.colour"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("sun.bearings[2].radial", std=1)], 10), "sun.bearings[2].radial"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("planet.bearings[3].tilt", std=1)], 10), "planet.bearings[3].tilt"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("sun_mesh.stiffness@7", std=1)], 10), "sun_mesh.stiffness@7"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("planet.mass@0", std=1)], 10), "planet.mass@0"),
    (lambda g: pm.Normal("sun_mesh.stiffness", std=-1.0), "sun_mesh.stiffness.std"),
    (lambda g: pm.Normal("sun_mesh.stiffness", rel_std=-0.1), "sun_mesh.stiffness.rel_std"),
    (lambda g: pm.Uniform("sun_mesh.stiffness", half_width=-1.0), "sun_mesh.stiffness.half_width"),
    (lambda g: pm.Uniform("sun_mesh.stiffness", rel=float("nan")), "sun_mesh.stiffness.rel"),
    (lambda g: pm.Lognormal("sun_mesh.stiffness", sigma=-0.1), "sun_mesh.stiffness.sigma"),
    (lambda g: pm.Normal("sun_mesh.stiffness", std=1.0, rel_std=0.1), "sun_mesh.stiffness"),
    (lambda g: pm.Normal("sun_mesh.stiffness"), "sun_mesh.stiffness"),
    (lambda g: pm.Normal("sun.mass", std=1.0, low=2.0, high=1.0), "sun.mass.low"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("sun.mass", std=1)], 0), "samples"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("sun.mass", std=1)], 10, chunk_size=0), "chunk_size"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("sun.mass", std=1)], 10, seed=-1), "seed"),
    (lambda g: pm.MonteCarlo(g, [], 10), "perturbations"),
    (lambda g: pm.MonteCarlo(g, [{"path": "sun.mass", "distribution": "cauchy", "std": 1}], 10),
     "perturbations[0].distribution"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("sun.mass", std=1)], 10).run(backend="spark"), "backend"),
    (lambda g: pm.MonteCarlo(g, [pm.Normal("sun.mass", std=1)], 10).run(backend="dask"), "client"),
])
def test_bad_input_raises_config_error_naming_the_field(gear, make, field):
    with pytest.raises(pm.ConfigError) as err:
        make(gear)
    assert err.value.path == field and str(err.value).startswith(field + ":")


def test_negative_spread_in_a_config_table_names_the_field(gear):
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["montecarlo"] = {"perturbations": [{"path": "sun.mass", "distribution": "normal", "rel_std": -0.1}]}
    with pytest.raises(pm.ConfigError, match=r"^montecarlo\.perturbations\[0\]\.rel_std: must be >= 0"):
        pm.MonteCarlo.from_config(cfg)


@pytest.mark.parametrize("table, field", [
    ({"path": "sun.mass", "distribution": "cauchy", "std": 1.0}, "montecarlo.perturbations[0].distribution"),
    ({"path": "sun.mass", "std": 1.0}, "montecarlo.perturbations[0].distribution"),
    ({"distribution": "normal", "std": 1.0}, "montecarlo.perturbations[0].path"),
    # an unknown key is named like an unknown config key
    ({"path": "sun.mass", "distribution": "normal", "sd": 1.0}, "montecarlo.perturbations[0].sd"),
    ({"path": "sun.colour", "distribution": "normal", "std": 1.0}, "sun.colour"),
    ({"path": "sun.mass", "distribution": "normal", "std": 1.0, "rel_std": 0.1}, "montecarlo.perturbations[0]"),
])
def test_bad_config_tables_raise_config_error(table, field):
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["montecarlo"] = {"samples": 10, "perturbations": [table]}
    with pytest.raises(pm.ConfigError) as err:
        pm.MonteCarlo.from_config(cfg)
    assert err.value.path == field


def test_config_without_or_with_unknown_montecarlo_keys():
    cfg = pm.examples.eritenel_parker_2009_config(4)
    with pytest.raises(pm.ConfigError, match="^montecarlo: required table is missing"):
        pm.MonteCarlo.from_config(cfg)
    cfg["montecarlo"] = {"sample": 10, "perturbations": []}
    with pytest.raises(pm.ConfigError, match=r"^montecarlo\.sample: unknown key"):
        pm.MonteCarlo.from_config(cfg)


# ---- files and configs ---------------------------------------------------------------------

def test_save_load_round_trip(tmp_path, mixed_run):
    path = tmp_path / "mc.npz"
    mixed_run.save(path)
    back = pm.MonteCarloResult.load(path)
    assert_same_result(back, mixed_run)
    assert back.summary() == mixed_run.summary()
    assert back.pair_splitting() == mixed_run.pair_splitting()
    assert back.rejected == mixed_run.rejected and back.rejected
    i = int(back.sample_index[7])
    assert np.array_equal(back.gear(i).natural_frequencies_hz(), mixed_run.gear(i).natural_frequencies_hz())


def test_loading_a_sweep_file_as_a_study_fails(tmp_path, gear):
    path = tmp_path / "sweep.npz"
    pm.sweep(gear, "sun.mass", [0.3, 0.4]).save(path)
    with pytest.raises(pm.ConfigError, match="not a Monte Carlo result"):
        pm.MonteCarloResult.load(path)


MC_TABLE = {"samples": 300, "seed": 7, "chunk_size": 64, "perturbations": [
    {"path": "sun_mesh.stiffness", "distribution": "normal", "rel_std": 0.05, "per_planet": True},
    {"path": "planet.mass", "distribution": "uniform", "rel": 0.01},
    {"path": "ring_mesh.stiffness@2", "distribution": "normal", "std": 1e8, "low": 0.0},
    {"path": "carrier.bearings[0].tilt", "distribution": "lognormal", "sigma": 0.1},
    {"path": "planet_angles_deg", "distribution": "normal", "std": 0.1},
]}


def _direct(gear):
    return pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
                                pm.Uniform("planet.mass", rel=0.01),
                                pm.Normal("ring_mesh.stiffness@2", std=1e8, low=0.0),
                                pm.Lognormal("carrier.bearings[0].tilt", sigma=0.1),
                                pm.Normal("planet_angles_deg", std=0.1, per_planet=True)], 300, seed=7)


def test_from_config_dict_equals_the_direct_study(gear):
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["montecarlo"] = copy.deepcopy(MC_TABLE)
    study = pm.MonteCarlo.from_config(cfg)
    assert (study.samples, study.seed, study.chunk_size) == (300, 7, 64)
    assert study.gear == gear
    assert [p.per_planet for p in study.perturbations] == [True, False, False, False, True]
    assert study.parameter_names[:5] == [f"sun_mesh.stiffness@{i}" for i in range(1, 5)] + ["planet.mass"]
    assert_same_result(study.run(), _direct(gear).run())
    # samples and seed can be overridden
    other = pm.MonteCarlo.from_config(cfg, samples=20, seed=8)
    assert (other.samples, other.seed) == (20, 8)


def test_from_config_through_a_toml_file(tmp_path, gear):
    cfg = pm.examples.eritenel_parker_2009_config(4)
    cfg["montecarlo"] = copy.deepcopy(MC_TABLE)
    path = tmp_path / "study.toml"
    path.write_text(dumps_toml(cfg))
    back = load_toml(path)
    assert back["montecarlo"] == MC_TABLE
    assert_same_result(pm.MonteCarlo.from_config(back).run(), _direct(gear).run())
