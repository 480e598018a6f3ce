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
    from matplotlib.lines import Line2D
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
        handles = [Line2D([], [], color=_GREY, lw=1, label="undeformed")]
        handles += [Line2D([], [], label=k, **BODY_STYLES[k]) for k in
                    ("sun", "ring", "carrier", "planet") if k in lay.kinds]
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9,
                  handlelength=2.2)


def _station_pitch(lay: _Layout) -> float:
    return 0.8 * lay.r_ring


def _draw_side(ax, lay: _Layout, v: np.ndarray, sc: _Scales, factor: float = 1.0,
               legend: bool = True) -> None:
    """Side view: each body as a bar (its diameter) at its axial station, shifted by z, tilted.

    Solid bar: the section through the y-z plane (tilt phi about x: dz = phi y);
    dashed bar: the section through the x-z plane (tilt theta about y: dz = -theta x).
    The gear axis runs left to right; bodies sit at separate stations (sun, ring,
    carrier, planets) plus their axial position (mass centre).
    """
    from matplotlib.lines import Line2D

    nb = len(lay.names)
    pitch = _station_pitch(lay)
    z = v[:, 5] * sc.axial * factor
    phi = v[:, 0] * sc.tilt * factor
    theta = v[:, 1] * sc.tilt * factor
    half = np.where(np.array(lay.kinds) == "carrier", lay.radii, lay.radii)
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
    ax.set_xlim(x0[0] - 0.75 * pitch, x0[-1] + 0.75 * pitch)
    ax.set_ylim(-1.22 * lay.r_ring, 1.22 * lay.r_ring)
    ax.set_aspect("equal")
    ax.set_xlabel("body at its axial station (axial direction z →)")
    ax.set_ylabel("radial extent (mm)")
    ax.tick_params(axis="y", labelsize=8)
    ax.text(0.02, 0.02, sc.side_text(), transform=ax.transAxes, fontsize=7.5,
            color="#333333", va="bottom")
    if legend:
        handles = [Line2D([], [], color=_GREY, lw=4, label="undeformed"),
                   Line2D([], [], color="k", lw=2.4, label="y-z section (tilt φ about x)"),
                   Line2D([], [], color="k", lw=1.6, ls="--", label="x-z section (tilt θ about y)")]
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)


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
    n = len(modes)
    if not -n <= int(index) < n:
        raise IndexError(f"index: must be in [0, {n - 1}] (0-based), got {index}")
    index = int(index) % n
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
    width_ratios = [1.0, 1.35 * (len(lay.names) * 0.8 + 0.7) / 2.44]
    if figsize is None:
        figsize = (4.6 * (1 + width_ratios[1]), 4.3 * rows + 0.6)
    fig = _new_figure(figsize)
    grid = fig.add_gridspec(rows, 2, width_ratios=width_ratios)
    for r, (i, v) in enumerate(zip(shown, vs)):
        a_front = fig.add_subplot(grid[r, 0])
        a_side = fig.add_subplot(grid[r, 1])
        _draw_front(a_front, lay, v, sc, legend=(r == 0))
        _draw_side(a_side, lay, v, sc, legend=(r == 0))
        member = f" (basis vector {r + 1} of {len(members)})" if len(members) > 1 else ""
        a_front.set_title(f"mode {i + 1}{member}: front view", fontsize=9)
        a_side.set_title(f"mode {i + 1}: side view", fontsize=9)
    fig.suptitle(_group_title(modes, members, rows), fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97 if rows > 1 else 0.95))
    return fig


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
    n = len(modes)
    if not -n <= int(index) < n:
        raise IndexError(f"index: must be in [0, {n - 1}] (0-based), got {index}")
    index = int(index) % n
    v = _global_dofs(gear, modes.shapes[:, index])
    sc = _scales(gear, lay, [v], _station_pitch(lay))
    fig = _new_figure((11.5, 4.8))
    grid = fig.add_gridspec(1, 2, width_ratios=[1.0, 1.3])
    a_front, a_side = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    title = (f"Mode {index + 1}: {_fmt_hz(modes.frequencies_hz[index])}, "
             f"{_label(modes.types[index])}, multiplicity {int(modes.multiplicity[index])}")

    def draw(k):
        s = math.sin(2 * math.pi * k / frames)
        for a in (a_front, a_side):
            a.clear()
        _draw_front(a_front, lay, v, sc, factor=s)
        _draw_side(a_side, lay, v, sc, factor=s)
        fig.suptitle(title, fontsize=11)
        return []

    draw(0)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    path = Path(path)
    anim.save(str(path), writer=PillowWriter(fps=fps), dpi=dpi)
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return path


# ---- spectrum ----------------------------------------------------------------------------
def plot_spectrum(modes, ax=None, max_hz: float | None = None, *, xscale: str = "auto"):
    """Natural frequencies as stems coloured (and marked) by type: a Figure.

    One stem per distinct frequency (a degenerate group drawn once), height =
    purity of the mode type; multiplicity > 1 is marked "x2", "x3", ... and by a
    larger marker. Rigid-body (0 Hz) modes are noted, not drawn, on a log axis.
    xscale: "linear", "log" or "auto" (log when the frequencies span more than
    1.5 decades).
    """
    f = np.asarray(modes.frequencies_hz, dtype=float)
    groups = degenerate_groups(modes.eigenvalues, getattr(modes, "rtol", 1e-8))
    firsts = [int(g[0]) for g in groups if max_hz is None or f[g[0]] <= max_hz]
    if ax is None:
        fig = _new_figure((10.0, 4.2))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    pos = [i for i in firsts if f[i] > 0]
    if xscale == "auto":
        xscale = "log" if pos and max(f[pos]) / min(f[pos]) > 10**1.5 else "linear"
    if xscale not in ("linear", "log"):
        raise ValueError(f"xscale: must be 'linear', 'log' or 'auto', got {xscale!r}")
    drawn = pos if xscale == "log" else firsts
    seen = []
    for i in drawn:
        t = modes.types[i]
        st = _style(t)
        mult = int(modes.multiplicity[i])
        y = float(modes.purity[i])
        ax.vlines(f[i], 0.0, y, color=st["color"], linestyle=st["linestyle"], linewidth=1.4)
        label = _label(t) if t not in seen else None
        seen.append(t)
        ax.plot(f[i], y, marker=st["marker"], color=st["color"], linestyle="none",
                markersize=6 + 2.5 * (mult - 1), markeredgecolor="k", markeredgewidth=0.5,
                label=label, zorder=3)
        if mult > 1:
            ax.annotate(f"x{mult}", (f[i], y), xytext=(0, 7), textcoords="offset points",
                        ha="center", fontsize=7, color=st["color"])
    ax.set_xscale(xscale)
    ax.set_ylim(0.0, 1.18)
    ax.set_xlabel("natural frequency (Hz)")
    ax.set_ylabel("type purity (kinetic-energy fraction)")
    n_zero = sum(int(modes.multiplicity[i]) for i in firsts if f[i] <= 0)
    gear = modes.gear
    name = gear.to_dict().get("name", "gear")
    limit = f", up to {max_hz:g} Hz" if max_hz is not None else ""
    ax.set_title(f"Natural frequencies of {name} ({gear.planets} planets, "
                 f"{sum(int(modes.multiplicity[i]) for i in firsts)} modes{limit})", fontsize=10)
    if n_zero and xscale == "log":
        ax.text(0.01, 0.97, f"{n_zero} rigid-body mode(s) at 0 Hz not shown", transform=ax.transAxes,
                fontsize=8, va="top")
    ax.grid(True, which="major", axis="x", color="#DDDDDD", linewidth=0.6)
    ax.legend(loc="lower left", fontsize=8, title="mode type (xn: multiplicity n)",
              title_fontsize=8, framealpha=0.9)
    if ax is not None and fig is not None:
        try:
            fig.tight_layout()
        except Exception:  # pragma: no cover - user-provided layouts
            pass
    return fig


# ---- studies -----------------------------------------------------------------------------
def _type_names(res, n: int) -> list[str]:
    """Nominal type name of each tracked mode of a study result."""
    nominal = getattr(res, "nominal", None)
    if nominal is not None:
        return list(nominal.types)[:n]
    types = getattr(res, "types", None)
    if types is not None:
        t = np.asarray(types)
        if t.ndim == 2 and t.size and np.issubdtype(t.dtype, np.integer):
            names = list(TYPES) + ["mixed"]
            return [names[c] if 0 <= c < len(names) else "mixed" for c in t[0]]
    return ["mixed"] * n


def _default_modes(n: int, modes, limit: int = 10) -> list[int]:
    if modes is None:
        return list(range(min(n, limit)))
    return [int(m) for m in modes]


def plot_study_distributions(res, modes=None, ax=None):
    """Monte Carlo frequency scatter: one violin per tracked mode of the relative deviation
    from the nominal frequency (%), coloured by the nominal type. `modes`: 0-based indices
    (default the lowest ten)."""
    freq = np.asarray(res.frequencies_hz, dtype=float)
    nominal = np.asarray(res.nominal.frequencies_hz, dtype=float)
    idx = _default_modes(freq.shape[1], modes)
    types = _type_names(res, freq.shape[1])
    if ax is None:
        fig = _new_figure((max(6.0, 0.75 * len(idx) + 2.0), 4.4))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    data, pos = [], []
    for k, i in enumerate(idx):
        d = 100.0 * (freq[:, i] - nominal[i]) / nominal[i] if nominal[i] > 0 else freq[:, i] * 0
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
        for key in ("cbars", "cmins", "cmaxes", "cmedians"):
            if key in parts:
                parts[key].set_color("#333333")
                parts[key].set_linewidth(0.8)
    ax.axhline(0.0, color="k", linewidth=0.8, linestyle="-", label="nominal")
    from matplotlib.patches import Patch

    present = [t for t in dict.fromkeys(types[i] for i in idx)]
    handles = [Patch(facecolor=_style(t)["color"], alpha=0.55, edgecolor="k", label=_label(t))
               for t in present]
    ax.legend(handles=handles + [ax.get_lines()[-1]], fontsize=8, loc="best")
    ax.set_xticks(range(len(idx)))
    ax.set_xticklabels([f"{i + 1}\n{nominal[i]:.0f} Hz\n{_style(types[i])['short']}" for i in idx],
                       fontsize=7)
    ax.set_xlabel("tracked mode (nominal frequency, type)")
    ax.set_ylabel("frequency deviation from nominal (%)")
    ax.set_title(f"Monte Carlo: frequency scatter of {freq.shape[0]} samples", fontsize=10)
    ax.grid(True, axis="y", color="#DDDDDD", linewidth=0.6)
    fig.tight_layout()
    return fig


def _relative_parameter_deviation(res) -> np.ndarray:
    """Norm over parameters of the relative deviation of each sample from nominal, (S,)."""
    params = np.asarray(res.parameters, dtype=float)
    nominal = getattr(res, "nominal_parameters", None)
    if nominal is None:
        nominal = np.median(params, axis=0)
    nominal = np.asarray(nominal, dtype=float)
    scale = np.where(np.abs(nominal) > 0, np.abs(nominal), 1.0)
    return np.linalg.norm((params - nominal) / scale, axis=1)


def _tt_pairs(res) -> list[tuple[int, int]]:
    nominal = res.nominal
    pairs = []
    for g in degenerate_groups(nominal.eigenvalues, getattr(nominal, "rtol", 1e-8)):
        if len(g) == 2 and nominal.types[g[0]] == TYPES[1]:
            pairs.append((int(g[0]), int(g[1])))
    return pairs


def plot_pair_splitting(res, ax=None, max_pairs: int = 6):
    """Splitting of the nominal T-T pairs vs the size of each sample's perturbation.

    x: Euclidean norm of the relative parameter deviations of the sample; y: relative
    splitting |f_b - f_a| / mean(f_a, f_b). One marker style per pair (lowest `max_pairs`)."""
    freq = np.asarray(res.frequencies_hz, dtype=float)
    x = _relative_parameter_deviation(res)
    pairs = _tt_pairs(res)[:max_pairs]
    if ax is None:
        fig = _new_figure((7.5, 4.8))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    markers = ["o", "s", "^", "v", "D", "P", "X", "*"]
    import matplotlib as mpl

    cmap = mpl.colormaps["viridis"]
    for k, (a, b) in enumerate(pairs):
        mean = 0.5 * (freq[:, a] + freq[:, b])
        split = np.abs(freq[:, b] - freq[:, a]) / np.where(mean > 0, mean, 1.0)
        f0 = res.nominal.frequencies_hz[a]
        ax.plot(x, split, linestyle="none", marker=markers[k % len(markers)], markersize=3.5,
                alpha=0.6, color=cmap(k / max(1, len(pairs) - 1) * 0.9),
                label=f"modes {a + 1}-{b + 1} ({f0:.0f} Hz)")
    if not pairs:
        ax.text(0.5, 0.5, "no translational-tilting pairs in the nominal gear",
                transform=ax.transAxes, ha="center")
    else:
        ax.legend(fontsize=8, title="T-T pair (nominal)", title_fontsize=8)
        positive = x > 0
        if np.any(positive):
            ax.set_xscale("log")
            ax.set_yscale("log")
    ax.set_xlabel("relative parameter deviation of the sample, ||Δp / p₀||")
    ax.set_ylabel("relative pair splitting |f₂ - f₁| / f̄")
    ax.set_title("Splitting of degenerate T-T pairs under perturbation", fontsize=10)
    ax.grid(True, which="major", color="#DDDDDD", linewidth=0.6)
    fig.tight_layout()
    return fig


def plot_correlation(res, modes=None, ax=None):
    """Pearson correlation between every perturbed parameter (rows) and every tracked
    frequency (columns, default the lowest ten) as a heatmap in [-1, 1]."""
    params = np.asarray(res.parameters, dtype=float)
    freq = np.asarray(res.frequencies_hz, dtype=float)
    idx = _default_modes(freq.shape[1], modes)
    names = [str(s) for s in res.parameter_names]
    corr = np.full((params.shape[1], len(idx)), np.nan)
    for r in range(params.shape[1]):
        for c, i in enumerate(idx):
            a, b = params[:, r], freq[:, i]
            if a.std() > 0 and b.std() > 0:
                corr[r, c] = np.corrcoef(a, b)[0, 1]
    if ax is None:
        fig = _new_figure((max(6.0, 0.62 * len(idx) + 4.0), max(3.0, 0.36 * len(names) + 2.0)))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    im = ax.imshow(np.nan_to_num(corr), cmap="RdBu_r", vmin=-1.0, vmax=1.0, aspect="auto")
    for r in range(corr.shape[0]):
        for c in range(corr.shape[1]):
            val = corr[r, c]
            if np.isfinite(val):
                ax.text(c, r, f"{val:.2f}", ha="center", va="center", fontsize=7,
                        color="white" if abs(val) > 0.6 else "black")
    types = _type_names(res, freq.shape[1])
    nominal = np.asarray(res.nominal.frequencies_hz)
    ax.set_xticks(range(len(idx)))
    ax.set_xticklabels([f"{i + 1}\n{nominal[i]:.0f}\n{_style(types[i])['short']}" for i in idx],
                       fontsize=7)
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels(names, fontsize=7)
    ax.set_xlabel("tracked mode (nominal Hz, type)")
    ax.set_ylabel("perturbed parameter")
    ax.set_title("Parameter-frequency correlation (Pearson)", fontsize=10)
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03)
    cb.set_label("correlation coefficient")
    fig.tight_layout()
    return fig


def _veering_spans(res, x):
    """(lo, hi) spans of the swept variable where modes veer, from `res.veering`."""
    spans = []
    for v in getattr(res, "veering", None) or []:
        lo = hi = None
        if isinstance(v, dict):
            for a, b in (("start", "stop"), ("value_low", "value_high"), ("low", "high"),
                         ("from", "to")):
                if a in v and b in v:
                    lo, hi = float(v[a]), float(v[b])
                    break
            if lo is None and "value" in v:
                lo = hi = float(v["value"])
            if lo is None and "index" in v:
                k = int(v["index"])
                lo, hi = x[max(0, k - 1)], x[min(len(x) - 1, k + 1)]
            if lo is not None and "modes" in v:
                spans.append((min(lo, hi), max(lo, hi), tuple(v["modes"])))
                continue
        if lo is not None:
            spans.append((min(lo, hi), max(lo, hi), ()))
    return spans


def plot_sweep(res, ax=None, modes=None, max_hz: float | None = None):
    """Tracked natural frequencies vs the swept parameter, coloured (and styled) by type,
    veering regions shaded. `modes`: 0-based tracked mode indices (default all below
    `max_hz`, or the lowest 12)."""
    values = np.asarray(res.values, dtype=float)
    x = values if values.ndim == 1 else values[0] if values.shape[0] < values.shape[-1] else values[:, 0]
    freq = np.asarray(res.frequencies_hz, dtype=float)
    n = freq.shape[1]
    if modes is None:
        if max_hz is not None:
            modes = [i for i in range(n) if np.nanmin(freq[:, i]) <= max_hz]
        else:
            modes = list(range(min(n, 12)))
    types_arr = np.asarray(getattr(res, "types", [])) if getattr(res, "types", None) is not None else None
    names = list(TYPES) + ["mixed"]
    if ax is None:
        fig = _new_figure((8.5, 5.2))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    for lo, hi, _m in _veering_spans(res, x):
        if hi == lo:
            hi = lo * 1.02 if lo else 1e-9
        ax.axvspan(lo, hi, color="#F0E442", alpha=0.35, linewidth=0, zorder=0)
    seen = set()
    for i in modes:
        if types_arr is not None and types_arr.ndim == 2 and np.issubdtype(types_arr.dtype, np.integer):
            codes = types_arr[:, i]
            t = names[int(np.bincount(codes[codes >= 0], minlength=4).argmax())] if np.any(codes >= 0) else "mixed"
        elif types_arr is not None and types_arr.ndim == 2:
            vals, counts = np.unique(types_arr[:, i].astype(str), return_counts=True)
            t = str(vals[np.argmax(counts)])
        else:
            t = "mixed"
        st = _style(t)
        ax.plot(x, freq[:, i], color=st["color"], linestyle=st["linestyle"], marker=st["marker"],
                markevery=max(1, len(x) // 8), markersize=4, linewidth=1.4,
                label=_label(t) if t not in seen else None)
        seen.add(t)
    from matplotlib.patches import Patch

    handles, labels = ax.get_legend_handles_labels()
    if _veering_spans(res, x):
        handles.append(Patch(color="#F0E442", alpha=0.35, label="veering region"))
    ax.legend(handles=handles, fontsize=8, loc="best")
    path = getattr(res, "path", None) or getattr(res, "paths", None)
    if isinstance(path, (list, tuple)):
        path = ", ".join(map(str, path))
    ax.set_xlabel(f"{path}" if path else "swept parameter")
    ax.set_ylabel("natural frequency (Hz)")
    if x.size and np.all(x > 0) and x.max() / x.min() > 20:
        ax.set_xscale("log")
    ax.set_title("Parameter sweep: tracked natural frequencies", fontsize=10)
    ax.grid(True, color="#DDDDDD", linewidth=0.6)
    fig.tight_layout()
    return fig
