"""The interference diagram: a Campbell diagram whose crossings with the mesh-harmonic
lines are marked excited or suppressed by the mesh excitation's participation.

A crossing of mode r with harmonic l at speed s is a resonance only if harmonic l of the
transmission error reaches mode r. `interference` solves the spinning modes at every
crossing's speed, takes the mode nearest the crossing frequency, and reports its
participation |phi_r^H f_l| (f_l the force vector of `phasing.MeshExcitation` at that
operating point, phi_r the complex mass-normalized shape) relative to the largest of all
modes at that speed. A crossing is drawn as excited when that relative participation
exceeds `threshold` (a drawing choice: every crossing keeps its number in the table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["InterferenceResult", "interference", "DEFAULT_THRESHOLD"]

DEFAULT_THRESHOLD = 1e-6
"""Relative participation above which a crossing is drawn as excited."""


@dataclass
class InterferenceResult:
    """campbell: the `CampbellResult`; crossings: its crossings, each with
    ``participation`` (relative, in [0, 1]) and ``excited`` (participation > threshold)."""

    campbell: object
    crossings: list
    threshold: float

    def plot(self, **kwargs):
        """The Campbell diagram with excited crossings as filled red circles and suppressed
        ones as open circles. Returns the Figure."""
        fig = self.campbell.plot(**kwargs)
        ax = fig.axes[0]
        top = ax.get_ylim()[1]
        for excited, style in ((True, {"color": "#D00000", "markerfacecolor": "#D00000"}),
                               (False, {"color": "#333333", "markerfacecolor": "none"})):
            pts = [(c["speed_rpm"], c["frequency_hz"]) for c in self.crossings
                   if c["excited"] == excited and c["frequency_hz"] <= top]
            if pts:
                ax.plot(*np.array(pts).T, "o", markersize=7, linestyle="none",
                        label="excited crossing" if excited else "suppressed crossing", **style)
        ax.legend(fontsize=8, loc="upper left")
        ax.set_title("Interference diagram: mesh harmonics against the modes")
        return fig


def interference(gear, speeds_rpm, fixed: str | None = None, input: str | None = None, *,
                 harmonics: int = 3, sun_ring_phase: float = 0.0,
                 threshold: float = DEFAULT_THRESHOLD) -> InterferenceResult:
    """The interference diagram of `gear` over `speeds_rpm` (rev/min): `campbell` with
    every crossing's mesh participation (module documentation). Needs ``[teeth]``."""
    from .campbell import campbell
    from .config import number
    from .phasing import MeshExcitation, _teeth

    _teeth(gear)
    threshold = number(threshold, "threshold", "nonneg")
    result = campbell(gear, speeds_rpm, fixed, input, harmonics=harmonics)
    out = []
    for c in result.crossings:
        op = result.operating.at(c["speed_rpm"])
        modes = gear.modes(operating=op)
        f = MeshExcitation(c["harmonic"], 1.0, operating=op, sun_ring_phase=sun_ring_phase).vector(gear)
        q = np.abs(modes.shapes.conj().T @ f)
        r = int(np.argmin(np.abs(modes.frequencies_hz - c["frequency_hz"])))
        rel = float(q[r] / q.max()) if q.max() > 0 else 0.0
        out.append({**c, "participation": rel, "excited": rel > threshold})
    return InterferenceResult(result, out, threshold)
