"""The findings of a first-use trial, each with the test that would have caught it:
overlapping planets, mode numbering, bearings[*] and tied paths, the sweep plot's marks,
messages, table export, quantity strings, short reprs and printed digits.
(The command line's side is in test_usertrial_cli.py.)"""

import math
import subprocess
import sys

import numpy as np
import pytest

import planetmodes as pm
from planetmodes import plotting
from planetmodes.export import format_hz


def _close(fig):
    from planetmodes.plotting.common import close_figure

    close_figure(fig)


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(planets=4)


@pytest.fixture(scope="module")
def modes(gear):
    return gear.modes()


# ---- 2. overlapping planets are refused when the gear is built ---------------------------------
def test_twelve_equally_spaced_planets_are_refused_naming_planets():
    cfg = pm.examples.eritenel_parker_2009_config(planets=4)
    cfg.update(planets=12)
    del cfg["planet_angles_deg"]
    with pytest.raises(pm.ConfigError) as err:
        pm.PlanetaryGear.from_dict(cfg)
    assert err.value.path == "planets"
    assert "planets 1 and 2 overlap" in str(err.value) and "at most 7" in str(err.value)


def test_the_example_says_how_many_planets_fit():
    assert pm.examples.max_planets() == 7
    pm.examples.eritenel_parker_2009(planets=7)
    with pytest.raises(pm.ConfigError) as err:
        pm.examples.eritenel_parker_2009(planets=12)
    assert err.value.path == "planets"
    assert "at most 7 equally spaced planets" in str(err.value) and str(err.value).endswith("got 12")


def test_close_planet_angles_are_refused_naming_the_angles_and_the_planets():
    cfg = pm.examples.eritenel_parker_2009_config(planets=4)
    cfg["planet_angles_deg"] = [0, 10, 180, 270]
    with pytest.raises(pm.ConfigError) as err:
        pm.PlanetaryGear.from_dict(cfg)
    assert err.value.path == "planet_angles_deg"
    msg = str(err.value)
    assert "planets 1 and 2 overlap" in msg and "10 deg apart" in msg and "47.16 deg needed" in msg


def test_the_gear_and_the_batch_engine_use_one_overlap_rule(gear):
    """Planet 2 moved towards planet 1 in fine steps: the gear builds exactly where the
    batch engine accepts the sample."""
    angles = np.linspace(40.0, 55.0, 61)
    res = pm.solve_batch(gear, "planet_angles_deg@2", angles[:, None])
    for a, status in zip(angles, res.status):
        cfg = gear.to_dict()
        cfg["planet_angles_deg"][1] = float(a)
        try:
            pm.PlanetaryGear.from_dict(cfg)
            builds = True
        except pm.ConfigError as err:
            assert err.path == "planet_angles_deg"
            builds = False
        assert builds == (status != 2), a
    assert (res.status == 2).any() and (res.status == 0).any()


def test_the_clearing_angle_is_the_boundary():
    """At the angle the message names, two pitch circles touch: 2 a sin(g/2) = 2 r_p / cos."""
    c = math.cos(math.radians(21.3))
    a, r = (0.024 + 0.016) / c, 0.016 / c
    g = math.degrees(2 * math.asin(r / a))
    assert g == pytest.approx(47.156, abs=1e-3)
    cfg = pm.examples.eritenel_parker_2009_config(planets=2)
    cfg["planet_angles_deg"] = [0.0, g * (1 + 1e-9)]
    pm.PlanetaryGear.from_dict(cfg)
    cfg["planet_angles_deg"] = [0.0, g * (1 - 1e-9)]
    with pytest.raises(pm.ConfigError, match="planets 1 and 2 overlap"):
        pm.PlanetaryGear.from_dict(cfg)


# ---- 3. mode numbering: arrays 0-based, records and labels 1-based -------------------------------
def test_indices_are_array_positions_and_records_count_from_one(modes):
    rows = modes.rows()
    for i in modes.indices("P"):
        assert rows[i]["mode"] == i + 1 and rows[i]["type"] == "planet"
    fig = modes.plot_shape(int(modes.indices("P")[0]))
    try:
        assert fig._suptitle.get_text().startswith(f"Mode {int(modes.indices('P')[0]) + 1}:")
    finally:
        _close(fig)


def test_veering_records_count_points_from_one(gear):
    res = pm.sweep(gear, "sun_mesh.stiffness", np.geomspace(2e8, 6e8, 21))
    assert res.veering
    for e in res.veering:
        assert 1 <= e["point"] <= 21 and e["value"] == res.values[e["point"] - 1, 0]
        assert all(m >= 1 for m in e["modes"])


def test_monte_carlo_records_count_modes_from_one(gear):
    res = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=0.02, per_planet=True)],
                        samples=40, seed=3).run(progress=False)
    assert [r["mode"] for r in res.summary()] == list(range(1, 43))
    for r in res.pair_splitting():
        assert min(r["modes"]) >= 1 and res.nominal_multiplicity[r["modes"][0] - 1] == len(r["modes"])
    long = res.records("samples")
    assert long[0]["mode"] == 1 and long[0]["sample_index"] == int(res.sample_index[0])


# ---- 4. bearings[*] and tied paths ----------------------------------------------------------------
def _with(gear, edit):
    cfg = gear.to_dict()
    edit(cfg)
    return pm.PlanetaryGear.from_dict(cfg)


def test_every_bearing_of_a_body(gear):
    from planetmodes.studies.paths import resolve_path

    assert [t.label for t in resolve_path(gear, "sun.bearings[*].radial")] == [
        "sun.bearings[0].radial", "sun.bearings[1].radial"]
    assert len(resolve_path(gear, "planet.bearings[*].tilt")) == 8
    assert [t.label for t in resolve_path(gear, "planet.bearings[*].tilt@3")] == [
        "planet.bearings[0].tilt@3", "planet.bearings[1].tilt@3"]
    k = np.array([2e8, 1e9])
    res = pm.sweep(gear, "sun.bearings[*].radial", k)

    def both(v):
        def edit(cfg):
            for b in cfg["sun"]["bearings"]:
                b["radial"] = v
        return edit

    for i, v in enumerate(k):
        np.testing.assert_allclose(res.frequencies_hz[i], _with(gear, both(v)).modes("fast").frequencies_hz,
                                   rtol=1e-9, atol=1e-6)


def test_a_bearing_path_without_index_says_how_to_write_it(gear):
    with pytest.raises(pm.ConfigError, match=r"sun\.bearings\[\*\]\.radial for every bearing"):
        pm.sweep(gear, "sun.bearings.radial", [1e8, 2e8])


def test_tied_paths_move_together_by_value(gear):
    k = np.array([3e8, 8e8])
    res = pm.sweep(gear, "sun.bearings[*].radial + ring.bearings[*].radial", k)
    assert res.paths == ["sun.bearings[*].radial + ring.bearings[*].radial"]

    def edit(v):
        def f(cfg):
            for body in ("sun", "ring"):
                for b in cfg[body]["bearings"]:
                    b["radial"] = v
        return f

    for i, v in enumerate(k):
        np.testing.assert_allclose(res.frequencies_hz[i], _with(gear, edit(v)).modes("fast").frequencies_hz,
                                   rtol=1e-9, atol=1e-6)
    # the list form is the same axis
    again = pm.sweep(gear, [["sun.bearings[*].radial", "ring.bearings[*].radial"]], [k])
    np.testing.assert_array_equal(again.eigenvalues, res.eigenvalues)


def test_tied_paths_move_together_by_a_factor_with_tracking(gear, modes):
    factors = np.linspace(0.8, 1.25, 10)
    factors[3] = 1.0
    res = pm.sweep(gear, "sun_mesh.stiffness + ring_mesh.stiffness", factors, relative=True)
    assert res.relative == [True] and "factor" in repr(res)
    # the nominal point (the structured solver's modes agree with the full solve to ~1e-7)
    np.testing.assert_allclose(res.frequencies_hz[3], modes.frequencies_hz, rtol=1e-6)

    def scaled(cfg):
        cfg["sun_mesh"]["stiffness"] *= factors[-1]
        cfg["ring_mesh"]["stiffness"] *= factors[-1]

    np.testing.assert_allclose(res.frequencies_hz[-1], _with(gear, scaled).modes("fast").frequencies_hz,
                               rtol=1e-9, atol=1e-6)
    # tracking kept: every row of order is a permutation, and the types stay pure
    assert all(sorted(r) == list(range(42)) for r in res.order)
    assert res.purity.min() > 1 - 1e-9


def test_tied_paths_of_different_units_need_a_factor(gear):
    with pytest.raises(pm.ConfigError, match="different units.*relative=True"):
        pm.sweep(gear, "sun_mesh.stiffness + sun_mesh.tilt_stiffness", [1e9, 2e9])
    pm.sweep(gear, "sun_mesh.stiffness + sun_mesh.tilt_stiffness", [0.9, 1.1], relative=True)
    with pytest.raises(pm.ConfigError, match="address sun_mesh.stiffness@1 twice"):
        pm.sweep(gear, "sun_mesh.stiffness + sun_mesh.stiffness@1", [1e9, 2e9])


def test_a_tied_monte_carlo_draw_is_shared(gear):
    study = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness + ring_mesh.stiffness", rel_std=0.05)],
                          samples=30, seed=5)
    res = study.run(progress=False)
    assert res.parameter_names == ["sun_mesh.stiffness + ring_mesh.stiffness"]
    ratio = res.target_values / study.nominal_values[None, :]
    np.testing.assert_allclose(ratio, ratio[:, :1] * np.ones_like(ratio), rtol=1e-12)
    with pytest.raises(pm.ConfigError, match="relative spread"):
        pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness + sun_mesh.tilt_stiffness", std=1e8)], 10)


# ---- 5. the sweep plot marks only what it draws --------------------------------------------------
def test_sweep_plot_marks_only_drawn_modes(gear):
    res = pm.sweep(gear, "ring_mesh.stiffness", np.geomspace(5e9, 5e10, 30))
    fig = plotting.plot_sweep(res)
    try:
        ax = fig.axes[0]
        drawn = [ln for ln in ax.get_lines() if str(ln.get_gid()).startswith("mode:")]
        shown = {int(str(ln.get_gid()).split(":")[1]) for ln in drawn}
        ys = [y for ln in drawn for y in ln.get_ydata()]
        marks = [ln for ln in ax.get_lines() if ln.get_marker() == "x" and ln.get_linestyle() == "None"]
        for mk in marks:
            for y in mk.get_ydata():
                assert np.isclose(ys, y, rtol=1e-12).any(), y
        expected = [e for e in res.veering if e["kind"] == "crossing"
                    and {m - 1 for m in e["modes"]} <= shown]
        assert len(marks) == len(expected)
        assert shown == set(range(12))      # the lowest 12: crossings with modes 13+ are not marked
    finally:
        _close(fig)


# ---- 6. messages ---------------------------------------------------------------------------------
def test_missing_bearing_says_which_indices_are_valid(gear):
    with pytest.raises(pm.ConfigError) as err:
        pm.sweep(gear, "sun.bearings[2].radial", [1e8, 2e8])
    assert str(err.value) == ("sun.bearings[2].radial: no bearing 2: sun has 2 bearings: valid "
                              "indices 0 and 1, or [*] for all, got 2")


def test_unphysical_sweep_point_is_one_statement_in_the_users_paths(gear):
    with pytest.raises(pm.ConfigError) as err:
        pm.sweep(gear, "ring_mesh.stiffness", [-1.0, 2e10])
    assert str(err.value) == "values[0]: ring_mesh.stiffness@1: must be >= 0, got -1.0"
    with pytest.raises(pm.ConfigError) as err:
        pm.sweep(gear, "planet_angles_deg@2", [5.0, 90.0])
    assert str(err.value).startswith("values[0]: planets 1 and 2 overlap: their centres are")
    assert "mm apart" in str(err.value)


# ---- 7. export -----------------------------------------------------------------------------------
def test_tables_as_csv_and_json_without_pandas(monkeypatch, gear, modes):
    import csv
    import io
    import json

    monkeypatch.setitem(sys.modules, "pandas", None)
    rows = list(csv.DictReader(io.StringIO(modes.to_csv())))
    assert len(rows) == 42 and rows[0]["mode"] == "1" and float(rows[0]["frequency_hz"]) == modes.frequencies_hz[0]
    shapes = json.loads(modes.to_json(table="shapes"))
    assert len(shapes) == 42 * 42 and shapes[1]["dof"] == "sun.theta" and shapes[1]["mode"] == 1
    assert shapes[1]["value"] == modes.shapes[1, 0]
    sw = pm.sweep(gear, "ring_mesh.stiffness", [2e10, 2.2e10, 2.4e10])
    pts = list(csv.DictReader(io.StringIO(sw.to_csv())))
    assert len(pts) == 3 * 42 and pts[-1]["point"] == "3" and pts[-1]["mode"] == "42"
    assert float(pts[-1]["ring_mesh.stiffness"]) == 2.4e10
    for res in (modes, sw):
        with pytest.raises(ImportError, match=r"pip install planetmodes\[pandas\]"):
            res.to_pandas()


def test_to_pandas_on_every_result(gear, modes):
    pd = pytest.importorskip("pandas")
    mc = pm.MonteCarlo(gear, [pm.Normal("ring_mesh.stiffness", rel_std=0.03, per_planet=True)],
                       samples=25, seed=2).run(progress=False)
    summary = mc.to_pandas()
    assert summary.index.name == "mode" and list(summary.index[:2]) == [1, 2]
    long = mc.to_pandas("samples")
    assert len(long) == mc.accepted * 42
    np.testing.assert_allclose(long["frequency_hz"].to_numpy().reshape(mc.accepted, 42),
                               mc.tracked_frequencies_hz)
    assert list(mc.to_pandas("parameters").columns) == ["sample_index", *mc.parameter_names]
    assert isinstance(mc.to_pandas("splitting"), pd.DataFrame)
    sw = pm.sweep(gear, "ring_mesh.stiffness", [2e10, 2.4e10])
    assert len(sw.to_pandas()) == 2 * 42
    batch = pm.solve_batch(gear, "sun_mesh.stiffness", [[6e9], [6.5e9]], purity=True)
    assert set(batch.to_pandas().columns) >= {"sample_index", "mode", "frequency_hz", "type"}
    assert modes.to_pandas("shapes").shape == (42 * 42, 6)
    match = pm.track_modes(modes, modes).to_pandas()
    assert list(match["matched_mode"][:3]) == [1, 2, 3] and match["mode"].iloc[0] == 1


# ---- 8. quantity strings -------------------------------------------------------------------------
def _catalogue_config():
    cfg = pm.examples.eritenel_parker_2009_config(planets=4)
    cfg["sun"]["base_radius"] = "24 mm"
    cfg["sun"]["mass"] = "300 g"
    cfg["sun"]["tilt_inertia"] = "5000 kg mm^2"
    cfg["sun_mesh"]["stiffness"] = "6.19 kN/um"
    cfg["sun_mesh"]["tilt_stiffness"] = "643 kN m/rad"
    cfg["ring"]["bearings"][0]["radial"] = "500 N/um"
    cfg["planet"]["bearings"][1]["tilt"] = "5e9 N mm/rad"
    cfg["helix_angle_deg"] = "28.5 deg"
    cfg["planet_angles_deg"] = ["0 deg", "90 deg", f"{math.pi} rad", 270]
    cfg["planet_overrides"] = [{"planet": 2, "sun_mesh": {"stiffness": "6.19e6 N/mm"}}]
    return cfg


def test_quantity_strings_are_converted_to_si_once(gear):
    g = pm.PlanetaryGear.from_dict(_catalogue_config())
    cfg = g.to_dict()
    assert cfg["sun"]["base_radius"] == pytest.approx(0.024, rel=1e-15)
    assert cfg["sun"]["mass"] == pytest.approx(0.3, rel=1e-15)
    assert cfg["sun"]["tilt_inertia"] == pytest.approx(5e-3, rel=1e-15)
    assert cfg["sun_mesh"]["stiffness"] == pytest.approx(6.19e9, rel=1e-15)
    assert cfg["planet"]["bearings"][1]["tilt"] == pytest.approx(5e6, rel=1e-15)
    assert cfg["planet_angles_deg"][2] == pytest.approx(180.0, rel=1e-15)
    assert cfg["planet_overrides"][0]["sun_mesh"]["stiffness"] == pytest.approx(6.19e9, rel=1e-15)
    np.testing.assert_allclose(g.natural_frequencies_hz(), gear.natural_frequencies_hz(), rtol=1e-12)
    text = g.to_toml()
    assert '"' not in text.split("name =", 1)[1].split("\n", 1)[1]     # SI numbers, no strings
    assert pm.PlanetaryGear.from_dict(pm.config.loads_toml(text)) == g


@pytest.mark.parametrize("field, value, expected", [
    (("sun_mesh", "stiffness"), "6.19 kN", "translational stiffness"),
    (("sun", "base_radius"), "24 kg", "length"),
    (("sun", "tilt_inertia"), "5 kg", "moment of inertia"),
    (("sun_mesh", "tilt_stiffness"), "5 N/mm", "rotational stiffness"),
])
def test_a_quantity_of_the_wrong_dimension_names_the_field(field, value, expected):
    cfg = pm.examples.eritenel_parker_2009_config(planets=4)
    cfg[field[0]][field[1]] = value
    with pytest.raises(pm.ConfigError) as err:
        pm.PlanetaryGear.from_dict(cfg)
    assert err.value.path == ".".join(field)
    assert expected in str(err.value) and "wrong dimension" in str(err.value)


@pytest.mark.parametrize("value, problem", [("24 furlongs per", "must be a number, or a quantity"),
                                            ("24", "this string has no unit"),
                                            ("mm", "must be a number, or a quantity")])
def test_a_bad_quantity_string_names_the_field(value, problem):
    cfg = pm.examples.eritenel_parker_2009_config(planets=4)
    cfg["sun"]["bearings"][1]["axial_position"] = value
    with pytest.raises(pm.ConfigError) as err:
        pm.PlanetaryGear.from_dict(cfg)
    assert err.value.path == "sun.bearings[1].axial_position" and problem in str(err.value)


def test_angles_as_quantities_and_plain_numbers_in_degrees():
    cfg = pm.examples.eritenel_parker_2009_config(planets=4)
    cfg["sun_pressure_angle_deg"] = "0.371755 rad"
    assert pm.config.validate(cfg)["sun_pressure_angle_deg"] == pytest.approx(21.3, rel=1e-6)
    cfg["sun_pressure_angle_deg"] = "21.3"
    with pytest.raises(pm.ConfigError, match="sun_pressure_angle_deg: must be a number.*has no unit"):
        pm.config.validate(cfg)


def test_pint_is_imported_only_for_a_string_value():
    code = ("import sys, planetmodes as pm; pm.examples.eritenel_parker_2009(4).modes(); "
            "assert 'pint' not in sys.modules; cfg = pm.examples.eritenel_parker_2009_config(4); "
            "cfg['sun']['mass'] = '0.3 kg'; pm.PlanetaryGear.from_dict(cfg); "
            "assert 'pint' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# ---- 9. short reprs, properties, figure texts, spectrum default ------------------------------------
def test_short_reprs_and_type_names(gear):
    sw = pm.sweep(gear, "ring_mesh.stiffness", np.geomspace(5e9, 5e10, 12))
    text = repr(sw)
    assert text.startswith("<SweepResult: ring_mesh.stiffness 5e+09 to 5e+10, 12 points, 42 modes")
    assert len(text) < 200 and "array" not in text and "\n" not in text
    assert sw.type_names.shape == sw.types.shape and sw.type_names[0, 0] == "rotational-axial"
    batch = pm.solve_batch(gear, "sun_mesh.stiffness", [[6e9]], purity=True)
    assert batch.type_names[0, 0] == "rotational-axial" and "1 samples" in repr(batch)


def test_mode_shape_figure_explains_its_views(modes):
    fig = plotting.plot_mode(modes, 1)
    try:
        side = fig.axes[1]
        assert "axial station" not in side.get_xlabel() and "side by side" in side.get_xlabel()
        texts = [t.get_text() for ax in fig.axes for t in ax.texts]
        assert any("magnifications of the mass-normalized shape" in t for t in texts)
        assert "mass-normalized" in fig.legends[0].get_title().get_text()
    finally:
        _close(fig)


def test_spectrum_default_is_the_band_of_interest(modes):
    from planetmodes.plotting.spectrum import default_max_hz

    top = default_max_hz(modes)
    f = modes.frequencies_hz
    assert top is not None and 8e4 < top < 1e5 and f.max() > 1e6
    fig = plotting.plot_spectrum(modes)
    try:
        ax = fig.axes[0]
        assert ax.get_xlim()[1] < 2e5
        assert any("not shown" in t.get_text() for t in ax.texts)
    finally:
        _close(fig)


# ---- 10. digits ----------------------------------------------------------------------------------
def test_frequencies_print_to_meaningful_digits(modes):
    assert format_hz(952.766) == "952.8" and format_hz(80605.97) == "80606.0"
    assert format_hz(15012345.6) == "15012300" and format_hz(99999.96) == "100000"
    assert format_hz(952.766, digits=3) == "953"
    last = modes.table().splitlines()[-1].split()
    assert len(last[1].replace(".", "").strip("0")) <= 6          # 15107800: six digits
    assert modes.table(count=3, digits=3).splitlines()[1].split()[1] == "953"


def test_every_config_unit_is_known_to_the_quantity_conversion():
    """The units come from the parameter table; each must have a name and a pint spelling."""
    from planetmodes import parameters, schema, units

    for p in parameters.TABLE:
        assert schema.FIELD_UNITS[p.name] == p.unit
        assert p.unit in schema.UNIT_QUANTITIES and p.unit in units._PINT_UNITS, p.name
