"""Hostile inputs (the findings of a fuzzing run), one test or more per finding: every case
ends in a valid gear or a ConfigError naming the field, never another exception, an
abort, a hang or a silently wrong answer. Saved study files: test_studyfile_validation.py;
the random search itself: test_fuzz.py."""

from __future__ import annotations

import copy
import math
import os
import threading
import time
import _thread

import numpy as np
import pytest

import planetmodes as pm
from planetmodes import classify, schema
from planetmodes.config import validate
from planetmodes.studies import batch as batch_mod

P4 = pm.examples.eritenel_parker_2009_config(4)


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(4)


def wide_config(planets: int) -> dict:
    """The example gear with a sun large enough for `planets` equally spaced planets
    (15 % more than the touching limit r_s = r_p (1 / sin(pi / p) - 1), as the benches)."""
    d = pm.examples.eritenel_parker_2009_config(1)
    r_p = d["planet"]["base_radius"]
    d["sun"]["base_radius"] = max(0.024, 1.15 * r_p * (1.0 / math.sin(math.pi / planets) - 1.0))
    d["ring"]["base_radius"] = d["sun"]["base_radius"] + 2 * r_p
    d["planets"] = planets
    d.pop("planet_angles_deg")
    return d


def cfg_with(**changes) -> dict:
    """The 4-planet example with "a.b.0.c" style keys (written a__b__0__c) changed."""
    d = copy.deepcopy(P4)
    for key, value in changes.items():
        *parts, last = key.split("__")
        x = d
        for p in parts:
            x = x[int(p)] if p.isdigit() else x[p]
        x[int(last) if last.isdigit() else last] = value
    return d


def raises_field(field: str, fn, *args, **kwargs) -> pm.ConfigError:
    with pytest.raises(pm.ConfigError) as err:
        fn(*args, **kwargs)
    assert err.value.path == field, str(err.value)
    assert str(err.value).startswith(field + ":")
    return err.value


# ---- 1. planet angles: bounded, so the model and the tuned test see one geometry ----------

@pytest.mark.parametrize("angles, field", [
    ([0, 90, 180, 1e20], "planet_angles_deg[3]"),
    ([1e20, 90, 180, 270], "planet_angles_deg[0]"),
    ([0, 90, 180, 1e16], "planet_angles_deg[3]"),
    ([0, 90, 180, -720.5], "planet_angles_deg[3]"),
])
def test_huge_planet_angles_are_rejected(angles, field):
    err = raises_field(field, pm.PlanetaryGear, cfg_with(planet_angles_deg=angles))
    assert "[-720, 720] deg" in str(err)


def test_angles_within_two_turns_are_the_same_geometry():
    # 640 deg = 280 deg: one answer from the tuned test, the full and the structured path
    ref = pm.PlanetaryGear(cfg_with(planet_angles_deg=[0, 90, 180, 280]))
    wrapped = pm.PlanetaryGear(cfg_with(planet_angles_deg=[0, 90, 180, 640]))
    assert not ref.is_tuned() and not wrapped.is_tuned()
    f = wrapped.natural_frequencies_hz()
    np.testing.assert_allclose(f, ref.natural_frequencies_hz(), rtol=1e-8)
    np.testing.assert_allclose(f[:3], [952.0, 3106.0, 3134.0], atol=0.5)
    np.testing.assert_allclose(wrapped.modes().frequencies_hz, f, rtol=1e-10)
    # equally spaced, written with whole extra turns: tuned, and both solvers agree
    turned = pm.PlanetaryGear(cfg_with(planet_angles_deg=[-720, 90, 540, 630]))
    assert turned.is_tuned()
    full = turned.modes("full").frequencies_hz
    np.testing.assert_allclose(turned.modes("structured").frequencies_hz, full, rtol=1e-10,
                               atol=1e-9 * full.max())


def test_batch_flags_a_planet_angle_outside_the_range(gear):
    res = pm.solve_batch(gear, "planet_angles_deg@4", [[270.0], [1e20], [-800.0]])
    assert res.status.tolist() == [0, 1, 1]
    assert "must be in [-720, 720] deg" in res.failures[1]
    assert np.all(res.eigenvalues[1:] == 0)


# ---- 2. sizes: planet counts, threads, samples, sweep points, files, Ctrl-C ---------------

@pytest.mark.parametrize("planets", [257, 6000, 99999999999999999999999])
def test_planet_counts_no_gear_has_are_config_errors(planets):
    t = time.perf_counter()
    err = raises_field("planets", pm.PlanetaryGear, wide_config(8) | {"planets": planets})
    assert f"must be <= {schema.MAX_PLANETS}" in str(err)
    raises_field("planets", pm.examples.eritenel_parker_2009_config, planets)
    assert time.perf_counter() - t < 1.0


def test_the_largest_planet_count_builds_fast_and_duplicate_angles_are_found():
    t = time.perf_counter()
    wide = wide_config(schema.MAX_PLANETS)
    gear = pm.PlanetaryGear(wide)
    assert gear.planets == schema.MAX_PLANETS and gear.is_tuned()
    angles = [360.0 * i / 256 for i in range(256)]
    angles[200] = angles[3] + 360.0
    err = raises_field("planet_angles_deg", pm.PlanetaryGear, wide | {"planet_angles_deg": angles})
    assert "planets 4 and 201 are at the same angle" in str(err)
    assert time.perf_counter() - t < 10.0


def test_bearing_and_override_counts_are_bounded():
    raises_field("sun.bearings", pm.PlanetaryGear,
                 cfg_with(sun__bearings=[{"axial_position": 0.0}] * (schema.MAX_BEARINGS + 1)))
    raises_field("planet_overrides", pm.PlanetaryGear,
                 cfg_with(planet_overrides=[{"planet": 1}] * 5))


def test_thread_counts_are_checked_and_capped(gear):
    one = pm.solve_batch(gear, "sun.mass", [[0.3], [0.31]], threads=1)
    many = pm.solve_batch(gear, "sun.mass", [[0.3], [0.31]], threads=100000)
    huge = pm.solve_batch(gear, "sun.mass", [[0.3], [0.31]], threads=10**30)
    assert np.array_equal(one.eigenvalues, many.eigenvalues)
    assert np.array_equal(one.eigenvalues, huge.eigenvalues)
    assert batch_mod.threads_arg(10**6) == schema.machine_threads()
    for bad in (0, -1, True, 1.5, "2"):
        raises_field("threads", pm.solve_batch, gear, "sun.mass", [0.3], threads=bad)
        raises_field("threads", pm.MonteCarlo(gear, [pm.Normal("sun.mass", rel_std=0.01)], 4).run,
                     threads=bad)


def test_samples_and_points_are_bounded_and_checked_against_memory(gear, monkeypatch):
    study = [pm.Normal("sun.mass", rel_std=0.01)]
    raises_field("samples", pm.MonteCarlo, gear, study, 10**30)
    raises_field("samples", pm.MonteCarlo, gear, study, schema.MAX_SAMPLES + 1)
    raises_field("values", pm.sweep, gear, "sun.mass", np.linspace(0.2, 0.4, schema.MAX_SWEEP_POINTS + 1))
    monkeypatch.setattr(batch_mod, "memory_budget", lambda: 10**6)
    err = raises_field("samples", pm.MonteCarlo(gear, study, 100000).run)
    assert "GiB" in str(err)
    raises_field("values", pm.sweep, gear, "sun.mass", np.linspace(0.2, 0.4, 10000))
    raises_field("values", pm.solve_batch, gear, "sun.mass", np.full(100000, 0.3), shapes=True)


def test_cli_sweep_and_planets_beyond_the_limits_exit_2(tmp_path, capsys, monkeypatch):
    from planetmodes.cli import main

    out = str(tmp_path / "s.npz")
    example = ["--example", "eritenel-parker-2009"]
    assert main(["sweep", *example, "--path", "sun.mass", "--values", "0.1", "1",
                 str(schema.MAX_SWEEP_POINTS + 1), "--out", out]) == 2
    assert "COUNT must be <=" in capsys.readouterr().err
    assert main(["modes", *example, "--planets", str(10**30)]) == 2
    assert "planets: must be <= 256" in capsys.readouterr().err
    assert main(["modes", *example, "--planets", "10**30"]) == 2
    monkeypatch.setattr(batch_mod, "memory_budget", lambda: 10**6)
    assert main(["sweep", *example, "--path", "sun.mass", "--values", "0.1", "1", "400000",
                 "--out", out]) == 2
    assert "GiB" in capsys.readouterr().err
    assert not os.path.exists(out)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_or_a_device_is_refused_not_read(tmp_path, capsys):
    from planetmodes.cli import main

    fifo = tmp_path / "gear.toml"
    os.mkfifo(fifo)
    t = time.perf_counter()
    with pytest.raises(pm.ConfigError, match="is a FIFO, not a regular file"):
        pm.config.load_toml(fifo)
    assert main(["modes", str(fifo)]) == 2
    assert main(["plot-study", str(fifo), "-o", str(tmp_path / "x.png")]) == 2
    with pytest.raises(pm.ConfigError, match="FIFO"):
        pm.MonteCarloResult.load(fifo)
    if os.path.exists("/dev/zero"):
        with pytest.raises(pm.ConfigError, match="is a device"):
            pm.config.load_toml("/dev/zero")
    assert time.perf_counter() - t < 5.0
    capsys.readouterr()


def test_a_huge_config_file_is_refused(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text("# " + "x" * schema.MAX_CONFIG_BYTES + "\n")
    with pytest.raises(pm.ConfigError, match="too large"):
        pm.config.load_toml(path)


def test_ctrl_c_stops_a_long_batch_promptly(gear):
    # a batch of ~20 s (measured on small ones first: the best of three, so that a load
    # spike during one cannot make the long batch short), interrupted after 0.3 s
    def small() -> float:
        t = time.perf_counter()
        pm.solve_batch(gear, "sun.mass", np.full(512, 0.3), threads=1)
        return time.perf_counter() - t

    per_sample = min(small() for _ in range(3)) / 512
    samples = int(min(2e7, max(20.0 / per_sample, 4096)))
    timer = threading.Timer(0.3, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            pm.solve_batch(gear, "sun.mass", np.full(samples, 0.3), threads=1)
    finally:
        timer.cancel()
    assert time.perf_counter() - start < 3.0


# ---- 3. canonical bases: no decomposition per vector of a group ---------------------------

def _reference_block(u, m, sm):
    """The pivot rule as first written: one SVD of the rest per vector (O(n g^3))."""
    out, size = [], u.shape[1]
    for _ in range(size):
        d = classify._pivot(m * np.sum(u**2, axis=1))
        v = u @ (m[d] * u[d])
        v /= np.sqrt(v @ (m * v))
        out.append(v)
        rem = u - np.outer(v, v @ (m[:, None] * u))
        left, _, _ = np.linalg.svd(sm[:, None] * rem, full_matrices=False)
        u = left[:, :size - len(out)] / sm[:, None]
    return np.stack(out, axis=1)


def test_canonical_block_is_the_pivot_rule():
    rng = np.random.default_rng(3)
    for _ in range(30):
        n, g = 48, int(rng.integers(1, 14))
        m = rng.uniform(0.05, 4.0, n)
        w, _ = np.linalg.qr(rng.standard_normal((n, g)))
        u = w / np.sqrt(m)[:, None]
        got = np.stack(classify._canonical_block(u, m, np.sqrt(m)), axis=1)
        np.testing.assert_allclose(got, _reference_block(u, m, np.sqrt(m)), atol=1e-10)
        np.testing.assert_allclose(got.T @ (m[:, None] * got), np.eye(g), atol=1e-12)


def test_canonical_shapes_cost_does_not_grow_with_the_group_size(monkeypatch):
    calls = []
    svd = np.linalg.svd
    monkeypatch.setattr(np.linalg, "svd", lambda *a, **k: (calls.append(1), svd(*a, **k))[1])
    counts = {}
    for p in (8, 24):
        g = pm.PlanetaryGear(wide_config(p))
        lam, q = pm._core.solve(g.planets, g._counts, g._params, True)
        calls.clear()
        classify.canonical_shapes(g, lam, q)
        counts[p] = len(calls)
    # planet groups have p - 3 modes; the decompositions are per group, not per mode
    assert counts[24] == counts[8], counts


# ---- 5. exception types that should be field-named errors ---------------------------------

@pytest.mark.parametrize("path", ["ring_mesh.stiffness\nx", "sun.ma\nss", "sun.bearings[1].radial\n.x",
                                  "sun.bearings[*].radial\nx", "sun_mesh.stiffness@²",
                                  "sun_mesh.stiffness@٣", "sun.maſs", "planet.bearings[*].tilt@²"])
def test_bad_paths_name_themselves(gear, path):
    raises_field(path, pm.solve_batch, gear, path, [1.0])


@pytest.mark.parametrize("path", ["ring_mesh.stiffness\n", " sun.mass", "sun.bearings[1].radial\n"])
def test_surrounding_whitespace_of_a_path_is_ignored(gear, path):
    # no KeyError from a slot that does not exist: the path is the one without the blanks
    got = pm.solve_batch(gear, path, [[2e9]])
    want = pm.solve_batch(gear, path.strip(), [[2e9]])
    assert got.status.tolist() == want.status.tolist()
    assert np.array_equal(got.eigenvalues, want.eigenvalues)


def test_a_bearing_index_with_a_leading_zero_is_that_bearing(gear):
    a = pm.solve_batch(gear, "sun.bearings[01].radial", [[4e8]])
    b = pm.solve_batch(gear, "sun.bearings[1].radial", [[4e8]])
    assert a.status.tolist() == [0] and np.array_equal(a.eigenvalues, b.eigenvalues)


def test_studies_accept_a_config_dict_or_name_the_gear():
    study = [pm.Normal("sun.mass", rel_std=0.01)]
    assert pm.MonteCarlo(P4, study, 8).run(progress=False).samples == 8
    assert pm.solve_batch(P4, "sun.mass", [0.3]).status.tolist() == [0]
    assert pm.sweep(P4, "sun.mass", [0.3, 0.31, 0.32]).shape == (3,)
    for fn, args in ((pm.MonteCarlo, (study, 8)), (pm.solve_batch, ("sun.mass", [0.3])),
                     (pm.sweep, ("sun.mass", [0.3, 0.31]))):
        raises_field("gear", fn, "gear.toml", *args)
        raises_field("gear", fn, None, *args)


def test_bad_client_and_tracking_arguments(gear):
    study = pm.MonteCarlo(gear, [pm.Normal("sun.mass", rel_std=0.01)], 4)
    raises_field("client", study.run, backend="dask", client=5)
    modes = gear.modes()
    raises_field("modes_a", pm.track_modes, None, modes)
    raises_field("modes_b", pm.track_modes, modes, "modes")


def test_dpi_and_frames_are_bounded(capsys, tmp_path):
    from planetmodes.cli import main

    example = ["--example", "eritenel-parker-2009"]
    assert main(["plot-mode", *example, "-o", str(tmp_path / "m.png"), "--dpi", "100000"]) == 2
    assert f"must be <= {schema.MAX_DPI}" in capsys.readouterr().err
    assert main(["plot-mode", *example, "-o", str(tmp_path / "m.gif"), "--frames", "100000"]) == 2
    capsys.readouterr()


def test_toml_perturbation_with_a_number_for_its_path():
    text = pm.config.dumps_toml(P4) + '\n[[montecarlo.perturbations]]\npath = 5\n' \
        'distribution = "normal"\nstd = 1.0\n'
    raises_field("montecarlo.perturbations[0].path", pm.MonteCarlo.from_config, pm.config.loads_toml(text))


# ---- 6. extreme finite values: the field and the range, never a solver message -------------

@pytest.mark.parametrize("key, value, unit", [
    ("sun__mass", 1e-300, "kg"), ("sun__mass", 1e300, "kg"),
    ("planet__tilt_inertia", 1.7976931348623157e308, "kg m^2"),
    ("carrier__polar_inertia", 1e-13, "kg m^2"),
    ("sun__bearings__0__radial", 1e300, "N/m"), ("ring__bearings__0__tilt", 1.8e307, "N m/rad"),
    ("sun_mesh__stiffness", 1e308, "N/m"), ("ring_mesh__tilt_stiffness", 1e21, "N m/rad"),
    ("planet__base_radius", 1e-9, "m"), ("sun__mass_center", 1e4, "m"),
    ("ring_mesh__stiffness_center", -1e300, "m"),
])
def test_extreme_values_name_the_field_and_the_range(key, value, unit):
    field = key.replace("__0__", ".bearings[0].").replace("__bearings", "").replace("__", ".")
    field = field.replace("bearings[0].bearings[0]", "bearings[0]")
    err = raises_field(field, pm.PlanetaryGear, cfg_with(**{key: value}))
    assert f"] {unit} (the representable range)" in str(err)


@pytest.mark.parametrize("corner", ["stiff-light", "soft-heavy", "mixed"])
def test_gears_at_the_ends_of_the_ranges_solve(corner):
    lo_m, hi_m = schema.QUANTITIES["mass"]
    _, hi_k = schema.QUANTITIES["stiffness"]
    d = copy.deepcopy(P4)
    for name in schema.BODY_TABLES:
        body = d[name]
        for key in ("mass", "tilt_inertia", "polar_inertia"):
            body[key] = {"stiff-light": lo_m, "soft-heavy": hi_m, "mixed": lo_m if name == "sun" else hi_m}[corner]
        for b in body["bearings"]:
            for key in ("radial", "axial", "tilt", "torsional"):
                b[key] = hi_k if corner != "soft-heavy" else 1.0
    for mesh in ("sun_mesh", "ring_mesh"):
        d[mesh]["stiffness"] = hi_k if corner != "soft-heavy" else 1.0
    gear = pm.PlanetaryGear(d)
    f = gear.natural_frequencies_hz()
    assert np.all(np.isfinite(f)) and np.all(f >= 0)
    for method in ("full", "structured"):
        modes = gear.modes(method)
        assert np.all(np.isfinite(modes.shapes)) and np.all(np.isfinite(modes.eigenvalues))
        m = np.diag(gear.mass_matrix())
        assert np.abs(np.sum(modes.shapes**2 * m[:, None], axis=0) - 1).max() < 1e-6


# ---- 7. perturbation fields: the config's rules and messages ------------------------------

@pytest.mark.parametrize("kwargs, field, problem", [
    ({"rel_std": 0.1, "per_planet": "no"}, "sun_mesh.stiffness.per_planet", "must be true or false"),
    ({"rel_std": 0.1, "per_planet": "false"}, "sun_mesh.stiffness.per_planet", "must be true or false"),
    ({"rel_std": 0.1, "per_planet": 1}, "sun_mesh.stiffness.per_planet", "must be true or false"),
    ({"std": "0.1"}, "sun_mesh.stiffness.std", "must be a number"),
    ({"std": True}, "sun_mesh.stiffness.std", "must be a number"),
    ({"std": "x"}, "sun_mesh.stiffness.std", "must be a number"),
    ({"std": [1]}, "sun_mesh.stiffness.std", "must be a number"),
    ({"std": math.inf}, "sun_mesh.stiffness.std", "must be finite"),
    ({"std": 1.0, "low": "0"}, "sun_mesh.stiffness.low", "must be a number"),
])
def test_perturbation_fields_follow_the_config_rules(kwargs, field, problem):
    err = raises_field(field, pm.Normal, "sun_mesh.stiffness", **kwargs)
    assert problem in str(err)
    # in a config table the value gets exactly the message the config field itself gets
    # (strings are quantity strings there: "0.1" has no unit)
    table = {"path": "sun_mesh.stiffness", "distribution": "normal", **kwargs}
    key = field.rsplit(".", 1)[1]
    where = f"montecarlo.perturbations[0].{key}"
    err = raises_field(where, pm.MonteCarlo.from_config, cfg_with(montecarlo={"perturbations": [table]}))
    if key == "per_planet":
        assert problem in str(err)
    else:
        same = raises_field("sun_mesh.stiffness", pm.PlanetaryGear, cfg_with(sun_mesh__stiffness=kwargs[key]))
        assert str(err)[len(where):] == str(same)[len("sun_mesh.stiffness"):]


def test_a_perturbation_path_with_a_superscript_planet(gear):
    raises_field("sun_mesh.stiffness@²", pm.MonteCarlo, gear, [pm.Normal("sun_mesh.stiffness@²", std=1.0)], 4)


# ---- 8. smaller ones ---------------------------------------------------------------------

def test_summary_quantiles_get_distinct_columns(gear):
    res = pm.MonteCarlo(gear, [pm.Normal("sun.mass", rel_std=0.01)], 40).run(progress=False)
    row = res.summary(quantiles=(0.05, 0.051, 0.5))[0]
    assert {"q05_hz", "q05_1_hz", "q50_hz"} <= set(row)
    assert row["q05_hz"] <= row["q05_1_hz"] <= row["q50_hz"]
    raises_field("quantiles[1]", res.summary, quantiles=(0.05, 0.05))
    raises_field("quantiles[0]", res.summary, quantiles=(1.5,))


def test_save_returns_the_path_written_and_the_cli_prints_it(gear, tmp_path, capsys):
    from planetmodes.cli import main

    res = pm.MonteCarlo(gear, [pm.Normal("sun.mass", rel_std=0.01)], 8).run(progress=False)
    assert res.save(tmp_path / "study") == tmp_path / "study.npz"
    assert (tmp_path / "study.npz").is_file() and not (tmp_path / "study").exists()
    out = str(tmp_path / "sw")
    assert main(["sweep", "--example", "eritenel-parker-2009", "--path", "sun.mass",
                 "--values", "0.3", "0.4", "3", "--out", out]) == 0
    assert capsys.readouterr().out.strip().endswith(f"wrote {out}.npz")


def test_to_toml_of_odd_tables_and_names_is_a_config_error():
    raises_field("montecarlo.samples", pm.PlanetaryGear, cfg_with(montecarlo={"samples": None}))
    raises_field("montecarlo.a[1]", pm.PlanetaryGear, cfg_with(montecarlo={"a": [1, object()]}))
    raises_field("name", pm.PlanetaryGear, cfg_with(name="gear \udc80"))
    deep: dict = {}
    node = deep
    for _ in range(schema.MAX_NESTING + 2):
        node["x"] = {}
        node = node["x"]
    with pytest.raises(pm.ConfigError, match="nested more than"):
        validate(cfg_with(sweep=deep))
    with pytest.raises(pm.ConfigError, match="nested too deeply|invalid TOML"):
        pm.config.loads_toml("a = " + "[" * 100000 + "]" * 100000)


def test_report_checks_its_path_before_rendering(gear, tmp_path, monkeypatch):
    from planetmodes import report

    monkeypatch.setattr(report, "render_report", lambda *a, **k: pytest.fail("rendered"))
    modes = gear.modes()
    for bad in (tmp_path / "missing" / "r.html", tmp_path):
        with pytest.raises(pm.ConfigError):
            report.write_report(modes, bad)
