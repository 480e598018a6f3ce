"""Figures: mode shapes, spectra, animations and study plots (matplotlib).

Every function returns a `matplotlib.figure.Figure` (or writes a file) and
never changes global matplotlib state: when `matplotlib.pyplot` has not been
imported, figures are plain `Figure` objects on an Agg canvas (no display
needed); when it has (interactive use, notebooks), they are made by pyplot so
that ``plt.show()`` shows them.

Mode-shape pictures follow Eritenel & Parker (2009), Figs. 3-6: a front view
(the gear plane, seen along the axis) with the undeformed gear in light grey
and the deformed gear drawn over it, and a side view for tilt and axial motion.
Mode shapes are M-normalized, so only relative amplitudes mean something; each
kind of motion is magnified by its own factor and the factors are written on
the figure:

* front view: in-plane translations (x, y) and rotations beta about the axis;
* side view: axial translations z and tilts (phi about x, theta about y).

Geometry: bodies are drawn as their pitch circles (base radius / cos of the
pressure angle), so the sun, planets and ring touch at the pitch points;
planet i's centre is R(alpha_i) ((r_s + r_p) tan Phi_sp, -(r_s + r_p)); the
carrier is the dashed circle through the planet centres plus the polygon
linking its pins. Planet DOFs live in E^i and are turned by alpha_i into the
global frame before drawing.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .classify import TYPES, degenerate_groups

__all__ = [
    "TYPE_STYLES", "BODY_STYLES", "mode_group", "plot_mode", "plot_spectrum", "animate_mode",
    "plot_study_distributions", "plot_pair_splitting", "plot_correlation", "plot_sweep",
    "relative_parameter_deviation",
]

# ---- styles ------------------------------------------------------------------------------
# Okabe-Ito colours (colour-blind safe) plus a marker and a line style per type, so the
# types stay apart in grey print.
TYPE_STYLES = {
    "rotational-axial": {"color": "#0072B2", "marker": "o", "linestyle": "-", "short": "R-A"},
    "translational-tilting": {"color": "#D55E00", "marker": "s", "linestyle": "--", "short": "T-T"},
    "planet": {"color": "#009E73", "marker": "^", "linestyle": ":", "short": "P"},
    "mixed": {"color": "#555555", "marker": "D", "linestyle": "-.", "short": "mixed"},
}
BODY_STYLES = {
    "sun": {"color": "#E69F00", "linestyle": "-", "linewidth": 2.0},
    "ring": {"color": "#0072B2", "linestyle": "-", "linewidth": 2.4},
    "carrier": {"color": "#009E73", "linestyle": "--", "linewidth": 1.6},
    "planet": {"color": "#CC79A7", "linestyle": "-", "linewidth": 1.8},
}
_GREY = "#B0B0B0"
_FRONT_TRANSLATION = 0.12   # largest in-plane translation drawn as this fraction of r_ring
_SIDE_TRANSLATION = 0.25    # largest axial translation drawn as this fraction of the station pitch
_MAX_ROTATION = math.radians(25.0)   # largest rotation beta drawn as this angle
_MAX_TILT = math.radians(20.0)       # largest tilt drawn as this angle
_NEGLIGIBLE = 1e-6          # a kind of motion below this (relative, energy-weighted) is not drawn
_MM = 1e3


def _style(mode_type: str) -> dict:
    return TYPE_STYLES.get(mode_type, TYPE_STYLES["mixed"])


def _label(mode_type: str) -> str:
    return f"{mode_type} ({_style(mode_type)['short']})" if mode_type in TYPES else mode_type


def _new_figure(figsize):
    """A Figure: through pyplot if the caller uses pyplot, else a bare Agg figure."""
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        return plt.figure(figsize=figsize)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def _fmt_hz(f: float) -> str:
    return f"{f:.1f} Hz" if f < 1e5 else f"{f:.4g} Hz"


# ---- geometry ----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Layout:
    names: list            # body names, sun, ring, carrier, planet1..p
    kinds: list            # "sun", "ring", "carrier", "planet"
    centres: np.ndarray    # (nb, 2) undeformed centres, mm
    radii: np.ndarray      # (nb,) drawn radius, mm (carrier: through the planet centres)
    axial: np.ndarray      # (nb,) axial positions (mass centres), mm
    alpha: np.ndarray      # (p,) planet angles, rad
    r_ring: float          # mm


def _rot(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def _layout(gear) -> _Layout:
    rg = gear.resolved
    b = rg.bodies
    r_s, r_r = b[0]["base_radius"], b[1]["base_radius"]
    cs, cr = math.cos(rg.phi_sp), math.cos(rg.phi_rp)
    centres = [np.zeros(2)] * 3
    radii = [r_s / cs, r_r / cr, 0.0]
    for i, a in enumerate(rg.alpha):
        r_p = b[3 + i]["base_radius"]
        d = r_s + r_p
        centres.append(_rot(a) @ np.array([d * math.tan(rg.phi_sp), -d]))
        radii.append(r_p / cs)
    centres = np.array(centres) * _MM
    radii = np.array(radii) * _MM
    if rg.planets:
        radii[2] = float(np.mean(np.hypot(centres[3:, 0], centres[3:, 1])))
    else:
        radii[2] = 0.5 * (radii[0] + radii[1])
    p = rg.planets
    return _Layout(
        names=gear.body_names(),
        kinds=["sun", "ring", "carrier"] + ["planet"] * p,
        centres=centres, radii=radii,
        axial=np.array([body["mass_center"] for body in b]) * _MM,
        alpha=np.array(rg.alpha), r_ring=float(radii[1]),
    )


def _global_dofs(gear, q) -> np.ndarray:
    """Mode vector q (n,) as (nb, 6) with every planet's DOFs turned into the global frame."""
    v = np.array(q, dtype=float).reshape(gear.planets + 3, 6)
    for i, a in enumerate(gear.planet_angles_rad):
        r = _rot(a)
        v[3 + i, 0:2] = r @ v[3 + i, 0:2]   # rotation vector (phi, theta)
        v[3 + i, 3:5] = r @ v[3 + i, 3:5]   # translation (x, y)
    return v


@dataclass(frozen=True)
class _Scales:
    translation: float     # front view, in-plane translations -> mm
    rotation: float        # front view, beta -> drawn rad
    axial: float           # side view, z -> mm
    tilt: float            # side view, phi/theta -> drawn rad

    def front_text(self) -> str:
        return f"translations x {_sci(self.translation)}, rotations x {_sci(self.rotation)}"

    def side_text(self) -> str:
        return f"axial x {_sci(self.axial)}, tilts x {_sci(self.tilt)}"


def _sci(s: float) -> str:
    return "0 (none)" if s == 0 else f"{s:.2g}" if 0.1 <= s < 1000 else f"{s:.1e}"


def _scales(gear, lay: _Layout, vs: list[np.ndarray], station_pitch: float) -> _Scales:
    """Magnifications shared by the mode vectors `vs` (global (nb, 6) arrays).

    Translations are drawn in mm and modal translations are in m, hence the 1e3
    inside each factor; a kind of motion whose energy share is negligible is not
    magnified (factor 0), so that round-off never gets blown up into a picture.
    """
    m = np.diag(gear.mass_matrix()).reshape(-1, 6)
    v = np.stack(vs)                           # (k, nb, 6)
    weighted = np.abs(v) * np.sqrt(m)[None]    # ~ sqrt of kinetic energy per DOF
    top = weighted.max() if weighted.size else 0.0

    def factor(cols, target, unit):
        amp = np.abs(v[:, :, cols]).max()
        if amp == 0 or weighted[:, :, cols].max() <= _NEGLIGIBLE * top:
            return 0.0
        return target / (amp * unit)

    return _Scales(
        translation=factor([3, 4], _FRONT_TRANSLATION * lay.r_ring, _MM) * _MM,
        rotation=factor([2], _MAX_ROTATION, 1.0),
        axial=factor([5], _SIDE_TRANSLATION * station_pitch, _MM) * _MM,
        tilt=factor([0, 1], _MAX_TILT, 1.0),
    )


def mode_group(modes, index: int) -> np.ndarray:
    """0-based indices of the degenerate group that contains mode `index` (0-based)."""
    n = len(modes)
    if not -n <= index < n:
        raise IndexError(f"index: must be in [0, {n - 1}], got {index}")
    index %= n
    for g in degenerate_groups(modes.eigenvalues, getattr(modes, "rtol", 1e-8)):
        if index in g:
            return np.asarray(g, dtype=int)
    return np.array([index])  # pragma: no cover


# ---- the two views -----------------------------------------------------------------------
def _draw_front(ax, lay: _Layout, v: np.ndarray, sc: _Scales, factor: float = 1.0,
                legend: bool = True) -> None:
    """Front view (gear plane, seen from +z): grey undeformed gear, deformed gear on top."""
    from matplotlib.patches import Circle, Polygon

    nb = len(lay.names)
    shift = v[:, 3:5] * sc.translation * factor        # mm
    turn = v[:, 2] * sc.rotation * factor              # rad
    p = nb - 3
    # reference direction of every body's rotation mark
    mark0 = np.full(nb, math.pi / 2)
    if p:
        mark0[3:] = np.arctan2(lay.centres[3:, 1], lay.centres[3:, 0])

    def carrier_pins(deformed: bool):
        pins = lay.centres[3:].copy()
        if deformed:
            pins = pins @ _rot(turn[2]).T + shift[2]
        return pins

    for deformed in (False, True):
        for b in range(nb):
            kind = lay.kinds[b]
            st = BODY_STYLES[kind]
            colour = st["color"] if deformed else _GREY
            lw = st["linewidth"] if deformed else 1.0
            centre = lay.centres[b] + (shift[b] if deformed else 0.0)
            if kind == "carrier":
                centre = shift[2] if deformed else np.zeros(2)
            gid = f"{'body' if deformed else 'outline'}:{lay.names[b]}"
            ax.add_patch(Circle(tuple(centre), lay.radii[b], fill=False, edgecolor=colour,
                                linewidth=lw, linestyle=st["linestyle"], gid=gid,
                                zorder=3 if deformed else 1))
            a = mark0[b] + (turn[b] if deformed else 0.0)
            direction = np.array([math.cos(a), math.sin(a)])
            if kind == "ring":   # a tick across the rim
                seg = np.array([centre + 0.88 * lay.radii[b] * direction,
                                centre + 1.1 * lay.radii[b] * direction])
            elif kind == "carrier":   # a spoke to pin 1 (drawn with the polygon below)
                continue
            else:
                seg = np.array([centre, centre + lay.radii[b] * direction])
            ax.plot(seg[:, 0], seg[:, 1], color=colour, linewidth=lw,
                    solid_capstyle="round", zorder=3 if deformed else 1,
                    gid=f"{'mark' if deformed else 'outline-mark'}:{lay.names[b]}")
            if kind != "ring":
                ax.plot(*centre, marker="+" if deformed else ".", color=colour,
                        markersize=6 if deformed else 3, zorder=4 if deformed else 1)
        if p:
            pins = carrier_pins(deformed)
            st = BODY_STYLES["carrier"]
            colour = st["color"] if deformed else _GREY
            c0 = shift[2] if deformed else np.zeros(2)
            if p >= 3:
                ax.add_patch(Polygon(pins, closed=True, fill=False, edgecolor=colour,
                                     linewidth=1.0, linestyle="-", alpha=0.8,
                                     zorder=2 if deformed else 1))
            else:
                seg = np.vstack([c0, pins])
                ax.plot(seg[:, 0], seg[:, 1], color=colour, linewidth=1.0)
            ax.plot([c0[0], pins[0, 0]], [c0[1], pins[0, 1]], color=colour,
                    linewidth=st["linewidth"], zorder=2 if deformed else 1,
                    gid=f"{'mark' if deformed else 'outline-mark'}:carrier")
    for i in range(p):
        c = lay.centres[3 + i]
        off = 0.62 * lay.radii[3 + i] * np.array([math.cos(mark0[3 + i] + 2.3),
                                                   math.sin(mark0[3 + i] + 2.3)])
        ax.annotate(f"P{i + 1}", c + off, ha="center", va="center", fontsize=7,
                    color="#444444", zorder=5)
    lim = 1.22 * lay.r_ring
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.tick_params(labelsize=8)
    ax.text(0.02, 0.02, sc.front_text(), transform=ax.transAxes, fontsize=7.5,
            color="#333333", va="bottom")
    if legend:
        ax.legend(handles=_front_handles(lay), loc="upper right", fontsize=7, framealpha=0.9,
                  handlelength=2.2)


def _front_handles(lay: _Layout) -> list:
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=_GREY, lw=1, label="undeformed")]
    handles += [Line2D([], [], label=k, **BODY_STYLES[k]) for k in
                ("sun", "ring", "carrier", "planet") if k in lay.kinds]
    return handles


def _side_handles() -> list:
    from matplotlib.lines import Line2D

    return [Line2D([], [], color=_GREY, lw=4, label="undeformed bar"),
            Line2D([], [], color="k", lw=2.4, label="y-z section (tilt φ about x)"),
            Line2D([], [], color="k", lw=1.6, ls="--", label="x-z section (tilt θ about y)")]


def _station_pitch(lay: _Layout) -> float:
    return 0.62 * lay.r_ring


def _side_aspect(lay: _Layout) -> float:
    """Width / height of the side view's data box."""
    nb = len(lay.names)
    span = (nb - 1 + 1.5) * _station_pitch(lay) + float(np.ptp(lay.axial))
    return span / (2.44 * lay.r_ring)


def _draw_side(ax, lay: _Layout, v: np.ndarray, sc: _Scales, factor: float = 1.0,
               legend: bool = True) -> None:
    """Side view: each body as a bar (its diameter) at its axial station, shifted by z, tilted.

    Solid bar: the section through the y-z plane (tilt phi about x: dz = phi y);
    dashed bar: the section through the x-z plane (tilt theta about y: dz = -theta x).
    The gear axis runs left to right; bodies sit at separate stations (sun, ring,
    carrier, planets) plus their axial position (mass centre).
    """
    nb = len(lay.names)
    pitch = _station_pitch(lay)
    z = v[:, 5] * sc.axial * factor
    phi = v[:, 0] * sc.tilt * factor
    theta = v[:, 1] * sc.tilt * factor
    half = lay.radii
    x0 = np.arange(nb) * pitch + lay.axial
    for b in range(nb):
        kind = lay.kinds[b]
        st = BODY_STYLES[kind]
        h = half[b]
        ax.plot([x0[b], x0[b]], [-h, h], color=_GREY, linewidth=4.5, solid_capstyle="butt",
                zorder=1, gid=f"outline-bar:{lay.names[b]}")
        for angle, ls, lw, tag in ((phi[b], "-", 2.4, "phi"), (-theta[b], "--", 1.6, "theta")):
            xc = x0[b] + z[b]
            dx, dy = h * math.sin(angle), h * math.cos(angle)
            ax.plot([xc - dx, xc + dx], [-dy, dy], color=st["color"], linestyle=ls,
                    linewidth=lw, zorder=3, gid=f"bar-{tag}:{lay.names[b]}")
        ax.plot(x0[b] + z[b], 0.0, marker="+", color=st["color"], markersize=6, zorder=4)
    labels = ["sun", "ring", "carrier"] + [f"P{i + 1}" for i in range(nb - 3)]
    ax.set_xticks(x0)
    ax.set_xticklabels(labels, fontsize=8)
    ax.set_xlim(x0.min() - 0.75 * pitch, x0.max() + 0.75 * pitch)
    ax.set_ylim(-1.22 * lay.r_ring, 1.22 * lay.r_ring)
    ax.set_aspect("equal")
    ax.set_xlabel("body at its axial station (axial direction z →)")
    ax.set_ylabel("radial extent (mm)")
    ax.tick_params(axis="y", labelsize=8)
    ax.text(0.02, 0.02, sc.side_text(), transform=ax.transAxes, fontsize=7.5,
            color="#333333", va="bottom")
    if legend:
        ax.legend(handles=_side_handles(), loc="upper right", fontsize=7, framealpha=0.9)


def _group_title(modes, members: np.ndarray, shown: int) -> str:
    i0 = int(members[0])
    f = float(modes.frequencies_hz[i0])
    t = modes.types[i0]
    mult = int(modes.multiplicity[i0])
    which = (f"Mode {i0 + 1}" if len(members) == 1
             else f"Modes {members[0] + 1}-{members[-1] + 1}")
    text = f"{which}: {_fmt_hz(f)}, {_label(t)}, multiplicity {mult}"
    if len(members) > 1:
        text += " (canonical basis" + (f", first {shown} of {len(members)} shown)" if shown < len(members) else ")")
    return text


def _mode_index(modes, index) -> int:
    """A 0-based mode index (negative counts from the end), or IndexError naming it."""
    n = len(modes)
    if not -n <= int(index) < n:
        raise IndexError(f"index: must be in [0, {n - 1}] (0-based), got {index}")
    return int(index) % n


def plot_mode(modes, index: int, ax=None, *, group: bool = True, max_rows: int = 4,
              figsize=None):
    """Mode shape of mode `index` (0-based, as in `modes.frequencies_hz`): a Figure.

    Each row is one mode: front view (gear plane) and side view (tilt, axial
    motion). With ``group=True`` a degenerate group is drawn whole: a
    translational-tilting pair gives two rows, a planet-mode group its
    canonical basis (at most `max_rows` rows). The title gives the frequency,
    type and multiplicity; the magnification factors are written in each view.

    ax: None (new figure), one Axes (front view of mode `index` only), or a pair
    of Axes (front and side view of mode `index` only).
    """
    gear = modes.gear
    lay = _layout(gear)
    index = _mode_index(modes, index)
    members = mode_group(modes, index) if group and ax is None else np.array([index])
    shown = members[:max(1, int(max_rows))]
    vs = [_global_dofs(gear, modes.shapes[:, i]) for i in shown]
    sc = _scales(gear, lay, vs, _station_pitch(lay))
    if ax is not None:
        axes = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        axes = list(np.ravel(axes))
        fig = axes[0].figure
        _draw_front(axes[0], lay, vs[0], sc)
        axes[0].set_title(f"mode {index + 1}: {_fmt_hz(modes.frequencies_hz[index])}, "
                          f"{_style(modes.types[index])['short']}", fontsize=9)
        if len(axes) > 1:
            _draw_side(axes[1], lay, vs[0], sc)
        return fig
    rows = len(shown)
    fig = _two_view_figure(lay, rows, figsize)
    axes = fig.axes
    for r, (i, v) in enumerate(zip(shown, vs)):
        a_front, a_side = axes[2 * r], axes[2 * r + 1]
        _draw_front(a_front, lay, v, sc, legend=False)
        _draw_side(a_side, lay, v, sc, legend=False)
        member = f" (basis vector {r + 1} of {len(members)})" if len(members) > 1 else ""
        a_front.set_title(f"mode {i + 1}{member}: front view", fontsize=9)
        a_side.set_title(f"mode {i + 1}{member}: side view", fontsize=9)
    fig.suptitle(_group_title(modes, members, rows), fontsize=11)
    _finish_two_view(fig, lay, rows)
    return fig


_ROW_HEIGHT = 3.9      # inches per row of views
_LEGEND_HEIGHT = 0.45  # inches for the figure legend
_TITLE_HEIGHT = 0.32   # inches for the figure title


def _two_view_figure(lay: _Layout, rows: int, figsize=None):
    """A figure with `rows` rows of (front, side) axes sized for equal-aspect data."""
    aspect = _side_aspect(lay)
    h = _ROW_HEIGHT
    if figsize is None:
        figsize = (h * (1.0 + aspect) + 1.5, h * rows + _LEGEND_HEIGHT + _TITLE_HEIGHT)
    fig = _new_figure(figsize)
    grid = fig.add_gridspec(rows, 2, width_ratios=[1.0, aspect])
    for r in range(rows):
        fig.add_subplot(grid[r, 0])
        fig.add_subplot(grid[r, 1])
    return fig


def _finish_two_view(fig, lay: _Layout, rows: int) -> None:
    height = fig.get_figheight()
    bottom = _LEGEND_HEIGHT / height
    top = 1.0 - _TITLE_HEIGHT / height
    fig.legend(handles=_front_handles(lay) + _side_handles(), loc="lower center",
               ncol=8, fontsize=8, frameon=False, handlelength=2.4)
    fig.tight_layout(rect=(0, bottom, 1, top), h_pad=1.2, w_pad=1.5)


# ---- animation ---------------------------------------------------------------------------
def animate_mode(modes, index: int, path, frames: int = 24, fps: int = 12, dpi: int = 90):
    """Write a GIF of mode `index` (0-based) oscillating: front and side view, one cycle.

    Needs Pillow (it comes with matplotlib); raises ImportError with a clear
    message if it is missing. Returns the path written.
    """
    try:
        import PIL  # noqa: F401
        from matplotlib.animation import FuncAnimation, PillowWriter
    except ImportError as exc:
        raise ImportError("animate_mode needs Pillow to write GIFs: pip install pillow") from exc
    frames = int(frames)
    if frames < 2:
        raise ValueError(f"frames: must be >= 2, got {frames}")
    gear = modes.gear
    lay = _layout(gear)
    index = _mode_index(modes, index)
    v = _global_dofs(gear, modes.shapes[:, index])
    sc = _scales(gear, lay, [v], _station_pitch(lay))
    fig = _two_view_figure(lay, 1)
    a_front, a_side = fig.axes
    title = (f"Mode {index + 1}: {_fmt_hz(modes.frequencies_hz[index])}, "
             f"{_label(modes.types[index])}, multiplicity {int(modes.multiplicity[index])}")

    def draw(k):
        s = math.sin(2 * math.pi * k / frames)
        for a in (a_front, a_side):
            a.clear()
        _draw_front(a_front, lay, v, sc, factor=s, legend=False)
        _draw_side(a_side, lay, v, sc, factor=s, legend=False)
        a_front.set_title("front view", fontsize=9)
        a_side.set_title("side view", fontsize=9)
        return []

    fig.suptitle(title, fontsize=11)
    draw(frames // 4)  # full amplitude while the layout is fixed
    _finish_two_view(fig, lay, 1)
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    path = Path(path)
    anim.save(str(path), writer=PillowWriter(fps=fps), dpi=dpi)
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return path


# ---- spectrum ----------------------------------------------------------------------------
def plot_spectrum(modes, ax=None, max_hz: float | None = None, *, xscale: str = "auto"):
    """Natural frequencies as stems, one lane per mode type: a Figure.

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
    groups = degenerate_groups(modes.eigenvalues, getattr(modes, "rtol", 1e-8))
    firsts = [int(g[0]) for g in groups if max_hz is None or f[g[0]] <= max_hz]
    if ax is None:
        fig = _new_figure((10.5, 4.0))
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
        st = _style(lane_type)
        mixed = modes.types[i] == "mixed"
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
    ax.set_yticklabels([_style(t)["short"] for t in lanes])
    for t in lanes:
        ax.axhline(lane_of[t], color="#CCCCCC", linewidth=0.8, zorder=0)
    ax.set_xlabel("natural frequency (Hz)")
    ax.set_ylabel("mode type")
    n_zero = sum(int(modes.multiplicity[i]) for i in firsts if f[i] <= 0)
    gear = modes.gear
    name = gear.to_dict().get("name", "gear")
    limit = f" up to {max_hz:g} Hz" if max_hz is not None else ""
    count = sum(int(modes.multiplicity[i]) for i in firsts)
    ax.set_title(f"Natural frequencies of {name}: {gear.planets} planets, {count} modes{limit}",
                 fontsize=10)
    if n_zero and xscale == "log":
        ax.text(0.01, 0.98, f"{n_zero} rigid-body mode(s) at 0 Hz not shown",
                transform=ax.transAxes, fontsize=8, va="top")
    ax.grid(True, which="major", axis="x", color="#E2E2E2", linewidth=0.6)
    handles = [Line2D([], [], color=_style(t)["color"], linestyle=_style(t)["linestyle"],
                      marker=_style(t)["marker"], markeredgecolor="k", markeredgewidth=0.5,
                      label=_label(t)) for t in lanes]
    if any_mixed:
        handles.append(Line2D([], [], color="#555555", marker="o", linestyle="none",
                              markerfacecolor="white", label="hollow: mixed (purity below threshold)"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              title="mode type\n(xn: multiplicity n)", title_fontsize=8, frameon=False)
    if own:
        fig.tight_layout()
    return fig


# ---- studies -----------------------------------------------------------------------------
# Written against planetmodes.montecarlo.MonteCarloResult and planetmodes.sweep.SweepResult:
# tracked frequencies (column j = nominal / first-point mode j), type codes 0 RA, 1 TT, 2 P.
_CODE_NAMES = list(TYPES) + ["mixed"]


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
        fig = _new_figure(figsize)
        return fig, fig.add_subplot(1, 1, 1)
    return ax.figure, ax


def _unit(path: str) -> str:
    """Unit of a config field from its parameter path ("" when unknown)."""
    from .config import _COMMENTS

    field = path.partition("@")[0].rsplit(".", 1)[-1]
    if field.endswith("_deg"):
        return "deg"
    unit = _COMMENTS.get(field, "").split(",", 1)[0].strip()
    return unit if len(unit.split()) <= 2 else ""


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
            st = _style(types[idx[k]])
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
    hatches = {"rotational-axial": "", "translational-tilting": "//", "planet": "..", "mixed": "xx"}
    handles = [Patch(facecolor=_style(t)["color"], alpha=0.55, edgecolor="k", label=_label(t),
                     hatch=hatches.get(t, "")) for t in present]
    if data:
        for body, k in zip(parts["bodies"], pos):
            body.set_hatch(hatches.get(types[idx[k]], ""))
    handles.append(Line2D([], [], color="k", lw=0.9, label="nominal frequency"))
    ax.legend(handles=handles, fontsize=8, loc="best")
    ax.set_xticks(range(len(idx)))
    ax.set_xticklabels([f"{i + 1}\n{nominal[i]:.0f} Hz\n{_style(types[i])['short']}" for i in idx],
                       fontsize=7)
    ax.set_xlim(-0.6, len(idx) - 0.4)
    ax.set_xlabel("tracked mode (nominal frequency, type)")
    ax.set_ylabel("deviation from the nominal frequency (%)")
    ax.set_title(f"Monte Carlo: frequency scatter of {freq.shape[0]} accepted samples", fontsize=10)
    ax.grid(True, axis="y", color="#DDDDDD", linewidth=0.6)
    fig.tight_layout()
    return fig


def _nominal_parameters(res) -> np.ndarray:
    """Nominal value of each parameter column of a Monte Carlo result (config units)."""
    from .gear import PlanetaryGear
    from .paths import nominal_value, resolve_path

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
                label=f"modes {g[0]}-{g[-1]}, {_style(types[g[0] - 1])['short']}, "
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
    ax.set_xlabel("perturbation size: norm of the relative parameter deviations ||Δp/p₀||")
    ax.set_ylabel("relative splitting (f_max - f_min) / f_nominal")
    ax.set_title(f"Splitting of degenerate T-T pairs ({x.size} samples)", fontsize=10)
    ax.grid(True, which="major", color="#DDDDDD", linewidth=0.6)
    fig.tight_layout()
    return fig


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
    ax.set_xticklabels([f"{i + 1}\n{nominal[i]:.0f}\n{_style(types[i])['short']}" for i in idx],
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
        return "mixed"
    return _CODE_NAMES[int(np.bincount(codes, minlength=len(_CODE_NAMES)).argmax())]


def plot_sweep(res, ax=None, modes=None, max_hz: float | None = None):
    """Tracked natural frequencies vs the swept parameter, coloured and styled by type;
    veering regions shaded, crossings marked.

    modes: 0-based indices of the tracked modes (those of the first point) to draw;
    default all below `max_hz`, else the lowest 12. A two-parameter sweep is drawn
    against the first path, one panel per value of the second (at most 6)."""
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
    if len(shape) == 2:
        cols = np.unique(np.linspace(0, shape[1] - 1, min(6, shape[1])).round().astype(int))
        panels = [(np.ravel_multi_index((np.arange(shape[0]), np.full(shape[0], c)), shape),
                   f"{paths[1]} = {values[np.ravel_multi_index((0, c), shape), 1]:.4g}") for c in cols]
    else:
        panels = [(np.arange(freq.shape[0]), None)]
    if ax is None:
        fig = _new_figure((min(16.0, 5.2 * len(panels) + 3.0) if len(panels) > 1 else 8.8, 5.4))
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
            st = _style(t)
            a.plot(x, freq[rows, i], color=st["color"], linestyle=st["linestyle"],
                   marker=st["marker"], markevery=max(1, len(x) // 8), markersize=4, linewidth=1.4,
                   gid=f"mode:{i}")
            seen[t] = st
        if subtitle is None:   # events are found on 1-D sweeps
            for ev in getattr(res, "veering", []) or []:
                pair = [int(m) - 1 for m in ev.get("modes", [])]
                if pair and not set(pair) & set(modes):
                    continue
                k = int(ev.get("point", np.argmin(np.abs(x - ev.get("value", x[0])))))
                if ev.get("kind") == "crossing":
                    cross_any = True
                    ys = [freq[k, m] for m in pair if m in modes]
                    a.plot([x[k]] * len(ys), ys, linestyle="none", marker="x", color="k",
                           markersize=7, zorder=5)
                else:
                    veer_any = True
                    lo, hi = x[max(0, k - 1)], x[min(len(x) - 1, k + 1)]
                    a.axvspan(lo, hi, color="#F0E442", alpha=0.45, linewidth=0, zorder=0)
        if x.size and np.all(x > 0) and x.max() / x.min() > 9.99:
            a.set_xscale("log")
        unit = _unit(paths[0])
        a.set_xlabel(f"{paths[0]}" + (f" ({unit})" if unit else ""))
        a.grid(True, color="#DDDDDD", linewidth=0.6)
        if subtitle:
            a.set_title(subtitle, fontsize=9)
    axes[0].set_ylabel("natural frequency (Hz)")
    handles = [Line2D([], [], color=st["color"], linestyle=st["linestyle"], marker=st["marker"],
                      markersize=4, label=_label(t))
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
