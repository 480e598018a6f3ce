"""The report's "At speed" section: present with an [operating] table, an interference
diagram and the phasing table with [teeth], a Campbell diagram without; absent otherwise."""

import planetmodes as pm
from planetmodes.report import render_report


def _gear(teeth: bool, speed: float = 3000.0):
    cfg = pm.examples.eritenel_parker_2009_config(planets=5)
    if teeth:
        cfg["teeth"] = {"sun": 33, "ring": 77, "planet": 22}
    cfg["operating"] = {"fixed": "ring", "input": "carrier", "speed_rpm": speed}
    return pm.PlanetaryGear.from_dict(cfg)


def test_section_with_teeth_has_the_interference_diagram_and_phasing_table():
    g = _gear(True)
    h = render_report(g.modes(), max_modes=1)
    assert '<h2 id="speed">At speed</h2>' in h and 'href="#speed"' in h
    assert "Interference diagram" in h and "harmonic  k" in h
    plain = render_report(pm.examples.eritenel_parker_2009(5).modes(), max_modes=1)
    assert h.count("<img") == plain.count("<img") + 1
    # the spinning modes at the operating point are listed
    first = g.modes(operating=g.operating_point()).frequencies_hz[0]
    assert f"{first:.1f}" in h


def test_section_without_teeth_has_a_campbell_diagram():
    h = render_report(_gear(False).modes(), max_modes=1)
    assert "At speed" in h and "Campbell diagram" in h and "Interference" not in h


def test_no_section_at_rest_or_without_an_operating_point():
    for gear in (_gear(True, 0.0), pm.examples.eritenel_parker_2009(4)):
        h = render_report(gear.modes(), max_modes=1)
        assert "At speed" not in h and 'href="#speed"' not in h
