"""Reference mode tracking for the cross-check in test_tracking_reference.py: the
algorithm `planetmodes.tracking.track_modes` used before the assignment moved to the
Rust core, kept as it was (scipy's Hungarian method, `linear_sum_assignment`)."""

import numpy as np
from scipy.optimize import linear_sum_assignment

from planetmodes.classify import DEFAULT_RTOL, degenerate_groups
from planetmodes.tracking import mac_matrix


def reference_track(shapes_a, shapes_b, mass, eigenvalues_b, rtol=DEFAULT_RTOL):
    """(permutation, mac, score): permutation[i] = column of shapes_b matched to column i
    of shapes_a, mac[i] its subspace score clipped to [0, 1], score the (na, nb) matrix of
    subspace scores (score[i, j] = sum of i's MACs with the members of j's group)."""
    mac = mac_matrix(shapes_a, shapes_b, mass)
    lam_b = np.asarray(eigenvalues_b, dtype=float)
    order = np.argsort(lam_b, kind="stable")
    groups = [order[g] for g in degenerate_groups(lam_b[order], rtol)]
    score = np.empty_like(mac)
    for g in groups:
        score[:, g] = mac[:, g].sum(axis=1, keepdims=True)
    rows, cols = linear_sum_assignment(-score)
    perm = np.empty(mac.shape[0], dtype=int)
    perm[rows] = cols
    for g in groups:
        members = np.flatnonzero(np.isin(perm, g))
        if len(members) > 1:
            targets = np.sort(perm[members])
            r, c = linear_sum_assignment(-mac[np.ix_(members, targets)])
            perm[members[r]] = targets[c]
    value = np.clip(score[np.arange(len(perm)), perm], 0.0, 1.0)
    return perm, value, score
