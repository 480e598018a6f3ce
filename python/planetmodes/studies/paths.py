"""Parameter paths: how studies address a numeric config field.

Grammar (config units: SI, angles in degrees):

* a field of the config as written: ``"helix_angle_deg"``, ``"sun.mass"``,
  ``"ring.bearings[1].tilt"``, ``"planet.polar_inertia"``,
  ``"planet.bearings[0].radial"``, ``"sun_mesh.stiffness"``,
  ``"ring_mesh.tilt_stiffness"``, ``"planet_angles_deg"``;
* for a planet item, ``@i`` (1-based) picks one planet: ``"sun_mesh.stiffness@2"``,
  ``"planet.mass@3"``, ``"planet_angles_deg@2"``. Without it the path means
  every planet at once.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..config import ConfigError
from ..schema import CENTRAL_MEMBERS, body_index

__all__ = ["Target", "resolve_path", "slot_name", "set_config_value"]

_ANGLES = {"sun_pressure_angle_deg": "sun_pressure_angle", "ring_pressure_angle_deg": "ring_pressure_angle",
           "helix_angle_deg": "helix_angle"}
_BODY_FIELDS = ("base_radius", "mass", "tilt_inertia", "polar_inertia", "mass_center")
_BEARING_FIELDS = ("axial_position", "radial", "axial", "tilt", "torsional")
_MESH_FIELDS = ("stiffness", "tilt_stiffness", "stiffness_center")
_BODY_RE = re.compile(r"^(sun|ring|carrier|planet)\.(?:bearings\[(\d+)\]\.)?(\w+)$")
_MESH_RE = re.compile(r"^(sun_mesh|ring_mesh)\.(\w+)$")


@dataclass(frozen=True)
class Target:
    """One config field of one planet (or of the gear): `path` without '@', `planet` 1-based or None."""

    path: str
    planet: int | None

    @property
    def label(self) -> str:
        return self.path if self.planet is None else f"{self.path}@{self.planet}"

    @property
    def is_angle(self) -> bool:
        return self.path.endswith("_deg")


def resolve_path(gear, path: str) -> list[Target]:
    """The targets a path addresses on `gear` (one per planet for planet items without '@').

    Raises ConfigError naming the path for an unknown field, a bearing the body
    does not have, or a planet that does not exist.
    """
    if not isinstance(path, str) or not path:
        raise ConfigError("path", "must be a non-empty string (a parameter path)", path)
    base, _, at = path.partition("@")
    p = gear.planets
    planet = None
    if at:
        if not (at.isascii() and at.isdigit()) or not 1 <= int(at) <= p:
            raise ConfigError(path, f"no such planet (gear has {p} planets)", at)
        planet = int(at)
    if base in _ANGLES:
        if planet is not None:
            raise ConfigError(path, "'@planet' only applies to planet items", path)
        return [Target(base, None)]
    if base == "planet_angles_deg":
        return [Target(base, i) for i in ([planet] if planet else range(1, p + 1))]
    m = _MESH_RE.fullmatch(base)  # fullmatch: "$" would let a trailing newline through
    if m:
        if m.group(2) not in _MESH_FIELDS:
            raise ConfigError(path, f"unknown mesh field (one of {', '.join(_MESH_FIELDS)})", m.group(2))
        return [Target(base, i) for i in ([planet] if planet else range(1, p + 1))]
    m = _BODY_RE.fullmatch(base)
    if not m or not base.isascii():
        raise ConfigError(path, "unknown parameter path", path)
    body, k, field = m.group(1), m.group(2), m.group(3)
    if k is not None and k != str(int(k)):  # "bearings[01]" is bearing 1: one spelling per slot
        k = str(int(k))
        base = f"{body}.bearings[{k}].{field}"
    fields = _BEARING_FIELDS if k is not None else _BODY_FIELDS
    if field not in fields or (body == "carrier" and field == "base_radius"):
        raise ConfigError(path, f"unknown field of {body}{'.bearings[k]' if k else ''}", field)
    planets = ([planet] if planet else list(range(1, p + 1))) if body == "planet" else [None]
    if body != "planet" and planet is not None:
        raise ConfigError(path, "'@planet' only applies to planet items", path)
    if k is not None:
        counts = gear._counts
        for pl in planets:
            b = body_index(body, pl)
            if int(k) >= counts[b]:
                where = body if pl is None else f"planet {pl}"
                raise ConfigError(path, f"{where} has {counts[b]} bearings", int(k))
    return [Target(base, pl) for pl in planets]


def slot_name(t: Target) -> str:
    """The Rust core's flat parameter slot of a target (docs/INTERNAL_INTERFACES.md)."""
    if t.path in _ANGLES:
        return _ANGLES[t.path]
    if t.path == "planet_angles_deg":
        return f"planet_angle[{t.planet - 1}]"
    head, _, rest = t.path.partition(".")
    if head in ("sun_mesh", "ring_mesh"):
        return f"{head}[{t.planet - 1}].{rest}"
    body = head if head != "planet" else f"planet[{t.planet - 1}]"
    return f"{body}.{rest}"


def to_internal(t: Target, values: np.ndarray) -> np.ndarray:
    """Config units -> the core's units: degrees -> rad by x * (pi / 180), the same
    product as math.radians in config.resolve, so a sample and `gear(i)` agree exactly."""
    return np.radians(values) if t.is_angle else values


def nominal_value(gear, t: Target) -> float:
    """The gear's value of a target, in config units."""
    cfg, rg = gear.to_dict(), gear.resolved
    if t.path in _ANGLES:
        return float(cfg[t.path])
    if t.path == "planet_angles_deg":
        return float(cfg["planet_angles_deg"][t.planet - 1])
    head, _, rest = t.path.partition(".")
    if head in ("sun_mesh", "ring_mesh"):
        meshes = rg.sun_meshes if head == "sun_mesh" else rg.ring_meshes
        return float(meshes[t.planet - 1][rest])
    body = rg.bodies[body_index(head, t.planet)]
    m = re.match(r"bearings\[(\d+)\]\.(\w+)", rest)
    return float(body["bearings"][int(m.group(1))][m.group(2)] if m else body[rest])


def set_config_value(cfg: dict, t: Target, value: float, resolved) -> None:
    """Write a target's value into a normalized config dict, in place (planet items via overrides)."""
    value = float(value)
    if t.path in _ANGLES:
        cfg[t.path] = value
        return
    if t.path == "planet_angles_deg":
        cfg["planet_angles_deg"][t.planet - 1] = value
        return
    head, _, rest = t.path.partition(".")
    if head in CENTRAL_MEMBERS:
        m = re.match(r"bearings\[(\d+)\]\.(\w+)", rest)
        if m:
            cfg[head]["bearings"][int(m.group(1))][m.group(2)] = value
        else:
            cfg[head][rest] = value
        return
    ovs = cfg.setdefault("planet_overrides", [])
    ov = next((o for o in ovs if o["planet"] == t.planet), None)
    if ov is None:
        ov = {"planet": t.planet}
        ovs.append(ov)
    if head in ("sun_mesh", "ring_mesh"):
        ov.setdefault(head, {})[rest] = value
        return
    m = re.match(r"bearings\[(\d+)\]\.(\w+)", rest)
    if m:
        if "bearings" not in ov:
            ov["bearings"] = [dict(b) for b in resolved.bodies[body_index("planet", t.planet)]["bearings"]]
        ov["bearings"][int(m.group(1))][m.group(2)] = value
    else:
        ov[rest] = value
