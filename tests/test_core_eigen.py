"""Tests of the compiled generalized eigen-solver against scipy."""

import numpy as np
import pytest
import scipy.linalg

from planetmodes import _core


def random_problem(n, seed):
    rng = np.random.default_rng(seed)
    b = rng.standard_normal((n, n))
    k = b.T @ b + n * np.eye(n)
    m = rng.uniform(0.5, 2.5, n)
    return k, m


@pytest.mark.parametrize("n,seed", [(1, 0), (6, 1), (36, 2), (54, 3), (150, 4)])
def test_matches_scipy_and_m_orthonormal(n, seed):
    k, m = random_problem(n, seed)
    vals, vecs = _core.eigh_scaled(k, m)
    ref = scipy.linalg.eigh(k, np.diag(m), eigvals_only=True)
    np.testing.assert_allclose(vals, ref, rtol=1e-10, atol=0)
    assert vecs.shape == (n, n)
    np.testing.assert_allclose(vecs.T @ (m[:, None] * vecs), np.eye(n), atol=1e-12)
    resid = k @ vecs - (m[:, None] * vecs) * vals
    assert np.abs(resid).max() <= 1e-11 * vals.max()
    # Sign rule: the (first) largest-|.| entry of each mode is positive.
    assert np.all(vecs[np.abs(vecs).argmax(axis=0), np.arange(n)] > 0)


def test_values_only_and_memory_layouts():
    k, m = random_problem(20, 5)
    vals, vecs = _core.eigh_scaled(k, m, vectors=False)
    assert vecs is None
    full, _ = _core.eigh_scaled(k, m)
    np.testing.assert_allclose(vals, full, rtol=1e-12)
    # Fortran order, a strided view and a list input give the same answer.
    big = np.zeros((40, 40))
    big[::2, ::2] = k
    for kk in (np.asfortranarray(k), big[::2, ::2], k.tolist()):
        v2, q2 = _core.eigh_scaled(kk, m[::1].copy())
        np.testing.assert_array_equal(v2, full)
    mm = np.zeros(40)
    mm[::2] = m
    v3, _ = _core.eigh_scaled(k, mm[::2])
    np.testing.assert_array_equal(v3, full)


def test_free_free_chain_zero_is_exact():
    n = 5
    m = np.array([1.0, 2.0, 0.5, 3.0, 1.5])
    k = np.zeros((n, n))
    for e in range(n - 1):
        ks = 1e8 * (1 + e)
        k[e : e + 2, e : e + 2] += ks * np.array([[1.0, -1.0], [-1.0, 1.0]])
    vals, vecs = _core.eigh_scaled(k, m)
    assert vals[0] == 0.0
    assert vals[1] > 1e6
    np.testing.assert_allclose(vecs[:, 0], 1 / np.sqrt(m.sum()), rtol=1e-9)


def test_indefinite_is_not_stable():
    with pytest.raises(_core.SolveError, match="not stable") as info:
        _core.eigh_scaled(np.diag([1.0, -2.0, 3.0]), np.ones(3))
    assert isinstance(info.value, ValueError)
    assert "rad^2/s^2" in str(info.value)


def test_bad_shapes_name_the_argument():
    with pytest.raises(ValueError, match=r"k: expected a square \(n, n\) float64 array, got shape \(3, 4\)"):
        _core.eigh_scaled(np.zeros((3, 4)), np.ones(3))
    with pytest.raises(ValueError, match=r"k: .*got shape \(3,\)"):
        _core.eigh_scaled(np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match=r"m: expected a \(3,\) float64 array, got shape \(4,\)"):
        _core.eigh_scaled(np.eye(3), np.ones(4))


@pytest.mark.parametrize("where", ["k", "m"])
def test_nan_rejected(where):
    k, m = np.eye(3), np.ones(3)
    if where == "k":
        k[1, 1] = np.nan
    else:
        m[2] = np.inf
    with pytest.raises(_core.SolveError, match=f"non-finite.*{where}"):
        _core.eigh_scaled(k, m)


def test_nonpositive_mass_and_asymmetry_rejected():
    with pytest.raises(_core.SolveError, match=r"m\[1\] must be > 0"):
        _core.eigh_scaled(np.eye(2), np.array([1.0, 0.0]))
    with pytest.raises(_core.SolveError, match="not symmetric"):
        _core.eigh_scaled(np.array([[2.0, 1.0], [0.0, 2.0]]), np.ones(2))


def test_version():
    assert isinstance(_core.__version__, str) and _core.__version__.count(".") == 2


def test_cached_solvers_follow_size_layout_and_vectors():
    """The bindings keep one solver per thread; alternating sizes, gear layouts and
    vectors on/off must give exactly what a fresh solve gives."""
    import planetmodes as pm

    gears = {p: pm.examples.eritenel_parker_2009(planets=p) for p in (3, 4, 5)}
    first = {(p, v): _core.solve(p, g._counts, g._params, v) for p, g in gears.items() for v in (True, False)}
    firsts = {p: _core.solve_structured(p, g._counts, g._params, True) for p, g in gears.items()}
    k, m = random_problem(12, 7)
    e12 = _core.eigh_scaled(k, m)
    for p in (5, 3, 4, 3, 5):
        g = gears[p]
        for v in (False, True):
            vals, vecs = _core.solve(p, g._counts, g._params, v)
            np.testing.assert_array_equal(vals, first[(p, v)][0])
            if v:
                np.testing.assert_array_equal(vecs, first[(p, v)][1])
        st = _core.solve_structured(p, g._counts, g._params, True)
        for a, b in zip(st, firsts[p]):
            np.testing.assert_array_equal(a, b)
        k2, m2 = random_problem(6 + p, p)
        ref = scipy.linalg.eigh(k2, np.diag(m2), eigvals_only=True)
        np.testing.assert_allclose(_core.eigh_scaled(k2, m2, vectors=False)[0], ref, rtol=1e-10)
    np.testing.assert_array_equal(_core.eigh_scaled(k, m)[0], e12[0])
