"""Mode-shape figures and animations, after Eritenel & Parker (2009), Figs. 3-6.

A front view (the gear plane, seen along the axis) with the undeformed gear in
light grey and the deformed gear drawn over it, and a side view for tilt and
axial motion. Mode shapes are M-normalized, so only relative amplitudes mean
something; each kind of motion is magnified by its own factor and the factors
are written on the figure:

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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..classify import degenerate_groups
from ..schema import BETA, BODY_TABLES, CENTRAL_MEMBERS, GROUP_RTOL, PHI, THETA, X, Y, Z
from .common import BODY_STYLES, GREY, close_figure, fmt_hz, new_figure, type_label, type_style

__all__ = ["mode_group", "plot_mode", "animate_mode", "MAGNIFICATION_NOTE"]

_FRONT_TRANSLATION = 0.12   # largest in-plane translation drawn as this fraction of r_ring
_SIDE_TRANSLATION = 0.25    # largest axial translation drawn as this fraction of the station pitch
_MAX_ROTATION = math.radians(25.0)   # largest rotation beta drawn as this angle
_MAX_TILT = math.radians(20.0)       # largest tilt drawn as this angle
_NEGLIGIBLE = 1e-6          # a kind of motion below this (relative, energy-weighted) is not drawn
_MM = 1e3
MAGNIFICATION_NOTE = ("Shapes are mass-normalized (q^T M q = 1). Each kind of motion is drawn "
                      "magnified by the factor written in its view (drawn mm or rad per modal "
                      "unit); 0 (none): that motion is negligible and not drawn.")
"""The note under a mode-shape figure that says what the magnification factors mean."""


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
        kinds=list(CENTRAL_MEMBERS) + ["planet"] * p,
        centres=centres, radii=radii,
        axial=np.array([body["mass_center"] for body in b]) * _MM,
        alpha=np.array(rg.alpha), r_ring=float(radii[1]),
    )


def _global_dofs(gear, q) -> np.ndarray:
    """Mode vector q (n,) as (nb, 6) with every planet's DOFs turned into the global frame."""
    v = np.array(q, dtype=float).reshape(gear.planets + 3, 6)
    for i, a in enumerate(gear.planet_angles_rad):
        r = _rot(a)
        v[3 + i, [PHI, THETA]] = r @ v[3 + i, [PHI, THETA]]   # rotation vector
        v[3 + i, [X, Y]] = r @ v[3 + i, [X, Y]]               # translation
    return v


@dataclass(frozen=True)
class _Scales:
    translation: float     # front view, in-plane translations -> mm
    rotation: float        # front view, beta -> drawn rad
    axial: float           # side view, z -> mm
    tilt: float            # side view, phi/theta -> drawn rad

    def front_text(self) -> str:
        return (f"translations x {_sci(self.translation)}, rotations x {_sci(self.rotation)}\n"
                "(magnifications of the mass-normalized shape)")

    def side_text(self) -> str:
        return (f"axial x {_sci(self.axial)}, tilts x {_sci(self.tilt)}\n"
                "(magnifications of the mass-normalized shape)")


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
        translation=factor([X, Y], _FRONT_TRANSLATION * lay.r_ring, _MM) * _MM,
        rotation=factor([BETA], _MAX_ROTATION, 1.0),
        axial=factor([Z], _SIDE_TRANSLATION * station_pitch, _MM) * _MM,
        tilt=factor([PHI, THETA], _MAX_TILT, 1.0),
    )


def mode_group(modes, index: int) -> np.ndarray:
    """0-based indices of the degenerate group that contains mode `index` (0-based)."""
    n = len(modes)
    if not -n <= index < n:
        raise IndexError(f"index: must be in [0, {n - 1}], got {index}")
    index %= n
    for g in degenerate_groups(modes.eigenvalues, getattr(modes, "rtol", GROUP_RTOL)):
        if index in g:
            return np.asarray(g, dtype=int)
    return np.array([index])  # pragma: no cover


# ---- the two views -----------------------------------------------------------------------
def _draw_front(ax, lay: _Layout, v: np.ndarray, sc: _Scales, factor: float = 1.0,
                legend: bool = True) -> None:
    """Front view (gear plane, seen from +z): grey undeformed gear, deformed gear on top."""
    from matplotlib.patches import Circle, Polygon

    nb = len(lay.names)
    shift = v[:, [X, Y]] * sc.translation * factor     # mm
    turn = v[:, BETA] * sc.rotation * factor           # rad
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
            colour = st["color"] if deformed else GREY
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
            colour = st["color"] if deformed else GREY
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

    handles = [Line2D([], [], color=GREY, lw=1, label="undeformed")]
    handles += [Line2D([], [], label=k, **BODY_STYLES[k]) for k in
                BODY_TABLES if k in lay.kinds]
    return handles


def _side_handles() -> list:
    from matplotlib.lines import Line2D

    return [Line2D([], [], color=GREY, lw=4, label="undeformed bar"),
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
    z = v[:, Z] * sc.axial * factor
    phi = v[:, PHI] * sc.tilt * factor
    theta = v[:, THETA] * sc.tilt * factor
    half = lay.radii
    x0 = np.arange(nb) * pitch + lay.axial
    for b in range(nb):
        kind = lay.kinds[b]
        st = BODY_STYLES[kind]
        h = half[b]
        ax.plot([x0[b], x0[b]], [-h, h], color=GREY, linewidth=4.5, solid_capstyle="butt",
                zorder=1, gid=f"outline-bar:{lay.names[b]}")
        for angle, ls, lw, tag in ((phi[b], "-", 2.4, "phi"), (-theta[b], "--", 1.6, "theta")):
            xc = x0[b] + z[b]
            dx, dy = h * math.sin(angle), h * math.cos(angle)
            ax.plot([xc - dx, xc + dx], [-dy, dy], color=st["color"], linestyle=ls,
                    linewidth=lw, zorder=3, gid=f"bar-{tag}:{lay.names[b]}")
        ax.plot(x0[b] + z[b], 0.0, marker="+", color=st["color"], markersize=6, zorder=4)
    labels = list(CENTRAL_MEMBERS) + [f"P{i + 1}" for i in range(nb - 3)]
    ax.set_xticks(x0)
    ax.set_xticklabels(labels, fontsize=8)
    ax.set_xlim(x0.min() - 0.75 * pitch, x0.max() + 0.75 * pitch)
    ax.set_ylim(-1.22 * lay.r_ring, 1.22 * lay.r_ring)
    ax.set_aspect("equal")
    ax.set_xlabel("bodies side by side, each bar a diameter (axial motion z →)")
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
    text = f"{which}: {fmt_hz(f)}, {type_label(t)}, multiplicity {mult}"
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
        axes[0].set_title(f"mode {index + 1}: {fmt_hz(modes.frequencies_hz[index])}, "
                          f"{type_style(modes.types[index])['short']}", fontsize=9)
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
_LEGEND_HEIGHT = 0.7   # inches for the figure legend and its note
_TITLE_HEIGHT = 0.32   # inches for the figure title


def _two_view_figure(lay: _Layout, rows: int, figsize=None):
    """A figure with `rows` rows of (front, side) axes sized for equal-aspect data."""
    aspect = _side_aspect(lay)
    h = _ROW_HEIGHT
    if figsize is None:
        figsize = (h * (1.0 + aspect) + 1.5, h * rows + _LEGEND_HEIGHT + _TITLE_HEIGHT)
    fig = new_figure(figsize)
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
               ncol=8, fontsize=8, frameon=False, handlelength=2.4, title_fontsize=7.5,
               title=MAGNIFICATION_NOTE)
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
    from ..config import integer
    from ..schema import MAX_DPI, MAX_FRAMES

    frames = integer(frames, "frames", 2, MAX_FRAMES)
    fps = integer(fps, "fps", 1, 1000)
    dpi = integer(dpi, "dpi", 1, MAX_DPI)
    gear = modes.gear
    lay = _layout(gear)
    index = _mode_index(modes, index)
    v = _global_dofs(gear, modes.shapes[:, index])
    sc = _scales(gear, lay, [v], _station_pitch(lay))
    fig = _two_view_figure(lay, 1)
    a_front, a_side = fig.axes
    title = (f"Mode {index + 1}: {fmt_hz(modes.frequencies_hz[index])}, "
             f"{type_label(modes.types[index])}, multiplicity {int(modes.multiplicity[index])}")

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
    close_figure(fig)
    return path
