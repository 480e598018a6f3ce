"""Fast Monte Carlo for small mistuning: every sample's frequencies predicted from the
nominal modes and the exact sensitivities, with a per-sample error estimate. An explicit
option (`MonteCarlo.run_first_order`); the exact batch (`MonteCarlo.run`) stays the default.

Algorithm. With the nominal M-normalized modes Q (n x N), eigenvalues lambda and, per
perturbed slot t, the projected derivatives A_t = Q^T dK_t Q and B_t = Q^T dM_t Q (exact,
`_core.eigenvalue_derivatives` and `_core.mass_derivative`), a sample's deviations dx_t
(SI, rad) give P = sum_t dx_t A_t and R = sum_t dx_t B_t. For each nominal group g (the
multiplicity groups of `Modes`, widened to clusters of modes closer than `CLUSTER_RTOL`,
whose coupling the perturbation would otherwise divide by a small gap; mean eigenvalue
lambda_g):

* first order: the eigenvalues mu (ascending) and eigenvectors U of the g x g block
  diag(lambda - lambda_g) + P_gg - lambda_g R_gg (one number for a simple mode);
* second order (the modal coupling, Rayleigh-Schroedinger): for member j of the rotated
  group, ``sum over modes k outside g of C_kj^2 / (lambda_g - lambda_k) - (U^T R_gg U)_jj mu_j``
  with C = (P - lambda_g R)[others, g] U. The curvature of K in the geometric parameters
  (d^2 K) is not included: exact to second order for stiffness and mass perturbations.

Predicted lambda = lambda_g + mu (+ the second-order term with ``second_order=True``); the
per-sample error estimate is the size of the second-order term (of the first one neglected
with ``second_order=True``, for which it is conservative). Frequencies are ordered as the
nominal modes (column j follows nominal mode j; inside a cluster ascending, `groups`), so they compare
with `MonteCarloResult.tracked_frequencies_hz` up to the order inside degenerate groups.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _core
from .paths import slot_name, to_internal

__all__ = ["FirstOrderResult", "run_first_order"]


@dataclass
class FirstOrderResult:
    """Predicted frequencies of a study's samples.

    frequencies_hz (S, N): column j follows nominal mode j (inside a degenerate group
    ascending); error_hz (S, N): the per-sample error estimate (Hz, >= 0); parameters
    (S, k): the sampled values (config units, columns `parameter_names`); sample_index (S,);
    second_order: whether the second-order term is included; nominal_frequencies_hz (N,).
    """

    frequencies_hz: np.ndarray
    error_hz: np.ndarray
    parameters: np.ndarray
    parameter_names: list
    sample_index: np.ndarray
    second_order: bool
    nominal_frequencies_hz: np.ndarray
    groups: list


def _projections(gear, modes, slots):
    """(A (T, N, N) = Q^T dK_t Q, B (T, N, N) = Q^T dM_t Q) for the slots."""
    q, n_modes = modes.shapes, len(modes)
    raw = _core.eigenvalue_derivatives(gear.planets, gear._counts, gear._params, np.asfortranarray(q),
                                       np.zeros(n_modes), [n_modes], slots)
    a = raw.reshape(len(slots), n_modes, n_modes, order="F")
    b = np.stack([(q * _core.mass_derivative(gear.planets, gear._counts, gear._params, s)[:, None]).T @ q
                  for s in slots])
    return a, b


CLUSTER_RTOL = 1e-2
"""Nominal modes closer than this (relative) are solved together (quasi-degenerate)."""


def run_first_order(study, second_order: bool = True, chunk: int = 2048,
                    cluster_rtol: float = CLUSTER_RTOL) -> FirstOrderResult:
    """Predict every sample of `study` (a `MonteCarlo`); see the module docs."""
    from ..classify import degenerate_groups

    gear = study.gear
    modes = gear.modes()
    lam = modes.eigenvalues
    groups = degenerate_groups(lam, max(modes.rtol, cluster_rtol))
    index = gear._slot_index()
    slots = [index[slot_name(t)] for t in study.targets]
    a, b = _projections(gear, modes, slots)
    nominal_si = np.array([to_internal(t, np.float64(v)) for t, v in zip(study.targets, study.nominal_values)])
    n_modes = len(modes)
    # W_kj = 1 / (lambda_j - lambda_k) for k outside j's group, else 0
    member = np.empty(n_modes, dtype=int)
    for gi, g in enumerate(groups):
        member[g] = gi
    same = member[:, None] == member[None, :]
    w = np.divide(1.0, lam[None, :] - lam[:, None], out=np.zeros((n_modes, n_modes)),
                  where=~same)
    pred = np.empty((study.samples, n_modes))
    err = np.empty_like(pred)
    values_all = np.empty((study.samples, len(study.targets)))
    for start in range(0, study.samples, chunk):
        stop = min(study.samples, start + chunk)
        values = study.draw(start, stop)
        values_all[start:stop] = values
        si = np.column_stack([to_internal(t, values[:, c]) for c, t in enumerate(study.targets)])
        dx = si - nominal_si
        p = (dx @ a.reshape(len(slots), -1)).reshape(-1, n_modes, n_modes)
        r = (dx @ b.reshape(len(slots), -1)).reshape(-1, n_modes, n_modes)
        d = p - r * lam[None, None, :]          # column j: P - lambda_j R
        simple = [int(g[0]) for g in groups if len(g) == 1]
        mu = np.einsum("sjj->sj", d)[:, simple]
        second = np.einsum("skj,kj->sj", d[:, :, simple] ** 2, w[:, simple]) \
            - np.einsum("sjj->sj", r)[:, simple] * mu
        pred[start:stop, simple] = lam[simple] + mu + (second if second_order else 0.0)
        err[start:stop, simple] = np.abs(second)
        for g in (g for g in groups if len(g) > 1):
            lg = lam[g].mean()
            block = p[:, g][:, :, g] - lg * r[:, g][:, :, g] + np.diag(lam[g] - lg)[None]
            mu, u = np.linalg.eigh(block)
            c = d[:, :, g] @ u
            rg = np.einsum("ski,skl,sli->si", u, r[:, g][:, :, g], u)
            second = np.einsum("skj,k->sj", c**2, w[:, g[0]]) - rg * mu
            pred[start:stop, g] = lg + mu + (second if second_order else 0.0)
            err[start:stop, g] = np.abs(second)
    moving = lam > 0
    if np.any(pred[:, moving] <= 0):
        raise ValueError("the first-order prediction gives a non-positive eigenvalue: the "
                         "perturbations are too large for it; use MonteCarlo.run (exact)")
    pred[:, ~moving] = 0.0
    err[:, ~moving] = 0.0
    f = np.sqrt(pred) / (2.0 * math.pi)
    err_hz = np.divide(err, 8.0 * math.pi**2 * f, out=np.zeros_like(err), where=f > 0)
    return FirstOrderResult(f, err_hz, study.parameters_of(values_all), list(study.parameter_names),
                            np.arange(study.samples), second_order, modes.frequencies_hz, groups)
