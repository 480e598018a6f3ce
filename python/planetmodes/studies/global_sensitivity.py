"""Global sensitivity from a Monte Carlo result: which sampled parameters explain the
variance of each tracked frequency.

First-order (main-effect) indices by binning, a given-data method (the study's samples,
no new solves, numpy only): for parameter X and tracked frequency Y over N samples, the
samples are put into B equal-count bins by the rank of X, and

    S = [ sum_b n_b (mean_b Y - mean Y)^2 / N  -  (B - 1) / N * W ] / Var Y,

with W = sum_b sum_{s in b} (Y_s - mean_b Y)^2 / (N - B) the within-bin variance: the
second term removes the bias of the between-bin variance, so an irrelevant parameter
gets about 0 (it may come out slightly negative: estimator noise, of order sqrt(B) / N,
left as it is) and a parameter that alone drives Y gets about 1. B defaults to
round(sqrt(N)) clamped to 2..50. A frequency with no spread (Var Y = 0) has nothing to
explain: all its indices are 0. Perturbations drawn once for all planets are one
parameter; ``per_planet`` ones one per planet (the result's `parameter_names`).
"""

from __future__ import annotations

import numpy as np

from ..export import TableExport

__all__ = ["first_order_indices", "SensitivityIndices", "sensitivity_indices", "default_bins"]


def default_bins(n: int) -> int:
    """Bins for N samples: round(sqrt(N)), at least 2 and at most 50."""
    return int(min(50, max(2, round(np.sqrt(n)))))


def first_order_indices(x, y, bins: int | None = None) -> np.ndarray:
    """First-order indices of every column of `x` (N, k) for every column of `y` (N, m):
    shape (k, m). See the module docs."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 2 or y.ndim != 2 or x.shape[0] != y.shape[0]:
        raise ValueError(f"x, y: expected (N, k) and (N, m) arrays, got shapes {x.shape} and {y.shape}")
    n = x.shape[0]
    b = default_bins(n) if bins is None else int(bins)
    if not 2 <= b <= n // 2:
        raise ValueError(f"bins: must be in 2..{n // 2} (at least two samples per bin), got {bins}")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("x, y: must be finite")
    var = y.var(axis=0)
    out = np.zeros((x.shape[1], y.shape[1]))
    mean = y.mean(axis=0)
    for r in range(x.shape[1]):
        if np.ptp(x[:, r]) == 0:
            continue   # a constant parameter explains nothing
        rank = np.empty(n, dtype=np.intp)
        rank[np.argsort(x[:, r], kind="stable")] = np.arange(n)
        label = rank * b // n
        counts = np.bincount(label, minlength=b).astype(float)
        sums = np.stack([np.bincount(label, weights=y[:, c], minlength=b) for c in range(y.shape[1])], axis=1)
        means = sums / counts[:, None]
        between = (counts[:, None] * (means - mean) ** 2).sum(axis=0) / n
        within = ((y - means[label]) ** 2).sum(axis=0) / (n - b)
        out[r] = np.divide(between - (b - 1) / n * within, var, out=np.zeros_like(var), where=var > 0)
    return out


class SensitivityIndices(TableExport):
    """First-order indices of a Monte Carlo result.

    parameters: the k sampled parameter names; modes: the m nominal mode numbers (1-based);
    first_order: (m, k) float64, the index of parameter j for tracked mode i; bins, samples.
    Table "indices": one row per mode and parameter.
    """

    TABLES = ("indices",)

    def __init__(self, parameters, modes, first_order, bins: int, samples: int, frequencies_hz):
        self.parameters, self.modes = list(parameters), list(modes)
        self.first_order, self.bins, self.samples = first_order, bins, samples
        self.frequencies_hz = frequencies_hz

    def _records(self, table: str) -> list[dict]:
        return [{"mode": m, "nominal_frequency_hz": float(f), "parameter": p, "first_order": float(v)}
                for m, f, row in zip(self.modes, self.frequencies_hz, self.first_order)
                for p, v in zip(self.parameters, row)]

    def plot(self, **kwargs):
        """Heat map of the indices; `plotting.sensitivity.plot_sensitivity_indices`."""
        from ..plotting.sensitivity import plot_sensitivity_indices

        return plot_sensitivity_indices(self, **kwargs)

    def __repr__(self) -> str:
        return (f"<SensitivityIndices: {len(self.modes)} modes x {len(self.parameters)} parameters, "
                f"{self.samples} samples, {self.bins} bins>")


def sensitivity_indices(result, modes=None, bins: int | None = None) -> SensitivityIndices:
    """First-order indices of every sampled parameter for the tracked frequencies of
    `result` (a `MonteCarloResult`); `modes`: nominal mode numbers (1-based, default all)."""
    freq = result.tracked_frequencies_hz
    n_modes = freq.shape[1]
    idx = np.arange(n_modes) if modes is None else np.asarray(modes, dtype=int) - 1
    if idx.size and (idx.min() < 0 or idx.max() >= n_modes):
        raise ValueError(f"modes: must be in 1..{n_modes} (nominal mode numbers), got {modes!r}")
    if result.accepted < 4:
        raise ValueError(f"result: needs at least 4 accepted samples, got {result.accepted}")
    b = default_bins(result.accepted) if bins is None else bins
    s = first_order_indices(result.parameters, freq[:, idx], b).T
    return SensitivityIndices(result.parameter_names, idx + 1, s, b, result.accepted,
                              np.asarray(result.nominal_frequencies_hz)[idx])
