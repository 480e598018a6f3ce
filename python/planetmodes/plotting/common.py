"""What every figure of `planetmodes.plotting` shares: the type and body styles, the
type labels, and how a figure is made and closed without touching global matplotlib state."""

from __future__ import annotations

import sys

from ..schema import MIXED, SHORT_LABELS, TYPES

__all__ = ["TYPE_STYLES", "BODY_STYLES", "GREY", "type_style", "type_label", "new_figure", "close_figure",
           "fmt_hz"]

# Okabe-Ito colours (colour-blind safe) plus a marker, a line style and a hatch per type, so
# the types stay apart in grey print; "short" is the type's label (`schema.SHORT_LABELS`).
TYPE_STYLES = {t: {**st, "short": SHORT_LABELS[t]} for t, st in {
    TYPES[0]: {"color": "#0072B2", "marker": "o", "linestyle": "-", "hatch": ""},
    TYPES[1]: {"color": "#D55E00", "marker": "s", "linestyle": "--", "hatch": "//"},
    TYPES[2]: {"color": "#009E73", "marker": "^", "linestyle": ":", "hatch": ".."},
    MIXED: {"color": "#555555", "marker": "D", "linestyle": "-.", "hatch": "xx"},
}.items()}
BODY_STYLES = {
    "sun": {"color": "#E69F00", "linestyle": "-", "linewidth": 2.0},
    "ring": {"color": "#0072B2", "linestyle": "-", "linewidth": 2.4},
    "carrier": {"color": "#009E73", "linestyle": "--", "linewidth": 1.6},
    "planet": {"color": "#CC79A7", "linestyle": "-", "linewidth": 1.8},
}
"""Line style of each body kind (`schema.BODY_TABLES`) in the mode-shape views."""
GREY = "#B0B0B0"
"""The undeformed gear."""


def type_style(mode_type: str) -> dict:
    """The `TYPE_STYLES` entry of a type name (that of "mixed" for anything else)."""
    return TYPE_STYLES.get(mode_type, TYPE_STYLES[MIXED])


def type_label(mode_type: str) -> str:
    """Legend text of a type: "rotational-axial (R-A)"; "mixed" as it is."""
    return f"{mode_type} ({type_style(mode_type)['short']})" if mode_type in TYPES else mode_type


def new_figure(figsize):
    """A Figure: through pyplot if the caller uses pyplot, else a bare Agg figure."""
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        return plt.figure(figsize=figsize)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def close_figure(fig) -> None:
    """Release a figure made by `new_figure` (pyplot keeps its figures until closed)."""
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        plt.close(fig)


def fmt_hz(f: float) -> str:
    return f"{f:.1f} Hz" if f < 1e5 else f"{f:.4g} Hz"
