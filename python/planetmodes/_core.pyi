"""Type stubs for the compiled core ``planetmodes._core`` (Rust, pyo3)."""

import numpy as np
import numpy.typing as npt

__version__: str
"""Version of the compiled core (the crate version)."""

GROUP_RTOL: float
"""Relative eigenvalue tolerance of a degenerate group: neighbours l_i <= l_{i+1} belong
together when l_{i+1} - l_i <= GROUP_RTOL |l_{i+1}| + GROUP_ATOL max|l|."""
GROUP_ATOL: float
"""Absolute part of the group tolerance, a fraction of the largest |eigenvalue|."""
SPLIT_TOL: float
"""How close to whole numbers (of modes) the type content of a degenerate group must be
for the group to be split into pure-type blocks."""
TIE: float
"""Entries within this relative distance of the largest count as tied (the pivot of a
canonical degenerate basis)."""
BATCH_RTOL: float
"""Default relative error bound a batch asks of every eigenvalue (the fast path's result
of a sample stands only within it; otherwise the accurate path solves the sample)."""

SPEED_PATHS: tuple[str, str]
"""The codes of a batch at speed's "path": 0 "hermitian", 1 "general" (`solve_spinning_modes`)."""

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

# ---- the gear model: a flat parameter vector (see docs/INTERNAL_INTERFACES.md) ----
# Every function below takes (planets, bearing_counts, params): p >= 1, bearings per
# body (sun, ring, carrier, planet 1..p) and the flat parameters in slot order
# (`param_names`), SI units, angles in rad. Invalid values raise ValueError naming the slot
# by its parameter path, the value in config units: "sun_mesh.stiffness@2: must be >= 0, got -1.0".

def param_names(planets: int, bearing_counts: list[int]) -> list[str]:
    """Names of the flat parameter slots: their parameter paths, planets 1-based, e.g.
    "planet.bearings[1].radial@1", "sun_mesh.stiffness@2", "helix_angle_deg" (the slot
    holds rad). The carrier's unused base radius slot is "carrier.base_radius"."""

def parameter_table() -> list[dict[str, object]]:
    """Every numeric field of a gear config (rust/model/params.rs), in slot order.

    Each dict: "name" (the config key), "group" ("gear", "planet_angle", "body",
    "bearing", "mesh"), "unit" (config unit, SI; "deg" for angles), "bound"
    ("positive", "nonneg", "finite" or "range"), "low" and "high" (the open range of
    "range", else None), "default" (float, or None when required or, for planet
    angles, equally spaced), "required" (bool), "tables" (list of the config tables
    having the field) and "description" (one line).
    """

def mass_diagonal(planets: int, bearing_counts: list[int], params: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Diagonal of M, shape (n,), n = 6 (p + 3): (J^x, J^x, J^z, m, m, m) per body."""

def stiffness_matrix(planets: int, bearing_counts: list[int], params: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Dense K, shape (n, n), symmetric positive semi-definite (N/m, N/rad, N m/rad)."""

def elements(
    planets: int, bearing_counts: list[int], params: npt.ArrayLike
) -> tuple[list[str], npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """Every spring: (names, stiffness (E,), bodies (E, 2) with -1 for ground, rows (E, 2, 6))."""

def solve(
    planets: int,
    bearing_counts: list[int],
    params: npt.ArrayLike,
    vectors: bool = True,
    held: list[bool] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64] | None]:
    """Full solve: ascending eigenvalues (n_free,) rad^2/s^2 and M-orthonormal modes
    (n, n_free) or None. ``held``: a mask over the n DOFs (True = held exactly, removed
    from the eigenproblem; the shapes are 0 there); None holds nothing (n_free = n).
    ValueError naming ``held`` for a mask of the wrong length or holding every DOF."""

def solve_structured(
    planets: int, bearing_counts: list[int], params: npt.ArrayLike, vectors: bool = True
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64] | None, npt.NDArray[np.uint8], int,
           npt.NDArray[np.float64]]:
    """Structured solve of a tuned, equally spaced gear (p >= 3), at the accuracy of
    `solve_factored`: the rotational-axial, translational-tilting and planet-mode
    problems (Section 3.3), each factored (``diag(sqrt k) B Y M^-1/2`` of the springs
    projected on the type's basis) and solved by the same Jacobi SVD. SolveError if the
    gear does not qualify (`tuned_reason`).

    Returns
    -------
    eigenvalues : (n,) float64 array
        Ascending, rad^2/s^2; the first ``n_zero`` exactly 0.0. A TT eigenvalue appears
        exactly twice, a planet-mode eigenvalue exactly p - 3 times.
    shapes : (n, n) float64 array or None
        M-orthonormal modes (columns). None if ``vectors`` is False.
    types : (n,) uint8 array
        Type code of each mode: 0 RA, 1 TT, 2 P.
    n_zero : int
        The structural zero count (rigid-body modes), as `solve_factored`'s.
    bounds : (n,) float64 array
        Relative error bound of each eigenvalue, ``4 n_T eps kappa(G_T) + eps^2
        lambda_max,T / lambda`` of its reduced problem T (``n_T`` = 12, 24 or 6 columns);
        0 for the structural zeros.

    The GIL is released during the solve.
    """

def solve_factored(
    planets: int,
    bearing_counts: list[int],
    params: npt.ArrayLike,
    vectors: bool = True,
    held: list[bool] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64] | None, int, npt.NDArray[np.float64]]:
    """Every mode to high relative accuracy, K never formed (any gear).

    Singular values of the factor ``F = diag(sqrt k) B M^-1/2`` (one row per spring with
    k > 0) by a one-sided Jacobi SVD after a pivoted QR of the norm-sorted rows. ``held``
    (as in `solve`): the held DOFs' columns of F are dropped; below, ``n`` counts the
    free DOFs (n_free) except in the rows of ``shapes``, which are all n DOFs (0 at the
    held ones).

    Returns
    -------
    eigenvalues : (n,) float64 array
        Ascending, rad^2/s^2. The first ``n_zero`` are exactly 0.0; every other mode keeps
        its computed value however small.
    shapes : (n, n) float64 array or None
        M-orthonormal modes (columns), sign rule of `eigh_scaled`; the first ``n_zero``
        columns are a basis of the free motions. None if ``vectors`` is False.
    n_zero : int
        Dimension of the null space of the springs (rigid-body modes): ``n`` minus the
        structural rank of the geometry of the springs with k > 0, whatever their stiffness.
    bounds : (n,) float64 array
        Relative error bound of each eigenvalue, ``4 n eps kappa(G) + eps^2 lambda_max /
        lambda`` (G the normalized spring geometry); 0 for the structural zeros. The fast
        path (`solve`) only guarantees ``eps * lambda_max / lambda``.

    The GIL is released during the solve.
    """

def tuned_reason(planets: int, bearing_counts: list[int], params: npt.ArrayLike) -> str | None:
    """Why the structured solver does not apply, or None if it does."""

def speed_matrices(
    planets: int,
    bearing_counts: list[int],
    params: npt.ArrayLike,
    body_speeds: npt.ArrayLike,
    carrier_speed: float,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """(G (n, n) skew-symmetric, C (n, n) diagonal, c (n,)) of the gear with its bodies
    spinning at ``body_speeds`` (rad/s about E3, body order, (p + 3,)) and the coordinates
    in the frame of the carrier turning at ``carrier_speed`` (rad/s):
    ``M q'' + G q' + (K - C) q = c + f``. Units: N s/m, N m s/rad; N/m, N m/rad; N."""

def solve_spinning_modes(
    planets: int,
    bearing_counts: list[int],
    params: npt.ArrayLike,
    body_speeds: npt.ArrayLike,
    carrier_speed: float,
    vectors: bool = True,
    held: list[bool] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64],
           tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None, str]:
    """Modes at speed (rust/modal/spinning.rs): (frequencies rad/s (n_free,) ascending,
    growth rates 1/s (n_free,), (real, imaginary) parts of the mass-normalized shapes
    (n, n_free) or None, the path "hermitian" or "general"). ``held`` as in `solve`."""

def solve_structured_spinning_modes(
    planets: int,
    bearing_counts: list[int],
    params: npt.ArrayLike,
    body_speeds: npt.ArrayLike,
    carrier_speed: float,
    vectors: bool = True,
    held: list[bool] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64],
           tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None, str,
           npt.NDArray[np.uint8]]:
    """Modes at speed of a tuned, equally spaced gear from its reduced RA, TT and planet
    problems (rust/modal/structured_speed.rs): as `solve_spinning_modes`, and the type of
    every mode (n_free,) 0=RA 1=TT 2=P. Raises SolveError when the gear does not qualify
    (`structured_speed_reason`)."""

def structured_speed_reason(
    planets: int,
    bearing_counts: list[int],
    params: npt.ArrayLike,
    held: list[bool] | None = None,
) -> str | None:
    """Why the structured solve at speed does not apply to this gear with ``held`` held
    (the spinning solve's mask), or None if it does."""

def solve_batch(
    planets: int,
    bearing_counts: list[int],
    nominal: npt.ArrayLike,
    slots: list[int],
    values: npt.ArrayLike,
    shapes: bool = False,
    purity: bool = False,
    nominal_shapes: npt.ArrayLike | None = None,
    group_of: list[int] | None = None,
    threads: int | None = None,
    rtol: float = 1e-6,
    held: list[bool] | None = None,
    modes: int | None = None,
) -> dict[str, object]:
    """Solve `nominal` with `slots` (k,) overwritten by each row of `values` (S, k), in parallel.

    modes: K, the lowest modes whose shapes, types, purity, order and mac are returned
    (1 to N; raised to close a degenerate group of the nominal modes when tracking): the
    arrays below with N columns of modes have K instead ("eigenvalues" keeps all N).

    N = n_free modes per sample (n unless ``held``, a mask over the n DOFs as in `solve`,
    the same for every sample). Returns a dict: "eigenvalues" (S, N); "status" (S,) uint8
    (0 ok, 1 invalid parameter, 2 planets overlap, 3 not stable, 4 solver failure);
    "failed_index" (F,) and "failed_message" (F,); with shapes, "shapes" (S, n, N); with
    purity, "types" (S, N) uint8 and "purity" (S, N); with nominal_shapes (n, N) and
    group_of (N,), "order" (S, N) int64 and "mac" (S, N): order[s, j] is the sample mode
    tracked to nominal mode j, by the algorithm of `track`; "path" (S,) uint8 (0 the fast
    path's result stood, 1 the accurate path solved the sample: the fast bound was above
    `rtol`) and "bound" (S,) float64, the largest relative error bound of the sample's
    eigenvalues. Rows of failed samples are zeros. The GIL is released.
    """

def solve_speed_batch(
    planets: int,
    bearing_counts: list[int],
    nominal: npt.ArrayLike,
    slots: list[int],
    values: npt.ArrayLike,
    fixed: str,
    input: str,
    speed: float,
    held: list[bool],
    teeth: tuple[float, float, float, float] | None = None,
    input_speeds: npt.ArrayLike | None = None,
    shapes: bool = False,
    purity: bool = False,
    nominal_re: npt.ArrayLike | None = None,
    nominal_im: npt.ArrayLike | None = None,
    group_of: list[int] | None = None,
    torque: float | None = None,
    static_held: list[bool] | None = None,
    singular_rtol: float = 1e-11,
    threads: int | None = None,
) -> dict[str, object]:
    """The batch at speed (rust/batch_speed.rs): `nominal` with `slots` (k,) overwritten by
    each row of `values` (S, k), each sample solved by the spinning solve at the operating
    point (`fixed`, `input`: "sun", "ring" or "carrier"; `speed`: the input's rad/s, or
    `input_speeds` (S,) per sample; with k = 0 the samples are the input speeds). The body
    speeds of each sample follow from its base radii, or from `teeth` (z_sun, z_ring,
    z_planet, rtol: a sample whose radii contradict them beyond rtol is invalid). `held`:
    the mask of the spinning solve (N = n_free modes). Returns a dict: "frequencies" (S, N)
    rad/s ascending, "growth" (S, N) 1/s, "stable" (S,) bool, "path" (S,) uint8
    (`SPEED_PATHS`), "status" (S,) uint8 (the codes of `solve_batch`), "failed_index",
    "failed_message"; with shapes "shapes_re", "shapes_im" (S, n, N); with purity "types"
    (S, N) uint8 and "purity" (S, N) (complex shapes); with nominal_re/nominal_im (n, N)
    and group_of (N,), "order" (S, N) int64 and "mac" (S, N) (complex MAC); with torque
    (N m on the input) and static_held (the static solve's mask) "load_sharing" (S,).
    Failed rows are zeros. The GIL is released; Ctrl-C cancels."""

def eigh_stack(
    a: npt.NDArray[np.float64],
    m: npt.NDArray[np.float64] | None = None,
    vectors: bool = True,
    threads: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64] | None]:
    """Eigenvalues (count, n) ascending and, if `vectors`, eigenvectors (count, n, n)
    (column j for eigenvalue j) of the symmetric matrices `a` (count, n, n) float64
    C-contiguous, with diagonal masses `m` (count, n) (M-orthonormal vectors) or without.
    Nothing is zeroed or refused but non-finite, asymmetric or non-positive-mass input
    (ValueError naming the problem). Parallel over the stack, the GIL released."""

def planet_overlap(
    planets: int, bearing_counts: list[int], params: npt.ArrayLike
) -> tuple[int, int, float, float, float] | None:
    """The batch engine's overlap rule: the first two planets whose pitch circles intersect,
    as (i, j) 1-based, their centre distance and the sum of their pitch radii (m), and the
    smallest angle between them that clears (rad); None when no two planets overlap.
    Planet centres sit at (r_s + r_p) / cos(Phi_sp) from the axis, pitch radii r_p / cos(Phi_sp)."""

def type_purities(
    alpha: npt.ArrayLike,
    mass: npt.ArrayLike,
    shapes: npt.ArrayLike,
) -> npt.NDArray[np.float64]:
    """Purity of every mode (column) of `shapes` (n, N) for each type: (N, 3), columns RA, TT, P.

    alpha: the p planet angles (rad); mass: the n = 6 (p + 3) diagonal masses, 0 at held DOFs.
    """

def assign(score: npt.ArrayLike) -> npt.NDArray[np.int64]:
    """The one-to-one assignment maximizing the total of `score` (nr, nc), nr <= nc, finite:
    the column of each row (nr,)."""
    ...

def canonical_modes(
    alpha: npt.ArrayLike,
    mass: npt.ArrayLike,
    eigenvalues: npt.ArrayLike,
    shapes: npt.ArrayLike,
    rtol: float,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.float64]] | None:
    """The canonical basis of the modes `shapes` (n, N) with ascending `eigenvalues` (N,):
    (shapes (n, N), multiplicity (N,), purities (N, 3) of the new shapes, columns RA, TT, P);
    the rule of `classify.canonical_shapes`, groups by relative tolerance `rtol`.

    alpha: the p planet angles (rad); mass: the n diagonal masses, 0 at held DOFs. None when
    a degenerate group is not of one type (the caller splits it by type).
    """

def gear_modes(
    planets: int,
    bearing_counts: list[int],
    params: npt.ArrayLike,
    method: str,
    held: list[bool] | None,
    rtol: float,
    norm_tol: float,
    classes: tuple[float, tuple[str, str, str, str]] | None = None,
) -> tuple[str, npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.int64] | None,
           npt.NDArray[np.float64] | None, npt.NDArray[np.float64], tuple[int, float],
           tuple[list[str], npt.NDArray[np.float64], list[str]] | None]:
    """One gear's modes in one call: the accurate solve, the M-norm check's numbers, the
    canonical basis (`canonical_modes`) and, asked for, its types (`mode_classes`) without a
    round trip of the shapes.

    method: "structured" (`solve_structured`), "full" (`solve_factored`) or "auto"
    (structured when no DOF is held and `tuned_reason` is None, else full). held: a mask
    over the n DOFs (True = held) or None.

    Returns (method that ran, eigenvalues (N,) rad^2/s^2, shapes (n, N), multiplicity (N,)
    or None, purities (N, 3) read-only or None, relative error bounds (N,), (j, q_j^T M q_j) of the
    mode whose squared M-norm is farthest from 1, the first NaN if any). When that norm is
    within `norm_tol` of 1 the shapes are `canonical_modes`' (groups by relative tolerance
    `rtol`) with its multiplicities and purities; otherwise, or when a degenerate group is
    not of one type, the solver's shapes and None, None. Last: with `classes` =
    (min_purity, names), `mode_classes(purities, min_purity, names)` of those purities
    (None with them); None when not asked for.
    """

def mode_classes(
    purities: npt.ArrayLike,
    min_purity: float,
    names: tuple[str, str, str, str],
) -> tuple[list[str], npt.NDArray[np.float64], list[str]]:
    """`classify.classify`'s triple from the purities (N, 3) (columns RA, TT, P): (types,
    purity (N,), best types), best type the argmax (the first on ties, the first NaN),
    "mixed" (names[3]) where its purity is below `min_purity` (in [0, 1]) or NaN. names:
    the type names by code, then "mixed" (`classify.CLASS_NAMES`), put into the lists as
    they are.
    """

def track(
    shapes_a: npt.ArrayLike,
    shapes_b: npt.ArrayLike,
    mass: npt.ArrayLike,
    group_of: list[int],
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """Match every mode of `shapes_a` to a distinct mode of `shapes_b` by the mass-weighted MAC.

    Parameters
    ----------
    shapes_a : (n, na) array_like
        Modes to match (columns), any scaling.
    shapes_b : (n, nb) array_like
        Modes to match them to, nb >= na.
    mass : (n,) array_like
        The diagonal of the MAC's mass matrix (kg, kg m^2).
    group_of : (nb,) list of int
        Degenerate-group label of every mode of `shapes_b`, each in [0, nb).

    Returns
    -------
    permutation : (na,) int64 array
        Index in `shapes_b` of the mode matched to each mode of `shapes_a`.
    mac : (na,) float64 array
        Its subspace score in [0, 1]: the sum of its MACs with the members of its group.

    The batch engine's tracking algorithm (module documentation of rust/modal/tracking.rs):
    stage 1 the assignment of maximum total subspace score, stage 2 inside each group the
    one of maximum total individual MAC, both optimal (Jonker-Volgenant); ties go to the
    lowest index. Wrong shapes raise ValueError naming the argument; NaN or inf raise
    SolveError naming the entry. The GIL is released.
    """

def track_stack(
    modes_a: npt.NDArray[np.float64],
    modes_b: npt.NDArray[np.float64],
    mass: npt.ArrayLike,
    group_of: npt.NDArray[np.int64],
    threads: int | None = None,
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """`track` of every pair of a stack: modes_a (S, na, n) against modes_b (S, nb, n), each mode a
    row (shapes transposed), C-contiguous, the modes of modes_b[s] labelled by group_of (S, nb); one
    mass diagonal (n,). Returns (permutations (S, na) int64, mac (S, na) float64); an error names
    the pair."""

def modal_response(
    eigenvalues: npt.ArrayLike,
    shapes: npt.ArrayLike,
    damping: npt.ArrayLike,
    force_re: npt.ArrayLike,
    force_im: npt.ArrayLike,
    omega: npt.ArrayLike,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Steady response x (F, n) = re + i im to the force (n,) at the angular frequencies omega (F,)
    (rad/s), by modal superposition over the mass-normalized shapes (n, N) with eigenvalues (N,) and
    modal damping (N,) (1/s). Returns (re, im). ValueError at an undamped eigenvalue."""
def stiffness_derivative(planets: int, bearing_counts: list[int], params: npt.ArrayLike, slot: int) -> npt.NDArray[np.float64]:
    """dK/dx_slot, dense (n, n), exactly symmetric, per SI unit of the slot (per rad for
    angles): exact, from the element rows over dual numbers."""

def mass_derivative(planets: int, bearing_counts: list[int], params: npt.ArrayLike, slot: int) -> npt.NDArray[np.float64]:
    """dM/dx_slot: the derivative of the mass diagonal, shape (n,)."""

def eigenvalue_derivatives(
    planets: int,
    bearing_counts: list[int],
    params: npt.ArrayLike,
    shapes: npt.ArrayLike,
    eigenvalues: npt.ArrayLike,
    group_sizes: list[int],
    slots: list[int],
) -> npt.NDArray[np.float64]:
    """The projected derivatives ``Q_g^T (dK - lambda_g dM) Q_g`` of every group of modes
    (consecutive, sizes `group_sizes`, summing to N; lambda_g the group's mean) and slot:
    shape (len(slots), sum of g^2), each group's g x g block column-major. shapes (n, N)
    M-normalized, eigenvalues (N,) rad^2/s^2; per SI unit of the slot (per rad for angles)."""
