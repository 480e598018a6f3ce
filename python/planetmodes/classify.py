"""Mode types of Section 3: rotational-axial, translational-tilting, planet.

Each type is a linear subspace of the DOFs (Eqs. 32-37, 83):

* RA: central members only rotate (beta) and move axially (z); all planets move
  alike, v_i = v_1 (planet pattern in span{1}).
* TT: central members only tilt (phi, theta) and translate in-plane (x, y);
  planets follow Eq. (35), v_i = cos(alpha_i) v_1 + sin(alpha_i) w_1
  (planet pattern in span{cos alpha, sin alpha}); pairs satisfy w_h = R v_h.
* P: central members still; v_i = w_i v_1 with sum w_i = sum w_i cos alpha_i =
  sum w_i sin alpha_i = 0 (rank one, pattern orthogonal to 1, cos, sin).

The purity of a mode for a type is the fraction of its kinetic energy
(q_d^2 m_d summed) in the M-orthogonal projection onto that subspace (for P,
the best rank-one part of the projection). For a tuned, equally spaced gear the
three subspaces are M-orthogonal and every mode has purity 1 for its type.
All functions are vectorized over modes.

Held DOFs (`PlanetaryGear.held_dofs`): the modes live on the free DOFs, so each ideal
subspace is restricted to them (its vectors' held entries dropped) and projected onto
M-orthogonally again. This is done by giving the held DOFs zero mass in every
projection and energy (`_free_masses`; the shapes are zero there anyway): a per-DOF
planet pattern restricted to the free planets gets its Gram from those planets only,
and a pattern (or a central direction) that vanishes on the free DOFs drops out of
the pseudo-inverse (rcond 1e-12). With the sun fully held, for example, RA is the
planet pattern 1 plus the ring's and carrier's beta, z; the types keep their meaning
wherever the held DOFs keep the cyclic symmetry (a whole central member, or the same
DOFs of every planet).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import _core
from .schema import (BETA, CENTRAL_MEMBERS, DOF_NAMES, GROUP_ATOL, GROUP_RTOL, MAX_PLANETS, MIXED, PHI,
                     SHORT_CODES, SPLIT_TOL, THETA, TIE, TYPES, X, Y, Z)

__all__ = [
    "TYPES", "SHORT_CODES", "canonical_type", "type_purities", "type_purities_reference", "classify",
    "degenerate_groups", "group_ids", "canonical_shapes", "canonical_modes", "canonical_shapes_reference", "DEFAULT_MIN_PURITY", "DEFAULT_RTOL", "CLASS_NAMES",
]

DEFAULT_MIN_PURITY = 0.9
"""A mode whose best purity is below this is labelled "mixed"."""
DEFAULT_RTOL = GROUP_RTOL
"""Relative eigenvalue tolerance of a degenerate group (`schema.GROUP_RTOL`)."""

_RA_CENTRAL = [BETA, Z]
_TT_CENTRAL = [PHI, THETA, X, Y]
# Decimal digits of energy / max compared when breaking ties (entries within ~5e-7 of
# the largest are equal). A dense solve resolves shapes only to ~1e-13 max|lambda| / gap,
# often ~1e-9: with 8 digits that noise broke exact symmetry ties (equal planets), so
# the full and structured solvers gave different canonical bases.
_LSTSQ_RCOND = np.finfo(float).eps
"""Relative singular-value cutoff of the TT planet-pattern fit (numpy.linalg.lstsq's
default, per matrix dimension)."""
_TIE = TIE                   # entries within this relative distance of the largest count as tied (schema.TIE)


def canonical_type(name: str) -> str:
    """Full type name from a full name or short code ("RA", "TT", "P", "mixed")."""
    if name in TYPES or name == MIXED:
        return name
    key = name.upper().replace("-", "")
    if key in SHORT_CODES:
        return SHORT_CODES[key]
    raise ValueError(f"type: must be one of {list(TYPES) + list(SHORT_CODES)}, got {name!r}")


def _free_masses(gear, m=None) -> np.ndarray:
    """The mass diagonal (n,) (`m` if the caller has it, else the gear's) with the held
    DOFs' masses set to 0: the weights of the projections onto the restricted subspaces."""
    if m is None:
        cached = getattr(gear, "_free_mass_diagonal", None)   # PlanetaryGear's, read-only
        if cached is not None:
            return cached
        m = np.diag(gear.mass_matrix())
    else:
        m = np.asarray(m, dtype=float)
    held = getattr(gear, "held_dofs", None)
    mask = held() if callable(held) else None
    return np.where(mask, 0.0, m) if mask is not None and mask.any() else m


def _layout(gear, shapes, m=None):
    """Shapes as (N, bodies, 6) and the masses as (bodies, 6), zero at the held DOFs; `m`
    the mass diagonal (n,) if the caller has it (else read from the gear)."""
    q = np.asarray(shapes, dtype=float)
    if q.ndim == 1:
        q = q[:, None]
    nb = gear.planets + 3
    if q.shape[0] != 6 * nb:
        raise ValueError(f"shapes: expected {6 * nb} rows for this gear, got shape {q.shape}")
    m = _free_masses(gear, m).reshape(nb, 6)
    return q.T.reshape(-1, nb, 6), m


def _planet_angles(gear) -> np.ndarray:
    """The planet angles (p,) rad of `gear` (PlanetaryGear's cached copy when it has one)."""
    cached = getattr(gear, "_alpha", None)
    return cached if cached is not None else np.asarray(gear.planet_angles_rad, dtype=float)


def _pattern_basis(alpha, which):
    c, s = np.cos(alpha), np.sin(alpha)
    cols = {"RA": [np.ones_like(alpha)], "TT": [c, s], "ALL": [np.ones_like(alpha), c, s]}[which]
    return np.stack(cols, axis=1)  # (p, k)


def _projected_energy(v, w, alpha, which):
    """Energy of the W-orthogonal projection of planet columns v (N, p, 6) onto the span of
    the planet pattern `which` ("RA", "TT" or "ALL", `_pattern_basis`) at angles `alpha`.

    w: (p, 6) per-planet, per-DOF masses; returns (N,) and the projection (N, p, 6). Per
    DOF d the projection is (v[:, :, d] * w[:, d]) @ P_d with the projector
    P_d = B pinv(B^T W_d B) B^T of the pattern basis B (`_projectors`, cached per gear).
    """
    proj = np.einsum("npd,dpq->nqd", v * w[None], _projectors(alpha, w, which))
    return np.einsum("npd,pd->n", proj**2, w), proj


def _projectors(alpha, w, which) -> np.ndarray:
    """(6, p, p) read-only: the W-orthogonal projectors of `_projected_energy`, one per
    planet DOF. They depend only on the planet angles and masses, so they are cached."""
    alpha, w = np.ascontiguousarray(alpha, dtype=float), np.ascontiguousarray(w, dtype=float)
    return _cached_projectors(alpha.tobytes(), w.tobytes(), w.shape[0], which)


@lru_cache(maxsize=64)
def _cached_projectors(alpha_bytes: bytes, w_bytes: bytes, p: int, which: str) -> np.ndarray:
    basis = _pattern_basis(np.frombuffer(alpha_bytes), which)
    w = np.frombuffer(w_bytes).reshape(p, 6)
    out = np.empty((6, p, p))
    for d in range(6):
        gram = basis.T @ (w[:, d][:, None] * basis)
        out[d] = basis @ np.linalg.pinv(gram, rcond=1e-12) @ basis.T
    out.setflags(write=False)
    return out


def type_purities(gear, shapes, mass_diagonal=None) -> np.ndarray:
    """Purity of each mode for each type, shape (N, 3), columns RA, TT, P, in [0, 1].

    shapes: (n, N) mode shapes (columns) of `gear`; mass_diagonal: diag(M) (n,), optional.
    Computed by the batch engine's code (`_core.type_purities`, rust/modal/purity.rs), so
    the single-gear and batch paths share one implementation; `type_purities_reference`
    is its readable definition, which the tests hold it to.
    """
    q = np.asarray(shapes, dtype=float)
    if q.ndim == 1:
        q = q[:, None]
    n = 6 * (gear.planets + 3)
    if q.shape[0] != n:
        raise ValueError(f"shapes: expected {n} rows for this gear, got shape {q.shape}")
    return _core.type_purities(_planet_angles(gear), _free_masses(gear, mass_diagonal), q)


def type_purities_reference(gear, shapes, mass_diagonal=None) -> np.ndarray:
    """`type_purities` in numpy, as defined in the module documentation (the test reference)."""
    q, m = _layout(gear, shapes, mass_diagonal)
    energy = q**2 * m
    total = energy.sum(axis=(1, 2))
    total = np.where(total > 0, total, 1.0)
    planets = q[:, 3:, :]
    mp = m[3:, :]
    alpha = gear.planet_angles_rad
    e_ra, _ = _projected_energy(planets, mp, alpha, "RA")
    e_tt, _ = _projected_energy(planets, mp, alpha, "TT")
    _, in_all = _projected_energy(planets, mp, alpha, "ALL")
    rest = (planets - in_all) * np.sqrt(mp)
    sigma = np.linalg.svd(rest, compute_uv=False)  # (N, min(p, 6))
    e_p = sigma[:, 0] ** 2 if sigma.shape[1] else np.zeros(len(q))
    out = np.stack([
        energy[:, :3, _RA_CENTRAL].sum(axis=(1, 2)) + e_ra,
        energy[:, :3, _TT_CENTRAL].sum(axis=(1, 2)) + e_tt,
        e_p,
    ], axis=1) / total[:, None]
    return np.clip(out, 0.0, 1.0)


def classify(gear, shapes, min_purity: float = DEFAULT_MIN_PURITY, purities=None):
    """Best-fitting type per mode: (types list[str], purity (N,), best list[str]).

    `types` is "mixed" where the best purity is below `min_purity`; `best` is the
    best-fitting type regardless. purities: the `type_purities` of `shapes` (N, 3) if the
    caller has them. The single-gear path (`Modes` from `_core.gear_modes`) takes this
    triple from the core's copy of the rule (`_core.mode_classes`, rust/modal/purity.rs
    `mode_class`), which the tests hold to this function.
    """
    if not 0.0 <= min_purity <= 1.0:
        raise ValueError(f"min_purity: must be in [0, 1], got {min_purity!r}")
    pur = type_purities(gear, shapes) if purities is None else np.asarray(purities)
    idx = pur.argmax(axis=1)
    # pur[i, idx[i]] by flat index (row offsets cached) and "mixed" set in place: few and
    # cheap numpy calls (a single gear's modes are classified in a few microseconds)
    rows = _ROW_OFFSETS[:idx.size] if idx.size <= _ROW_OFFSETS.size else np.arange(0, pur.size, len(TYPES))
    purity = pur.ravel()[idx + rows]
    best = _NAMES[idx].tolist()
    if purity.min(initial=1.0) >= min_purity:   # none "mixed" (a NaN fails the test)
        return list(best), purity, best
    idx[~(purity >= min_purity)] = len(TYPES)   # "mixed" (a NaN purity too)
    return _NAMES[idx].tolist(), purity, best


CLASS_NAMES = tuple(TYPES) + (MIXED,)
"""The type names by code (`TYPES`' order), then "mixed" (code 3): the names the core's
`_core.mode_classes` (the single-gear path's types) puts into its lists."""
_NAMES = np.array(CLASS_NAMES, dtype=object)
"""`CLASS_NAMES` as an array: `classify`'s lookup."""
_ROW_OFFSETS = np.arange(0, len(TYPES) * len(DOF_NAMES) * (MAX_PLANETS + len(CENTRAL_MEMBERS)), len(TYPES))
"""Flat index of the first purity of each mode's row (N, 3), for as many modes as a gear
can have (`classify`'s lookup)."""


def group_ids(eigenvalues, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Degenerate-group number of every mode (ascending input): int64 of the input's shape,
    0, 1, ... along the last axis (a stack (S, N) is grouped row by row).

    Neighbours i, i+1 belong together when |l_{i+1} - l_i| <= rtol * |l_{i+1}| +
    `schema.GROUP_ATOL` * max|l| (the absolute part groups the rigid-body zeros).
    """
    lam = np.asarray(eigenvalues, dtype=float)
    ids = np.zeros(lam.shape, dtype=np.int64)
    if lam.ndim and lam.shape[-1] > 1:
        atol = GROUP_ATOL * np.max(np.abs(lam), axis=-1, keepdims=True)
        np.cumsum(np.abs(np.diff(lam, axis=-1)) > rtol * np.abs(lam[..., 1:]) + atol, axis=-1, out=ids[..., 1:])
    return ids


def degenerate_groups(eigenvalues, rtol: float = DEFAULT_RTOL) -> list[np.ndarray]:
    """Index groups of repeated eigenvalues (ascending input): the modes of each
    `group_ids` number, in order."""
    ids = group_ids(eigenvalues, rtol)
    if ids.size == 0:
        return []
    starts = np.flatnonzero(np.diff(ids, prepend=-1)).tolist() + [ids.size]
    return [np.arange(a, b) for a, b in zip(starts[:-1], starts[1:])]


def _pivot(energy):
    """First index whose entry is within `_TIE` of the largest (deterministic tie-break:
    entries equal by symmetry differ only by round-off, and rounding to digits would
    split them at a rounding boundary)."""
    top = energy.max()
    return int(np.flatnonzero(energy >= top * (1.0 - _TIE))[0]) if top > 0 else 0


def _tt_partner(gear, q):
    """J q: the partner of a TT mode by Eqs. (34)-(35) (central w = R v, planets rotated)."""
    nb = gear.planets + 3
    v = q.reshape(nb, 6)
    out = np.zeros_like(v)
    out[:3, 0], out[:3, 1] = v[:3, 1], -v[:3, 0]
    out[:3, 3], out[:3, 4] = v[:3, 4], -v[:3, 3]
    basis = _pattern_basis(gear.planet_angles_rad, "TT")
    ab, *_ = np.linalg.lstsq(basis, v[3:], rcond=None)  # v_i = cos a_i * a + sin a_i * b
    out[3:] = np.outer(basis[:, 0], ab[1]) - np.outer(basis[:, 1], ab[0])
    return out.ravel()


def _type_parts(gear, u, m=None):
    """The three type projections (RA, TT, P) of columns u (n, N): shape (3, n, N).

    RA: central beta, z and the planet part in span{1}; TT: central phi, theta, x, y
    and the planet part in span{cos alpha, sin alpha}; P: the planet part
    orthogonal to span{1, cos, sin} (per DOF, planet-mass weighted).
    """
    q, m = _layout(gear, u, m)
    planets, mp = q[:, 3:, :], m[3:, :]
    alpha = gear.planet_angles_rad
    _, in_ra = _projected_energy(planets, mp, alpha, "RA")
    _, in_tt = _projected_energy(planets, mp, alpha, "TT")
    _, in_all = _projected_energy(planets, mp, alpha, "ALL")
    out = np.zeros((3,) + q.shape)
    for t, dofs in ((0, _RA_CENTRAL), (1, _TT_CENTRAL)):
        out[t][:, :3, dofs] = q[:, :3, dofs]
    out[0, :, 3:], out[1, :, 3:], out[2, :, 3:] = in_ra, in_tt, planets - in_all
    return out.reshape(3, q.shape[0], -1).transpose(0, 2, 1)


def _type_blocks(gear, u, m):
    """Split an M-orthonormal group basis u (n, g) into pure-type blocks, or None.

    For a tuned, equally spaced gear the type subspaces are the isotypic components
    of the cyclic symmetry, so an eigenspace that holds modes of several types
    (an accidental degeneracy, e.g. spur gears) is the direct sum of its type parts: it
    splits when every type's energy Gram has eigenvalues within `SPLIT_TOL` of 0 or 1.
    The blocks are M-orthonormal combinations of the columns of u (they stay in the
    eigenspace). None when the group is of one type or not split cleanly by type.
    """
    g = u.shape[1]
    parts = _type_parts(gear, u, m)
    grams = [pt.T @ (m[:, None] * pt) for pt in np.ascontiguousarray(parts)]
    dims = []
    for gr in grams:
        ev = np.linalg.eigvalsh(0.5 * (gr + gr.T))
        if np.any(np.minimum(np.abs(ev), np.abs(1.0 - ev)) > SPLIT_TOL):
            return None
        dims.append(int(np.count_nonzero(ev > 0.5)))
    if sum(dims) != g or sum(d > 0 for d in dims) < 2:
        return None
    blocks, rest = [], np.eye(g)
    for gr, d in zip(grams, dims):
        if d == 0:
            continue
        _, vec = np.linalg.eigh(rest.T @ gr @ rest)
        blocks.append(u @ (rest @ vec[:, -d:]))
        rest = rest @ vec[:, :-d]
    return blocks


def _canonical_block(u, m, sm):
    """Deterministic M-orthonormal basis of span(u) (u M-orthonormal): the pivot rule.

    Pivoted Gram-Schmidt in the group's coordinates (a pivoted Cholesky of the rows):
    with W = sqrt(M) u (orthonormal columns) and B the coefficient vectors chosen so far
    (orthonormal rows), the energy of DOF d in what remains of the group is
    |W[d] (I - B^T B)|^2. The pivot's residual r = W[d] (I - B^T B), normalized, gives the
    next vector u r (the projection of e_d, its entry d positive); the energies lose
    (W r)^2 (r is orthogonal to B, so W r is the residual's component along r). One
    matrix-vector product W r per vector, O(n g) each and O(n g^2) for the group, the
    cost of one QR of it; the energies are recomputed exactly whenever they have
    fallen by 1e3, so the tie rule `_pivot` never compares cancellation noise.
    """
    g = u.shape[1]
    w = sm[:, None] * u                          # (n, g)
    basis = np.zeros((g, g))                     # chosen coefficient vectors (rows)
    energy = np.einsum("ij,ij->i", w, w)
    scale = energy.max(initial=0.0)
    out = []
    for k in range(g):
        if energy.max(initial=0.0) < 1e-3 * scale:   # downdates cancelled: recompute
            rest = w - (w @ basis[:k].T) @ basis[:k]
            energy = np.einsum("ij,ij->i", rest, rest)
            scale = energy.max(initial=0.0)
        d = _pivot(energy)
        r = w[d].copy()
        for _ in range(2):                       # twice is enough (Gram-Schmidt)
            r -= basis[:k].T @ (basis[:k] @ r)
        norm = np.linalg.norm(r)
        if not norm > 0.0:                       # round-off only: any unit vector of the rest
            r = np.linalg.svd(np.eye(g) - basis[:k].T @ basis[:k])[0][:, 0]
            norm = 1.0
        r /= norm
        basis[k] = r
        out.append(u @ r)
        energy = energy - (w @ r) ** 2
    return out


def canonical_shapes(gear, eigenvalues, shapes, rtol: float = DEFAULT_RTOL):
    """A deterministic M-orthonormal basis inside every degenerate group.

    In each group, the first vector is the group's projection of the unit vector
    at the DOF carrying the most kinetic energy in the group (ties broken by DOF
    order), the next the same in what remains, and so on; each has that entry
    positive. A group that holds modes of several types (an accidental degeneracy
    of a tuned, equally spaced gear) is first split into its RA, TT and P parts, in
    that order, and each part gets this basis. A TT pair comes out in the (v, R v)
    form of Eq. (34). Returns the new shapes (n, N) and the multiplicity of each mode (N,).

    The rule is `canonical_shapes_reference`, computed in one call to the core
    (`_core.canonical_modes`, rust/modal/canonical.rs: pivoted Gram-Schmidt per group,
    O(n g^2)); a gear with a group of several types takes the numpy path
    (`_canonical_modes_numpy`: all groups together, single modes by one sign rule over all
    of them, the groups of each size as one stack (`_canonical_stack`), the type split
    tried only where a group's type energies do not already show it is of one type
    (`_one_type`), the TT pairs' orientation in one pass).
    """
    q, mult, _ = canonical_modes(gear, eigenvalues, shapes, rtol)
    return q, mult


def canonical_modes(gear, eigenvalues, shapes, rtol: float = DEFAULT_RTOL):
    """`canonical_shapes` and the `type_purities` of the canonical shapes: (q (n, N),
    multiplicity (N,), purities (N, 3)), the purities computed once for both.

    Computed by the core (`_core.canonical_modes`, rust/modal/canonical.rs) in one call;
    a gear with a degenerate group of several types (an accidental degeneracy, which
    needs the type split) takes the numpy path, `_canonical_modes_numpy`. Both are held to
    `canonical_shapes_reference` by the tests.
    """
    m = _free_masses(gear)  # the held DOFs, where every shape is 0, weigh nothing
    out = _core.canonical_modes(_planet_angles(gear), m, np.asarray(eigenvalues, dtype=float), shapes,
                                float(rtol))
    return _canonical_modes_numpy(gear, eigenvalues, shapes, rtol, m) if out is None else out


def _canonical_modes_numpy(gear, eigenvalues, shapes, rtol: float = DEFAULT_RTOL, m=None):
    """`canonical_modes` in numpy, all groups together (with the type split of groups of
    several types); `m`: `_free_masses(gear)` if the caller has it."""
    q = np.array(shapes, dtype=float, copy=True)
    m = _free_masses(gear) if m is None else m
    sm = np.sqrt(m)
    ids = group_ids(eigenvalues, rtol)
    sizes = np.bincount(ids) if ids.size else np.zeros(0, dtype=np.int64)
    mult = sizes[ids] if ids.size else np.ones(0, dtype=int)
    single = np.flatnonzero(mult == 1)
    if single.size:
        q[:, single] = _canonical_stack(q[:, single].T[:, :, None], sm)[:, :, 0].T
    multi = np.flatnonzero(sizes > 1)
    blocks = []                                   # column indices of each block to canonicalize
    if multi.size:
        starts = np.searchsorted(ids, multi)
        cols = np.flatnonzero(mult > 1)           # the groups' columns, group after group
        offsets = np.concatenate([[0], np.cumsum(sizes[multi])[:-1]])
        one = _one_type(np.add.reduceat(type_purities(gear, q[:, cols], m), offsets, axis=0), sizes[multi])
        for a, g, single_type in zip(starts.tolist(), sizes[multi].tolist(), one.tolist()):
            cols = np.arange(a, a + g)
            split = None if single_type else _type_blocks(gear, q[:, cols], m)
            if split is None:
                blocks.append(cols)
                continue
            # rare: an accidental degeneracy of several types; each part its own block
            q[:, cols] = np.concatenate(split, axis=1)
            c = 0
            for u in split:
                blocks.append(cols[c:c + u.shape[1]])
                c += u.shape[1]
    by_size: dict[int, list] = {}
    for cols in blocks:
        by_size.setdefault(len(cols), []).append(cols)
    pairs = []
    for g, members in by_size.items():
        idx = np.array(members)                       # (G, g)
        stack = q[:, idx].transpose(1, 0, 2)          # (G, n, g)
        q[:, idx] = _canonical_stack(stack, sm).transpose(1, 0, 2)
        if g == 2:
            pairs.append(idx)
    purities = type_purities(gear, q, m)   # the orientation below changes signs only
    if pairs:
        _orient_tt_pairs(gear, q, m, np.concatenate(pairs), purities)
    return q, mult, purities


def _one_type(sums, sizes) -> np.ndarray:
    """Per group, True when its summed type purities `sums` (G, 3) show it is of one type:
    a type's Gram trace (its summed purities for RA and TT; for P the summed purities are
    at most the trace) within `SPLIT_TOL` / 2 of the size g puts all the Gram's eigenvalues
    within `SPLIT_TOL` of 1, and then `_type_blocks` finds no split (it returns None)."""
    return np.any(sums >= np.asarray(sizes)[:, None] - 0.5 * SPLIT_TOL, axis=1)


def _canonical_stack(u, sm) -> np.ndarray:
    """`_canonical_block` on a stack u (G, n, g) of M-orthonormal group bases at once.

    The energies of what remains are recomputed exactly at every step (rest = W (I - B^T B)
    with W = sqrt(M) u and the chosen coefficient rows B), so no downdate is needed; the
    pivot of each group by `_pivot`'s rule (first DOF within `_TIE` of the largest)."""
    G, n, g = u.shape
    w = sm[None, :, None] * u
    basis = np.zeros((G, g, g))
    out = np.empty_like(u)
    rows = np.arange(G)
    for k in range(g):
        b = basis[:, :k]                                           # (G, k, g)
        bt = b.transpose(0, 2, 1)
        rest = w - (w @ bt) @ b if k else w
        energy = np.square(rest).sum(axis=2)                       # (G, n)
        top = energy.max(axis=1)
        d = np.argmax(energy >= (top * (1.0 - _TIE))[:, None], axis=1)
        r = w[rows, d][:, :, None]                                 # (G, g, 1)
        for _ in range(2):
            r = r - bt @ (b @ r)
        r = r[:, :, 0]
        norm = np.sqrt(np.square(r).sum(axis=1))
        for i in np.flatnonzero(~(norm > 0.0)):  # round-off only: any unit vector of the rest
            r[i] = np.linalg.svd(np.eye(g) - b[i].T @ b[i])[0][:, 0]
            norm[i] = 1.0
        r /= norm[:, None]
        basis[:, k] = r
        out[:, :, k] = (u @ r[:, :, None])[:, :, 0]
    return out


def _orient_tt_pairs(gear, q, m, pairs, purities) -> None:
    """In place: the second vector of every canonical pair (columns `pairs`, (P, 2)) whose
    two vectors are both translational-tilting (by `purities` (N, 3) of q's columns) turned
    to the (v, R v) form of Eq. (34): v1 . M J v0 >= 0, J = `_tt_partner`."""
    tt = np.all(np.argmax(purities[pairs], axis=2) == 1, axis=1)
    if not tt.any():
        return
    a, b = pairs[tt, 0], pairs[tt, 1]
    turn = np.einsum("nk,n,nk->k", q[:, b], m, _tt_partners(gear, q[:, a])) < 0
    q[:, b[turn]] *= -1.0


@lru_cache(maxsize=64)
def _tt_fit(alpha_bytes: bytes) -> np.ndarray:
    """(2, p) read-only: the least-squares fit of a planet column by cos, sin at the angles."""
    basis = _pattern_basis(np.frombuffer(alpha_bytes), "TT")
    out = np.linalg.pinv(basis, rcond=_LSTSQ_RCOND * max(basis.shape))
    out.setflags(write=False)
    return out


def _tt_partners(gear, q) -> np.ndarray:
    """`_tt_partner` of every column of q (n, K): (n, K)."""
    nb = gear.planets + 3
    v = q.T.reshape(-1, nb, 6)
    out = np.zeros_like(v)
    out[:, :3, 0], out[:, :3, 1] = v[:, :3, 1], -v[:, :3, 0]
    out[:, :3, 3], out[:, :3, 4] = v[:, :3, 4], -v[:, :3, 3]
    basis = _pattern_basis(gear.planet_angles_rad, "TT")
    ab = np.einsum("kp,npd->nkd", _tt_fit(np.ascontiguousarray(gear.planet_angles_rad, dtype=float).tobytes()), v[:, 3:])
    out[:, 3:] = (np.einsum("p,nd->npd", basis[:, 0], ab[:, 1])
                  - np.einsum("p,nd->npd", basis[:, 1], ab[:, 0]))
    return out.reshape(len(v), -1).T


def canonical_shapes_reference(gear, eigenvalues, shapes, rtol: float = DEFAULT_RTOL):
    """`canonical_shapes` (its documentation states the rule) as first written, one group
    and one vector at a time: the readable definition the vectorized code is tested
    against. Returns the new shapes (n, N) and the multiplicity of each mode (N,)."""
    q = np.array(shapes, dtype=float, copy=True)
    m = _free_masses(gear)  # the held DOFs, where every shape is 0, weigh nothing
    mult = np.ones(q.shape[1], dtype=int)
    sm = np.sqrt(m)
    for g in degenerate_groups(eigenvalues, rtol):
        mult[g] = len(g)
        if len(g) == 1:
            # the pivot rule on a single mode: the sign of its largest-energy entry
            q[:, g] = np.stack(_canonical_block(q[:, g], m, sm), axis=1)
            continue
        blocks = _type_blocks(gear, q[:, g], m) or [q[:, g]]
        out = []
        for u in blocks:
            vecs = _canonical_block(u, m, sm)
            if len(vecs) == 2:
                pur = type_purities(gear, np.stack(vecs, axis=1), m)
                if np.all(np.argmax(pur, axis=1) == 1) and vecs[1] @ (m * _tt_partner(gear, vecs[0])) < 0:
                    vecs[1] = -vecs[1]
            out.extend(vecs)
        q[:, g] = np.stack(out, axis=1)
    return q, mult
