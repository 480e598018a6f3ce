"""The steady deflection under load: equilibrium, torque balance, load sharing."""

import numpy as np
import pytest

import planetmodes as pm

OP = pm.OperatingPoint("ring", "carrier", 3000.0)


def _cfg(planets=4):
    return pm.examples.eritenel_parker_2009(planets=planets).to_dict()


def _no_torsion(cfg):
    for body in ("sun", "ring", "carrier"):
        for b in cfg[body]["bearings"]:
            b["torsional"] = 0.0
    return cfg


@pytest.mark.parametrize("op", [OP, OP.at(0.0), pm.OperatingPoint("sun", "ring", -2000.0)])
def test_every_body_is_in_equilibrium(op):
    g = pm.PlanetaryGear.from_dict(_cfg())
    r = g.static_response(op, torque=500.0)
    # generalized spring forces from the element forces, minus the centripetal terms,
    # the applied torque and the reactions: zero at every DOF of every body
    names, k, bodies, rows = g.elements()
    gen = np.zeros(g.n_dof)
    for e in range(len(k)):
        for side in range(2):
            b = bodies[e, side]
            if b >= 0:
                gen[6 * b:6 * b + 6] += r.element_forces[e] * rows[e, side]
    load = g.centripetal_force(op) + g.centripetal_stiffness_matrix(op) @ r.q
    load[6 * ("sun", "ring", "carrier").index(op.input) + 2] += 500.0
    for lb, f in r.reactions.items():
        load[g.dof_labels().index(lb)] += f
    scale = np.abs(gen).max()
    assert np.abs(gen - load).max() <= 1e-9 * scale


def test_torques_balance_and_follow_the_ratio():
    g = pm.PlanetaryGear.from_dict(_no_torsion(_cfg()))
    r = g.static_response(OP.at(0.0), torque=500.0)
    assert r.input_torque + r.output_torque + r.held_torque == pytest.approx(0.0, abs=1e-8)
    # power: T_in Omega_in + T_out Omega_out = 0 (ring held, carrier in, sun out)
    s = g.speeds(OP)
    assert r.output_torque == pytest.approx(-500.0 * s.carrier / s.sun, rel=1e-9)


def test_load_sharing_tuned_and_mistuned():
    g = pm.PlanetaryGear.from_dict(_no_torsion(_cfg()))
    r = g.static_response(OP, torque=500.0)
    # the torque goes through the meshes: 500 N m on the carrier, sun out at 0.3
    assert np.abs(r.mesh_forces("sun_mesh")).sum() > 100.0
    assert r.load_sharing == pytest.approx(1.0, abs=1e-9)   # round-off of the dense solve (cond(K) ~ 1e8)
    cfg = _no_torsion(_cfg())
    cfg["planet_overrides"] = [{"planet": 2, "sun_mesh": {"stiffness": 1.5 * 6.19e9}}]
    cfg["planet"]["bearings"][0]["radial"] = cfg["planet"]["bearings"][1]["radial"] = 1e8
    m = pm.PlanetaryGear.from_dict(cfg).static_response(OP, torque=500.0)
    assert m.load_sharing > 1.0 + 1e-6
    assert np.argmax(np.abs(m.mesh_forces("sun_mesh"))) == 1
    assert "load-sharing factor" in m.table()


def test_centripetal_load_alone_deflects_planets_outward():
    g = pm.PlanetaryGear.from_dict(_cfg())
    r = g.static_response(OP.at(20000.0), torque=0.0)
    c = g.centripetal_force(OP.at(20000.0)).reshape(-1, 6)
    q = r.q.reshape(-1, 6)
    for i in range(3, 7):
        assert q[i, 3:5] @ c[i, 3:5] > 0


def test_bad_inputs():
    g = pm.PlanetaryGear.from_dict(_cfg())
    with pytest.raises(pm.ConfigError, match="torque"):
        g.static_response(OP, torque=float("nan"))
    cfg = _cfg()
    for body in ("sun", "ring", "carrier"):
        cfg[body]["bearings"] = []
    with pytest.raises(pm.SolveError, match="singular"):
        pm.PlanetaryGear.from_dict(cfg).static_response(OP.at(0.0), torque=1.0)


def test_cli_static(capsys):
    import json

    from planetmodes.cli import main

    assert main(["static", "--example", "eritenel-parker-2009", "--torque", "500", "--speed-rpm", "3000"]) == 0
    out = capsys.readouterr().out
    assert "load-sharing factor: 1.000000" in out and "carrier 3000 rpm" in out
    assert main(["static", "--example", "eritenel-parker-2009", "--torque", "500", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["sun_mesh_forces"]) == 4 and "sun_mesh.planet1" in doc["element_forces"]
    assert main(["static", "--example", "eritenel-parker-2009", "--torque", "nan"]) == 2
