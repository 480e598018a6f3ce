"""Mesh phasing: phases from tooth counts, the assembly check, the participations of the
mesh harmonics, and Parker's phasing rules as their consequence (equally spaced planets,
p = 3..8); unequal spacing changes the participations continuously."""

from __future__ import annotations

import math

import numpy as np
import pytest

import planetmodes as pm
from planetmodes.schema import TYPES

RA, TT, P = TYPES
R_P = 0.016


def _teeth(p: int) -> dict:
    """Tooth counts (ring = sun + 2 planet) that assemble p equally spaced planets, whose
    planets fit (the sun 15 % over the touching limit, at least Table 1's 1.5 planet), and
    whose sun count is prime to p (so the harmonics reach every wavenumber)."""
    low = max(1.5, 1.15 * (1.0 / math.sin(math.pi / p) - 1.0))
    for zp in range(15, 60):
        for zs in range(math.ceil(low * zp), 4 * zp):
            if math.gcd(zs, p) == 1 and (2 * zs + 2 * zp) % p == 0:
                return {"sun": zs, "ring": zs + 2 * zp, "planet": zp}
    raise AssertionError(f"no tooth counts for p = {p}")


def _gear(p: int, angles=None):
    """The Table 1 gear with p planets and tooth counts; base radii in the teeth's ratios."""
    cfg = pm.examples.eritenel_parker_2009_config(min(p, pm.examples.max_planets()))
    cfg["planets"] = p
    cfg.pop("planet_angles_deg", None)
    z = _teeth(p)
    cfg["teeth"] = z
    cfg["sun"]["base_radius"] = R_P * z["sun"] / z["planet"]
    cfg["ring"]["base_radius"] = R_P * z["ring"] / z["planet"]
    if angles is not None:
        cfg["planet_angles_deg"] = list(angles)
    return pm.PlanetaryGear.from_dict(cfg)


def test_phases_follow_the_tooth_counts_and_angles():
    gear = _gear(4, [0.0, 91.8, 180.0, 270.0])
    z = gear.to_dict()["teeth"]
    ph = gear.mesh_phases()
    alpha = np.radians([0.0, 91.8, 180.0, 270.0])
    np.testing.assert_allclose(ph.sun, np.mod(z["sun"] * alpha / (2 * np.pi), 1.0), atol=1e-12)
    np.testing.assert_allclose(ph.ring, np.mod(-z["ring"] * alpha / (2 * np.pi), 1.0), atol=1e-12)
    assert ph.sun[0] == 0.0 and ph.ring[0] == 0.0 and ph.sun_ring == 0.0
    # the other direction of rotation mirrors every phase
    back = gear.mesh_phases(pm.OperatingPoint("ring", "carrier", -1000.0))
    assert back.sign == -ph.sign
    np.testing.assert_allclose(np.exp(2j * np.pi * back.sun), np.conj(np.exp(2j * np.pi * ph.sun)), atol=1e-12)
    np.testing.assert_allclose(np.exp(2j * np.pi * back.ring), np.conj(np.exp(2j * np.pi * ph.ring)), atol=1e-12)
    assert gear.mesh_phases(sun_ring_phase=1.25).sun_ring == 0.25


def test_assembly_check_reports_without_raising():
    ok = _gear(4)
    assert all(r["ok"] for r in ok.assembly_check())
    odd = _gear(4, [0.0, 91.8, 180.0, 270.0])
    report = odd.assembly_check()
    assert [r["ok"] for r in report] == [True, False, True, True]
    total = sum(odd.to_dict()["teeth"][k] for k in ("sun", "ring"))
    assert abs(report[1]["nearest_deg"] - 360.0 * round(total * 91.8 / 360.0) / total) < 1e-12


def test_phasing_needs_tooth_counts():
    with pytest.raises(pm.ConfigError, match="^teeth: "):
        pm.examples.eritenel_parker_2009(4).mesh_phases()


@pytest.mark.parametrize("p", [3, 4, 5, 6, 7, 8])
def test_phasing_rules_follow_from_the_participations(p):
    gear = _gear(p)
    zs = gear.to_dict()["teeth"]["sun"]
    part = gear.mesh_participation(harmonics=range(1, 2 * p + 1))
    types = np.array(part.types)
    seen = set()
    for j, l in enumerate(part.harmonics):
        k = (l * zs) % p
        q = np.abs(part.forces[j])
        scale = q.max()
        assert scale > 0
        quiet = {0: (types != RA), 1: (types != TT), p - 1: (types != TT)}.get(k, types != P)
        assert q[quiet].max() < 1e-10 * scale, (p, l, k)
        assert part.wavenumber[j] == k
        seen.add("RA" if k == 0 else "TT" if k in (1, p - 1) else "P")
    assert seen == ({"RA", "TT", "P"} if p >= 4 else {"RA", "TT"})   # every wavenumber is reached


@pytest.mark.parametrize("p", [5, 6])
def test_a_harmonic_of_the_planet_pattern_leaves_the_central_members_at_rest(p):
    gear = _gear(p)
    zs = gear.to_dict()["teeth"]["sun"]
    l = next(l for l in range(1, 4 * p) if (l * zs) % p not in (0, 1, p - 1))
    f = np.geomspace(300.0, 3e4, 40)
    r = pm.frequency_response(gear, pm.MeshExcitation(harmonic=l, amplitude=1e-6), f)
    planets = np.abs(r.displacements[:, 18:]).max()
    assert planets > 0
    assert np.abs(r.displacements[:, :18]).max() < 1e-12 * planets
    assert np.allclose(r.input_power, r.dissipated_power, rtol=1e-9, atol=1e-12 * r.input_power.max())


def test_unequal_spacing_changes_the_participation_continuously():
    base = _gear(4)
    zs = base.to_dict()["teeth"]["sun"]
    l = next(l for l in range(1, 5) if (l * zs) % 4 == 1)     # a translational-tilting pattern
    shares = []
    for delta in (0.0, 0.25, 0.5, 1.0):
        g = base.replace({"planet_angles_deg@2": 90.0 + delta})
        shares.append(g.mesh_participation(harmonics=[l]).by_type().get(RA, np.zeros(1))[0])
    # at equal spacing the TT pattern misses the RA modes; the spacing error feeds them
    # in smoothly, growing with the error
    assert shares[0] < 1e-20
    assert 0 < shares[1] < shares[2] < shares[3]


def test_mesh_excitation_force_is_the_mesh_springs_rows():
    gear = _gear(3)
    f = pm.MeshExcitation(harmonic=2, amplitude=1e-6, meshes="sun").vector(gear)
    names, k, bodies, rows = gear.elements()
    ph = gear.mesh_phases()
    want = np.zeros((gear.planets + 3, 6), dtype=complex)
    for i in range(3):
        e = list(names).index(f"sun_mesh.planet{i + 1}")
        for s in range(2):
            want[bodies[e, s]] += k[e] * 1e-6 * np.exp(-2j * np.pi * 2 * ph.sun[i]) * rows[e, s]
    np.testing.assert_allclose(f, want.ravel(), rtol=1e-14)
    with pytest.raises(pm.ConfigError, match="^meshes: "):
        pm.MeshExcitation(meshes="planet")
    with pytest.raises(pm.ConfigError, match="^harmonic: "):
        pm.MeshExcitation(harmonic=0)


def _config_file(tmp_path, p=4):
    gear = _gear(p)
    path = tmp_path / "gear.toml"
    gear.to_toml(path)
    return path


def test_cli_phasing_prints_the_harmonics_against_the_types(tmp_path, capsys):
    from planetmodes.cli import main

    path = _config_file(tmp_path, 5)
    assert main(["phasing", str(path), "--harmonics", "5"]) == 0
    out = capsys.readouterr().out
    assert "harmonic  k" in out and len([ln for ln in out.splitlines() if ln.strip()[:1].isdigit()]) == 5
    assert main(["phasing", "--example", "eritenel-parker-2009"]) == 2     # no [teeth]: a named error
    assert "teeth" in capsys.readouterr().err


def test_cli_response_draws_the_frequency_response(tmp_path, capsys):
    from planetmodes.cli import main

    path = _config_file(tmp_path)
    png = tmp_path / "frf.png"
    assert main(["response", str(path), "--harmonic", "1", "--points", "60", "--element", "sun_mesh.planet1",
                 "-o", str(png)]) == 0
    assert png.stat().st_size > 0 and "peak" in capsys.readouterr().out
    assert main(["response", str(path), "--dof", "sun.beta", "--points", "30"]) == 0
    assert main(["response", str(path), "--dof", "sun.gamma"]) == 2
    assert "sun.gamma" in capsys.readouterr().err


def test_interference_marks_crossings_by_the_phasing_rules(tmp_path):
    gear = _gear(5)
    zs = gear.to_dict()["teeth"]["sun"]
    r = pm.interference(gear, np.linspace(0.0, 6000.0, 41), fixed="ring", input="carrier", harmonics=4)
    assert r.crossings
    kinds = {0: RA, 1: TT, 4: TT}
    for c in r.crossings:
        k = (c["harmonic"] * zs) % 5
        reached = kinds.get(k, P)
        if c["type"] != reached:     # the rule: this harmonic cannot reach this mode
            assert c["participation"] < 1e-9 and not c["excited"], c
    assert any(c["excited"] for c in r.crossings)
    fig = r.plot()
    assert any(line.get_label() == "excited crossing" for line in fig.axes[0].lines)


def test_cli_interference(tmp_path, capsys):
    from planetmodes.cli import main

    path = _config_file(tmp_path, 5)
    png = tmp_path / "i.png"
    assert main(["interference", str(path), "--max-rpm", "4000", "--points", "21", "-o", str(png)]) == 0
    assert "participation" in capsys.readouterr().out and png.stat().st_size > 0


def test_response_at_speed_balances_energy_and_tends_to_the_response_at_rest():
    gear = _gear(5)
    f = np.geomspace(500.0, 2e4, 30)
    op = pm.OperatingPoint("ring", "carrier", 3000.0)
    exc = pm.MeshExcitation(2, 1e-6, operating=op)
    r = pm.frequency_response(gear, exc, f, operating=op)
    assert r.method == "direct" and r.operating == op
    np.testing.assert_allclose(r.input_power, r.dissipated_power, rtol=1e-9, atol=1e-12 * r.input_power.max())
    # the speed terms vanish with the speed; the held ring rotation is held by its bearing at rest
    cfg = gear.to_dict()
    cfg["ring"]["fixed_dofs"] = ["beta"]
    held = pm.PlanetaryGear.from_dict(cfg)
    # (undamped: the damping at speed comes from the modes of the gear without the held ring)
    slow = pm.frequency_response(gear, pm.ForceExcitation("sun.beta", 1.0), f, damping_ratio=0.0,
                                 operating=pm.OperatingPoint("ring", "carrier", 1e-6))
    rest = pm.frequency_response(held, pm.ForceExcitation("sun.beta", 1.0), f, damping_ratio=0.0, method="direct")
    assert np.abs(slow.displacements - rest.displacements).max() < 1e-8 * np.abs(rest.displacements).max()
    with pytest.raises(pm.ConfigError, match="^method: "):
        pm.frequency_response(gear, exc, f, method="modal", operating=op)


def test_run_up_tracks_the_mesh_orders():
    gear = _gear(5)
    speeds = np.linspace(500.0, 4000.0, 8)
    ru = pm.run_up(gear, speeds, fixed="ring", input="sun", harmonics=(1, 2), torque=50.0)
    assert ru.mesh_forces.shape == (2, 8, 10) and len(ru.mesh_names) == 10
    for j in (0, 5):
        op = pm.OperatingPoint("ring", "sun", float(speeds[j]))
        fm = gear.speeds(op).mesh_frequency_hz
        assert np.isclose(ru.excitation_hz[1, j], 2 * fm)
        r = pm.frequency_response(gear, pm.MeshExcitation(2, 1e-6, operating=op), [2 * fm], operating=op)
        names = list(r.element_names)
        want = r.element_forces[0, [names.index(n) for n in ru.mesh_names]]
        np.testing.assert_allclose(ru.mesh_forces[1, j], want, rtol=1e-12)
    assert np.all(ru.dynamic_mesh_factor >= 1.0)
    assert len(ru.plot().axes) == 2
    with pytest.raises(pm.ConfigError, match="^speeds_rpm: "):
        pm.run_up(gear, [0.0, 100.0])
