"""Campbell diagrams: tracking, order lines and crossings, instabilities, the figure and
the command line."""

import json

import numpy as np
import pytest

import planetmodes as pm
from gear_strategies import diverging_planet_config
from planetmodes.campbell import _assign, complex_mac
from planetmodes.cli import main

TEETH = {"sun": 30, "ring": 70, "planet": 20}


def _gear(planets=4, **tables):
    cfg = pm.examples.eritenel_parker_2009(planets=planets).to_dict()
    cfg.update(tables)
    return pm.PlanetaryGear.from_dict(cfg)


def test_assignment_is_optimal():
    scipy_opt = pytest.importorskip("scipy.optimize")
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 40):
        a = rng.random((n, n))
        a[rng.random((n, n)) < 0.3] = 0.0
        r, c = scipy_opt.linear_sum_assignment(a, maximize=True)
        mine = _assign(a)
        assert sorted(mine) == list(range(n))
        assert a[np.arange(n), mine].sum() == pytest.approx(a[r, c].sum(), abs=1e-12)


def test_complex_mac_is_phase_invariant():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(6, 3)) + 1j * rng.normal(size=(6, 3))
    m = rng.random(6) + 0.5
    mac = complex_mac(a, a * np.exp(0.7j), m)
    np.testing.assert_allclose(np.diag(mac), 1.0, rtol=1e-14)
    assert (mac <= 1 + 1e-14).all()


def test_tracking_follows_modes_through_crossings():
    g = _gear(teeth=TEETH)
    speeds = np.linspace(0.0, 10000.0, 41)
    c = pm.campbell(g, speeds, fixed="ring", input="carrier")
    assert c.frequencies_hz.shape == (41, g.n_free - 1)   # the ring's rotation is held
    # each tracked mode keeps its type at every speed (a tuned gear keeps its classes)
    assert all(len(set(c.types[:, k])) == 1 for k in range(c.types.shape[1]))
    # every step matches a mode to itself closely, from rest too: a degenerate pair at
    # rest scores the split modes by the MAC with its whole subspace
    assert c.mac[1:].min() > 0.99
    # the first T-T pair splits: forward goes down, backward up
    k_f, k_b = 1, 2
    assert {c.whirl[-1, k_f], c.whirl[-1, k_b]} == {"forward", "backward"}
    f, b = (k_f, k_b) if c.whirl[-1, k_f] == "forward" else (k_b, k_f)
    assert c.frequencies_hz[-1, f] < 3120.9 < c.frequencies_hz[-1, b]
    # the same speeds solved one by one give the same frequencies
    one = g.modes(operating=pm.OperatingPoint("ring", "carrier", 10000.0)).frequencies_hz
    np.testing.assert_allclose(np.sort(c.frequencies_hz[-1]), one, rtol=1e-13)


def test_order_lines_and_crossings():
    g = _gear(teeth=TEETH)
    c = pm.campbell(g, np.linspace(0.0, 2000.0, 21), harmonics=2)
    lines = c.order_lines_hz()
    # ring held, carrier input: mesh frequency = z_r * carrier rev/s
    np.testing.assert_allclose(lines[0], 70 * c.speeds_rpm / 60.0, rtol=1e-13)
    np.testing.assert_allclose(lines[1], 2 * lines[0], rtol=1e-15)
    # the first mode (952.8 Hz, R-A) crosses 1x at 952.8 * 60 / 70 rpm
    first = [x for x in c.crossings if x["mode"] == 1 and x["harmonic"] == 1]
    assert len(first) == 1
    assert first[0]["speed_rpm"] == pytest.approx(952.78 * 60 / 70, rel=1e-3)
    assert first[0]["type"] == "rotational-axial" and first[0]["whirl"] is None
    assert {r["mode"] for r in c.records("crossings")} == {x["mode"] for x in c.crossings}
    assert len(c.records("modes")) == 21 * c.frequencies_hz.shape[1]


def test_no_teeth_no_order_lines():
    c = pm.campbell(_gear(planets=3), [0.0, 500.0])
    assert c.order_lines_hz() is None and c.crossings == [] and c.instabilities == []


def test_instability_is_found():
    g = pm.PlanetaryGear.from_dict(diverging_planet_config())
    c = pm.campbell(g, np.linspace(0.0, 40000.0, 9))
    assert c.instabilities and c.instabilities[0]["speed_rpm"] > 0
    assert c.instabilities[0]["kind"] in ("divergence", "flutter")


@pytest.mark.parametrize("bad,field", [([], "speeds_rpm"), ([0.0, float("nan")], "speeds_rpm[1]")])
def test_bad_speeds(bad, field):
    with pytest.raises(pm.ConfigError) as e:
        pm.campbell(_gear(planets=3), bad)
    assert e.value.path == field


def test_plot(tmp_path):
    c = pm.campbell(_gear(teeth=TEETH), np.linspace(0.0, 6000.0, 7))
    fig = c.plot()
    fig.savefig(tmp_path / "c.png")
    assert (tmp_path / "c.png").stat().st_size > 1000


def test_cli_modes_at_speed(capsys):
    assert main(["modes", "--example", "eritenel-parker-2009", "--planets", "4", "--speed-rpm", "3000",
                 "--count", "3", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["stable"] and doc["operating"] == {"fixed": "ring", "input": "carrier", "speed_rpm": 3000.0}
    assert [round(r["frequency_hz"]) for r in doc["modes"]] == [953, 3077, 3165]
    assert [r["whirl"] for r in doc["modes"]] == [None, "forward", "backward"]
    # without speed flags: the static table as before
    assert main(["modes", "--example", "eritenel-parker-2009", "--count", "2"]) == 0
    assert "growth" not in capsys.readouterr().out


def test_cli_campbell(tmp_path, capsys):
    gear = _gear(teeth=TEETH, operating={"fixed": "ring", "input": "carrier", "speed_rpm": 1.0})
    cfg = tmp_path / "g.toml"
    gear.to_toml(cfg)
    png = tmp_path / "c.png"
    assert main(["campbell", str(cfg), "--max-rpm", "3000", "--points", "11", "-o", str(png)]) == 0
    out = capsys.readouterr().out
    assert "crossings with mesh-frequency harmonics" in out and "stable over the whole range" in out
    assert png.stat().st_size > 1000
    assert main(["campbell", str(cfg), "--max-rpm", "3000", "--points", "5", "--format", "csv"]) == 0
    assert capsys.readouterr().out.startswith("speed_rpm,mode")
    assert main(["campbell", str(cfg), "--max-rpm", "-1"]) == 2
    assert "--max-rpm" in capsys.readouterr().err


def test_assignment_refuses_bad_scores():
    with pytest.raises(ValueError, match="score: must be finite"):
        _assign(np.array([[1.0, np.nan], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="score: expected no more rows than columns"):
        _assign(np.ones((3, 2)))
    # a rectangular score: every row its own column, the best total
    a = np.array([[0.1, 0.9, 0.0], [0.8, 0.7, 0.0]])
    assert list(_assign(a)) == [1, 0]
