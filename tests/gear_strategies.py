"""Hypothesis strategies for random, physical gear configs (shared by the tests)."""

from __future__ import annotations

import copy
import math

from hypothesis import strategies as st

from planetmodes.examples import eritenel_parker_2009_config


def _scale(draw, lo=0.5, hi=2.0):
    return draw(st.floats(lo, hi))


@st.composite
def bearings(draw, max_count=3, planet=False):
    n = draw(st.integers(0 if not planet else 1, max_count))
    out = []
    for _ in range(n):
        out.append({
            "axial_position": draw(st.floats(-0.05, 0.05)),
            "radial": draw(st.floats(1e7, 1e9)),
            "axial": draw(st.floats(1e7, 1e9)),
            "tilt": draw(st.floats(1e5, 1e8)),
            "torsional": draw(st.sampled_from([0.0, 1e6, 9e10])),
        })
    return out


def _clear_planets(cfg, margin=1.02):
    """Widen the sun (and the ring with it) until no two pitch circles intersect: planet
    centres at (r_s + r_p) / cos(Phi_sp) need 2 (r_s + r_p) sin(gap / 2) >= 2 r_p for the
    smallest gap between two planets (the overlap rule of planetmodes.overlap)."""
    angles = sorted(a % 360.0 for a in cfg["planet_angles_deg"])
    if len(angles) < 2:
        return
    gaps = [b - a for a, b in zip(angles, angles[1:])] + [360.0 - angles[-1] + angles[0]]
    r_p = cfg["planet"]["base_radius"]
    need = margin * (r_p / math.sin(math.radians(min(gaps)) / 2) - r_p)
    if cfg["sun"]["base_radius"] < need:
        grow = need - cfg["sun"]["base_radius"]
        cfg["sun"]["base_radius"] += grow
        cfg["ring"]["base_radius"] += grow


@st.composite
def gear_configs(draw, min_planets=1, max_planets=12, tuned=False, equal_spacing=False,
                 overrides=True):
    """A random gear: planet count, angles, e, c, bearings and per-planet overrides."""
    p = draw(st.integers(min_planets, max_planets))
    # the Table 1 gear fits 7 planets; more get a wider sun below (planets must not overlap)
    cfg = eritenel_parker_2009_config(planets=min(p, 7))
    cfg["planets"] = p
    del cfg["planet_angles_deg"]
    for body in ("sun", "ring", "carrier", "planet"):
        b = cfg[body]
        for key in ("mass", "tilt_inertia", "polar_inertia"):
            b[key] *= _scale(draw)
        b["mass_center"] = draw(st.floats(-0.01, 0.01))
        b["bearings"] = draw(bearings(planet=(body == "planet")))
    # keep radii consistent (r_r = r_s + 2 r_p) most of the time, not always
    cfg["sun"]["base_radius"] = draw(st.floats(0.01, 0.05))
    cfg["planet"]["base_radius"] = draw(st.floats(0.008, 0.03))
    cfg["ring"]["base_radius"] = cfg["sun"]["base_radius"] + 2 * cfg["planet"]["base_radius"]
    if not tuned and draw(st.booleans()):
        cfg["ring"]["base_radius"] *= _scale(draw, 0.95, 1.05)
    cfg["helix_angle_deg"] = draw(st.floats(-35.0, 35.0))
    phi = draw(st.floats(15.0, 25.0))
    cfg["sun_pressure_angle_deg"] = phi
    cfg["ring_pressure_angle_deg"] = phi if tuned else draw(st.floats(15.0, 25.0))
    for mesh in ("sun_mesh", "ring_mesh"):
        m = cfg[mesh]
        m["stiffness"] *= _scale(draw)
        m["tilt_stiffness"] *= _scale(draw)
        m["stiffness_center"] = draw(st.floats(-0.01, 0.01))
    offset = draw(st.floats(0.0, 360.0))
    if equal_spacing:
        cfg["planet_angles_deg"] = [offset + 360.0 * i / p for i in range(p)]
    else:
        jitter = [draw(st.floats(-10.0, 10.0)) for _ in range(p)]
        cfg["planet_angles_deg"] = [offset + 360.0 * i / p + (j if p > 1 else 0.0) * min(1.0, 18.0 / p)
                                    for i, j in enumerate(jitter)]
    _clear_planets(cfg)
    if overrides and not tuned and p > 1:
        chosen = draw(st.sets(st.integers(1, p), max_size=min(p, 3)))
        ovs = []
        for i in sorted(chosen):
            ov = {"planet": i, "mass": cfg["planet"]["mass"] * _scale(draw, 0.8, 1.2),
                  "sun_mesh": {"stiffness": cfg["sun_mesh"]["stiffness"] * _scale(draw, 0.8, 1.2)},
                  "ring_mesh": {"stiffness_center": draw(st.floats(-0.01, 0.01))}}
            if draw(st.booleans()):
                ov["bearings"] = draw(bearings(planet=True))
            ovs.append(ov)
        cfg["planet_overrides"] = ovs
    return copy.deepcopy(cfg)


def diverging_planet_config() -> dict:
    """The Table 1 gear with three planets, sun and ring held, the ring meshes removed
    (stiffness 1e-9) and the planets on weak radial bearings: stiff along the sun mesh's
    line of action only, so the carrier frame's centrifugal softening makes K - C
    indefinite between two critical speeds (a divergence)."""
    cfg = eritenel_parker_2009_config(planets=3)
    for body in ("sun", "ring"):
        cfg[body]["fixed"] = True
    cfg["ring_mesh"]["stiffness"] = cfg["ring_mesh"]["tilt_stiffness"] = 1e-9
    for b in cfg["planet"]["bearings"]:
        b["radial"] = 1e5
    return cfg
