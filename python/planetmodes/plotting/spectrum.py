"""The spectrum figure: natural frequencies as stems, one lane per mode type."""

from __future__ import annotations

import math

import numpy as np

from ..classify import degenerate_groups
from ..schema import GROUP_RTOL, MIXED, TYPES
from .common import new_figure, type_label, type_style

__all__ = ["plot_spectrum", "default_max_hz", "SPECTRUM_GAP"]

SPECTRUM_GAP = 3.0
"""`default_max_hz` ends the axis below the first jump of more than this factor between
neighbouring frequencies in the upper half of the spectrum."""


def default_max_hz(modes) -> float | None:
    """The default top of the spectrum axis: the band of interest.

    The highest frequency below the first gap of more than `SPECTRUM_GAP` times between two
    neighbouring distinct frequencies above the median; None (every mode) when there is no
    such gap. Above it sit the stiff-direction modes of light parts, far from any mesh
    frequency: on the example gear the ring's tilt and torsion modes at 0.5-15 MHz (its
    tilt inertia is 1e-5 kg m^2), beside a band of interest that ends near 81 kHz."""
    f = np.asarray(modes.frequencies_hz, dtype=float)
    groups = degenerate_groups(modes.eigenvalues, getattr(modes, "rtol", GROUP_RTOL))
    top = sorted(float(f[g[0]]) for g in groups if f[g[0]] > 0)
    if len(top) < 4:
        return None
    median = top[len(top) // 2]
    for lo, hi in zip(top, top[1:]):
        if lo >= median and hi > SPECTRUM_GAP * lo:
            return lo
    return None


def plot_spectrum(modes, ax=None, max_hz: float | str | None = "auto", *, xscale: str = "auto"):
    """Natural frequencies as stems, one lane per mode type: a Figure.

    max_hz: the top of the axis in Hz; "auto" (default) the band of interest
    (`default_max_hz`: the modes beyond a wide gap at the top are left out, and their
    count is written on the figure); None every mode.

    Each distinct frequency is one stem (a degenerate group drawn once) in the lane
    of its type, coloured, marked and line-styled by type; multiplicity > 1 is
    written "x2", "x3", ... above the stem and enlarges the marker. A mode below
    the purity threshold ("mixed") sits in the lane of its best-fitting type with
    a hollow marker. Rigid-body (0 Hz) modes are noted, not drawn, on a log axis.
    xscale: "linear", "log" or "auto" (log when the frequencies span more than
    1.5 decades).
    """
    from matplotlib.lines import Line2D

    f = np.asarray(modes.frequencies_hz, dtype=float)
    groups = degenerate_groups(modes.eigenvalues, getattr(modes, "rtol", GROUP_RTOL))
    auto = isinstance(max_hz, str)
    if auto:
        if max_hz != "auto":
            raise ValueError(f"max_hz: must be a number, 'auto' or None, got {max_hz!r}")
        max_hz = default_max_hz(modes)
    firsts = [int(g[0]) for g in groups if max_hz is None or f[g[0]] <= max_hz]
    left_out = sum(len(g) for g in groups if max_hz is not None and f[g[0]] > max_hz)
    if ax is None:
        fig = new_figure((10.5, 4.0))
        ax = fig.add_subplot(1, 1, 1)
        own = True
    else:
        fig, own = ax.figure, False
    pos = [i for i in firsts if f[i] > 0]
    if xscale == "auto":
        xscale = "log" if pos and max(f[pos]) / min(f[pos]) > 10**1.5 else "linear"
    if xscale not in ("linear", "log"):
        raise ValueError(f"xscale: must be 'linear', 'log' or 'auto', got {xscale!r}")
    drawn = pos if xscale == "log" else firsts
    best = list(getattr(modes, "best_types", modes.types))
    lanes = [t for t in TYPES if any(best[i] == t for i in drawn)] or [TYPES[0]]
    lane_of = {t: len(lanes) - 1 - k for k, t in enumerate(lanes)}   # first type on top
    height = 0.62
    lo_x = min(f[drawn]) if drawn else 1.0
    hi_x = max(f[drawn]) if drawn else 1.0

    def axis_position(x):  # 0..1 across the data range, for spacing the "xn" labels
        if xscale == "log":
            span = max(1e-12, math.log10(hi_x) - math.log10(lo_x))
            return (math.log10(x) - math.log10(lo_x)) / span
        return (x - lo_x) / max(1e-12, hi_x - lo_x)

    last_label = {t: -1.0 for t in lanes}
    level = {t: 0 for t in lanes}
    any_mixed = False
    for i in drawn:
        lane_type = best[i] if best[i] in lane_of else lanes[0]
        st = type_style(lane_type)
        mixed = modes.types[i] == MIXED
        any_mixed |= mixed
        mult = int(modes.multiplicity[i])
        y0 = lane_of[lane_type]
        ax.vlines(f[i], y0, y0 + height, color=st["color"], linestyle=st["linestyle"],
                  linewidth=1.5, gid=f"stem:{i}")
        ax.plot(f[i], y0 + height, marker=st["marker"], linestyle="none",
                color=st["color"], markerfacecolor="white" if mixed else st["color"],
                markersize=6.5 + 2.5 * (mult - 1), markeredgecolor=st["color"] if mixed else "k",
                markeredgewidth=1.2 if mixed else 0.5, zorder=3)
        if mult > 1:
            here = axis_position(f[i])
            t = lane_type
            level[t] = level[t] + 1 if here - last_label[t] < 0.03 and level[t] < 1 else 0
            last_label[t] = here
            ax.annotate(f"x{mult}", (f[i], y0 + height), xytext=(0, 7 + 8 * level[t]),
                        textcoords="offset points", ha="center", fontsize=7, color="#222222")
    ax.set_xscale(xscale)
    ax.set_ylim(-0.15, len(lanes) - 0.05)
    ax.set_yticks([lane_of[t] + height / 2 for t in lanes])
    ax.set_yticklabels([type_style(t)["short"] for t in lanes])
    for t in lanes:
        ax.axhline(lane_of[t], color="#CCCCCC", linewidth=0.8, zorder=0)
    ax.set_xlabel("natural frequency (Hz)")
    ax.set_ylabel("mode type")
    n_zero = sum(int(modes.multiplicity[i]) for i in firsts if f[i] <= 0)
    gear = modes.gear
    name = gear.to_dict().get("name", "gear")
    limit = f" up to {max_hz:g} Hz" if max_hz is not None else ""
    if auto and left_out:
        ax.text(0.99, 0.98, f"{left_out} mode(s) above {max_hz:.4g} Hz not shown "
                "(max_hz=None shows all)", transform=ax.transAxes, fontsize=8, va="top", ha="right")
    count = sum(int(modes.multiplicity[i]) for i in firsts)
    ax.set_title(f"Natural frequencies of {name}: {gear.planets} planets, {count} modes{limit}",
                 fontsize=10)
    if n_zero and xscale == "log":
        ax.text(0.01, 0.98, f"{n_zero} rigid-body mode(s) at 0 Hz not shown",
                transform=ax.transAxes, fontsize=8, va="top")
    ax.grid(True, which="major", axis="x", color="#E2E2E2", linewidth=0.6)
    handles = [Line2D([], [], color=type_style(t)["color"], linestyle=type_style(t)["linestyle"],
                      marker=type_style(t)["marker"], markeredgecolor="k", markeredgewidth=0.5,
                      label=type_label(t)) for t in lanes]
    if any_mixed:
        handles.append(Line2D([], [], color=type_style(MIXED)["color"], marker="o", linestyle="none",
                              markerfacecolor="white", label=f"hollow: {MIXED} (purity below threshold)"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              title="mode type\n(xn: multiplicity n)", title_fontsize=8, frameon=False)
    if own:
        fig.tight_layout()
    return fig

