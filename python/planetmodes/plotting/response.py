"""The frequency-response figure: magnitude and phase against frequency on log axes."""

from __future__ import annotations

import numpy as np

from .common import GREY, new_figure

__all__ = ["plot_response"]


def plot_response(response, dofs=None, elements=None, path=None, dpi: int = 150):
    """Magnitude (log) and phase (deg) of DOF responses and spring forces of a
    `FrequencyResponse` against frequency (log), natural frequencies in the range marked.

    dofs: DOF labels (default: the excited DOFs); elements: spring names (default: none);
    path: also save the figure there. Returns the matplotlib Figure.
    """
    if dofs is None:
        dofs = [lab for lab, f in zip(response.dof_labels, response.force) if f != 0] if elements is None else []
    curves = [(lab, response.dof(lab), "m or rad") for lab in dofs]
    curves += [(name, response.element(name), "N or N m") for name in (elements or [])]
    fig = new_figure((7.5, 5.5))
    mag, ph = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    f = response.frequencies_hz
    for label, values, _ in curves:
        line, = mag.loglog(f, np.abs(values), label=label)
        ph.semilogx(f, np.degrees(np.angle(values)), color=line.get_color())
    lo, hi = f.min(), f.max()
    for fn in np.unique(np.round(response.natural_frequencies_hz, 6)):
        if lo <= fn <= hi:
            for ax in (mag, ph):
                ax.axvline(fn, color=GREY, linewidth=0.8, linestyle=":", zorder=0)
    units = sorted({u for *_, u in curves})
    mag.set_ylabel(f"|response| ({', '.join(units)})")
    ph.set_ylabel("phase (deg)")
    ph.set_yticks([-180, -90, 0, 90, 180])
    ph.set_xlabel("frequency (Hz); dotted: natural frequencies")
    if curves:
        mag.legend(fontsize=8)
    mag.set_title(f"Frequency response ({response.method} solve)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig
