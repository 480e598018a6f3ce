"""Pictures of sensitivities: a tornado plot of one mode's parameters and a heat map of
modes against parameters (`planetmodes.sensitivity.Sensitivity`), and the first-order
indices of a Monte Carlo result (`planetmodes.studies.global_sensitivity`).

Both show the normalized sensitivity (theta / f) df/dtheta: the percent change of the
frequency per percent change of the parameter, comparable across units.
"""

from __future__ import annotations

import numpy as np

from .common import fmt_hz, new_figure, type_style

__all__ = ["plot_tornado", "plot_sensitivity_heatmap", "plot_sensitivity_indices"]

LABEL = "(theta / f) df/dtheta"


def plot_tornado(sens, mode: int, top: int = 10):
    """Horizontal bars of the `top` parameters of mode `mode` (1-based), largest on top,
    coloured by sign."""
    rows = sens.rows(mode, top)
    fig = new_figure((7.0, 0.45 * max(len(rows), 3) + 1.4))
    ax = fig.add_subplot(1, 1, 1)
    values = [r["normalized"] for r in rows][::-1]
    labels = [r["path"] for r in rows][::-1]
    colors = ["#0072B2" if v >= 0 else "#D55E00" for v in values]
    ax.barh(range(len(values)), values, color=colors)
    ax.set_yticks(range(len(values)), labels)
    ax.axvline(0.0, color="black", linewidth=0.8)
    ax.set_xlabel(LABEL)
    i = mode - 1
    t = sens.modes.types[i]
    ax.set_title(f"mode {mode}: {fmt_hz(sens.modes.frequencies_hz[i])}, {t}", color=type_style(t)["color"])
    fig.tight_layout()
    return fig


def plot_sensitivity_heatmap(sens, max_modes: int | None = None):
    """Modes (rows, 1-based) against parameters (columns), coloured by the normalized
    sensitivity on a symmetric scale; `max_modes` the lowest modes only."""
    f = sens.frequency[:max_modes]
    n, p = f.shape
    fig = new_figure((max(6.0, 0.32 * p + 2.5), max(4.0, 0.22 * n + 1.8)))
    ax = fig.add_subplot(1, 1, 1)
    top = float(np.abs(f).max()) or 1.0
    im = ax.imshow(f, aspect="auto", cmap="RdBu_r", vmin=-top, vmax=top, interpolation="nearest")
    ax.set_xticks(range(p), sens.paths, rotation=90, fontsize=7)
    ax.set_yticks(range(n), [str(k + 1) for k in range(n)], fontsize=7)
    ax.set_ylabel("mode")
    fig.colorbar(im, ax=ax, label=LABEL)
    fig.tight_layout()
    return fig


def plot_sensitivity_indices(indices, max_modes: int | None = 20):
    """First-order indices of a Monte Carlo result (`studies.global_sensitivity`):
    parameters (rows) against tracked modes (columns), 0 to 1."""
    s = indices.first_order[:max_modes].T
    k, m = s.shape
    fig = new_figure((max(6.0, 0.45 * m + 3.5), max(3.0, 0.4 * k + 2.0)))
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(s, aspect="auto", cmap="viridis", vmin=0.0, vmax=1.0, interpolation="nearest")
    ticks = [f"{mode}\n{f:.0f}" for mode, f in zip(indices.modes[:m], indices.frequencies_hz[:m])]
    ax.set_xticks(range(m), ticks,
                  fontsize=7)
    ax.set_yticks(range(k), indices.parameters, fontsize=7)
    ax.set_xlabel("tracked mode (nominal frequency in Hz)")
    ax.set_title(f"First-order sensitivity indices ({indices.samples} samples, {indices.bins} bins)",
                 fontsize=10)
    fig.colorbar(im, ax=ax, label="first-order index")
    fig.tight_layout()
    return fig
