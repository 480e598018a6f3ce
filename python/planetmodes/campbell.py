"""Campbell diagrams: the modes at speed over a range of input speeds, tracked.

``pm.campbell(gear, speeds_rpm, fixed="ring", input="carrier")`` solves the spinning
modes (`planetmodes.spinning`) at every speed and follows each mode from one speed to
the next by the mass-weighted **complex MAC**
``|a^H M b|^2 / ((a^H M a)(b^H M b))``, assigned optimally (the assignment maximizing
the sum of MACs over one-to-one matches; `_assign`, the core's assignment solver): column k
of every array is the same mode at every speed, numbered by its order at the first
speed. A **degenerate group** at the previous speed (equal frequencies, the `classify`
rule: a T-T pair at rest, which speed splits into a forward and a backward whirl) has no
preferred basis, so each of its members scores a mode by the MAC of that mode with the
group's whole subspace (`_subspace_mac`; 1 for any mode inside it) and ties go in
frequency order. Frequencies are in the carrier frame (`planetmodes.spinning`).

**Order lines** (only with tooth counts, the config's ``[teeth]``): the mesh frequency
(`operating.Speeds.mesh_frequency_hz`) times each harmonic 1..``harmonics``.
**Crossings**: where a tracked mode's frequency meets an order line between two speeds
(a sign change of their difference), located by linear interpolation: speed, mode,
type, whirl, harmonic, frequency. **Stability**: the speeds where a mode's growth rate
turns positive, called "divergence" when its frequency there is 0 (a real eigenvalue)
and "flutter" otherwise; the first speed of the range at which it is unstable is given
(the grid's resolution).
"""

from __future__ import annotations

import numpy as np

from . import _core
from .classify import degenerate_groups
from .export import TableExport
from .operating import OperatingPoint
from .spinning import solve_spinning, spinning_method

__all__ = ["campbell", "CampbellResult", "complex_mac", "DEFAULT_HARMONICS", "MAX_SPEEDS"]

DEFAULT_HARMONICS = 3
"""Mesh-frequency harmonics drawn and searched for crossings."""
MAX_SPEEDS = 10_000
"""Most speeds of one diagram."""


def complex_mac(a, b, mass_diag) -> np.ndarray:
    """MAC_ij = |a_i^H M b_j|^2 / ((a_i^H M a_i)(b_j^H M b_j)), shape (Na, Nb); complex
    shapes a (n, Na), b (n, Nb), diagonal masses (n,)."""
    m = np.asarray(mass_diag, dtype=float)
    cross = a.conj().T @ (m[:, None] * b)
    na = np.einsum("ij,i,ij->j", a.conj(), m, a).real
    nb = np.einsum("ij,i,ij->j", b.conj(), m, b).real
    return np.abs(cross)**2 / np.outer(np.where(na > 0, na, 1.0), np.where(nb > 0, nb, 1.0))


def match(prev, prev_omega, shapes, mass_diag) -> tuple[np.ndarray, np.ndarray]:
    """One tracking step: the tracked modes `prev` (n, N) with their angular frequencies
    `prev_omega` (N,) against today's `shapes` (n, N). Returns (order, mac): order[k] is
    today's mode matched to tracked mode k (the optimal assignment of the complex MAC, a
    degenerate group of `prev` scoring by its subspace, ties to the lower frequency) and
    mac[k] its score."""
    w = np.asarray(prev_omega, dtype=float)
    up = np.argsort(w, kind="stable")
    groups = [sorted(up[g]) for g in degenerate_groups(w[up] ** 2) if len(g) > 1]
    score = _subspace_mac(prev, groups, shapes, mass_diag, complex_mac(prev, shapes, mass_diag))
    order = _assign(score)
    return order, score[np.arange(len(order)), order]


def _subspace_mac(prev, groups, b, mass_diag, score: np.ndarray) -> np.ndarray:
    """`score` (the complex MAC of the columns of `prev` with those of `b`) with the rows
    of every group of `groups` (lists of column indices of `prev`, two or more) replaced
    by the MAC of each column of `b` with the span of the group's columns:
    ``(P^H M b)^H (P^H M P)^-1 (P^H M b) / (b^H M b)``."""
    m = np.asarray(mass_diag, dtype=float)
    nb = np.einsum("ij,i,ij->j", b.conj(), m, b).real
    out = score.copy()
    for g in groups:
        pg = prev[:, g]
        gram = pg.conj().T @ (m[:, None] * pg)
        proj = pg.conj().T @ (m[:, None] * b)
        sub = np.einsum("gj,gj->j", proj.conj(), np.linalg.pinv(gram) @ proj).real
        out[g] = np.clip(sub / np.where(nb > 0, nb, 1.0), 0.0, 1.0)
    return out


def _assign(score: np.ndarray) -> np.ndarray:
    """Column of each row maximizing the total score, one-to-one (square score; the
    assignment solver of the core, `_core.assign`, ties by index)."""
    return _core.assign(np.asarray(score, dtype=float))


class CampbellResult(TableExport):
    """A Campbell diagram (see the module docs). S speeds, N modes; column k is one
    tracked mode.

    Attributes
    ----------
    operating : OperatingPoint (its speed the first of the range)
    speeds_rpm : (S,) input speeds, rev/min
    frequencies_hz : (S, N) carrier-frame frequencies, Hz; growth_rates : (S, N), 1/s
    types : (S, N) str; whirl : (S, N) object ("forward", "backward" or None)
    mac : (S, N) complex MAC of each mode with itself at the previous speed (1 at the first)
    mesh_frequency_hz : (S,) or None (no tooth counts); harmonics : int
    crossings : list of dicts (speed_rpm, mode (1-based), type, whirl, harmonic, frequency_hz)
    instabilities : list of dicts (speed_rpm, mode, kind "divergence" | "flutter", growth_rate)

    Tables: "modes" (long form: speed_rpm, mode, frequency_hz, growth_rate, type, whirl,
    mac), "crossings", "instabilities".
    """

    TABLES = ("modes", "crossings", "instabilities")
    _INDEX = {"modes": ["speed_rpm", "mode"]}

    def __init__(self, gear, operating, speeds_rpm, freq, growth, types, whirl, mac, mesh, harmonics):
        self.gear, self.operating = gear, operating
        self.speeds_rpm, self.frequencies_hz, self.growth_rates = speeds_rpm, freq, growth
        self.types, self.whirl, self.mac = types, whirl, mac
        self.mesh_frequency_hz, self.harmonics = mesh, harmonics
        self.crossings = self._crossings()
        self.instabilities = self._instabilities()

    def __repr__(self) -> str:
        s = self.speeds_rpm
        return (f"<CampbellResult: {self.frequencies_hz.shape[1]} modes of {self.gear!r}, "
                f"{self.operating.input} {s[0]:g}..{s[-1]:g} rpm, {len(self.crossings)} crossings, "
                f"{len(self.instabilities)} instabilities>")

    def order_lines_hz(self) -> np.ndarray | None:
        """(harmonics, S): harmonic h (row h - 1) of the mesh frequency, Hz; None without teeth."""
        if self.mesh_frequency_hz is None:
            return None
        return np.arange(1, self.harmonics + 1)[:, None] * self.mesh_frequency_hz[None, :]

    def _crossings(self) -> list[dict]:
        lines = self.order_lines_hz()
        if lines is None or len(self.speeds_rpm) < 2:
            return []
        out = []
        s, f = self.speeds_rpm, self.frequencies_hz
        for h, line in enumerate(lines, start=1):
            d = f - line[:, None]
            for k in range(f.shape[1]):
                for i in np.nonzero(np.sign(d[:-1, k]) * np.sign(d[1:, k]) < 0)[0]:
                    t = d[i, k] / (d[i, k] - d[i + 1, k])
                    near = i if t < 0.5 else i + 1
                    out.append({"speed_rpm": float(s[i] + t * (s[i + 1] - s[i])), "mode": k + 1,
                                "type": self.types[near, k], "whirl": self.whirl[near, k], "harmonic": h,
                                "frequency_hz": float(f[i, k] + t * (f[i + 1, k] - f[i, k]))})
        return sorted(out, key=lambda r: (r["speed_rpm"], r["mode"]))

    def _instabilities(self) -> list[dict]:
        out = []
        g = self.growth_rates
        for k in range(g.shape[1]):
            bad = np.nonzero(g[:, k] > 0)[0]
            if bad.size:
                i = int(bad[0])
                kind = "divergence" if self.frequencies_hz[i, k] == 0.0 else "flutter"
                out.append({"speed_rpm": float(self.speeds_rpm[i]), "mode": k + 1, "kind": kind,
                            "growth_rate": float(g[i, k])})
        return sorted(out, key=lambda r: (r["speed_rpm"], r["mode"]))

    def _records(self, table: str) -> list[dict]:
        if table == "crossings":
            return list(self.crossings)
        if table == "instabilities":
            return list(self.instabilities)
        out = []
        for i, s in enumerate(self.speeds_rpm):
            for k in range(self.frequencies_hz.shape[1]):
                out.append({"speed_rpm": float(s), "mode": k + 1, "frequency_hz": float(self.frequencies_hz[i, k]),
                            "growth_rate": float(self.growth_rates[i, k]), "type": self.types[i, k],
                            "whirl": self.whirl[i, k], "mac": float(self.mac[i, k])})
        return out

    def save(self, path):
        """Write the diagram to a zarr store (`path` ends with ".zarr"; `studies.campbell_store`);
        returns the path. `CampbellResult.load(path)` reads it back."""
        from .studies.campbell_store import save

        return save(self, path)

    @classmethod
    def load(cls, path) -> "CampbellResult":
        """A diagram written by `save`, its content checked (ConfigError naming the entry)."""
        from .studies.campbell_store import load

        return load(path)

    open = load

    def plot(self, **kwargs):
        """Figure: frequencies against speed (`plotting.campbell.plot_campbell`)."""
        from .plotting.campbell import plot_campbell

        return plot_campbell(self, **kwargs)


def campbell(gear, speeds_rpm, fixed: str | None = None, input: str | None = None, *,
             harmonics: int = DEFAULT_HARMONICS, method: str = "auto", store=None) -> CampbellResult:
    """The Campbell diagram of `gear` over the input speeds `speeds_rpm` (rev/min, a
    sequence of finite numbers, ascending or not, at most `MAX_SPEEDS`). fixed / input:
    the held and driven members (default: the config's ``[operating]`` table, else ring
    held and carrier driven). harmonics: the mesh-frequency harmonics (>= 1). method: the
    spinning solver (`spinning.METHODS`; "auto": the structured solve for a tuned gear).
    store: a path ending with ".zarr": the diagram is also written there
    (`CampbellResult.save`)."""
    from .config import ConfigError, integer, number

    s = np.atleast_1d(np.asarray(speeds_rpm, dtype=object))
    if s.ndim != 1 or not 1 <= s.size <= MAX_SPEEDS:
        raise ConfigError("speeds_rpm", f"must be a sequence of 1 to {MAX_SPEEDS} speeds", s.shape)
    s = np.array([number(v, f"speeds_rpm[{i}]") for i, v in enumerate(s)])
    harmonics = integer(harmonics, "harmonics", 1, 100)
    base = gear.operating_point()
    fixed = fixed or (base.fixed if base else "ring")
    input = input or (base.input if base else ("carrier" if fixed != "carrier" else "sun"))
    op = OperatingPoint(fixed, input, float(s[0]))
    m = np.diag(gear.mass_matrix())
    method = spinning_method(gear, op, method)   # the same solver at every speed
    first = solve_spinning(gear, op, method=method)
    S, N = s.size, len(first)
    freq, growth = np.empty((S, N)), np.empty((S, N))
    types, whirl = np.empty((S, N), dtype=object), np.empty((S, N), dtype=object)
    mac = np.ones((S, N))
    mesh = [] if gear._config.get("teeth") else None
    prev = prev_w = None
    for i, rpm in enumerate(s):
        modes = first if i == 0 else solve_spinning(gear, op.at(float(rpm)), method=method)
        if mesh is not None:
            mesh.append(modes.speeds.mesh_frequency_hz)
        if prev is None:
            order = np.arange(N)
        else:
            order, mac[i] = match(prev, prev_w, modes.shapes, m)
        prev, prev_w = modes.shapes[:, order], modes.angular_frequencies[order]
        freq[i], growth[i] = modes.frequencies_hz[order], modes.growth_rates[order]
        types[i] = np.array(modes.types, dtype=object)[order]
        whirl[i] = np.array(modes.whirl, dtype=object)[order]
    out = CampbellResult(gear, op, s, freq, growth, types, whirl, mac,
                         None if mesh is None else np.array(mesh), harmonics)
    if store is not None:
        out.save(store)
    return out
