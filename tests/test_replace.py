"""`gear.replace`: edits in the parameter-path syntax give the gear `from_dict` gives."""

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.studies.paths import resolve_path, set_config_value


@pytest.fixture(scope="module")
def gear():
    return pm.examples.eritenel_parker_2009(planets=4)


def _by_hand(gear, changes):
    """The edited config built target by target, then validated in full."""
    cfg = gear.to_dict()
    for path, value in changes.items():
        targets = resolve_path(gear, path)
        values = value if isinstance(value, list) else [value] * len(targets)
        for t, v in zip(targets, values):
            set_config_value(cfg, t, v, gear.resolved)
    return pm.PlanetaryGear.from_dict(cfg)


@pytest.mark.parametrize("changes", [
    {"ring_mesh.stiffness": 5e9},
    {"sun_mesh.stiffness@2": 6.5e9, "planet.mass@3": 0.71},
    {"planet_angles_deg": [0.0, 95.0, 180.0, 270.0]},
    {"planet.bearings[*].radial": 1.2e9, "helix_angle_deg": 25.0},
    {"sun_mesh.stiffness + ring_mesh.stiffness": 4e9},
    {"carrier.bearings[1].torsional": 0.0, "sun.base_radius": 0.025},
])
def test_replace_equals_from_dict_of_the_edited_config(gear, changes):
    new = gear.replace(changes)
    ref = _by_hand(gear, changes)
    assert new == ref
    assert np.array_equal(new._params, ref._params)
    assert new.resolved == ref.resolved
    np.testing.assert_array_equal(new.natural_frequencies_hz(), ref.natural_frequencies_hz())
    # the original gear is untouched
    assert gear == pm.examples.eritenel_parker_2009(planets=4)


def test_quantity_strings_and_per_value_sequences(gear):
    new = gear.replace({"sun_mesh.stiffness@2": "6.5 kN/um", "ring_mesh.stiffness": [1e9, 2e9, 3e9, 4e9]})
    assert new.to_dict() == _by_hand(gear, {"sun_mesh.stiffness@2": 6.5e9,
                                            "ring_mesh.stiffness": [1e9, 2e9, 3e9, 4e9]}).to_dict()
    assert [m["stiffness"] for m in new.resolved.ring_meshes] == [1e9, 2e9, 3e9, 4e9]


@pytest.mark.parametrize("changes, match", [
    ({"sun_mesh.stiffness@2": -1.0}, r"sun_mesh.stiffness@2: must be >= 0, got -1.0"),
    ({"planet.mass": 0.0}, r"planet.mass@1: must be > 0"),
    ({"helix_angle_deg": 95.0}, r"helix_angle_deg: must be in \(-90, 90\)"),
    ({"ring_mesh.stiffness": [1e9, 2e9]}, r"ring_mesh.stiffness: addresses 4 values: give one value or 4"),
    ({"sun.bearings[5].radial": 1e9}, r"sun.bearings\[5\].radial: no bearing 5"),
    ({"sun_mesh.stifness": 1e9}, r"unknown mesh field"),
    ({"sun_mesh.stiffness": "5 kg"}, r"sun_mesh.stiffness@1"),
    ({"planet_angles_deg": [0.0, 5.0, 180.0, 270.0]}, r"planet_angles_deg"),
])
def test_bad_values_name_the_path(gear, changes, match):
    with pytest.raises(pm.ConfigError, match=match):
        gear.replace(changes)


def test_replace_needs_a_mapping(gear):
    with pytest.raises(pm.ConfigError, match="changes"):
        gear.replace([("sun.mass", 1.0)])


def test_edits_of_an_edited_gear_leave_both_earlier_gears_untouched(gear):
    # the new config shares the tables an edit does not touch: a later edit of the same
    # override, body or angle list must copy them, never write into the earlier gear's
    first = gear.replace({"sun_mesh.stiffness@2": 6.5e9, "planet_angles_deg": [0.0, 91.0, 180.0, 270.0]})
    before = first.to_dict()
    second = first.replace({"sun_mesh.stiffness@2": 7.0e9, "planet.bearings[0].radial@2": 1.0e9,
                            "planet_angles_deg@2": 92.0, "sun.bearings[0].radial": 2.0e9})
    assert first.to_dict() == before and first == _by_hand(gear, {"sun_mesh.stiffness@2": 6.5e9,
                                                                  "planet_angles_deg": [0.0, 91.0, 180.0, 270.0]})
    assert gear == pm.examples.eritenel_parker_2009(planets=4)
    ref = _by_hand(first, {"sun_mesh.stiffness@2": 7.0e9, "planet.bearings[0].radial@2": 1.0e9,
                           "planet_angles_deg@2": 92.0, "sun.bearings[0].radial": 2.0e9})
    assert second == ref and np.array_equal(second._params, ref._params)


def test_the_float_shortcut_is_field_values_rule():
    """`gear.replace` takes a float within its field's bounds as it is (`_float_test`): for
    every field, at and around its bounds, the shortcut passes a float exactly when the
    full checks (`_field_value`) return it unchanged."""
    import math

    from planetmodes import gear as gm

    g = pm.examples.eritenel_parker_2009(4)
    fields = {}
    for label in g._slot_index():   # every editable field of the core's flat vector, one target each
        try:
            t = resolve_path(g, label)[0]
        except pm.ConfigError:   # a slot no config field sets (e.g. the carrier's base radius)
            continue
        fields.setdefault(t.path, t)
    assert len(fields) > 20
    for path in fields.values():
        lo, slo, hi, shi = gm._float_test(path.path)
        probes = [lo, hi, 0.0, -0.0, 1.0, -1.0, 5e9, 1e300, -1e300, math.inf, -math.inf, math.nan]
        for b in (lo, hi):
            probes += [math.nextafter(b, math.inf), math.nextafter(b, -math.inf)]
        for v in probes:
            fast = (v > lo if slo else v >= lo) and (v < hi if shi else v <= hi)
            try:
                full = gm._field_value(path, v)
                ok = full == v or (math.isnan(full) and math.isnan(v))
            except pm.ConfigError:
                ok = False
            assert fast == ok, (path.path, v, fast, ok)
        assert any((v > lo if slo else v >= lo) and (v < hi if shi else v <= hi) for v in probes), path.path
