"""Statistics of columns too long for memory, read in batches: moments, extrema and exact
quantiles, equal to numpy's on the whole column.

Moments: per batch the count, mean and sum of squared deviations, merged by Chan,
Golub and LeVeque's pairwise update (the mean and std agree with numpy's to round-off).

Quantiles: exact, numpy's default ("linear") definition: the virtual index
h = (N - 1) q, the order statistics x_(floor h) and x_(floor h + 1), and numpy's own
interpolation between them. The order statistics are found by a radix selection on
the float64 bit patterns mapped to order-preserving unsigned integers (no float bin
edges, so membership of a bucket is exact and duplicates are harmless): a pass over
the data histograms each wanted rank's current key interval into 2^`RADIX_BITS`
buckets; the bucket holding the rank becomes the next interval, until it holds at most
`COLLECT` values (the next pass gathers and sorts them) or a single key. Typical data
needs three passes (extrema, one histogram, one gather); memory is the histograms
(targets x 2^RADIX_BITS counts) and the gathered values, independent of N.

`batches` is a callable returning a fresh iterator of 2-D float arrays (rows, columns):
each pass calls it once.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Moments", "keys_of", "exact_quantiles", "RADIX_BITS", "COLLECT"]

RADIX_BITS = 12
"""Buckets per radix pass: 2^12."""
COLLECT = 1 << 16
"""A bucket of at most this many values is gathered and sorted instead of refined."""

_SIGN = np.uint64(1 << 63)


def keys_of(x: np.ndarray) -> np.ndarray:
    """Unsigned integers ordered as the float64 values `x` (NaN excluded by the caller)."""
    b = np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)
    return np.where(b & _SIGN, ~b, b | _SIGN)


def _value_of(key: int) -> float:
    k = np.uint64(key)
    b = (k ^ _SIGN) if k & _SIGN else ~k
    return float(np.array([b], dtype=np.uint64).view(np.float64)[0])


class Moments:
    """Running count, mean, M2 (sum of squared deviations), min and max per column."""

    def __init__(self, columns: int):
        self.n = 0
        self.mean = np.zeros(columns)
        self.m2 = np.zeros(columns)
        self.min = np.full(columns, np.inf)
        self.max = np.full(columns, -np.inf)

    def add(self, x: np.ndarray) -> None:
        m = x.shape[0]
        if m == 0:
            return
        mean = x.mean(axis=0)
        m2 = ((x - mean) ** 2).sum(axis=0)
        n = self.n + m
        delta = mean - self.mean
        self.mean = self.mean + delta * (m / n)
        self.m2 = self.m2 + m2 + delta ** 2 * (self.n * m / n)
        self.n = n
        self.min = np.minimum(self.min, x.min(axis=0))
        self.max = np.maximum(self.max, x.max(axis=0))

    @property
    def std(self) -> np.ndarray:
        """Population standard deviation (numpy's default ddof = 0)."""
        return np.sqrt(self.m2 / self.n) if self.n else np.full_like(self.mean, np.nan)


def _lerp(a: float, b: float, t: float) -> float:
    """numpy's quantile interpolation (`numpy.lib._function_base_impl._lerp`), scalar."""
    a, b, t = np.float64(a), np.float64(b), np.float64(t)
    d = b - a
    return float(b - d * (1 - t)) if t >= 0.5 else float(a + d * t)


def exact_quantiles(batches, count: int, kmin: np.ndarray, kmax: np.ndarray,
                    wanted: list[tuple[int, float]]) -> list[float]:
    """Exact quantiles (numpy "linear") of the columns of the data `batches` yields.

    count: rows of the whole data (N >= 1); kmin, kmax: per column the smallest and
    largest `keys_of` value (from a first pass); wanted: (column, q) pairs, q in [0, 1].
    Returns one value per pair, in order."""
    ranks: dict = {}
    plan = []
    for c, q in wanted:
        h = np.float64(count - 1) * np.float64(q)
        lo = int(np.floor(h))
        if h >= count - 1:
            lo = hi = count - 1
        else:
            hi = lo + 1
        plan.append((c, lo, hi, float(h - lo)))
        ranks.setdefault((c, lo), None)
        ranks.setdefault((c, hi), None)
    found = _select(batches, kmin, kmax, list(ranks))
    return [_lerp(found[(c, lo)], found[(c, hi)], g) if lo != hi else found[(c, lo)]
            for c, lo, hi, g in plan]


def _shift(last: int) -> int:
    """Bucket shift of an interval [base, base + last]: (last >> shift) < 2^RADIX_BITS."""
    return max(0, last.bit_length() - RADIX_BITS)


def _select(batches, kmin, kmax, targets: list[tuple[int, int]]) -> dict:
    """{(column, rank): the rank-th smallest value of the column} by radix selection."""
    # per target: the key interval [base, base + last], the values below base, the state
    # ("hist": histogram it, "gather": collect and sort it, "done") and the value found
    state = {}
    for c, r in targets:
        lo, hi = int(kmin[c]), int(kmax[c])
        state[(c, r)] = {"base": lo, "last": hi - lo, "below": 0,
                         "kind": "done" if lo == hi else "hist", "value": _value_of(lo)}
    while any(s["kind"] != "done" for s in state.values()):
        # targets sharing (column, interval, state) share one histogram or gathering
        jobs: dict = {}
        for t, s in state.items():
            if s["kind"] != "done":
                jobs.setdefault((t[0], s["base"], s["last"], s["kind"]), []).append(t)
        hist = {j: np.zeros(1 << RADIX_BITS, dtype=np.int64) for j in jobs if j[3] == "hist"}
        gathered: dict = {j: [] for j in jobs if j[3] == "gather"}
        for x in batches():
            keys = {c: keys_of(x[:, c]) for c in {j[0] for j in jobs}}
            for j in jobs:
                c, base, last, kind = j
                k, b64 = keys[c], np.uint64(base)
                sel = k[(k >= b64) & ((k - b64) <= np.uint64(last))]
                if kind == "hist":
                    hist[j] += np.bincount(((sel - b64) >> np.uint64(_shift(last))).astype(np.int64),
                                           minlength=1 << RADIX_BITS)
                else:
                    gathered[j].append(sel)
        for j, members in jobs.items():
            c, base, last, kind = j
            if kind == "gather":
                keys = np.sort(np.concatenate(gathered[j]))
                for t in members:
                    s = state[t]
                    s["kind"], s["value"] = "done", _value_of(int(keys[t[1] - s["below"]]))
                continue
            shift = _shift(last)
            cum = np.cumsum(hist[j])
            for t in members:
                s = state[t]
                b = int(np.searchsorted(cum, t[1] - s["below"], side="right"))
                s["below"] += int(cum[b - 1]) if b else 0
                s["base"] = base + (b << shift)
                s["last"] = min((1 << shift) - 1, base + last - s["base"])
                if s["last"] == 0:
                    s["kind"], s["value"] = "done", _value_of(s["base"])
                elif hist[j][b] <= COLLECT:
                    s["kind"] = "gather"
    return {t: s["value"] for t, s in state.items()}
