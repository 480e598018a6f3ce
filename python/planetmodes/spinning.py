"""`SpinningModes`: the modes of a gear at an operating point (`gear.modes(operating=op)`).

The equation of motion at speed, with every coordinate in the frame turning with the
carrier (docs/model.md "At speed"), is ``M q'' + G q' + (K - C) q = c + f``; its modes
``q e^{lambda t}`` solve ``(lambda^2 M + lambda G + K - C) q = 0`` on the free DOFs (the
gear's held DOFs and the held member's rotation, `operating.held_mask`). The solve is
the Rust core's (`rust/modal/spinning.rs`): a Hermitian 2n problem while K - C is
positive semi-definite (frequencies with the accuracy of a symmetric solve, growth rates
exactly 0), the general eigenproblem of the state matrix past divergence.

**Solvers** (``method``): "full" solves the whole gear; "structured" (tuned, equally
spaced gears: `STRUCTURED`) solves its rotational-axial, translational-tilting and planet
problems, each with its own gyroscopic and centripetal blocks
(`rust/modal/structured_speed.rs`): the same modes at a cost flat in the number of
planets, each mode's type that of its problem; "auto" takes it when `gear.is_tuned()`
and the held DOFs of the operating point let it.

**Frequencies** are seen from the carrier frame (the frame of the coordinates): a whirl
at omega in that frame is at omega + Omega_c seen from the ground. With the carrier held
the two agree.

**Whirl.** A mode moves each central member's centre and axis on ellipses in the plane
(x, y and phi, theta). ``whirl`` is "forward" when the mass-weighted orbit of the
central members turns (in the carrier frame) in the sense of the input member's rotation,
"backward" when against it, and None when the central members hardly move in the plane
(in-plane kinetic energy below `WHIRL_TOL` of the mode's: the rotational-axial and planet
modes of a tuned gear), when the orbits are straight lines (|mean angular momentum| below
`WHIRL_TOL` of the circular orbit's) or at zero speed (no sense of rotation).

**Types** are the static classification's subspaces (`classify`) measured on complex
shapes (`complex_type_purities`): the R-A and T-T energies of the real and imaginary
parts add up; the P energy is that of the best complex rank-one planet motion.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from . import _core
from .classify import DEFAULT_MIN_PURITY, DEFAULT_RTOL, degenerate_groups
from .export import DIGITS, TableExport, format_hz
from .modes import TypedModes
from .operating import OperatingPoint, Speeds, held_mask, speeds
from .schema import MIXED, TYPES, short_label

__all__ = ["SpinningModes", "solve_spinning", "METHODS", "WHIRL_TOL", "WHIRLS"]

METHODS = ("auto", "full", "structured")
"""The solvers of the modes at speed (module docs)."""

WHIRL_TOL = 1e-6
"""Relative size below which a mode has no in-plane whirl (see the module docs)."""
WHIRLS = ("forward", "backward")

_CENTRAL_PLANE = (0, 1, 3, 4)   # phi, theta, x, y of a body


class SpinningModes(TypedModes, TableExport):
    """Modes of a gear at an operating point, ascending in frequency (carrier frame).

    Attributes
    ----------
    operating : OperatingPoint; speeds : `operating.Speeds` of the bodies
    angular_frequencies : (N,) rad/s, >= 0; frequencies_hz : (N,) Hz
    growth_rates : (N,) 1/s, the real parts of the eigenvalues (0 when stable)
    stable : bool, no growth rate above 0
    shapes : (n, N) complex, columns mass-normalized ``q^H M q = 1``, the entry of most
        kinetic energy real and positive; zeros at held DOFs
    whirl : list of N, "forward", "backward" or None
    types, purity, best_types, multiplicity : as `planetmodes.Modes`
    path : "hermitian" or "general", the formulation that solved it
    method : "full" or "structured", the solver (module docs); a structured solve's
        types are those of its reduced problems, its purity measured for them
    """

    TABLES = ("modes",)
    _INDEX = {"modes": "mode"}

    def __init__(self, gear, operating: OperatingPoint, speeds_: Speeds, omega, growth, shapes,
                 path: str, rtol: float = DEFAULT_RTOL, min_purity: float = DEFAULT_MIN_PURITY,
                 method: str = "full", type_codes=None):
        self.gear, self.operating, self.speeds, self.path = gear, operating, speeds_, path
        self.method = method
        self._type_codes = None if type_codes is None else np.asarray(type_codes, dtype=int)
        self.rtol, self.min_purity = rtol, min_purity
        self.angular_frequencies = np.asarray(omega, dtype=float)
        self.growth_rates = np.asarray(growth, dtype=float)
        self.shapes = shapes

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.angular_frequencies / (2.0 * math.pi)

    @property
    def stable(self) -> bool:
        return bool(np.all(self.growth_rates <= 0.0))

    def __len__(self) -> int:
        return self.angular_frequencies.size

    def __repr__(self) -> str:
        op = self.operating
        return (f"<SpinningModes: {len(self)} modes of {self.gear!r} at {op.input} "
                f"{op.speed_rpm:g} rpm ({op.fixed} held), {'stable' if self.stable else 'UNSTABLE'}>")

    @cached_property
    def multiplicity(self) -> np.ndarray:
        """(N,) int: size of each mode's group of equal frequencies (`classify` rule on
        omega^2; only among modes of equal growth rate)."""
        out = np.ones(len(self), dtype=int)
        for g in degenerate_groups(self.angular_frequencies**2, self.rtol):
            out[g] = g.size
        return out

    def type_purities(self) -> np.ndarray:
        """Purity of every mode for each of RA, TT, P: shape (N, 3) (module docs)."""
        return complex_type_purities(self.gear, self.shapes)

    @cached_property
    def _classes(self):
        pur = self.type_purities()
        if self._type_codes is not None:
            # the structured solve: every mode of its reduced problem's type
            idx = self._type_codes
            best = [TYPES[i] for i in idx]
            return best, pur[np.arange(len(idx)), idx], best
        idx = np.argmax(pur, axis=1)
        best = [TYPES[i] for i in idx]
        purity = pur[np.arange(len(idx)), idx]
        return [t if p >= self.min_purity else MIXED for t, p in zip(best, purity)], purity, best


    def whirl_ratio(self) -> np.ndarray:
        """(N,): mean angular momentum of the central members' in-plane orbits about +E3
        over that of circular orbits of the same size, in [-1, 1] (carrier frame)."""
        m = np.diag(self.gear.mass_matrix())
        q = self.shapes[:18]   # central members: 3 bodies x 6 DOFs
        mc = m[:18]
        num = np.zeros(len(self))
        den = np.zeros(len(self))
        for b in range(3):
            for a, c in ((0, 1), (3, 4)):   # (phi, theta) and (x, y)
                i, j = 6 * b + a, 6 * b + c
                # x = Re(X e^{i w t}): mean (x y' - y x') = -w Im(conj(X) Y)
                num += mc[i] * -np.imag(np.conj(q[i]) * q[j])
                den += mc[i] * (np.abs(q[i])**2 + np.abs(q[j])**2) / 2.0
        return np.divide(num, den, out=np.zeros_like(num), where=den > 0)

    @cached_property
    def whirl(self) -> list:
        sense = np.sign(self.operating.speed_rpm)
        m = np.diag(self.gear.mass_matrix())
        e = np.abs(self.shapes)**2 * m[:, None]
        plane = e[[6 * b + d for b in range(3) for d in _CENTRAL_PLANE]].sum(axis=0)
        total = e.sum(axis=0)
        rho = self.whirl_ratio()
        out = []
        for k in range(len(self)):
            if sense == 0 or plane[k] <= WHIRL_TOL * total[k] or abs(rho[k]) <= WHIRL_TOL:
                out.append(None)
            else:
                out.append(WHIRLS[0] if rho[k] * sense > 0 else WHIRLS[1])
        return out

    def table(self, count: int | None = None, digits: int = DIGITS) -> str:
        """The mode table: mode (from 1), frequency (Hz, carrier frame), growth rate
        (1/s), type, whirl, multiplicity, purity."""
        lines = [f"{'mode':>4}  {'frequency (Hz)':>14}  {'growth (1/s)':>12}  {'type':<6}  "
                 f"{'whirl':<8}  {'mult':>4}  {'purity':>8}"]
        for r in self.rows(count):
            lines.append(f"{r['mode']:>4}  {format_hz(r['frequency_hz'], digits):>14}  "
                         f"{r['growth_rate']:>12.4g}  {short_label(r['type']):<6}  "
                         f"{r['whirl'] or '-':<8}  {r['multiplicity']:>4}  {r['purity']:>8.6f}")
        return "\n".join(lines)

    def rows(self, count: int | None = None) -> list[dict]:
        """The table as records: mode (1-based), frequency_hz, growth_rate, type, whirl,
        multiplicity, purity."""
        n = len(self) if count is None else max(0, min(int(count), len(self)))
        f, g, t, w = self.frequencies_hz, self.growth_rates, self.types, self.whirl
        mu, pu = self.multiplicity, self.purity
        return [{"mode": i + 1, "frequency_hz": float(f[i]), "growth_rate": float(g[i]),
                 "type": t[i], "whirl": w[i], "multiplicity": int(mu[i]),
                 "purity": float(pu[i])} for i in range(n)]

    def _records(self, table: str) -> list[dict]:
        return self.rows()


def complex_type_purities(gear, shapes) -> np.ndarray:
    """`classify.type_purities` of complex shapes (n, N): (N, 3), columns RA, TT, P.

    The R-A and T-T subspaces are real, so a complex mode's energy in them is that of
    its real part plus that of its imaginary part (the same projections as
    `classify.type_purities`). The P energy is that of the best complex rank-one fit
    v_i = w_i v_1 (w, v_1 complex) of the planet motion left after projecting off
    span{1, cos, sin}: the largest singular value squared of the complex residual.
    """
    from .classify import _RA_CENTRAL, _TT_CENTRAL, _layout, _projected_energy

    m = np.diag(gear.mass_matrix())
    qr, mm = _layout(gear, shapes.real, m)
    qi, _ = _layout(gear, shapes.imag, m)
    energy = (qr**2 + qi**2) * mm
    total = energy.sum(axis=(1, 2))
    total = np.where(total > 0, total, 1.0)
    alpha, mp = gear.planet_angles_rad, mm[3:]
    pr, pi = qr[:, 3:], qi[:, 3:]

    def planet_energy(which):
        return _projected_energy(pr, mp, alpha, which)[0] + _projected_energy(pi, mp, alpha, which)[0]

    rest = ((pr - _projected_energy(pr, mp, alpha, "ALL")[1])
            + 1j * (pi - _projected_energy(pi, mp, alpha, "ALL")[1])) * np.sqrt(mp)
    sigma = np.linalg.svd(rest, compute_uv=False)
    e_p = sigma[:, 0]**2 if sigma.shape[1] else np.zeros(len(total))
    out = np.stack([energy[:, :3, _RA_CENTRAL].sum(axis=(1, 2)) + planet_energy("RA"),
                    energy[:, :3, _TT_CENTRAL].sum(axis=(1, 2)) + planet_energy("TT"), e_p],
                   axis=1) / total[:, None]
    return np.clip(out, 0.0, 1.0)


def structured_reason(gear, operating: OperatingPoint) -> str | None:
    """Why the structured solve at `operating` does not apply to `gear` ("needs at least
    3 planets, got 2", "does not reduce a gear with a held planet DOF (planet1.x)"), or
    None if it does (the core's rule, `_core.structured_speed_reason`)."""
    return _core.structured_speed_reason(gear.planets, gear._counts, gear._params,
                                         held_mask(gear, operating).tolist())


def spinning_method(gear, operating: OperatingPoint, method: str = "auto") -> str:
    """The solver `solve_spinning` runs for `method` ("full" or "structured"; "auto":
    structured when the gear holds no DOF of its own and qualifies at `operating`, whose
    speed does not enter). ValueError for an unknown method; ConfigError naming why for
    "structured" on a gear that does not qualify."""
    if method not in METHODS:
        raise ValueError(f"method: must be one of {', '.join(map(repr, METHODS))} at speed, "
                         f"got {method!r}")
    if method == "full":
        return method
    why = structured_reason(gear, operating)
    if method == "auto":
        return "structured" if gear._held is None and why is None else "full"
    if why is not None:
        from .config import ConfigError

        raise ConfigError("method", f"the structured solver {why}; use method='full'", method)
    return method


def solve_spinning(gear, operating: OperatingPoint, vectors: bool = True, method: str = "auto"):
    """The modes of `gear` at `operating` (a `SpinningModes`; frequencies only when
    ``vectors=False``: a tuple (omega rad/s, growth rates 1/s, path)). `method`: one of
    `METHODS` (module docs); "structured" raises ConfigError naming why for a gear that
    does not qualify (`spinning_method`)."""
    method = spinning_method(gear, operating, method)
    sp = speeds(gear, operating)
    held = held_mask(gear, operating)
    codes = None
    if method == "structured":
        omega, growth, shapes, path, codes = _core.solve_structured_spinning_modes(
            gear.planets, gear._counts, gear._params, sp.bodies, sp.carrier, vectors, held.tolist())
    else:
        omega, growth, shapes, path = _core.solve_spinning_modes(
            gear.planets, gear._counts, gear._params, sp.bodies, sp.carrier, vectors, held.tolist())
    if not vectors:
        return omega, growth, path
    q = shapes[0] + 1j * shapes[1]
    return SpinningModes(gear, operating, sp, omega, growth, q, path, method=method, type_codes=codes)
