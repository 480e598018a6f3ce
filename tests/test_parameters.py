"""The parameter table of the core (`planetmodes.parameters`) and the one naming
scheme: config validation, slot names, core errors and the reference model agree."""

from __future__ import annotations

import re

import numpy as np
import pytest

import planetmodes as pm
from planetmodes import _core, parameters, reference
from planetmodes.config import ConfigError, validate
from planetmodes.toml import dumps_toml
from planetmodes.studies.paths import nominal_value, resolve_path, set_config_value


def _config():
    return pm.examples.eritenel_parker_2009_config(4)


def test_table_rows_are_complete_and_typed():
    groups = {p.group for p in parameters.TABLE}
    assert groups == {"gear", "planet_angle", "body", "bearing", "mesh"}
    for p in parameters.TABLE:
        assert p.unit and p.description
        assert p.bound in ("positive", "nonneg", "finite", "range")
        assert (p.low is not None) == (p.bound == "range") == (p.high is not None)
        assert not (p.required and p.default is not None)
        assert (p.unit == "deg") == p.name.endswith("_deg")
    assert list(parameters.GEAR_ANGLES) == ["sun_pressure_angle_deg", "ring_pressure_angle_deg", "helix_angle_deg"]
    assert "carrier" not in parameters.BODY["base_radius"].tables
    assert parameters.PLANET_ANGLES.name == "planet_angles_deg"


@pytest.mark.parametrize("group", ["body", "bearing", "mesh"])
def test_config_validation_follows_the_table(group):
    fields = {"body": parameters.BODY, "bearing": parameters.BEARING, "mesh": parameters.MESH}[group]
    base = {"body": "sun", "bearing": "ring.bearings[1]", "mesh": "sun_mesh"}[group]

    def table_of(cfg):
        if group == "bearing":
            return cfg["ring"]["bearings"][1]
        return cfg[base]

    for name, p in fields.items():
        path = f"{base}.{name}"
        bad = {"positive": 0.0, "nonneg": -1.0}.get(p.bound)
        if bad is not None:
            cfg = _config()
            table_of(cfg)[name] = bad
            rule = "must be > 0" if p.bound == "positive" else "must be >= 0"
            with pytest.raises(ConfigError, match=rf"^{re.escape(path)}: {rule}, got"):
                validate(cfg)
        cfg = _config()
        del table_of(cfg)[name]
        if p.required:
            with pytest.raises(ConfigError, match=r": required field is missing$"):
                validate(cfg)
        else:
            out = validate(cfg)
            assert (out["ring"]["bearings"][1] if group == "bearing" else out[base])[name] == p.default


def test_slot_names_are_the_parameter_paths():
    cfg = _config()
    cfg["ring"]["bearings"] = cfg["ring"]["bearings"][:1]
    cfg["planet_overrides"] = [{"planet": 3, "bearings": cfg["planet"]["bearings"][:1]}]
    gear = pm.PlanetaryGear.from_dict(cfg)
    names = _core.param_names(gear.planets, gear._counts)
    assert len(set(names)) == len(names) == len(gear._params)
    for slot, name in enumerate(names):
        if name == "carrier.base_radius":
            continue  # the slot exists, the config field does not
        (target,) = resolve_path(gear, name)
        assert target.label == name
        value = nominal_value(gear, target)
        internal = np.radians(value) if target.is_angle else value
        assert internal == gear._params[slot], name
    assert "planet.bearings[1].radial@3" not in names and "planet.bearings[1].radial@2" in names
    assert "ring.bearings[1].radial" not in names


@pytest.mark.parametrize("path, value", [
    ("sun.bearings[1].radial", -5.0),
    ("carrier.mass", 0.0),
    ("ring_mesh.tilt_stiffness", -2.0),
    ("helix_angle_deg", 95.0),
    ("sun_pressure_angle_deg", 0.0),
])
def test_core_errors_read_as_config_errors(path, value):
    # the same invalid value, through the config and through a batch sample
    gear = pm.examples.eritenel_parker_2009(4)
    (target, *_) = resolve_path(gear, path)
    cfg = gear.to_dict()
    set_config_value(cfg, target, value, gear.resolved)
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    res = pm.solve_batch(gear, target.label, [[value]])
    assert res.status.tolist() == [1]
    core = res.failures[0].removeprefix("invalid input: ")
    if target.planet is None:
        assert core == str(info.value)
    assert core.startswith(f"{target.label}: ") and core.endswith(str(info.value).split(": ", 1)[1])


def test_reference_elements_follow_the_core_names_and_parameters():
    cfg = _config()
    cfg["planet_overrides"] = [{"planet": 2, "mass": 0.25, "sun_mesh": {"stiffness": 7e9}}]
    cfg["carrier"]["bearings"] = cfg["carrier"]["bearings"][:1]
    gear = pm.PlanetaryGear.from_dict(cfg)
    names, k, bodies, rows = gear.elements()
    ref = reference.elements(gear.resolved)
    assert [r[0] for r in ref] == list(names)
    n = gear.n_dof
    for e, (name, param, stiffness, ref_rows) in enumerate(ref):
        assert stiffness == k[e], name
        (target,) = resolve_path(gear, param)
        assert target.label == param and nominal_value(gear, target) == stiffness
        a_ref, a = np.zeros(n), np.zeros(n)
        for body, row in ref_rows:
            a_ref[6 * body:6 * body + 6] += row
        for side in range(2):
            if bodies[e, side] >= 0:
                a[6 * bodies[e, side]:6 * bodies[e, side] + 6] += rows[e, side]
        np.testing.assert_allclose(a, a_ref, rtol=0, atol=1e-12 * max(1.0, np.abs(a_ref).max()), err_msg=name)
    by_name = {r[0]: r[1] for r in ref}
    assert by_name["sun_mesh.planet1"] == "sun_mesh.stiffness@1"
    assert by_name["planet3.bearings[1].z"] == "planet.bearings[1].axial@3"
    assert by_name["ring_mesh.planet2.tilt"] == "ring_mesh.tilt_stiffness@2"
    assert by_name["carrier.bearings[0].beta"] == "carrier.bearings[0].torsional"


def test_config_comments_come_from_the_table():
    text = dumps_toml(_config(), comments=True)
    for p in (parameters.BEARING["axial"], parameters.MESH["stiffness_center"], parameters.GEAR_ANGLES["helix_angle_deg"]):
        assert f"{p.name} = " in text
        assert f"# {p.unit}, {p.description}" in text



# ---- from_dict reads the flat parameters straight from the normalized config ------------

from hypothesis import given, settings  # noqa: E402

from gear_strategies import gear_configs  # noqa: E402


@settings(max_examples=40, deadline=None)
@given(gear_configs(min_planets=1, max_planets=8, tuned=False, equal_spacing=False, overrides=True))
def test_flat_view_of_a_config_equals_its_resolved_gear(cfg):
    # `gear._FlatView` (no per-planet copies) and `config.resolve_normalized` give the
    # same layout, the same slot values bit for bit and the same held DOFs
    from planetmodes.config import resolve_normalized
    from planetmodes.gear import _FlatView, flat_parameters

    norm = validate(cfg)
    view, rg = _FlatView(norm), resolve_normalized(norm)
    counts, params = flat_parameters(view)
    counts_rg, params_rg = flat_parameters(rg)
    assert counts == counts_rg
    assert np.array_equal(params, params_rg)
    assert any(view.held) == any(rg.held)
    if any(view.held):
        assert view.held == rg.held
    gear = pm.PlanetaryGear.from_dict(cfg)
    assert np.array_equal(gear.planet_angles_rad, np.array(rg.alpha))
    assert np.array_equal(gear.held_dofs(), np.array([d in h for h in (rg.held or ((),) * (norm["planets"] + 3))
                                                      for d in pm.schema.DOF_NAMES]))


def _held_configs():
    over = pm.examples.eritenel_parker_2009_config(4)
    over["planet_overrides"] = [{"planet": 2, "fixed_dofs": ["z", "phi"]}, {"planet": 3, "fixed": False}]
    sun = pm.examples.eritenel_parker_2009_config(4)
    sun["sun"]["fixed_dofs"] = ["theta", "phi"]
    return [pm.examples.held_ring_config(fixed=True), sun, over]


@pytest.mark.parametrize("k", range(3))
def test_flat_view_holds_the_resolved_gears_held_dofs(k):
    from planetmodes.config import resolve_normalized
    from planetmodes.gear import _FlatView

    norm = validate(_held_configs()[k])
    rg = resolve_normalized(norm)
    assert _FlatView(norm).held == rg.held and any(rg.held)
    gear = pm.PlanetaryGear.from_dict(norm)
    want = np.array([d in h for h in rg.held for d in pm.schema.DOF_NAMES])
    assert np.array_equal(gear.held_dofs(), want) and gear._held == want.tolist()
