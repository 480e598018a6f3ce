"""Planets whose pitch circles intersect: refused when a gear is built.

The rule is the batch engine's (`rust/batch.rs`, `planet_overlap`, here through
`_core.planet_overlap`), so a gear that builds is never a sample the engine rejects as
"planets overlap", and the other way round. Planet i's centre sits at radius
(r_s + r_p,i) / cos(Phi_sp) from the axis; planets i and j overlap when their centre
distance is below the sum of their pitch radii (r_p,i + r_p,j) / cos(Phi_sp).

`check_planets(config, counts, params)` raises a `ConfigError` naming
``planet_angles_deg`` (angles given) or ``planets`` (the default equal spacing) and the
two planets; `max_equally_spaced_planets(config)` is the largest planet count of a gear
whose identical planets are equally spaced without overlap.
"""

from __future__ import annotations

import math
from . import _core
from .config import ConfigError
from .schema import MAX_PLANETS

__all__ = ["check_planets", "max_equally_spaced_planets", "MAX_PLANETS_SEARCHED"]

MAX_PLANETS_SEARCHED = MAX_PLANETS
"""`max_equally_spaced_planets` looks no further than this many planets (no config may
have more: `schema.MAX_PLANETS`)."""

_MM = 1e3


def _default_angles(planets: int) -> list[float]:
    return [360.0 * i / planets for i in range(planets)]


def _is_default_spacing(angles: list[float]) -> bool:
    p = len(angles)
    return all(abs(a - b) <= 1e-9 for a, b in zip(angles, _default_angles(p)))


def _gap_deg(a: float, b: float) -> float:
    d = (a - b) % 360.0
    return min(d, 360.0 - d)


def check_planets(config: dict, counts: list[int], params) -> None:
    """Raise `ConfigError` when two planets of a validated config overlap.

    counts, params: the core's flat view of the same gear (`gear.flat_parameters`).
    """
    p = int(config["planets"])
    hit = _core.planet_overlap(p, counts, params)
    if hit is None:
        return
    i, j, distance, needed, min_angle = hit
    angles = list(config["planet_angles_deg"])
    detail = (f"planets {i} and {j} overlap: their centres are {distance * _MM:.2f} mm apart, "
              f"their pitch circles need {needed * _MM:.2f} mm")
    if _is_default_spacing(angles):
        most = max_equally_spaced_planets(config)
        raise ConfigError("planets", f"{p} equally spaced planets do not fit: {detail}; at most "
                          f"{most} equally spaced planets fit on this gear", p)
    raise ConfigError("planet_angles_deg",
                      f"{detail} ({_gap_deg(angles[i - 1], angles[j - 1]):.4g} deg apart, at least "
                      f"{math.degrees(min_angle):.4g} deg needed)", angles)


def max_equally_spaced_planets(config: dict) -> int:
    """The most identical planets that fit equally spaced (no two pitch circles
    intersecting) on a gear with `config`'s sun, nominal planet and sun pressure angle
    (overrides ignored); at least 1, at most `MAX_PLANETS_SEARCHED`."""
    from .config import resolve
    from .gear import flat_parameters

    template = {k: v for k, v in config.items()
                if k not in ("planet_angles_deg", "planet_overrides", "montecarlo", "sweep")}
    for p in range(2, MAX_PLANETS_SEARCHED + 1):
        counts, params = flat_parameters(resolve({**template, "planets": p}))
        if _core.planet_overlap(p, counts, params) is not None:
            return p - 1
    return MAX_PLANETS_SEARCHED
