"""Figures of studies: Monte Carlo scatter, pair splitting and correlation, and sweeps.

Written against `planetmodes.studies.montecarlo.MonteCarloResult` and
`planetmodes.studies.sweep.SweepResult` (or objects with the same attributes):
tracked frequencies (column j = nominal / first-point mode j) and type codes
(`schema.TYPES`: 0 RA, 1 TT, 2 P).
"""

from __future__ import annotations

import numpy as np

from ..schema import MIXED, TYPES
from .common import new_figure, type_label, type_style

__all__ = ["plot_study_distributions", "plot_pair_splitting", "plot_correlation", "plot_sweep",
           "relative_parameter_deviation"]

_CODE_NAMES = (*TYPES, MIXED)


def _tracked(res) -> np.ndarray:
    f = getattr(res, "tracked_frequencies_hz", None)
    return np.asarray(f if f is not None else res.frequencies_hz, dtype=float)


def _nominal_hz(res) -> np.ndarray:
    f = getattr(res, "nominal_frequencies_hz", None)
    if f is None:
        f = res.nominal.frequencies_hz
    return np.asarray(f, dtype=float)


def _nominal_types(res) -> list[str]:
    t = getattr(res, "nominal_types", None)
    if t is None:
        t = res.nominal.types
    return list(t)


def _default_modes(n: int, modes, limit: int = 10) -> list[int]:
    if modes is None:
        return list(range(min(n, limit)))
    out = [int(m) for m in modes]
    for m in out:
        if not 0 <= m < n:
            raise IndexError(f"modes: indices must be in [0, {n - 1}] (0-based), got {m}")
    return out


def _study_axes(ax, figsize):
    if ax is None:
        fig = new_figure(figsize)
        return fig, fig.add_subplot(1, 1, 1)
    return ax.figure, ax


def _unit(path: str) -> str:
    """Unit of a config field from its parameter path ("" when unknown or mixed)."""
    from ..schema import field_unit
    from ..studies.paths import tie_members

    units = {field_unit(m) for m in tie_members(path)}
    return units.pop() if len(units) == 1 else ""


def _axis_label(res, axis: int) -> str:
    """The x label of a sweep axis: its path and unit, or "(factor of nominal)"."""
    paths = list(getattr(res, "paths", ["parameter"]))
    relative = getattr(res, "is_relative", lambda a: False)(axis)
    if relative:
        return f"{paths[axis]} (factor of nominal)"
    unit = _unit(paths[axis])
    return f"{paths[axis]}" + (f" ({unit})" if unit else "")


def plot_study_distributions(res, modes=None, ax=None):
    """Monte Carlo frequency scatter: per tracked mode a violin of the deviation from the
    nominal frequency (%), coloured by the nominal type, the nominal value as the zero line.
    `modes`: 0-based nominal mode indices (default the lowest ten)."""
    freq = _tracked(res)
    nominal = _nominal_hz(res)
    types = _nominal_types(res)
    idx = _default_modes(freq.shape[1], modes)
    fig, ax = _study_axes(ax, (max(6.5, 0.8 * len(idx) + 2.5), 4.6))
    data, pos = [], []
    for k, i in enumerate(idx):
        if nominal[i] <= 0:
            continue
        d = 100.0 * (freq[:, i] - nominal[i]) / nominal[i]
        d = d[np.isfinite(d)]
        if d.size:
            data.append(d)
            pos.append(k)
    if data:
        parts = ax.violinplot(data, positions=pos, showextrema=True, showmedians=True, widths=0.8)
        for body, k in zip(parts["bodies"], pos):
            st = type_style(types[idx[k]])
            body.set_facecolor(st["color"])
            body.set_edgecolor("k")
            body.set_alpha(0.55)
            body.set_gid(f"violin:{idx[k]}")
        for key in ("cbars", "cmins", "cmaxes", "cmedians"):
            if key in parts:
                parts[key].set_color("#333333")
                parts[key].set_linewidth(0.8)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ax.axhline(0.0, color="k", linewidth=0.9)
    present = list(dict.fromkeys(types[i] for i in idx))
    handles = [Patch(facecolor=type_style(t)["color"], alpha=0.55, edgecolor="k", label=type_label(t),
                     hatch=type_style(t)["hatch"]) for t in present]
    if data:
        for body, k in zip(parts["bodies"], pos):
            body.set_hatch(type_style(types[idx[k]])["hatch"])
    handles.append(Line2D([], [], color="k", lw=0.9, label="nominal frequency"))
    ax.legend(handles=handles, fontsize=8, loc="best")
    ax.set_xticks(range(len(idx)))
    ax.set_xticklabels([f"{i + 1}\n{nominal[i]:.0f} Hz\n{type_style(types[i])['short']}" for i in idx],
                       fontsize=7)
    ax.set_xlim(-0.6, len(idx) - 0.4)
    return _finish(fig, ax, "tracked mode (nominal frequency, type)",
                   "deviation from the nominal frequency (%)",
                   f"Monte Carlo: frequency scatter of {freq.shape[0]} accepted samples", axis="y")


def _nominal_parameters(res) -> np.ndarray:
    """Nominal value of each parameter column of a Monte Carlo result (config units)."""
    from ..gear import PlanetaryGear
    from ..studies.paths import nominal_value, resolve_path

    gear = PlanetaryGear.from_dict(res.config)
    return np.array([nominal_value(gear, resolve_path(gear, name)[0]) for name in res.parameter_names])


def relative_parameter_deviation(res) -> np.ndarray:
    """Size of each sample's perturbation: the Euclidean norm over the parameters of the
    relative deviations from nominal, shape (S_ok,).

    Angles (deg) count in rad (a planet position error as arc / radius, whatever the
    nominal angle); another parameter with nominal value 0 counts as an absolute
    deviation, divided by the ring base radius for lengths (axial positions)."""
    params = np.asarray(res.parameters, dtype=float)
    nominal = _nominal_parameters(res)
    dev = params - nominal
    ring = float(res.config["ring"]["base_radius"])
    for j, name in enumerate(res.parameter_names):
        if name.partition("@")[0].endswith("_deg"):
            dev[:, j] = np.radians(dev[:, j])
        elif nominal[j] != 0:
            dev[:, j] /= abs(nominal[j])
        elif name.partition("@")[0].rsplit(".", 1)[-1] in ("mass_center", "axial_position",
                                                           "stiffness_center", "base_radius"):
            dev[:, j] /= ring
    return np.linalg.norm(dev, axis=1)


def plot_pair_splitting(res, ax=None, max_groups: int = 4, planet_groups: bool = False,
                        bins: int = 12):
    """Splitting of the nominal T-T pairs vs the size of each sample's perturbation.

    x: `relative_parameter_deviation(res)`; y: relative splitting (largest - smallest
    tracked frequency of the group) / nominal frequency. Each sample is a faint point,
    the line is the median in `bins` bins of x; one colour and marker per pair (the
    lowest `max_groups`). planet_groups=True adds the degenerate planet-mode groups."""
    groups, split = res.relative_splitting()
    types = _nominal_types(res)
    keep = [k for k, g in enumerate(groups)
            if types[g[0] - 1] == TYPES[1] or (planet_groups and types[g[0] - 1] == TYPES[2])]
    keep = keep[:max_groups]
    x = relative_parameter_deviation(res)
    nominal = _nominal_hz(res)
    fig, ax = _study_axes(ax, (7.8, 5.0))
    markers = ["o", "s", "^", "D", "v", "P", "X", "*"]
    linestyles = ["-", "--", "-.", ":"]
    import matplotlib as mpl

    cmap = mpl.colormaps["viridis"]
    logx = bool(x.size) and bool(np.all(x > 0))
    if x.size:
        edges = (np.geomspace(x.min(), x.max(), bins + 1) if logx and x.max() > x.min()
                 else np.linspace(x.min(), x.max() + 1e-300, bins + 1))
    logy = False
    for n, k in enumerate(keep):
        g = groups[k]
        y = split[:, k]
        ok = np.isfinite(y)
        logy = logy or bool(np.any(y[ok] > 0))
        colour = cmap(0.85 * n / max(1, len(keep) - 1))
        marker = markers[n % len(markers)]
        ax.plot(x[ok], y[ok], linestyle="none", marker=marker, markersize=2.5, alpha=0.18,
                color=colour, markeredgewidth=0, rasterized=True)
        centres, medians = [], []
        which = np.digitize(x[ok], edges[1:-1]) if x.size else np.zeros(0, int)
        for b in range(bins):
            sel = y[ok][which == b]
            if sel.size >= 5:
                centres.append(np.sqrt(edges[b] * edges[b + 1]) if logx else 0.5 * (edges[b] + edges[b + 1]))
                medians.append(np.median(sel))
        ax.plot(centres, medians, color=colour, marker=marker, markersize=6, markeredgecolor="k",
                markeredgewidth=0.5, linewidth=2.0, linestyle=linestyles[n % len(linestyles)],
                label=f"modes {g[0]}-{g[-1]}, {type_style(types[g[0] - 1])['short']}, "
                      f"{nominal[g[0] - 1]:.0f} Hz", zorder=4)
    if keep:
        ax.legend(fontsize=8, title="degenerate group (nominal); line: binned median",
                  title_fontsize=8)
        if logx:
            ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no translational-tilting pairs in the nominal gear",
                transform=ax.transAxes, ha="center")
    return _finish(fig, ax, "perturbation size: norm of the relative parameter deviations ||Δp/p₀||",
                   "relative splitting (f_max - f_min) / f_nominal",
                   f"Splitting of degenerate T-T pairs ({x.size} samples)", which="major")


def plot_correlation(res, modes=None, ax=None):
    """Pearson correlation of every sampled parameter (rows) with every tracked frequency
    (columns; default the lowest ten nominal modes) as a heatmap in [-1, 1]."""
    params = np.asarray(res.parameters, dtype=float)
    freq = _tracked(res)
    idx = _default_modes(freq.shape[1], modes)
    names = [str(s) for s in res.parameter_names]
    corr = np.full((params.shape[1], len(idx)), np.nan)
    for r in range(params.shape[1]):
        a = params[:, r]
        for c, i in enumerate(idx):
            b = freq[:, i]
            if a.size > 1 and a.std() > 0 and b.std() > 0:
                corr[r, c] = np.corrcoef(a, b)[0, 1]
    fig, ax = _study_axes(ax, (max(6.5, 0.62 * len(idx) + 4.5), max(3.4, 0.36 * len(names) + 2.2)))
    import matplotlib as mpl

    cmap = mpl.colormaps["RdBu_r"].with_extremes(bad="#EEEEEE")
    im = ax.imshow(np.ma.masked_invalid(corr), cmap=cmap, vmin=-1.0, vmax=1.0, aspect="auto")
    for r in range(corr.shape[0]):
        for c in range(corr.shape[1]):
            val = corr[r, c]
            ax.text(c, r, f"{val:.2f}" if np.isfinite(val) else "-", ha="center", va="center",
                    fontsize=7, color="white" if np.isfinite(val) and abs(val) > 0.6 else "black")
    types = _nominal_types(res)
    nominal = _nominal_hz(res)
    ax.set_xticks(range(len(idx)))
    ax.set_xticklabels([f"{i + 1}\n{nominal[i]:.0f}\n{type_style(types[i])['short']}" for i in idx],
                       fontsize=7)
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels(names, fontsize=7)
    ax.set_xlabel("tracked mode (nominal frequency in Hz, type)")
    ax.set_ylabel("sampled parameter")
    ax.set_title(f"Parameter-frequency correlation (Pearson, {params.shape[0]} samples)", fontsize=10)
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03)
    cb.set_label("correlation coefficient")
    fig.tight_layout()
    return fig


def _majority_type(codes) -> str:
    codes = np.asarray(codes).astype(int)
    codes = codes[(codes >= 0) & (codes < len(_CODE_NAMES))]
    if not codes.size:
        return MIXED
    return _CODE_NAMES[int(np.bincount(codes, minlength=len(_CODE_NAMES)).argmax())]


def plot_sweep(res, ax=None, modes=None, max_hz: float | None = None):
    """Tracked natural frequencies vs the swept parameter, coloured and styled by type;
    veering regions shaded, crossings marked.

    modes: 0-based indices of the tracked modes (those of the first point; mode number
    index + 1) to draw; default all below `max_hz`, else the lowest 12. Crossings and
    veerings are marked only between two drawn modes. A two-parameter sweep is drawn against the first path, one panel per
    value of the second (at most 6)."""
    freq = np.asarray(res.tracked_frequencies_hz, dtype=float)
    values = np.asarray(res.values, dtype=float)
    shape = tuple(getattr(res, "shape", (values.shape[0],)))
    paths = list(getattr(res, "paths", ["parameter"]))
    types = np.asarray(res.types)
    n = freq.shape[1]
    if modes is None:
        if max_hz is not None:
            modes = [i for i in range(n) if np.nanmin(freq[:, i]) <= max_hz]
        else:
            modes = list(range(min(n, 12)))
    modes = _default_modes(n, modes, limit=n)
    drawn = set(modes)
    if len(shape) == 2:
        cols = np.unique(np.linspace(0, shape[1] - 1, min(6, shape[1])).round().astype(int))
        panels = [(np.ravel_multi_index((np.arange(shape[0]), np.full(shape[0], c)), shape),
                   f"{paths[1]} = {values[np.ravel_multi_index((0, c), shape), 1]:.4g}"
                   + (" x nominal" if getattr(res, "is_relative", lambda a: False)(1) else ""))
                  for c in cols]
    else:
        panels = [(np.arange(freq.shape[0]), None)]
    if ax is None:
        fig = new_figure((min(16.0, 5.2 * len(panels) + 3.0) if len(panels) > 1 else 8.8, 5.4))
        axes = [fig.add_subplot(1, len(panels), k + 1) for k in range(len(panels))]
        for a in axes[1:]:
            a.sharey(axes[0])
    else:
        fig, axes = ax.figure, [ax]
        panels = panels[:1]
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    veer_any = cross_any = False
    seen = {}
    for a, (rows, subtitle) in zip(axes, panels):
        x = values[rows, 0]
        for i in modes:
            t = _majority_type(types[rows, i])
            st = type_style(t)
            a.plot(x, freq[rows, i], color=st["color"], linestyle=st["linestyle"],
                   marker=st["marker"], markevery=max(1, len(x) // 8), markersize=4, linewidth=1.4,
                   gid=f"mode:{i}")
            seen[t] = st
        if subtitle is None:   # events are found on 1-D sweeps
            for ev in getattr(res, "veering", []) or []:
                pair = [int(m) - 1 for m in ev.get("modes", [])]
                if not pair or not set(pair) <= drawn:
                    continue   # mark only what is drawn
                k = (int(ev["point"]) - 1 if "point" in ev
                     else int(np.argmin(np.abs(x - ev.get("value", x[0])))))
                if ev.get("kind") == "crossing":
                    cross_any = True
                    ys = [freq[k, m] for m in pair]
                    a.plot([x[k]] * len(ys), ys, linestyle="none", marker="x", color="k",
                           markersize=7, zorder=5)
                else:
                    veer_any = True
                    lo, hi = x[max(0, k - 1)], x[min(len(x) - 1, k + 1)]
                    a.axvspan(lo, hi, color="#F0E442", alpha=0.45, linewidth=0, zorder=0)
        if x.size and np.all(x > 0) and x.max() / x.min() > 9.99:
            a.set_xscale("log")
        a.set_xlabel(_axis_label(res, 0))
        a.grid(True, color="#DDDDDD", linewidth=0.6)
        if subtitle:
            a.set_title(subtitle, fontsize=9)
    axes[0].set_ylabel("natural frequency (Hz)")
    handles = [Line2D([], [], color=st["color"], linestyle=st["linestyle"], marker=st["marker"],
                      markersize=4, label=type_label(t))
               for t, st in sorted(seen.items(), key=lambda kv: _CODE_NAMES.index(kv[0]))]
    if veer_any:
        handles.append(Patch(color="#F0E442", alpha=0.45, label="veering region"))
    if cross_any:
        handles.append(Line2D([], [], linestyle="none", marker="x", color="k", label="crossing"))
    axes[-1].legend(handles=handles, fontsize=8, loc="best", framealpha=0.9)
    title = f"Sweep of {paths[0]}" if len(shape) == 1 else f"Sweep of {paths[0]} and {paths[1]}"
    if ax is None:
        fig.suptitle(f"{title}: tracked natural frequencies", fontsize=10)
        fig.tight_layout()
    else:
        ax.set_title(f"{title}: tracked natural frequencies", fontsize=10)
    return fig


def _finish(fig, ax, xlabel: str, ylabel: str, title: str, **grid):
    """Axis labels, the title, the light grid (`grid`: its axis / which) and the layout of a
    study figure; returns the figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, color="#DDDDDD", linewidth=0.6, **grid)
    fig.tight_layout()
    return fig
