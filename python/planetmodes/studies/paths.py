"""Parameter paths: how studies address a numeric config field.

Grammar (config units: SI, angles in degrees):

* a field of the config as written: ``"helix_angle_deg"``, ``"sun.mass"``,
  ``"ring.bearings[1].tilt"``, ``"planet.polar_inertia"``,
  ``"planet.bearings[0].radial"``, ``"sun_mesh.stiffness"``,
  ``"ring_mesh.tilt_stiffness"``, ``"planet_angles_deg"``;
* for a planet item, ``@i`` (1-based) picks one planet: ``"sun_mesh.stiffness@2"``,
  ``"planet.mass@3"``, ``"planet_angles_deg@2"``. Without it the path means
  every planet at once;
* ``bearings[*]`` means every bearing of the body (of each planet, for a planet item):
  ``"sun.bearings[*].radial"``, ``"planet.bearings[*].tilt@2"``;
* tied paths, several paths moved together as one parameter, are joined by ``+``:
  ``"sun.bearings[*].radial + ring.bearings[*].radial"``. A sweep sets all their targets
  to each value (or scales each by a factor, ``relative=True``); a Monte Carlo
  perturbation draws once for all of them (unless ``per_planet``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from .. import parameters
from ..config import ConfigError
from ..schema import CENTRAL_MEMBERS, body_index

__all__ = ["Target", "resolve_path", "slot_name", "set_config_value", "tie_members", "join_tie"]

_ANGLES = tuple(parameters.GEAR_ANGLES)
_PLANET_ANGLES = parameters.PLANET_ANGLES.name
_BODY_FIELDS = tuple(parameters.BODY)
_BEARING_FIELDS = tuple(parameters.BEARING)
_MESH_FIELDS = tuple(parameters.MESH)
_BODY_RE = re.compile(r"^(sun|ring|carrier|planet)\.(?:bearings\[(\d+)\]\.)?(\w+)$")
_MESH_RE = re.compile(r"^(sun_mesh|ring_mesh)\.(\w+)$")


@dataclass(frozen=True)
class Target:
    """One config field of one planet (or of the gear): `path` without '@', `planet` 1-based or None."""

    path: str
    planet: int | None
    #: the path as written with '@' (`parameters.path`), the name errors give
    label: str = field(init=False, repr=False, compare=False)
    #: whether the field is an angle (degrees in configs, radians in the core)
    is_angle: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        # worked out once: a target is resolved once per layout and then read per edit
        object.__setattr__(self, "label", parameters.path(self.path, self.planet))
        object.__setattr__(self, "is_angle", self.path in _ANGLES or self.path == _PLANET_ANGLES)


_STAR_RE = re.compile(r"^(sun|ring|carrier|planet)\.bearings\[\*\]\.(\w+)(?:@(.*))?$")
_NO_INDEX_RE = re.compile(r"^(sun|ring|carrier|planet)\.bearings\.(\w+)(@.*)?$")


def tie_members(path: str) -> list[str]:
    """The member paths of a tied path ("a + b" -> ["a", "b"]); one member otherwise."""
    return [m.strip() for m in str(path).split("+")]


def join_tie(paths) -> str:
    """One path string for a path or a list of tied paths: ["a", "b"] -> "a + b"."""
    if isinstance(paths, str):
        return " + ".join(tie_members(paths))
    return " + ".join(str(p).strip() for p in paths)


def resolve_path(gear, path: str) -> list[Target]:
    """The targets a path addresses on `gear`: one per planet for planet items without
    '@', one per bearing for ``bearings[*]``, those of every member of tied paths.

    Raises ConfigError naming the path for an unknown field, a bearing the body
    does not have, a planet that does not exist, or tied paths that address a field twice.
    """
    if not isinstance(path, str) or not path:
        raise ConfigError("path", "must be a non-empty string (a parameter path)", path)
    members = tie_members(path)
    if len(members) > 1:
        if not all(members):
            raise ConfigError(path, "tied paths: an empty path beside '+'", path)
        out, seen = [], {}
        for member in members:
            for t in resolve_path(gear, member):
                if t in seen:
                    raise ConfigError(path, f"tied paths address {t.label} twice (in "
                                      f"{seen[t]} and {member})", path)
                seen[t] = member
                out.append(t)
        return out
    path = members[0]
    m = _STAR_RE.fullmatch(path)
    if m:
        return _every_bearing(gear, path, m.group(1), m.group(2), m.group(3))
    m = _NO_INDEX_RE.fullmatch(path)
    if m:
        raise ConfigError(path, f"a bearing field needs the bearing: {m.group(1)}.bearings[*]."
                          f"{m.group(2)} for every bearing, or {m.group(1)}.bearings[k]."
                          f"{m.group(2)} (k from 0) for one", path)
    return _resolve_one(gear, path)


def _every_bearing(gear, path: str, body: str, field: str, at: str | None) -> list[Target]:
    """The targets of ``body.bearings[*].field`` (every bearing; of each planet or of @at)."""
    if at is not None and body != "planet":
        raise ConfigError(path, "'@planet' only applies to planet items", path)
    if body != "planet":
        planets = [None]
    elif at is not None:
        if not (at.isascii() and at.isdigit()) or not 1 <= int(at) <= gear.planets:
            raise ConfigError(path, f"no such planet (gear has {gear.planets} planets)", at)
        planets = [int(at)]
    else:
        planets = list(range(1, gear.planets + 1))
    out = []
    for pl in planets:
        count = gear._counts[body_index(body, pl)]
        if count == 0:
            where = body if pl is None else f"planet {pl}"
            raise ConfigError(path, f"{where} has no bearings", path)
        for k in range(count):
            out += _resolve_one(gear, f"{body}.bearings[{k}].{field}" + (f"@{pl}" if pl else ""))
    return out


def _bearing_indices(count: int) -> str:
    """ "has 2 bearings: valid indices 0 and 1, or [*] for all" and the like."""
    if count == 0:
        return "has no bearings"
    valid = "0" if count == 1 else "0 and 1" if count == 2 else f"0 to {count - 1}"
    return (f"has {count} bearing{'s' if count > 1 else ''}: valid {'index' if count == 1 else 'indices'}"
            f" {valid}, or [*] for all")


def _resolve_one(gear, path: str) -> list[Target]:
    """The targets of one path without ties or ``[*]``."""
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
    if base == _PLANET_ANGLES:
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
    table = parameters.BEARING if k is not None else parameters.BODY
    if field not in fields or body not in table[field].tables:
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
                raise ConfigError(path, f"no bearing {k}: {where} {_bearing_indices(counts[b])}",
                                  int(k))
    return [Target(base, pl) for pl in planets]


def slot_name(t: Target) -> str:
    """The Rust core's flat parameter slot of a target: its path, `t.label`
    (docs/INTERNAL_INTERFACES.md)."""
    return t.label


def to_internal(t: Target, values: np.ndarray) -> np.ndarray:
    """Config units -> the core's units: degrees -> rad by x * (pi / 180), the same
    product as math.radians in config.resolve, so a sample and `gear(i)` agree exactly."""
    return np.radians(values) if t.is_angle else values


def nominal_value(gear, t: Target) -> float:
    """The gear's value of a target, in config units."""
    cfg, rg = gear.to_dict(), gear.resolved
    if t.path in _ANGLES:
        return float(cfg[t.path])
    if t.path == _PLANET_ANGLES:
        return float(cfg[_PLANET_ANGLES][t.planet - 1])
    head, _, rest = t.path.partition(".")
    if head in ("sun_mesh", "ring_mesh"):
        meshes = rg.sun_meshes if head == "sun_mesh" else rg.ring_meshes
        return float(meshes[t.planet - 1][rest])
    body = rg.bodies[body_index(head, t.planet)]
    m = re.match(r"bearings\[(\d+)\]\.(\w+)", rest)
    return float(body["bearings"][int(m.group(1))][m.group(2)] if m else body[rest])


def config_key(t: Target) -> str:
    """The top-level key of a normalized config that `set_config_value` writes under for `t`
    (a top-level angle, ``planet_angles_deg``, a central member's table, or
    ``planet_overrides`` for every per-planet field): what an edit must copy."""
    if t.path in _ANGLES or t.path == _PLANET_ANGLES:
        return t.path
    head = t.path.partition(".")[0]
    return head if head in CENTRAL_MEMBERS else "planet_overrides"


def set_config_value(cfg: dict, t: Target, value: float, resolved) -> None:
    """Write a target's value into a normalized config dict, in place (planet items via overrides)."""
    value = float(value)
    if t.path in _ANGLES:
        cfg[t.path] = value
        return
    if t.path == _PLANET_ANGLES:
        cfg[_PLANET_ANGLES][t.planet - 1] = value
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
