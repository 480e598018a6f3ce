"""Stacked dense symmetric eigen-solvers: the Rust core's kernels as a backend.

`eigh` follows `numpy.linalg.eigh` (ascending eigenvalues, orthonormal eigenvectors in
the columns) for arrays of real symmetric matrices of shape (..., n, n);
`eigh_diagonal_mass` solves K q = lambda M q with a diagonal positive M given as the
array m (..., n) (LAPACK dsygv's contract with B = diag(m): M-orthonormal vectors). Both
release the GIL and solve the stack in parallel (rayon, `threads` workers, default all
cores): the small dense solver of the core (Householder tridiagonalization and implicit
QL/QR, LAPACK's algorithms) up to n = `_core`'s fast limit (192), faer above it.

Differences from numpy: the input must be symmetric (checked to SYM_TOL of each
matrix's largest entry: numpy silently reads the lower triangle) and finite; every
eigenvector is given a sign by one rule (its first entry within 1e-8 of its largest
magnitude is positive), so results are deterministic. float32 input is solved in
float64 and returned as float32, as numpy returns float32 for it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _core

__all__ = ["eigh", "eigh_diagonal_mass", "EighResult", "SYM_TOL"]

SYM_TOL = 1e-10
"""Largest |a_ij - a_ji| accepted, relative to the largest |entry| of the matrix (the core's
`linalg::eigen::SYM_TOL`)."""


class EighResult(NamedTuple):
    """eigenvalues (..., n) ascending; eigenvectors (..., n, n), column j for eigenvalue j."""

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray


def eigh(a, vectors: bool = True, threads: int | None = None):
    """Eigenvalues and eigenvectors of real symmetric matrices, like `numpy.linalg.eigh`.

    a: array of shape (..., n, n), float64 or float32 (other real types are converted).
    vectors: False returns only the eigenvalues (like `numpy.linalg.eigvalsh`).
    threads: worker threads (default: all cores), capped at the cores.
    Returns `EighResult(eigenvalues (..., n), eigenvectors (..., n, n))`, or the eigenvalues.
    Raises ValueError naming `a` (and the matrix, as a[i, ...]) for a non-square, complex,
    non-finite or asymmetric input.
    """
    arr, dtype = _stack_of_matrices(a, "a")
    return _solve(arr, None, dtype, vectors, threads, "a")


def eigh_diagonal_mass(k, m, vectors: bool = True, threads: int | None = None):
    """K q = lambda M q with M = diag(m), for stacks: LAPACK dsygv (itype 1) with B = diag(m).

    k: (..., n, n) real symmetric; m: (..., n) positive masses (broadcast against k's
    leading dimensions). Eigenvalues ascending (..., n); eigenvectors (..., n, n) with
    q^T diag(m) q = I. Raises ValueError naming `k` or `m`.
    """
    arr, dtype = _stack_of_matrices(k, "k")
    lead, n = arr.shape[:-2], arr.shape[-1]
    masses = _real(m, "m")
    if masses.ndim < 1 or masses.shape[-1] != n:
        raise ValueError(f"m: expected shape (..., {n}) for k of shape {arr.shape}, got {masses.shape}")
    try:
        masses = np.broadcast_to(masses, lead + (n,))
    except ValueError:
        raise ValueError(f"m: shape {masses.shape} does not broadcast to {lead + (n,)}") from None
    bad = ~(np.isfinite(masses) & (masses > 0))
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"m{list(where)}: must be finite and > 0, got {float(masses[where])!r}")
    return _solve(arr, masses, dtype, vectors, threads, "k")


def _real(x, name: str) -> np.ndarray:
    arr = np.asarray(x)
    if np.iscomplexobj(arr):
        raise ValueError(f"{name}: must be real (complex Hermitian matrices are not supported)")
    if arr.dtype.kind not in "fiub":
        raise ValueError(f"{name}: must be an array of real numbers, got dtype {arr.dtype}")
    return arr


def _stack_of_matrices(a, name: str) -> tuple[np.ndarray, np.dtype]:
    """(a as float64 (..., n, n), the output dtype) after the checks of `eigh`."""
    arr = _real(a, name)
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2]:
        raise ValueError(f"{name}: expected square matrices of shape (..., n, n), got {arr.shape}")
    dtype = np.dtype(np.float32) if arr.dtype == np.float32 else np.dtype(np.float64)
    return arr.astype(np.float64, copy=False), dtype


def _diagnose(arr: np.ndarray, name: str) -> None:
    """The ValueError naming the first non-finite or asymmetric entry of `arr`, if any (the
    core checks the same and refuses; this finds the entry for the message)."""
    if not np.all(np.isfinite(arr)):
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"{name}{list(where)}: must be finite, got {float(arr[where])!r}")
    scale = np.abs(arr).max(axis=(-2, -1), keepdims=True)
    bad = np.abs(arr - np.swapaxes(arr, -1, -2)) > SYM_TOL * scale
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        mirror = where[:-2] + (where[-1], where[-2])
        raise ValueError(f"{name}{list(where)}: the matrix is not symmetric: {float(arr[where])!r} but "
                         f"{name}{list(mirror)} = {float(arr[mirror])!r}")


def _solve(arr: np.ndarray, masses, dtype, vectors: bool, threads, name: str):
    from .config import boolean
    from .studies.batch import threads_arg

    vectors = boolean(vectors, "vectors")
    threads = threads_arg(threads)
    lead, n = arr.shape[:-2], arr.shape[-1]
    flat = np.ascontiguousarray(arr.reshape((-1, n, n)))
    m = None if masses is None else np.ascontiguousarray(np.asarray(masses, dtype=float).reshape((-1, n)))
    if flat.shape[0] == 0 or n == 0:
        w = np.zeros(lead + (n,), dtype=dtype)
        return EighResult(w, np.zeros(lead + (n, n), dtype=dtype)) if vectors else w
    try:
        w, v = _core.eigh_stack(flat, m, vectors, threads)
    except ValueError:
        _diagnose(arr, name)
        raise
    w = w.reshape(lead + (n,)).astype(dtype, copy=False)
    if not vectors:
        return w
    return EighResult(w, v.reshape(lead + (n, n)).astype(dtype, copy=False))
