"""Rust M, K and eigen-solve held against the pure-numpy reference (Eqs. 5-14)."""

import numpy as np
from hypothesis import given, settings
from gear_strategies import gear_configs

import planetmodes as pm
from planetmodes import reference


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


@settings(max_examples=60, deadline=None)
@given(gear_configs())
def test_matrices_match_reference(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    K, M = gear.stiffness_matrix(), gear.mass_matrix()
    n = 6 * (gear.planets + 3)
    assert K.shape == M.shape == (n, n)
    assert _rel(K, reference.stiffness_matrix(gear.resolved)) < 1e-12
    assert _rel(M, reference.mass_matrix(gear.resolved)) < 1e-12
    assert np.array_equal(M, np.diag(np.diag(M))) and np.all(np.diag(M) > 0)


@settings(max_examples=40, deadline=None)
@given(gear_configs())
def test_eigen_matches_numpy(cfg):
    gear = pm.PlanetaryGear.from_dict(cfg)
    K, M = gear.stiffness_matrix(), gear.mass_matrix()
    s = 1.0 / np.sqrt(np.diag(M))
    lam_np = np.linalg.eigvalsh(K * np.outer(s, s))
    modes = gear.modes(method="full")
    lam = modes.eigenvalues
    top = np.max(np.abs(lam_np))
    # below ZERO_TOL * top (1e-11) an eigenvalue is reported as an exact rigid-body 0
    assert np.all(np.abs(lam - lam_np) <= 1e-10 * np.abs(lam_np) + 1.01e-11 * top)
    Q = modes.shapes
    assert np.max(np.abs(Q.T @ M @ Q - np.eye(len(lam)))) < 1e-10
    # each column solves K q = lambda M q
    resid = K @ Q - (M @ Q) * lam
    assert np.max(np.abs(resid)) <= 1e-8 * top * np.max(np.abs(M @ Q))
    assert np.all(np.diff(lam) >= 0)


def test_dof_labels_follow_eq16():
    gear = pm.examples.eritenel_parker_2009(planets=3)
    labels = gear.dof_labels()
    assert labels[:6] == ["sun.phi", "sun.theta", "sun.beta", "sun.x", "sun.y", "sun.z"]
    assert labels[6] == "ring.phi" and labels[12] == "carrier.phi"
    assert labels[-1] == "planet3.z" and len(labels) == gear.n_dof == 36
