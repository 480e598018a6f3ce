"""The Campbell diagram figure (`CampbellResult.plot`)."""

from __future__ import annotations

import numpy as np

from ..schema import TYPES
from .common import GREY, new_figure, type_label, type_style

__all__ = ["plot_campbell", "WHIRL_STYLES"]

WHIRL_STYLES = {"forward": "-", "backward": "--", None: ":"}
"""Line style of a tracked mode by its whirl (the whirl of most of its speeds)."""


def _majority(values) -> object:
    vals = [v for v in values]
    return max(set(vals), key=lambda v: (vals.count(v), str(v)))


def plot_campbell(result, ax=None, max_hz: float | None = None):
    """Frequencies (Hz, carrier frame) against input speed (rev/min): a Figure.

    Every tracked mode is a line coloured by its type (its most frequent type over the
    range), solid for forward whirl, dashed for backward, dotted for no whirl; the
    mesh-frequency order lines (with tooth counts) are grey and labelled "1x", "2x", ...;
    crossings are marked x, the first unstable speed of a mode with a red dot.
    max_hz: top of the frequency axis (default: 1.1 times the highest order line at the
    top speed, or all modes without order lines).
    """
    from matplotlib.lines import Line2D

    s = result.speeds_rpm
    f = result.frequencies_hz
    if ax is None:
        fig = new_figure((9.0, 6.0))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    lines = result.order_lines_hz()
    if max_hz is None:
        max_hz = 1.1 * float(lines[:, -1].max()) if lines is not None and lines.max() > 0 else float(f.max()) * 1.05
    seen = set()
    for k in range(f.shape[1]):
        if f[:, k].min() > max_hz:
            continue
        t = _majority(result.types[:, k])
        w = _majority(result.whirl[:, k])
        st = type_style(t)
        ax.plot(s, f[:, k], color=st["color"], linestyle=WHIRL_STYLES.get(w, ":"), linewidth=1.3)
        seen.add(t)
    if lines is not None:
        for h, line in enumerate(lines, start=1):
            ax.plot(s, line, color=GREY, linewidth=1.0)
            ax.annotate(f"{h}x", (s[-1], min(line[-1], max_hz)), fontsize=8, color="#666666",
                        xytext=(2, 0), textcoords="offset points")
    cx = [(c["speed_rpm"], c["frequency_hz"]) for c in result.crossings if c["frequency_hz"] <= max_hz]
    if cx:
        ax.plot(*np.array(cx).T, "x", color="black", markersize=6, label="crossing")
    for r in result.instabilities:
        i = int(np.searchsorted(s, r["speed_rpm"])) if np.all(np.diff(s) >= 0) else 0
        ax.plot(r["speed_rpm"], f[min(i, len(s) - 1), r["mode"] - 1], "o", color="red")
    handles = [Line2D([], [], color=type_style(t)["color"], label=type_label(t)) for t in (*TYPES, "mixed")
               if t in seen]
    handles += [Line2D([], [], color="black", linestyle=ls, label=f"{w} whirl" if w else "no whirl")
                for w, ls in WHIRL_STYLES.items()]
    if lines is not None:
        handles.append(Line2D([], [], color=GREY, label="mesh-frequency orders"))
    if cx:
        handles.append(Line2D([], [], color="black", marker="x", linestyle="", label="crossing"))
    ax.legend(handles=handles, fontsize=8, loc="upper left")
    op = result.operating
    ax.set_xlabel(f"{op.input} speed (rev/min), {op.fixed} held")
    ax.set_ylabel("frequency in the carrier frame (Hz)")
    ax.set_ylim(0, max_hz)
    ax.set_xlim(float(s.min()), float(s.max()) if s.max() > s.min() else float(s.min()) + 1.0)
    ax.set_title("Campbell diagram")
    return fig
