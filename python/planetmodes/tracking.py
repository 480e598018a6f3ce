"""Mode tracking between two nearby gears by the mass-weighted MAC.

The assignment runs in the Rust core (`_core.track`), the one tracking algorithm of the
package: `track_modes`, the sweeps (point to point, through `track_modes`) and the Monte
Carlo batch engine (against the nominal modes) all use it. It is optimal in two stages,
subspace scores of the degenerate groups first, then individual MACs inside each group,
with ties broken by index; the rule is stated once, in the module documentation of
``rust/modal/tracking.rs``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from .classify import DEFAULT_RTOL, group_ids
from .export import TableExport

__all__ = ["TrackResult", "track_modes", "track_shapes", "mac_matrix", "group_labels"]

AMBIGUOUS_MAC = 0.8
"""A match whose (subspace) MAC is below this is flagged ambiguous."""


@dataclass(frozen=True)
class TrackResult(TableExport):
    """permutation[i]: index in modes_b of mode i of modes_a; mac[i]: its (subspace) MAC in [0, 1];
    ambiguous[i]: True where mac[i] < AMBIGUOUS_MAC (all arrays 0-based).

    Table "matches" (`records`, `to_csv`, `to_json`, `to_pandas`): mode (of modes_a) and
    matched_mode (of modes_b), both 1-based, mac, ambiguous."""

    permutation: np.ndarray
    mac: np.ndarray
    ambiguous: np.ndarray

    TABLES = ("matches",)

    def _records(self, table: str) -> list[dict]:
        return [{"mode": i + 1, "matched_mode": int(j) + 1, "mac": float(m), "ambiguous": bool(a)}
                for i, (j, m, a) in enumerate(zip(self.permutation, self.mac, self.ambiguous))]


def mac_matrix(shapes_a, shapes_b, mass_diag) -> np.ndarray:
    """MAC_ij = (a_i^T M b_j)^2 / ((a_i^T M a_i)(b_j^T M b_j)), shape (Na, Nb).

    shapes_a (n, Na), shapes_b (n, Nb): columns are modes; mass_diag (n,).
    """
    a, b, m = np.asarray(shapes_a), np.asarray(shapes_b), np.asarray(mass_diag)
    cross = a.T @ (m[:, None] * b)
    na = np.einsum("ij,i,ij->j", a, m, a)
    nb = np.einsum("ij,i,ij->j", b, m, b)
    return cross**2 / np.outer(np.where(na > 0, na, 1.0), np.where(nb > 0, nb, 1.0))


def group_labels(eigenvalues, rtol: float = DEFAULT_RTOL) -> list[int]:
    """Degenerate-group label of every mode: `classify.degenerate_groups` on the sorted
    eigenvalues (the input need not be sorted), labels 0, 1, ... in ascending eigenvalue."""
    lam = np.asarray(eigenvalues, dtype=float)
    order = np.argsort(lam, kind="stable")
    labels = np.empty(lam.size, dtype=np.int64)
    labels[order] = group_ids(lam[order], rtol)
    return labels.tolist()


def track_modes(modes_a, modes_b, rtol: float = DEFAULT_RTOL) -> TrackResult:
    """Match every mode of `modes_a` to a distinct one of `modes_b` (same DOF count).

    Degenerate groups of `modes_b` (`group_labels`, found on its sorted eigenvalues, so
    `modes_b` need not be sorted) are matched as subspaces: the score of mode i against a
    group is the sum of its MACs with the group's members (basis independent). Stage 1
    maximizes the total score (optimal assignment); stage 2 assigns the modes matched to
    each group to its members by their individual MACs, again optimally, so an exact
    relabelling of `modes_a` maps every mode to itself. Ties go to the lowest index. The
    rule in full: the module documentation of ``rust/modal/tracking.rs`` (`_core.track`,
    the code of the Monte Carlo tracking too). The MAC's mass matrix is the mean of the two
    gears' diagonal mass matrices.
    """
    _check_modes(modes_a, "modes_a")
    _check_modes(modes_b, "modes_b")
    na, nb = np.shape(modes_a.shapes)[0], np.shape(modes_b.shapes)[0]
    if na != nb:
        raise ValueError(f"modes_b: expected {na} DOFs like modes_a, got {nb}")
    m = 0.5 * (np.diag(modes_a.gear.mass_matrix()) + np.diag(modes_b.gear.mass_matrix()))
    return track_shapes(modes_a.shapes, modes_b.shapes, m, modes_b.eigenvalues, rtol)


def track_shapes(shapes_a, shapes_b, mass_diag, eigenvalues_b, rtol: float = DEFAULT_RTOL) -> TrackResult:
    """`track_modes` on arrays: match every column of `shapes_a` (n, Na) to a distinct column
    of `shapes_b` (n, Nb), Na <= Nb, by the MAC under the diagonal masses `mass_diag` (n,),
    the degenerate groups of `shapes_b` found on `eigenvalues_b` (Nb,) with `rtol`."""
    qa, qb = np.asarray(shapes_a, dtype=float), np.asarray(shapes_b, dtype=float)
    if qa.ndim != 2 or qb.ndim != 2:
        raise ValueError(f"shapes_a, shapes_b: expected 2-D arrays (n, modes), got {qa.shape} and {qb.shape}")
    if qa.shape[0] != qb.shape[0]:
        raise ValueError(f"modes_b: expected {qa.shape[0]} DOFs like modes_a, got {qb.shape[0]}")
    if qb.shape[1] < qa.shape[1]:
        raise ValueError(f"modes_b: expected at least the {qa.shape[1]} modes of modes_a, got {qb.shape[1]}")
    perm, mac = _core.track(qa, qb, np.asarray(mass_diag, dtype=float), group_labels(eigenvalues_b, rtol))
    return TrackResult(perm, mac, mac < AMBIGUOUS_MAC)


def _check_modes(modes, name: str) -> None:
    """ConfigError naming `name` unless `modes` is a `Modes` (shapes (n, N) of its gear's n
    DOFs, N eigenvalues, no NaN)."""
    from .config import ConfigError

    shapes, lam, gear = (getattr(modes, k, None) for k in ("shapes", "eigenvalues", "gear"))
    if shapes is None or lam is None or not callable(getattr(gear, "mass_matrix", None)):
        raise ConfigError(name, "must be a Modes (from gear.modes())", type(modes).__name__)
    q, lam = np.asarray(shapes), np.asarray(lam)
    if q.ndim != 2 or lam.shape != (q.shape[1],) or q.shape[1] > q.shape[0]:
        raise ConfigError(name, "shapes (n, N) and N eigenvalues expected", (q.shape, lam.shape))
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(lam))):
        raise ConfigError(name, "shapes and eigenvalues must be finite")
