"""Type stubs for the compiled core ``planetmodes._core`` (Rust, pyo3)."""

import numpy as np
import numpy.typing as npt

__version__: str
"""Version of the compiled core (the crate version)."""

class SolveError(ValueError):
    """The eigen-solve failed.

    Raised for a configuration that is not stable (a clearly negative eigenvalue,
    quoted in rad^2/s^2), for NaN/inf in an input, for non-positive masses or an
    asymmetric stiffness matrix, and if the eigen-solver does not converge.
    """

def eigh_scaled(
    k: npt.ArrayLike,
    m: npt.ArrayLike,
    vectors: bool = True,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64] | None]:
    """Solve ``K q = lambda M q`` for symmetric ``K`` and diagonal positive ``M``.

    Parameters
    ----------
    k : (n, n) array_like
        Symmetric stiffness matrix (any memory order; cast to float64).
    m : (n,) array_like
        The diagonal of the mass matrix, all > 0.
    vectors : bool
        Also compute the eigenvectors (slower).

    Returns
    -------
    vals : (n,) float64 array
        Eigenvalues ``lambda = omega**2`` (rad^2/s^2), ascending. Those with
        ``|lambda| <= 1e-11 * max|lambda|`` are exactly 0.0 (rigid-body modes).
    vecs : (n, n) float64 array or None
        Column ``j`` is mode ``j``, normalized so that ``vecs.T @ diag(m) @ vecs = I``.
        Sign: the first entry whose magnitude is within 1e-8 (relative) of the
        column's largest magnitude is positive. ``None`` if ``vectors`` is False.

    Raises
    ------
    ValueError
        Wrong shapes, naming the argument (``"k: expected a square (n, n) ..."``).
    SolveError
        Not stable, non-finite input, non-positive mass, asymmetric ``k``.

    The GIL is released during the solve.
    """
