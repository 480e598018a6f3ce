"""Tests of planetmodes.config: validation, normalization, resolution, TOML I/O."""

import copy
import math
import pickle
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planetmodes.config import (
    ConfigError,
    ResolvedGear,
    dumps_toml,
    load_toml,
    loads_toml,
    resolve,
    validate,
)
from planetmodes.examples import EXAMPLES, eritenel_parker_2009_config


# --------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------


def base():
    """A minimal valid raw config (defaults left out)."""
    return {
        "planets": 4,
        "sun_pressure_angle_deg": 21.3,
        "ring_pressure_angle_deg": 21.3,
        "helix_angle_deg": 28.5,
        "sun": {"base_radius": 0.024, "mass": 0.3, "tilt_inertia": 5e-3,
                "polar_inertia": 10e-3,
                "bearings": [{"axial_position": -0.02, "radial": 0.5e9},
                             {"axial_position": 0.02, "radial": 0.5e9}]},
        "ring": {"base_radius": 0.056, "mass": 2.512, "tilt_inertia": 10e-6,
                 "polar_inertia": 20e-6},
        "carrier": {"mass": 0.5, "tilt_inertia": 4e-3, "polar_inertia": 8e-3},
        "planet": {"base_radius": 0.016, "mass": 0.2, "tilt_inertia": 50e-6,
                   "polar_inertia": 100e-6,
                   "bearings": [{"axial_position": 0.0, "radial": 1e8}]},
        "sun_mesh": {"stiffness": 6.19e9},
        "ring_mesh": {"stiffness": 22.3e9, "tilt_stiffness": 2.31e6},
    }


def expect_error(cfg, path, value_repr=None, problem=None):
    """Validate ``cfg``; check the ConfigError path, message prefix and value."""
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    err = info.value
    msg = str(err)
    assert isinstance(err, ValueError)
    assert err.path == path, msg
    assert msg.startswith(path + ": "), msg
    if value_repr is not None:
        assert msg.endswith(", got " + value_repr), msg
    if problem is not None:
        assert problem in msg, msg
    return msg


def full_config():
    """The paper gear with overrides, custom angles and a montecarlo table."""
    cfg = eritenel_parker_2009_config(4)
    cfg["planet_angles_deg"] = [0.0, 85.5, 181.25, 272.0]
    cfg["planet_overrides"] = [
        {"planet": 2, "mass": 0.21, "sun_mesh": {"stiffness": 6.5e9}},
        {"planet": 4, "ring_mesh": {"tilt_stiffness": 2.0e6, "stiffness_center": 1e-3},
         "bearings": [{"axial_position": 0.01, "radial": 3e8, "tilt": 1.0 / 3.0}]},
        {"planet": 3, "bearings": []},
    ]
    cfg["montecarlo"] = {
        "samples": 200,
        "seed": 7,
        "enabled": True,
        "label": 'quote " backslash \\ tab \t',
        "scale": 0.1 + 0.2,
        "quantiles": [0.05, 0.5, 0.95],
        "grid": [[1, 2], [3.5]],
        "empty": [],
        "vary": [
            {"field": "sun_mesh.stiffness", "cov": 0.1, "dist": {"kind": "normal"}},
            {"field": "planet.mass", "cov": 0.02},
        ],
        "nested": {"deeper": {"x": 1e-300}},
        "blank": {},
    }
    cfg["sweep"] = {"field": "sun_mesh.stiffness", "values": [1e9, 2e9, 4e9]}
    return validate(cfg)


# --------------------------------------------------------------------------
# Normalization
# --------------------------------------------------------------------------


def test_defaults_filled():
    cfg = validate(base())
    assert cfg["planet_angles_deg"] == [0.0, 90.0, 180.0, 270.0]
    assert cfg["sun"]["mass_center"] == 0.0
    assert cfg["ring"]["bearings"] == []
    assert cfg["sun"]["bearings"][0] == {"axial_position": -0.02, "radial": 0.5e9,
                                         "axial": 0.0, "tilt": 0.0, "torsional": 0.0}
    assert cfg["sun_mesh"] == {"stiffness": 6.19e9, "tilt_stiffness": 0.0,
                               "stiffness_center": 0.0}
    assert cfg["planet_overrides"] == []
    assert "name" not in cfg and "montecarlo" not in cfg


def test_integers_become_floats():
    raw = base()
    raw["sun"]["mass"] = 1
    raw["sun_mesh"]["stiffness"] = 6190000000
    raw["planet_angles_deg"] = [0, 90, 180, 270]
    cfg = validate(raw)
    assert type(cfg["sun"]["mass"]) is float and cfg["sun"]["mass"] == 1.0
    assert type(cfg["sun_mesh"]["stiffness"]) is float
    assert all(type(a) is float for a in cfg["planet_angles_deg"])
    assert type(cfg["planets"]) is int


def test_validate_is_idempotent_and_copies():
    raw = base()
    raw["planet_overrides"] = [{"planet": 2, "mass": 0.3, "sun_mesh": {"stiffness": 1e9}}]
    raw["montecarlo"] = {"samples": 10, "vary": [{"field": "sun.mass"}]}
    before = copy.deepcopy(raw)
    once = validate(raw)
    twice = validate(once)
    assert once == twice
    assert raw == before  # input untouched
    once["sun"]["bearings"][0]["radial"] = -1.0
    once["montecarlo"]["vary"][0]["field"] = "changed"
    assert raw == before  # deep copy


def test_montecarlo_and_sweep_kept_verbatim():
    raw = base()
    raw["montecarlo"] = {"anything": {"goes": [1, "x", True]}}
    raw["sweep"] = {"field": "ring.mass", "values": [1, 2]}
    cfg = validate(raw)
    assert cfg["montecarlo"] == raw["montecarlo"]
    assert cfg["sweep"] == raw["sweep"]
    assert cfg["montecarlo"] is not raw["montecarlo"]


def test_name_kept():
    raw = base()
    raw["name"] = "my gear"
    assert validate(raw)["name"] == "my gear"


# --------------------------------------------------------------------------
# Validation rules (one test each)
# --------------------------------------------------------------------------


def test_config_must_be_table():
    expect_error(5, "config", "5")


def test_unknown_top_level_key():
    raw = base()
    raw["colour"] = "red"
    expect_error(raw, "colour", "'red'", "unknown key")


def test_unknown_body_key():
    raw = base()
    raw["sun"]["colour"] = "red"
    msg = expect_error(raw, "sun.colour", "'red'", "unknown key")
    assert msg == "sun.colour: unknown key, got 'red'"


def test_unknown_bearing_key():
    raw = base()
    raw["sun"]["bearings"][1]["damping"] = 3.0
    expect_error(raw, "sun.bearings[1].damping", "3.0", "unknown key")


def test_unknown_mesh_key():
    raw = base()
    raw["ring_mesh"]["phase"] = 0.5
    expect_error(raw, "ring_mesh.phase", "0.5", "unknown key")


def test_carrier_base_radius_is_unknown():
    raw = base()
    raw["carrier"]["base_radius"] = 0.03
    expect_error(raw, "carrier.base_radius", "0.03", "unknown key")


def test_unknown_override_key():
    raw = base()
    raw["planet_overrides"] = [{"planet": 1, "colour": "blue"}]
    expect_error(raw, "planet_overrides[0].colour", "'blue'", "unknown key")


def test_unknown_override_mesh_key():
    raw = base()
    raw["planet_overrides"] = [{"planet": 1, "sun_mesh": {"stiff": 1.0}}]
    expect_error(raw, "planet_overrides[0].sun_mesh.stiff", "1.0", "unknown key")


@pytest.mark.parametrize("key", ["planets", "sun_pressure_angle_deg", "ring_pressure_angle_deg",
                                 "helix_angle_deg", "sun", "ring", "carrier", "planet",
                                 "sun_mesh", "ring_mesh"])
def test_missing_top_level_field(key):
    raw = base()
    del raw[key]
    msg = expect_error(raw, key)
    assert msg == f"{key}: required field is missing"


def test_missing_body_field():
    raw = base()
    del raw["ring"]["mass"]
    msg = expect_error(raw, "ring.mass")
    assert msg == "ring.mass: required field is missing"


def test_missing_base_radius():
    raw = base()
    del raw["planet"]["base_radius"]
    expect_error(raw, "planet.base_radius", problem="required field is missing")


def test_missing_bearing_position():
    raw = base()
    del raw["sun"]["bearings"][0]["axial_position"]
    expect_error(raw, "sun.bearings[0].axial_position", problem="required field is missing")


def test_missing_mesh_stiffness():
    raw = base()
    del raw["sun_mesh"]["stiffness"]
    expect_error(raw, "sun_mesh.stiffness", problem="required field is missing")


def test_missing_override_planet():
    raw = base()
    raw["planet_overrides"] = [{"mass": 0.3}]
    expect_error(raw, "planet_overrides[0].planet", problem="required field is missing")


def test_string_for_number():
    raw = base()
    raw["sun"]["mass"] = "0.3"
    expect_error(raw, "sun.mass", "'0.3'", "must be a number")


def test_bool_for_number():
    raw = base()
    raw["ring_mesh"]["stiffness"] = True
    expect_error(raw, "ring_mesh.stiffness", "True", "must be a number")


@pytest.mark.parametrize("value", [True, 4.0, "4"])
def test_planets_must_be_integer(value):
    raw = base()
    raw["planets"] = value
    expect_error(raw, "planets", repr(value), "must be an integer")


def test_planets_at_least_one():
    raw = base()
    raw["planets"] = 0
    expect_error(raw, "planets", "0", "must be >= 1")


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite(value):
    raw = base()
    raw["sun"]["mass_center"] = value
    expect_error(raw, "sun.mass_center", repr(value), "must be finite")


def test_non_finite_bearing():
    raw = base()
    raw["sun"]["bearings"][0]["tilt"] = math.inf
    expect_error(raw, "sun.bearings[0].tilt", "inf", "must be finite")


def test_non_finite_angle():
    raw = base()
    raw["planet_angles_deg"] = [0.0, math.nan, 180.0, 270.0]
    expect_error(raw, "planet_angles_deg[1]", "nan", "must be finite")


@pytest.mark.parametrize("field", ["mass", "tilt_inertia", "polar_inertia", "base_radius"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive(field, value):
    raw = base()
    raw["planet"][field] = value
    expect_error(raw, f"planet.{field}", repr(value), "must be > 0")


def test_negative_bearing_stiffness():
    raw = base()
    raw["sun"]["bearings"][1]["radial"] = -5.0
    msg = expect_error(raw, "sun.bearings[1].radial", "-5.0")
    assert msg == "sun.bearings[1].radial: must be >= 0, got -5.0"


def test_negative_mesh_stiffness():
    raw = base()
    raw["sun_mesh"]["tilt_stiffness"] = -1
    expect_error(raw, "sun_mesh.tilt_stiffness", "-1.0", "must be >= 0")


def test_zero_stiffness_allowed_and_signed_positions():
    raw = base()
    raw["sun_mesh"]["stiffness"] = 0
    raw["sun"]["mass_center"] = -0.01
    raw["ring_mesh"]["stiffness_center"] = -0.003
    cfg = validate(raw)
    assert cfg["sun_mesh"]["stiffness"] == 0.0
    assert cfg["sun"]["mass_center"] == -0.01


@pytest.mark.parametrize("key,value", [("sun_pressure_angle_deg", 0.0),
                                       ("sun_pressure_angle_deg", 90.0),
                                       ("ring_pressure_angle_deg", -3.0),
                                       ("helix_angle_deg", 90.0),
                                       ("helix_angle_deg", -95.0)])
def test_angle_ranges(key, value):
    raw = base()
    raw[key] = value
    expect_error(raw, key, repr(value), "must be in (")


def test_negative_helix_allowed():
    raw = base()
    raw["helix_angle_deg"] = -28.5
    assert validate(raw)["helix_angle_deg"] == -28.5


def test_planet_angles_wrong_length():
    raw = base()
    raw["planet_angles_deg"] = [0.0, 90.0, 180.0]
    expect_error(raw, "planet_angles_deg", "[0.0, 90.0, 180.0]", "must have 4 entries")


def test_planet_angles_same_angle_modulo_360():
    raw = base()
    raw["planet_angles_deg"] = [0.0, 90.0, 180.0, 360.0 + 1e-12]
    expect_error(raw, "planet_angles_deg", problem="planets 1 and 4 are at the same angle")


def test_planet_angles_distinct_beyond_tolerance():
    raw = base()
    raw["planet_angles_deg"] = [0.0, 90.0, 180.0, 360.0 + 1e-6]
    assert validate(raw)["planet_angles_deg"][3] == 360.0 + 1e-6


def test_planet_angles_not_a_list():
    raw = base()
    raw["planet_angles_deg"] = "0 90 180 270"
    expect_error(raw, "planet_angles_deg", "'0 90 180 270'")


def test_body_must_be_table():
    raw = base()
    raw["sun"] = 3
    expect_error(raw, "sun", "3", "must be a table")


def test_bearings_must_be_list():
    raw = base()
    raw["sun"]["bearings"] = {"axial_position": 0.0}
    expect_error(raw, "sun.bearings", problem="must be a list")


def test_override_no_such_planet():
    raw = base()
    raw["planet_overrides"] = [{"planet": 7}]
    msg = expect_error(raw, "planet_overrides[0].planet", "7")
    assert msg == "planet_overrides[0].planet: no such planet (gear has 4 planets), got 7"


def test_override_planet_zero():
    raw = base()
    raw["planet_overrides"] = [{"planet": 0}]
    expect_error(raw, "planet_overrides[0].planet", "0", "no such planet")


def test_override_planet_not_integer():
    raw = base()
    raw["planet_overrides"] = [{"planet": 2.0}]
    expect_error(raw, "planet_overrides[0].planet", "2.0", "must be an integer")


def test_override_duplicate():
    raw = base()
    raw["planet_overrides"] = [{"planet": 2, "mass": 0.3}, {"planet": 2, "mass": 0.4}]
    expect_error(raw, "planet_overrides[1].planet", "2", "duplicate")


def test_override_value_rules():
    raw = base()
    raw["planet_overrides"] = [{"planet": 1, "mass": -0.2}]
    expect_error(raw, "planet_overrides[0].mass", "-0.2", "must be > 0")


def test_override_mesh_value_rules():
    raw = base()
    raw["planet_overrides"] = [{"planet": 3}, {"planet": 1, "sun_mesh": {"stiffness": "big"}}]
    expect_error(raw, "planet_overrides[1].sun_mesh.stiffness", "'big'", "must be a number")


def test_override_bearing_value_rules():
    raw = base()
    raw["planet_overrides"] = [{"planet": 1, "bearings": [{"axial_position": 0.0,
                                                            "radial": -1.0}]}]
    expect_error(raw, "planet_overrides[0].bearings[0].radial", "-1.0", "must be >= 0")


def test_override_bearing_missing_position():
    raw = base()
    raw["planet_overrides"] = [{"planet": 1, "bearings": [{"radial": 1.0}]}]
    expect_error(raw, "planet_overrides[0].bearings[0].axial_position",
                 problem="required field is missing")


def test_overrides_must_be_list():
    raw = base()
    raw["planet_overrides"] = {"planet": 1}
    expect_error(raw, "planet_overrides", problem="must be a list")


def test_name_must_be_string():
    raw = base()
    raw["name"] = 3
    expect_error(raw, "name", "3", "must be a string")


def test_montecarlo_must_be_table():
    raw = base()
    raw["montecarlo"] = [1, 2]
    expect_error(raw, "montecarlo", "[1, 2]", "must be a table")


def test_config_error_single_message_and_pickle():
    err = ConfigError("sweep.values: must not be empty")
    assert err.path == "sweep.values"
    assert str(err) == "sweep.values: must not be empty"
    err2 = ConfigError("sun.mass", "must be > 0", -1.0)
    back = pickle.loads(pickle.dumps(err2))
    assert str(back) == str(err2) and back.path == "sun.mass"


# --------------------------------------------------------------------------
# Resolution
# --------------------------------------------------------------------------


def test_resolve_default_angles_in_radians():
    raw = base()
    raw["planets"] = 5
    r = resolve(validate(raw))
    assert isinstance(r, ResolvedGear)
    assert r.planets == 5
    assert r.alpha == pytest.approx([2 * math.pi * i / 5 for i in range(5)])
    assert r.alpha[0] == 0.0
    assert r.phi_sp == pytest.approx(math.radians(21.3))
    assert r.phi_rp == pytest.approx(math.radians(21.3))
    assert r.psi == pytest.approx(math.radians(28.5))


def test_resolve_custom_angles():
    raw = base()
    raw["planet_angles_deg"] = [10.0, 100.0, 190.0, 300.0]
    r = resolve(validate(raw))
    assert r.alpha == tuple(math.radians(a) for a in (10.0, 100.0, 190.0, 300.0))


def test_resolve_body_order_and_carrier():
    cfg = validate(base())
    r = resolve(cfg)
    assert len(r.bodies) == 3 + 4
    assert len(r.sun_meshes) == len(r.ring_meshes) == 4
    sun, ring, carrier = r.bodies[:3]
    assert sun["base_radius"] == 0.024 and ring["base_radius"] == 0.056
    assert carrier["base_radius"] == 0.0 and carrier["mass"] == 0.5
    for body in r.bodies:
        assert set(body) == {"base_radius", "mass", "tilt_inertia", "polar_inertia",
                             "mass_center", "bearings"}
        assert isinstance(body["bearings"], tuple)
    assert len(sun["bearings"]) == 2 and set(sun["bearings"][0]) == {
        "axial_position", "radial", "axial", "tilt", "torsional"}
    for mesh in r.sun_meshes + r.ring_meshes:
        assert set(mesh) == {"stiffness", "tilt_stiffness", "stiffness_center"}


def test_resolve_override_only_named_planet():
    raw = base()
    raw["planet_overrides"] = [
        {"planet": 2, "mass": 0.21, "sun_mesh": {"stiffness": 6.5e9},
         "ring_mesh": {"tilt_stiffness": 2.0e6}},
        {"planet": 4, "bearings": [{"axial_position": 0.005, "tilt": 1e6}]},
    ]
    r = resolve(validate(raw))
    planets = r.bodies[3:]
    assert [b["mass"] for b in planets] == [0.2, 0.21, 0.2, 0.2]
    assert [m["stiffness"] for m in r.sun_meshes] == [6.19e9, 6.5e9, 6.19e9, 6.19e9]
    # untouched fields of the overridden mesh keep the nominal value
    assert r.sun_meshes[1]["tilt_stiffness"] == 0.0
    assert [m["tilt_stiffness"] for m in r.ring_meshes] == [2.31e6, 2.0e6, 2.31e6, 2.31e6]
    assert r.ring_meshes[1]["stiffness"] == 22.3e9
    # override bearings replace the nominal list for planet 4 only
    assert [len(b["bearings"]) for b in planets] == [1, 1, 1, 1]
    assert planets[3]["bearings"][0]["axial_position"] == 0.005
    assert planets[3]["bearings"][0]["tilt"] == 1e6
    assert planets[0]["bearings"][0]["radial"] == 1e8
    assert planets[1]["base_radius"] == 0.016


def test_resolve_bodies_are_independent_copies():
    cfg = validate(base())
    r = resolve(cfg)
    r.bodies[3]["mass"] = 99.0
    assert r.bodies[4]["mass"] == 0.2
    assert cfg["planet"]["mass"] == 0.2


def test_resolve_accepts_raw_dict():
    assert resolve(base()) == resolve(validate(base()))


def test_resolved_gear_is_frozen():
    r = resolve(base())
    with pytest.raises(Exception):
        r.planets = 3


# --------------------------------------------------------------------------
# TOML round trips
# --------------------------------------------------------------------------


def test_round_trip_minimal():
    cfg = validate(base())
    assert loads_toml(dumps_toml(cfg)) == cfg


def test_round_trip_full():
    cfg = full_config()
    text = dumps_toml(cfg)
    assert loads_toml(text) == cfg
    # also valid TOML for the stdlib parser directly
    assert tomllib.loads(text)["planet_overrides"][2]["bearings"] == []


def test_round_trip_comments_mode_and_header():
    cfg = full_config()
    text = dumps_toml(cfg, header_comment="planetmodes example\nedit me", comments=True)
    assert text.startswith("# planetmodes example\n# edit me\n")
    assert "mass = 0.3  # kg" in text
    assert loads_toml(text) == cfg


def test_comments_mode_has_units():
    text = dumps_toml(eritenel_parker_2009_config(), comments=True)
    assert "# N/m" in text and "# N m/rad" in text and "# m" in text and "kg m^2" in text
    assert "# deg" in text


def test_round_trip_floats_exact():
    raw = base()
    raw["sun"]["mass"] = 0.1 + 0.2
    raw["sun"]["mass_center"] = -1.0 / 3.0
    raw["sun_mesh"]["stiffness"] = 6.19e9
    raw["planet"]["mass_center"] = 5e-324  # subnormal (an inertia must be >= 1e-12)
    cfg = validate(raw)
    back = loads_toml(dumps_toml(cfg))
    assert back["sun"]["mass"] == 0.1 + 0.2
    assert back["sun"]["mass_center"] == -1.0 / 3.0
    assert back["planet"]["mass_center"] == 5e-324


def test_round_trip_special_keys_and_strings():
    cfg = validate(base())
    cfg["name"] = 'gear "A" \\ é\n'
    cfg["montecarlo"] = {"odd key": 1, "ctl": "\x01\x7f", "nan": math.inf}
    back = loads_toml(dumps_toml(cfg))
    assert back == validate(cfg)


def test_round_trip_examples():
    for planets in (1, 3, 4, 5):
        cfg = eritenel_parker_2009_config(planets)
        assert loads_toml(dumps_toml(cfg)) == cfg
        assert loads_toml(dumps_toml(cfg, comments=True)) == cfg


def test_load_toml_file(tmp_path):
    cfg = full_config()
    path = tmp_path / "gear.toml"
    path.write_text(dumps_toml(cfg), encoding="utf-8")
    assert load_toml(path) == cfg
    assert load_toml(str(path)) == cfg


def test_load_toml_syntax_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("planets = = 4\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_toml(path)
    assert info.value.path == str(path)
    assert str(info.value).startswith(str(path) + ": ")


def test_load_toml_validation_error_path(tmp_path):
    text = dumps_toml(validate(base())).replace("mass = 0.3", "mass = -0.3")
    path = tmp_path / "neg.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_toml(path)
    assert info.value.path == "sun.mass"


def test_loads_toml_hand_written():
    text = """
planets = 3
sun_pressure_angle_deg = 20
ring_pressure_angle_deg = 20
helix_angle_deg = 0
[sun]
base_radius = 0.02
mass = 1
tilt_inertia = 1e-3
polar_inertia = 2e-3
[[sun.bearings]]
axial_position = 0
radial = 1e9
[ring]
base_radius = 0.06
mass = 2
tilt_inertia = 1
polar_inertia = 2
[carrier]
mass = 1
tilt_inertia = 1
polar_inertia = 2
[planet]
base_radius = 0.02
mass = 0.1
tilt_inertia = 1e-5
polar_inertia = 2e-5
[sun_mesh]
stiffness = 1e9
[ring_mesh]
stiffness = 1e9
[[planet_overrides]]
planet = 2
sun_mesh = { stiffness = 6.5e9 }
"""
    cfg = loads_toml(text)
    assert cfg["planet_angles_deg"] == [0.0, 120.0, 240.0]
    assert cfg["helix_angle_deg"] == 0.0
    assert cfg["planet_overrides"] == [{"planet": 2, "sun_mesh": {"stiffness": 6.5e9}}]
    assert resolve(cfg).sun_meshes[1]["stiffness"] == 6.5e9


# --------------------------------------------------------------------------
# Examples
# --------------------------------------------------------------------------


def test_example_values():
    cfg = eritenel_parker_2009_config()
    assert cfg == validate(cfg)
    assert cfg["name"] == "eritenel-parker-2009"
    assert cfg["planets"] == 4
    assert cfg["ring"]["mass"] == 2.512
    assert cfg["helix_angle_deg"] == 28.5
    assert [b["axial_position"] for b in cfg["planet"]["bearings"]] == [-0.02, 0.02]
    assert cfg["planet"]["bearings"][0]["tilt"] == 5e6
    assert cfg["sun"]["bearings"][1]["tilt"] == 50e6
    assert cfg["ring"]["bearings"][0]["torsional"] == 90e9
    assert cfg["carrier"]["bearings"][0]["torsional"] == 90e9
    assert cfg["sun"]["bearings"][0]["torsional"] == 0.0
    assert cfg["sun_mesh"] == {"stiffness": 6.19e9, "tilt_stiffness": 643e3,
                               "stiffness_center": 0.0}
    assert cfg["ring_mesh"] == {"stiffness": 22.3e9, "tilt_stiffness": 2.31e6,
                                "stiffness_center": 0.0}
    assert "base_radius" not in cfg["carrier"]
    assert EXAMPLES["eritenel-parker-2009"] is eritenel_parker_2009_config


def test_example_planet_count():
    assert eritenel_parker_2009_config(5)["planet_angles_deg"] == [0.0, 72.0, 144.0,
                                                                  216.0, 288.0]
    for bad in (0, True, 2.5):
        with pytest.raises(ConfigError) as info:
            eritenel_parker_2009_config(bad)
        assert info.value.path == "planets"


def _field_cases():
    from planetmodes.config import _BEARING_FIELDS, _BODY_FIELDS, _MESH_FIELDS

    return [(spec, name) for spec in (_BODY_FIELDS, _BEARING_FIELDS, _MESH_FIELDS) for name in spec]


_EDGES = [0.0, -0.0, 5e-324, -5e-324, 1e-12, 1e-9, 1e12, 1e30, 1e300, -1.0, float("nan"), float("inf"),
          -float("inf")]


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(_EDGES)),
       st.sampled_from(_field_cases()))
def test_the_fields_fast_path_accepts_exactly_what_number_accepts(x, case):
    # `_fields` returns a plain float its bounds (`schema.field_bounds`) pass as it is, and
    # sends every other value to `number`: both must accept the same floats
    from planetmodes.config import ConfigError, _fields, number
    from planetmodes.schema import field_range

    spec, name = case
    try:
        want = number(x, "f", spec[name][0], field_range(name))
    except ConfigError:
        want = None
    try:
        got = _fields({name: x}, spec, "t", partial=True)[name]
    except ConfigError:
        got = None
    assert (got is None) == (want is None)
    assert got is None or got == want
