"""Operating points and the speeds of the members (kinematics of the gear at speed).

An **operating point** says which central member is held (``fixed``: "ring", "sun" or
"carrier"), which one is driven (``input``, another central member) and the input's
speed (``speed_rpm``, signed: positive about +E3). The third central member is the
output. In a config it is the optional ``[operating]`` table::

    [operating]
    fixed = "ring"
    input = "carrier"
    speed_rpm = 3000.0

**Speeds.** The base circles roll on each other without slip (the paper's kinematics;
docs/model.md "At speed"): with absolute spin speeds Omega_s, Omega_r, Omega_c, Omega_p
about E3,

    (Omega_s - Omega_c) r_s = -(Omega_p - Omega_c) r_p
    (Omega_r - Omega_c) r_r =  (Omega_p - Omega_c) r_p

so Omega_s r_s + Omega_r r_r = Omega_c (r_s + r_r). With the held member at 0 and the
input at its speed, this fixes the output, then the planets. When the optional
``[teeth]`` table gives tooth counts (``sun``, ``ring``, ``planet``; integers >= 1),
the tooth counts replace the base radii in these ratios (a base radius is proportional
to the tooth count of gears in mesh), and the mesh frequency is
``z_p |Omega_p - Omega_c| / (2 pi)`` Hz. Tooth counts whose ratios z_s / z_p or
z_r / z_p differ from r_s / r_p or r_r / r_p (nominal planet) by more than
`TEETH_RTOL` (relative) are a ConfigError naming both fields.

**Held member.** At speed the held member's rotation ``beta`` is a held DOF of the
spinning solve (`held_mask`), in addition to the gear's own held DOFs (``fixed`` /
``fixed_dofs`` in its body tables): the reaction that holds it is the constraint, not
its torsional bearing. Its other DOFs stay as the config has them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .schema import BETA, CENTRAL_MEMBERS, DOF_NAMES

__all__ = ["OperatingPoint", "Speeds", "speeds", "operating_point", "validate_tables",
           "TEETH_RTOL", "RPM", "OPERATING_KEYS", "TEETH_KEYS"]

RPM = 2.0 * math.pi / 60.0
"""One rev/min in rad/s."""
TEETH_RTOL = 0.01
"""Largest relative difference between a tooth-count ratio and the base-radius ratio."""
OPERATING_KEYS = ("fixed", "input", "speed_rpm")
TEETH_KEYS = ("sun", "ring", "planet")
MAX_RPM = 1e7
"""Bound on |speed_rpm| (a physical speed is far below; keeps Omega^2 terms finite)."""


def _config_error():
    from .config import ConfigError

    return ConfigError


def _member(value: Any, path: str) -> str:
    if not isinstance(value, str) or value not in CENTRAL_MEMBERS:
        raise _config_error()(path, f"must be one of {', '.join(map(repr, CENTRAL_MEMBERS))}", value)
    return value


@dataclass(frozen=True)
class OperatingPoint:
    """Held member, driven member and its speed (rev/min, signed about +E3).

    ``OperatingPoint(fixed="ring", input="carrier", speed_rpm=3000.0)``; a bad field is a
    `ConfigError` naming it (``operating.input: must differ from operating.fixed ...``).
    """

    fixed: str = "ring"
    input: str = "carrier"
    speed_rpm: float = 0.0

    def __post_init__(self):
        from .config import number

        _member(self.fixed, "operating.fixed")
        _member(self.input, "operating.input")
        if self.input == self.fixed:
            raise _config_error()("operating.input", f"must differ from operating.fixed "
                                  f"({self.fixed!r}): the held member does not turn", self.input)
        speed = number(self.speed_rpm, "operating.speed_rpm")
        if abs(speed) > MAX_RPM:
            raise _config_error()("operating.speed_rpm", f"must be within +-{MAX_RPM:g} rev/min", speed)
        object.__setattr__(self, "speed_rpm", speed)

    @property
    def output(self) -> str:
        """The third central member (neither held nor driven)."""
        return next(m for m in CENTRAL_MEMBERS if m not in (self.fixed, self.input))

    @property
    def input_speed(self) -> float:
        """The input member's speed, rad/s."""
        return self.speed_rpm * RPM

    def at(self, speed_rpm: float) -> "OperatingPoint":
        """The same members at another input speed."""
        return OperatingPoint(self.fixed, self.input, speed_rpm)

    def to_dict(self) -> dict:
        """The ``[operating]`` table."""
        return {"fixed": self.fixed, "input": self.input, "speed_rpm": self.speed_rpm}


@dataclass(frozen=True)
class Speeds:
    """Absolute spin speeds about E3 (rad/s) of a gear at an operating point.

    bodies: (p + 3,) in body order (sun, ring, carrier, planet 1..p); the planets all
    turn at ``planet``. ratio: input speed over output speed. mesh_frequency_hz: the
    tooth-passing frequency (Hz) when tooth counts are given, else None.
    """

    sun: float
    ring: float
    carrier: float
    planet: float
    bodies: np.ndarray
    ratio: float
    output: str
    mesh_frequency_hz: float | None

    def rpm(self) -> dict:
        """{member: speed in rev/min} of sun, ring, carrier and planet."""
        return {k: getattr(self, k) / RPM for k in ("sun", "ring", "carrier", "planet")}


def _ratios(gear) -> tuple[float, float]:
    """(sun over planet, ring over planet): tooth counts if given, else base radii."""
    teeth = gear._config.get("teeth")
    if teeth:
        return teeth["sun"] / teeth["planet"], teeth["ring"] / teeth["planet"]
    r = gear.resolved.bodies
    return r[0]["base_radius"] / r[3]["base_radius"], r[1]["base_radius"] / r[3]["base_radius"]


def speeds(gear, op: OperatingPoint) -> Speeds:
    """The spin speeds of every body of `gear` at `op` (see the module docs)."""
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"operating: expected a planetmodes.OperatingPoint, got {type(op).__name__}")
    a, b = _ratios(gear)   # r_s / r_p, r_r / r_p
    w = {op.fixed: 0.0, op.input: op.input_speed}
    # Omega_s a + Omega_r b = Omega_c (a + b): solve for the output
    out = op.output
    if out == "carrier":
        w["carrier"] = (w["sun"] * a + w["ring"] * b) / (a + b)
    elif out == "sun":
        w["sun"] = (w["carrier"] * (a + b) - w["ring"] * b) / a
    else:
        w["ring"] = (w["carrier"] * (a + b) - w["sun"] * a) / b
    wc = w["carrier"]
    wp = wc + (w["ring"] - wc) * b
    bodies = np.array([w["sun"], w["ring"], wc] + [wp] * gear.planets)
    ratio = w[op.input] / w[out] if w[out] != 0.0 else math.inf
    teeth = gear._config.get("teeth")
    mesh = teeth["planet"] * abs(wp - wc) / (2.0 * math.pi) if teeth else None
    return Speeds(w["sun"], w["ring"], wc, wp, bodies, ratio, out, mesh)


def held_mask(gear, op: OperatingPoint) -> np.ndarray:
    """The held DOFs of the spinning solve: the gear's own plus the held member's rotation."""
    mask = np.array(gear.held_dofs(), dtype=bool).copy()
    mask[len(DOF_NAMES) * CENTRAL_MEMBERS.index(op.fixed) + BETA] = True
    return mask


def operating_point(gear) -> OperatingPoint | None:
    """The config's ``[operating]`` table as an OperatingPoint, or None."""
    t = gear._config.get("operating")
    return OperatingPoint(**t) if t else None


def _table_of(d: Mapping, name: str, keys) -> Mapping:
    """The table `name` of config `d`, checked to be a table with exactly the `keys`."""
    from .config import ConfigError

    t = d[name]
    if not isinstance(t, Mapping):
        raise ConfigError(name, "must be a table", t)
    for k in t:
        if k not in keys:
            raise ConfigError(f"{name}.{k}", f"unknown key (allowed: {', '.join(keys)})")
    for k in keys:
        if k not in t:
            raise ConfigError(f"{name}.{k}", "required field is missing")
    return t


def validate_tables(d: Mapping, out: Mapping) -> dict:
    """The normalized ``operating`` and ``teeth`` tables of a config (those given).

    d: the raw config; out: the validated rest (for the base radii). ConfigError names
    the field: a missing or unknown key, a bad member or speed, a tooth count that is
    not an integer >= 1, tooth counts that contradict the base radii.
    """
    from .config import ConfigError, integer

    res: dict = {}
    if "operating" in d:
        t = _table_of(d, "operating", OPERATING_KEYS)
        res["operating"] = OperatingPoint(t["fixed"], t["input"], t["speed_rpm"]).to_dict()
    if "teeth" in d:
        t = _table_of(d, "teeth", TEETH_KEYS)
        z = {k: integer(t[k], f"teeth.{k}", 1) for k in TEETH_KEYS}
        rp = out["planet"]["base_radius"]
        for k in ("sun", "ring"):
            want, got = out[k]["base_radius"] / rp, z[k] / z["planet"]
            if abs(got - want) > TEETH_RTOL * want:
                raise ConfigError(f"teeth.{k}, {k}.base_radius", f"tooth ratio teeth.{k} / teeth.planet "
                                  f"= {got:.6g} contradicts {k}.base_radius / planet.base_radius = "
                                  f"{want:.6g} (tolerance {TEETH_RTOL:g} relative)", z[k])
        res["teeth"] = z
    return res
