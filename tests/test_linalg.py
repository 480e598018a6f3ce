"""`pm.linalg.eigh` and `eigh_diagonal_mass`: numpy.linalg.eigh's contract on stacks."""

import numpy as np
import pytest

import planetmodes as pm


def _symmetric(shape, n, seed=0, dtype=np.float64):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal(tuple(shape) + (n, n))
    return ((a + np.swapaxes(a, -1, -2)) / 2).astype(dtype)


@pytest.mark.parametrize("n", [1, 2, 12, 42, 90, 200])
def test_eigh_is_numpys_decomposition(n):
    a = _symmetric((3, 4), n, seed=n)
    w, v = pm.linalg.eigh(a)
    ref = np.linalg.eigvalsh(a)
    assert w.shape == (3, 4, n) and v.shape == (3, 4, n, n) and w.dtype == v.dtype == np.float64
    scale = np.abs(ref).max()
    assert np.abs(w - ref).max() <= 50 * n * np.finfo(float).eps * scale
    assert np.all(np.diff(w, axis=-1) >= 0)
    eye = np.eye(n)
    assert np.abs(np.swapaxes(v, -1, -2) @ v - eye).max() <= 20 * n * np.finfo(float).eps
    assert np.abs(a @ v - v * w[..., None, :]).max() <= 20 * n * np.finfo(float).eps * scale
    # values only: the same eigenvalues to round-off, and a plain array like eigvalsh
    only = pm.linalg.eigh(a, vectors=False)
    assert isinstance(only, np.ndarray) and only.shape == w.shape
    assert np.abs(only - w).max() <= 50 * n * np.finfo(float).eps * scale


@pytest.mark.parametrize("n", [30, 90])
@pytest.mark.parametrize("tiny", [1e-150, 1e-160, 1e-200, 1e-300])
def test_tiny_couplings_keep_lapacks_accuracy(n, tiny):
    """A block of order 1 coupled to a block of order `tiny`, rows shuffled: the
    tridiagonalization meets columns whose squares are subnormal (their reflectors are
    computed rescaled, as LAPACK's dlarfg does; summed as they were, a reflector far from
    orthogonal had moved the large eigenvalues by 7e-8 at 1e-160)."""
    rng = np.random.default_rng(n)
    k = n // 3
    b = rng.standard_normal((k, k))
    c = rng.standard_normal((k, n - k)) * tiny
    d = rng.standard_normal((n - k, n - k)) * tiny
    a = np.block([[b + b.T, c], [c.T, d + d.T]])
    perm = rng.permutation(n)
    a = a[perm][:, perm]
    w, v = pm.linalg.eigh(a)
    ref = np.linalg.eigvalsh(a)
    scale = np.abs(ref).max()
    eps = np.finfo(float).eps
    assert np.abs(w - ref).max() <= 50 * n * eps * scale
    assert np.abs(v.T @ v - np.eye(n)).max() <= 20 * n * eps
    assert np.abs(a @ v - v * w).max() <= 20 * n * eps * scale
    assert np.abs(pm.linalg.eigh(a, vectors=False) - ref).max() <= 50 * n * eps * scale


def test_accuracy_is_lapacks_against_a_high_precision_solve():
    mp = pytest.importorskip("mpmath")
    a = _symmetric((6,), 12, seed=4)
    w = pm.linalg.eigh(a, vectors=False)
    ours = theirs = 0.0
    mp.mp.dps = 40
    for s in range(a.shape[0]):
        exact = np.array([float(x) for x in sorted(mp.eigsy(mp.matrix(a[s].tolist()))[0])])
        ours = max(ours, np.abs(w[s] - exact).max())
        theirs = max(theirs, np.abs(np.linalg.eigvalsh(a[s]) - exact).max())
    assert ours <= 3 * max(theirs, np.finfo(float).eps * np.abs(a).max())


def test_results_do_not_depend_on_threads_and_signs_follow_one_rule():
    a = _symmetric((64,), 20, seed=1)
    w1, v1 = pm.linalg.eigh(a, threads=1)
    w2, v2 = pm.linalg.eigh(a, threads=2)
    assert np.array_equal(w1, w2) and np.array_equal(v1, v2)
    # the first entry within 1e-8 of each vector's largest magnitude is positive
    big = np.abs(v1).max(axis=-2, keepdims=True)
    first = np.argmax(np.abs(v1) >= big * (1 - 1e-8), axis=-2)
    assert np.all(np.take_along_axis(v1, first[..., None, :], axis=-2) > 0)


def test_negative_and_tiny_eigenvalues_are_kept():
    a = np.diag([-3.0, 1e-30, 2.0])[None]
    assert pm.linalg.eigh(a, vectors=False).tolist() == [[-3.0, 1e-30, 2.0]]


def test_float32_in_float32_out():
    a = _symmetric((5,), 8, seed=2, dtype=np.float32)
    w, v = pm.linalg.eigh(a)
    assert w.dtype == v.dtype == np.float32
    np.testing.assert_allclose(w, np.linalg.eigvalsh(a.astype(float)), rtol=1e-5, atol=1e-5)


def test_a_single_matrix_and_empty_stacks():
    a = _symmetric((), 6, seed=3)
    w, v = pm.linalg.eigh(a)
    assert w.shape == (6,) and v.shape == (6, 6)
    w, v = pm.linalg.eigh(np.zeros((0, 4, 4)))
    assert w.shape == (0, 4) and v.shape == (0, 4, 4)


def test_diagonal_mass_is_the_generalized_problem():
    k = _symmetric((7,), 15, seed=5)
    k = k @ np.swapaxes(k, -1, -2) + 15 * np.eye(15)           # K positive definite
    m = np.random.default_rng(6).uniform(0.5, 3.0, (7, 15))
    w, q = pm.linalg.eigh_diagonal_mass(k, m)
    mq = m[..., :, None] * q
    assert np.abs(np.swapaxes(q, -1, -2) @ mq - np.eye(15)).max() < 1e-12
    assert np.abs(k @ q - mq * w[..., None, :]).max() < 1e-11 * np.abs(k).max()
    # the same as numpy on the scaled matrix M^-1/2 K M^-1/2
    s = 1 / np.sqrt(m)
    ref = np.linalg.eigvalsh(s[..., :, None] * k * s[..., None, :])
    np.testing.assert_allclose(w, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    # one mass vector for the whole stack broadcasts
    w1 = pm.linalg.eigh_diagonal_mass(k, m[0], vectors=False)
    assert w1.shape == (7, 15)


@pytest.mark.parametrize("bad, match", [
    (np.zeros((3, 4)), r"a: expected square matrices"),
    (np.zeros(5), r"a: expected square matrices"),
    (np.eye(3, dtype=complex), r"a: must be real"),
    (np.array([[[1.0, np.nan], [np.nan, 1.0]]]), r"a\[0, 0, 1\]: must be finite"),
    (np.array([[[1.0, 2.0], [2.5, 1.0]]]), r"a\[0, 0, 1\]: the matrix is not symmetric: 2.0 but a\[0, 1, 0\] = 2.5"),
    (np.array([["x"]]), r"a: must be an array of real numbers"),
])
def test_bad_input_names_the_argument_and_the_entry(bad, match):
    with pytest.raises(ValueError, match=match):
        pm.linalg.eigh(bad)


def test_bad_masses_name_the_entry():
    k = _symmetric((2,), 3, seed=7)
    with pytest.raises(ValueError, match=r"m\[1, 2\]: must be finite and > 0"):
        pm.linalg.eigh_diagonal_mass(k, [[1.0, 1.0, 1.0], [1.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match=r"m: expected shape \(\.\.\., 3\)"):
        pm.linalg.eigh_diagonal_mass(k, [1.0, 1.0])
    with pytest.raises(pm.ConfigError, match="threads"):
        pm.linalg.eigh(k, threads=0)
