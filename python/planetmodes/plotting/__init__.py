"""Figures: mode shapes, spectra, animations and study plots (matplotlib).

Every function returns a `matplotlib.figure.Figure` (or writes a file) and
never changes global matplotlib state: when `matplotlib.pyplot` has not been
imported, figures are plain `Figure` objects on an Agg canvas (no display
needed); when it has (interactive use, notebooks), they are made by pyplot so
that ``plt.show()`` shows them. matplotlib is imported by the functions, not by
this package.

Modules: `shapes` (mode shapes and their animation), `spectrum` (the natural
frequencies by type), `studies` (Monte Carlo and sweep results), `sensitivity` (tornado plot, heat map) and `common`
(styles, labels, figure handling).
"""

from .common import BODY_STYLES, TYPE_STYLES
from .shapes import animate_mode, mode_group, plot_mode
from .sensitivity import plot_sensitivity_heatmap, plot_tornado
from .spectrum import plot_spectrum
from .studies import (plot_correlation, plot_pair_splitting, plot_study_distributions, plot_sweep,
                      relative_parameter_deviation)

__all__ = [
    "TYPE_STYLES", "BODY_STYLES", "mode_group", "plot_mode", "plot_spectrum", "animate_mode",
    "plot_study_distributions", "plot_pair_splitting", "plot_correlation", "plot_sweep",
    "relative_parameter_deviation", "plot_tornado", "plot_sensitivity_heatmap",
]
