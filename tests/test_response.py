"""Forced response: modal superposition against the direct solve, the energy balance,
the quasi-static limit, what a sun torque excites on a tuned gear, held DOFs, errors."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planetmodes as pm
from gear_strategies import gear_configs
from planetmodes.schema import TYPES

FREQS = np.geomspace(200.0, 3.0e4, 60)


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@settings(max_examples=10, deadline=None)
@given(gear_configs(min_planets=2, max_planets=5, tuned=False, equal_spacing=False, overrides=True),
       st.sampled_from(["sun.beta", "ring.x", "planet1.z", "carrier.theta"]),
       st.sampled_from(["ratio", "per_mode", "rayleigh"]))
def test_modal_superposition_equals_the_direct_solve_and_balances_energy(cfg, dof, damping):
    gear = pm.PlanetaryGear.from_dict(cfg)
    n = gear.n_free
    lam = gear.modes().eigenvalues
    kwargs = {"ratio": {"damping_ratio": 0.03},
              "per_mode": {"damping_ratio": np.linspace(0.01, 0.08, n)},
              "rayleigh": {"rayleigh": (5.0, 2e-6)}}[damping]
    exc = [pm.ForceExcitation(dof, 20.0), pm.ForceExcitation("sun.z", 3.0 - 1.0j)]
    modal = pm.frequency_response(gear, exc, FREQS, method="modal", **kwargs)
    direct = pm.frequency_response(gear, exc, FREQS, method="direct", **kwargs)
    # the scaled direct-solve matrix is normal, its singular values |lambda_r - w^2 + i w c_r|:
    # its solve is good to about eps times their spread (for a gear with rigid-body modes, or
    # a soft one, more than 1e-10: the dense K holds its zeros only to eps lambda_max)
    w = 2 * np.pi * FREQS[:, None]
    sv = np.abs(lam[None, :] - w**2 + 1j * w * modal.modal_damping[None, :])
    tol = max(1e-10, 20 * np.finfo(float).eps * (sv.max(axis=1) / sv.min(axis=1)).max())
    assert _rel(modal.displacements, direct.displacements) < tol
    assert _rel(modal.element_forces, direct.element_forces) < tol
    # input power = dissipated power at every frequency (both >= 0)
    pin, pdiss = modal.input_power, modal.dissipated_power
    assert np.all(pin >= -1e-12 * pin.max())
    np.testing.assert_allclose(pin, pdiss, rtol=1e-9, atol=1e-12 * pin.max())


def test_quasi_static_limit_is_the_static_deflection():
    gear = pm.examples.eritenel_parker_2009(4)     # no rigid-body mode
    f = pm.ForceExcitation("sun.beta", 10.0).vector(gear).real
    static = np.linalg.solve(gear.stiffness_matrix(), f)
    low = pm.frequency_response(gear, pm.ForceExcitation("sun.beta", 10.0), [1e-3], damping_ratio=0.0)
    assert _rel(low.displacements[0], static) < 1e-9


def test_a_sun_torque_on_a_tuned_gear_excites_only_rotational_axial_modes():
    gear = pm.examples.eritenel_parker_2009(4)
    modes = gear.modes()
    r = pm.frequency_response(gear, pm.ForceExcitation("sun.beta", 10.0), FREQS)
    eta = (r.displacements * np.diag(gear.mass_matrix())) @ modes.shapes     # modal coordinates
    ra = np.array([t == TYPES[0] for t in modes.types])
    assert np.abs(eta[:, ~ra]).max() < 1e-12 * np.abs(eta[:, ra]).max()
    # the central members do not translate or tilt
    for body in ("sun", "ring", "carrier"):
        for d in ("x", "y", "phi", "theta"):
            assert np.abs(r.dof(f"{body}.{d}")).max() < 1e-12 * np.abs(r.dof("sun.beta")).max()


def test_held_dofs_do_not_move_and_a_force_on_them_does_nothing():
    gear = pm.PlanetaryGear.from_dict(pm.examples.held_ring_config(fixed=True))
    held = gear.held_dofs()
    r = pm.frequency_response(gear, pm.ForceExcitation("sun.beta", 1.0), FREQS[:5])
    assert np.all(r.displacements[:, held] == 0) and np.abs(r.displacements).max() > 0
    none = pm.frequency_response(gear, pm.ForceExcitation("ring.beta", 1.0), FREQS[:5])
    assert np.all(none.displacements == 0)
    direct = pm.frequency_response(gear, pm.ForceExcitation("sun.beta", 1.0), FREQS[:5], method="direct")
    assert _rel(r.displacements, direct.displacements) < 1e-10


def test_spring_forces_are_stiffness_times_deflection():
    gear = pm.examples.eritenel_parker_2009(3)
    r = pm.frequency_response(gear, pm.ForceExcitation("ring.z", 5.0), FREQS[:3])
    names, k, bodies, rows = gear.elements()
    e = list(names).index("sun_mesh.planet2")
    q = r.displacements.reshape(3, -1, 6)
    delta = sum(q[:, bodies[e, s]] @ rows[e, s] for s in range(2) if bodies[e, s] >= 0)
    np.testing.assert_allclose(r.element("sun_mesh.planet2"), k[e] * delta, rtol=1e-12)


@pytest.mark.parametrize("call, field", [
    (lambda g: pm.frequency_response(g, pm.ForceExcitation("sun.gamma"), FREQS), "dof"),
    (lambda g: pm.frequency_response(g, pm.ForceExcitation("sun.beta"), [0.0, 10.0]), "frequencies_hz"),
    (lambda g: pm.frequency_response(g, pm.ForceExcitation("sun.beta"), FREQS, damping_ratio=1.5), "damping_ratio"),
    (lambda g: pm.frequency_response(g, pm.ForceExcitation("sun.beta"), FREQS, damping_ratio=[0.1, 0.2]),
     "damping_ratio"),
    (lambda g: pm.frequency_response(g, pm.ForceExcitation("sun.beta"), FREQS, rayleigh=(-1.0, 0.0)), "rayleigh[0]"),
    (lambda g: pm.frequency_response(g, pm.ForceExcitation("sun.beta"), FREQS, method="fft"), "method"),
    (lambda g: pm.frequency_response(g, "sun.beta", FREQS), "excitation"),
    (lambda g: pm.ForceExcitation("sun.beta", float("nan")), "amplitude"),
])
def test_bad_arguments_name_themselves(call, field):
    gear = pm.examples.eritenel_parker_2009(4)
    with pytest.raises(pm.ConfigError, match="^" + re.escape(field) + ": "):
        call(gear)


def test_plot_draws_magnitude_and_phase(tmp_path):
    gear = pm.examples.eritenel_parker_2009(4)
    r = pm.frequency_response(gear, pm.ForceExcitation("sun.beta", 10.0), FREQS)
    fig = r.plot(elements=["sun_mesh.planet1"], path=tmp_path / "frf.png")
    assert len(fig.axes) == 2 and (tmp_path / "frf.png").stat().st_size > 0
    assert len(fig.axes[0].lines) >= 2     # the sun's rotation and the mesh force


def test_rust_modal_superposition_is_the_formula():
    gear = pm.examples.eritenel_parker_2009(3)
    modes = gear.modes()
    lam, phi = modes.eigenvalues, modes.shapes
    c = 2 * 0.03 * np.sqrt(lam)
    f = np.random.default_rng(1).standard_normal(gear.n_dof) * (1 + 0.5j)
    w = 2 * np.pi * FREQS
    re, im = pm._core.modal_response(lam, phi, c, f.real, f.imag, w)
    want = ((phi.T @ f)[None, :] / (lam[None, :] - w[:, None] ** 2 + 1j * w[:, None] * c[None, :])) @ phi.T
    np.testing.assert_allclose(re + 1j * im, want, rtol=0, atol=1e-13 * np.abs(want).max())
    with pytest.raises(ValueError, match="undamped eigenvalue of mode 1"):
        pm._core.modal_response(lam, phi, np.zeros_like(c), f.real, f.imag, [np.sqrt(lam[0])])


def test_dynamic_mesh_factor_from_the_static_mesh_forces():
    cfg = pm.examples.eritenel_parker_2009_config(4)
    gear = pm.PlanetaryGear.from_dict(cfg)
    op = pm.OperatingPoint("ring", "sun", 0.0)
    r = pm.frequency_response(gear, pm.ForceExcitation("sun.beta", 5.0), FREQS, operating=op, torque=100.0)
    static = gear.static_response(op, 100.0)
    np.testing.assert_array_equal(r.static_forces, static.element_forces)
    names = r.element_names
    mesh = [i for i, n in enumerate(names) if "_mesh.planet" in n and not n.endswith(".tilt")]
    want = ((np.abs(static.element_forces[mesh]) + np.abs(r.element_forces[:, mesh]))
            / np.abs(static.element_forces[mesh])).max(axis=1)
    np.testing.assert_allclose(r.dynamic_mesh_factor, want, rtol=1e-12)
    assert np.all(r.dynamic_mesh_factor >= 1.0) and r.dynamic_mesh_factor.max() > 1.0
    assert pm.frequency_response(gear, pm.ForceExcitation("sun.beta"), FREQS).dynamic_mesh_factor is None
