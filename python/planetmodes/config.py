"""Gear configuration: schema validation and resolution (TOML input/output: `toml`).

A configuration describes one helical planetary gear (the Eritenel & Parker 2009
model) as a plain nested dict with the same structure as the TOML file format.
Units are SI throughout: lengths in m, masses in kg, inertias in kg m^2,
translational stiffnesses in N/m, rotational stiffnesses in N m/rad, and angles
in degrees (every angle field has a ``_deg`` suffix).  Axial positions
(``mass_center``, ``axial_position``, ``stiffness_center``) are signed
coordinates along the gear axis, measured from a common datum.

Held DOFs (constraints): a body table or a [[planet_overrides]] entry may hold DOFs
exactly with ``fixed = true`` (all six) or ``fixed_dofs = ["beta", ...]`` (any of
`schema.DOF_NAMES`); ``fixed = true`` with a non-empty list in one table is an error. An
override replaces the [planet] table's keys one by one (``fixed = false`` releases a
planet); a body's held DOFs are all six if its ``fixed`` is true, else its ``fixed_dofs``.
Normalized: a body table keeps ``fixed`` only when true and ``fixed_dofs`` only when
non-empty, in DOF order; an override keeps what it gives.

Public API
----------
``ConfigError``
    Raised for any invalid configuration; the message starts with the field path.
``validate(d)``
    Check a raw dict, fill in defaults and return a normalized deep copy.
``resolve(cfg)``
    Per-planet view (overrides applied, angles in radians) as a ``ResolvedGear``.
``load_toml``, ``loads_toml``, ``dumps_toml``
    TOML input and output, in `planetmodes.toml` (re-exported here).
"""

from __future__ import annotations

import copy
import datetime
import math
import numbers
from collections.abc import Mapping
from typing import Any

from . import parameters
from .schema import (BODY_TABLES, DOF_NAMES, FIXED, FIXED_DOFS, HELD_KEYS,
                     MAX_BEARINGS, MAX_NESTING, MAX_PLANETS, field_bounds, field_range)

__all__ = [
    "ConfigError",
    "ResolvedGear",
    "validate",
    "resolve",
    "load_toml",
    "loads_toml",
    "dumps_toml",
    "BODY_NAMES",
    "number",
    "integer",
    "boolean",
    "text",
]

#: The body tables of a configuration, in the resolved body order
#: (the planet table stands for planets 1..p).
BODY_NAMES = BODY_TABLES
_TOML_NAMES = ("load_toml", "loads_toml", "dumps_toml")

_MISSING = object()



def _spec(fields: Mapping[str, parameters.Parameter]) -> dict:
    """name -> (kind, default or _MISSING when required), from the parameter table.

    Field kinds: "positive" (> 0), "nonneg" (>= 0), "finite" (any finite number).
    """
    return {p.name: (p.bound, _MISSING if p.required else p.default) for p in fields.values()}


_BODY_FIELDS = _spec(parameters.BODY)
_BEARING_FIELDS = _spec(parameters.BEARING)
_MESH_FIELDS = _spec(parameters.MESH)
_ANGLE_SPEC = {"planet_angles_deg": ("finite", _MISSING)}
"""A planet angle's checks as a field spec (`_field_plan`: `_number`'s fast path)."""
_BODY_SPECS = {name: {k: v for k, v in _BODY_FIELDS.items() if name in parameters.BODY[k].tables}
               for name in BODY_TABLES}
"""The fields of each body table (the carrier has no base_radius)."""
_BODY_KEYS = {name: frozenset((*spec, "bearings", *HELD_KEYS)) for name, spec in _BODY_SPECS.items()}
_BEARING_KEYS, _MESH_KEYS = frozenset(_BEARING_FIELDS), frozenset(_MESH_FIELDS)
"""The keys allowed in each table (`_check_keys`)."""
_TOP_KEYS = (
    "name",
    "planets",
    "planet_angles_deg",
    "sun_pressure_angle_deg",
    "ring_pressure_angle_deg",
    "helix_angle_deg",
    "sun",
    "ring",
    "carrier",
    "planet",
    "sun_mesh",
    "ring_mesh",
    "planet_overrides",
    "montecarlo",
    "sweep",
    "operating",
    "teeth",
)
_OVERRIDE_KEYS = ("planet", *_BODY_FIELDS, "bearings", *HELD_KEYS, "sun_mesh", "ring_mesh")
_ANGLE_TOL_DEG = 1e-9


# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------


class ConfigError(ValueError):
    """An invalid configuration value.

    ``ConfigError(path, problem, value)`` builds the message
    ``"<path>: <problem>, got <value!r>"``; without ``value`` the message is
    ``"<path>: <problem>"``.  ``ConfigError(message)`` with a single argument is
    also accepted: the path is then the text before the first ``": "``.
    The field path is available as ``.path``; ``str(err)`` is the message.
    """

    def __init__(self, path: str, problem: str | None = None, value: Any = _MISSING):
        if problem is None:
            message = str(path)
            path = message.split(": ", 1)[0]
        else:
            message = f"{path}: {problem}"
            if value is not _MISSING:
                message += f", got {value!r}"
        super().__init__(message)
        self.path = str(path)
        self.message = message

    def __str__(self) -> str:
        return self.message


# --------------------------------------------------------------------------
# Scalar checks: the one implementation of each rule, also used by the studies
# (perturbations, study options) so that a value gets the same message everywhere
# --------------------------------------------------------------------------


def _join(prefix: str, key: Any) -> str:
    """Field path of ``key`` inside the table at ``prefix`` ('' = top level)."""
    return f"{prefix}.{key}" if prefix else str(key)


def number(value: Any, path: str, kind: str = "finite", limits: tuple | None = None) -> float:
    """Check a real number (bool and text rejected, finite) of the given kind; return a float.

    ``kind`` is "finite" (any finite value), "nonneg" (>= 0) or "positive" (> 0).
    ``limits`` (low, high, unit) also bounds it to [low, high] (`schema.QUANTITIES`).
    """
    if type(value) is float:      # the common case, without the abstract-class check
        x = value
    else:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ConfigError(path, "must be a number", value)
        try:
            x = float(value)
        except (OverflowError, ValueError, TypeError):
            raise ConfigError(path, "must be finite", value) from None
    if not math.isfinite(x):
        raise ConfigError(path, "must be finite", value)
    if kind == "positive" and not x > 0.0:
        raise ConfigError(path, "must be > 0", x)
    if kind == "nonneg" and not x >= 0.0:
        raise ConfigError(path, "must be >= 0", x)
    if limits is not None and not limits[0] <= x <= limits[1]:
        raise ConfigError(path, f"must be in [{limits[0]:g}, {limits[1]:g}] {limits[2]} "
                          "(the representable range)", x)
    return x


def integer(value: Any, path: str, low: int | None = None, high: int | None = None) -> int:
    """Check an integer (bool, float and text rejected) in [low, high]; return an int."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigError(path, "must be an integer", value)
    x = int(value)
    if low is not None and x < low:
        raise ConfigError(path, f"must be >= {low}", x)
    if high is not None and x > high:
        raise ConfigError(path, f"must be <= {high}", x)
    return x


def boolean(value: Any, path: str) -> bool:
    """Check a boolean (true/false; 0, 1 and text such as "no" rejected); return it."""
    if isinstance(value, bool):
        return value
    if type(value).__module__ == "numpy" and type(value).__name__ in ("bool", "bool_"):
        return bool(value)
    raise ConfigError(path, "must be true or false", value)


def text(value: Any, path: str, nonempty: bool = False) -> str:
    """Check a string of valid Unicode (no lone surrogates: it must encode as UTF-8); return it."""
    if not isinstance(value, str):
        raise ConfigError(path, "must be a string", value)
    if nonempty and not value:
        raise ConfigError(path, "must be a non-empty string", value)
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise ConfigError(path, "must be valid Unicode text (it holds a lone surrogate)", value) from None
    return value


def _number(value: Any, path: str, kind: str = "finite") -> float:
    """`number` of a config field: the representable range of the field's kind applies
    (the field's key is the last part of `path`, `schema.FIELD_QUANTITY`)."""
    key = path.rsplit(".", 1)[-1].split("[", 1)[0]
    return number(value, path, kind, field_range(key))


def _integer(value: Any, path: str) -> int:
    """Check an integer (bool and float rejected); return it as int."""
    return integer(value, path)


def _angle(value: Any, path: str, low: float, high: float) -> float:
    """Check an angle in deg strictly inside (low, high); return it as float."""
    x = number(value, path)
    if not low < x < high:
        raise ConfigError(path, f"must be in ({low:g}, {high:g})", x)
    return x


def _table(value: Any, path: str) -> Mapping:
    """Check that ``value`` is a table (mapping)."""
    if type(value) is not dict and not isinstance(value, Mapping):
        raise ConfigError(path, "must be a table", value)
    return value


def _check_keys(table: Mapping, allowed, path: str) -> None:
    """Reject any key of ``table`` that is not in ``allowed``."""
    if table.keys() <= (allowed if type(allowed) is frozenset else _key_set(allowed)):
        return
    for key, value in table.items():
        if key not in allowed:
            # an empty, blank, unprintable or non-text key is named by its repr
            shown = key if isinstance(key, str) and key.strip() and key.isprintable() else repr(key)
            raise ConfigError(_join(path, shown), "unknown key", value)


def _fields(table: Mapping, spec: Mapping, path: str, partial: bool = False) -> dict:
    """Validate the numeric fields of ``table`` described by ``spec``.

    With ``partial=False`` missing optional fields get their default and missing
    required fields raise; with ``partial=True`` (overrides) only the fields
    present are returned.
    """
    out = {}
    for name, kind, default, limits, low, strict, high in _field_plan(spec):
        value = table[name] if name in table else _MISSING
        if value is not _MISSING:   # `_number`, the field's key being `name`
            # a plain float that `number` accepts is returned as it is: `_field_plan`'s
            # bounds are `number`'s checks in two comparisons (`schema.field_bounds`; NaN
            # and inf fail them)
            if type(value) is float and (value > low if strict else value >= low) and value <= high:
                out[name] = value
            else:
                out[name] = number(value, _join(path, name), kind, limits)
        elif partial:
            continue
        elif default is _MISSING:
            raise ConfigError(_join(path, name), "required field is missing")
        else:
            out[name] = float(default)
    return out


_PLANS: dict[int, tuple] = {}
_KEY_SETS: dict[tuple, frozenset] = {}


def _key_set(allowed) -> frozenset:
    """`allowed` (a tuple of keys, or a spec dict) as a frozenset, cached."""
    key = tuple(allowed)
    out = _KEY_SETS.get(key)
    if out is None:
        out = _KEY_SETS[key] = frozenset(key)
    return out


def _field_plan(spec: Mapping) -> tuple:
    """Per field of ``spec`` (a module-level spec: cached by identity): (name, kind,
    default, limits, low, strict, high), the last three `schema.field_bounds`: `number`'s
    test of a float x as ``(x > low if strict else x >= low) and x <= high``."""
    plan = _PLANS.get(id(spec))
    if plan is None or plan[0] is not spec:
        rows = tuple((name, kind, default, field_range(name), *field_bounds(name, kind))
                     for name, (kind, default) in spec.items())
        plan = _PLANS[id(spec)] = (spec, rows)
    return plan[1]


# --------------------------------------------------------------------------
# Table validators
# --------------------------------------------------------------------------


def _bearing(value: Any, path: str) -> dict:
    """Validate one bearing table: axial_position (m) and four stiffnesses."""
    table = _table(value, path)
    _check_keys(table, _BEARING_KEYS, path)
    return _fields(table, _BEARING_FIELDS, path)


def _bearings(value: Any, path: str) -> list:
    """Validate a list of bearing tables (at most `schema.MAX_BEARINGS`)."""
    if type(value) is not list and (isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (list, tuple))):
        raise ConfigError(path, "must be a list of tables", value)
    if len(value) > MAX_BEARINGS:
        raise ConfigError(path, f"at most {MAX_BEARINGS} bearings per body", f"{len(value)} bearings")
    return [_bearing(b, f"{path}[{k}]") for k, b in enumerate(value)]


def _held(table: Mapping, path: str, partial: bool = False) -> dict:
    """Validate the held-DOF keys of a body table or override (module docs): ``fixed``
    (true/false) and ``fixed_dofs`` (a list of distinct `schema.DOF_NAMES`), returned in
    DOF order; ``partial=False`` (a body table) drops ``fixed = false`` and an empty list."""
    out: dict = {}
    if FIXED in table:
        out[FIXED] = boolean(table[FIXED], _join(path, FIXED))
    if FIXED_DOFS in table:
        where, value = _join(path, FIXED_DOFS), table[FIXED_DOFS]
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (list, tuple)):
            raise ConfigError(where, f"must be a list of DOF names ({', '.join(DOF_NAMES)})", value)
        seen: list = []
        for i, d in enumerate(value):
            if not isinstance(d, str) or d not in DOF_NAMES:
                raise ConfigError(f"{where}[{i}]", f"must be one of {', '.join(DOF_NAMES)}", d)
            if d in seen:
                raise ConfigError(f"{where}[{i}]", "duplicate DOF (already in the list)", d)
            seen.append(d)
        if seen and out.get(FIXED):
            raise ConfigError(where, f"must be empty or absent when {_join(path, FIXED)} = true "
                              "(fixed holds all six DOFs)", list(value))
        out[FIXED_DOFS] = [d for d in DOF_NAMES if d in seen]
    if not partial:
        if out.get(FIXED) is False:
            del out[FIXED]
        if out.get(FIXED_DOFS) == []:
            del out[FIXED_DOFS]
    return out


def _body(value: Any, name: str) -> dict:
    """Validate a body table ([sun], [ring], [carrier] or [planet]).

    The carrier has no ``base_radius``; for it the key is unknown. The held-DOF keys:
    `_held`.
    """
    table = _table(value, name)
    spec = _BODY_SPECS[name]
    _check_keys(table, _BODY_KEYS[name], name)
    out = _fields(table, spec, name)
    out["bearings"] = _bearings(table.get("bearings", []), _join(name, "bearings"))
    out.update(_held(table, name))
    return out


def _mesh(value: Any, path: str, partial: bool = False) -> dict:
    """Validate a mesh table: stiffness (N/m), tilt_stiffness (N m/rad), stiffness_center (m)."""
    table = _table(value, path)
    _check_keys(table, _MESH_KEYS, path)
    return _fields(table, _MESH_FIELDS, path, partial=partial)


def _planet_angles(value: Any, planets: int) -> list:
    """Validate planet angles (deg): one per planet, within `schema.QUANTITIES`' planet-angle
    range, distinct modulo 360 (sorted on the circle: O(p log p))."""
    path = "planet_angles_deg"
    if value is _MISSING:
        return [360.0 * i / planets for i in range(planets)]
    if type(value) is not list and (isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (list, tuple))):
        raise ConfigError(path, "must be a list of numbers", value)
    if len(value) != planets:
        raise ConfigError(
            path, f"must have {planets} entries (one per planet), has {len(value)}", _short(value)
        )
    low, strict, high = _field_plan(_ANGLE_SPEC)[0][4:]
    angles = [a if type(a) is float and (a > low if strict else a >= low) and a <= high
              else _number(a, f"{path}[{i}]") for i, a in enumerate(value)]
    order = sorted(range(planets), key=lambda i: angles[i] % 360.0)
    for a, b in zip(order, order[1:] + order[:1]):
        if a == b:
            continue
        d = (angles[b] - angles[a]) % 360.0
        if min(d, 360.0 - d) < _ANGLE_TOL_DEG:
            i, j = sorted((a, b))
            raise ConfigError(
                path, f"planets {i + 1} and {j + 1} are at the same angle", _short(angles)
            )
    return angles


def _short(values: list, keep: int = 12) -> Any:
    """A list for an error message: whole when short, else its first entries and a count."""
    if len(values) <= keep:
        return list(values)
    return f"[{', '.join(repr(v) for v in values[:keep])}, ... ({len(values)} entries)]"


def _override(value: Any, path: str, planets: int, seen: set) -> dict:
    """Validate one [[planet_overrides]] entry (partial [planet] and mesh tables)."""
    table = _table(value, path)
    _check_keys(table, _OVERRIDE_KEYS, path)
    if "planet" not in table:
        raise ConfigError(_join(path, "planet"), "required field is missing")
    planet = _integer(table["planet"], _join(path, "planet"))
    if not 1 <= planet <= planets:
        raise ConfigError(
            _join(path, "planet"), f"no such planet (gear has {planets} planets)", planet
        )
    if planet in seen:
        raise ConfigError(
            _join(path, "planet"), f"duplicate override (planet {planet} already overridden)", planet
        )
    seen.add(planet)
    out = {"planet": planet}
    out.update(_fields(table, _BODY_FIELDS, path, partial=True))
    if "bearings" in table:
        out["bearings"] = _bearings(table["bearings"], _join(path, "bearings"))
    out.update(_held(table, path, partial=True))
    for mesh in ("sun_mesh", "ring_mesh"):
        if mesh in table:
            out[mesh] = _mesh(table[mesh], _join(path, mesh), partial=True)
    return out


def _overrides(value: Any, planets: int) -> list:
    """Validate the optional list of planet overrides."""
    path = "planet_overrides"
    if type(value) is not list and (isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (list, tuple))):
        raise ConfigError(path, "must be a list of tables", value)
    if len(value) > planets:
        raise ConfigError(path, f"at most one override per planet ({planets})", f"{len(value)} overrides")
    seen: set = set()
    return [_override(o, f"{path}[{k}]", planets, seen) for k, o in enumerate(value)]


def _plain_copy(value: Any, path: str, depth: int = 0) -> Any:
    """Deep copy with mappings as dict and tuples as list (TOML-like structure).

    Only what TOML can hold is accepted (tables with string keys, arrays, strings, numbers,
    booleans, dates), nested at most `schema.MAX_NESTING` deep; else ConfigError naming
    the entry."""
    if depth > MAX_NESTING:
        raise ConfigError(path, f"nested more than {MAX_NESTING} levels deep")
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise ConfigError(_join(path, k), "keys must be strings", k)
            text(k, _join(path, repr(k)))
            out[k] = _plain_copy(v, _join(path, k), depth + 1)
        return out
    if isinstance(value, (list, tuple)):
        return [_plain_copy(v, f"{path}[{i}]", depth + 1) for i, v in enumerate(value)]
    if isinstance(value, str):
        return text(value, path)
    if isinstance(value, (bool, numbers.Integral, numbers.Real, datetime.date, datetime.time)):
        if isinstance(value, numbers.Integral) and not isinstance(value, bool) \
                and not -2**63 <= int(value) < 2**63:
            raise ConfigError(path, "integers must fit in 64 bits (TOML)", value)
        return copy.deepcopy(value)
    raise ConfigError(path, "must be a TOML value (table, array, string, number, boolean "
                      "or date)", value)


_NEIGHBOURS: tuple = ()


def _neighbours() -> tuple:
    """(`units.convert_quantities`, `operating.validate_tables`): imported on first use (both
    modules import this one; pint itself is imported only for a string value), then
    read from a global, not imported again on every call."""
    global _NEIGHBOURS
    if not _NEIGHBOURS:
        from .operating import validate_tables
        from .units import convert_quantities

        _NEIGHBOURS = (convert_quantities, validate_tables)
    return _NEIGHBOURS


def validate(d: Mapping) -> dict:
    """Check a configuration and return a normalized deep copy.

    The result is a plain dict with every default filled in: numbers as float
    (``planets`` and override ``planet`` as int), ``planet_angles_deg`` always
    present (default equally spaced, planet 1 at 0 deg), every bearing and mesh
    field present, ``planet_overrides`` always present (possibly empty; the
    override tables keep only the fields given).  ``name`` is kept when given;
    ``montecarlo`` and ``sweep`` are copied as plain TOML data (only checked to be
    representable in TOML; the studies check their meaning).  Every numeric field is
    also bounded to the representable range of its kind (`schema.QUANTITIES`), and
    ``planets`` to `schema.MAX_PLANETS`.  Validating a normalized dict again returns an
    equal dict.

    Numeric fields may be quantity strings ("6.19 kN/um", "24 mm"): they are converted to
    the field's unit (SI, angles in deg) first, by `planetmodes.units` (pint).

    Raises ``ConfigError`` naming the first offending field.
    """
    _table(d, "config")
    convert_quantities, validate_tables = _neighbours()
    d = convert_quantities(d)
    _check_keys(d, _TOP_KEYS, "")
    for key in ("planets", *parameters.GEAR_ANGLES, *BODY_NAMES, "sun_mesh", "ring_mesh"):
        if key not in d:
            raise ConfigError(key, "required field is missing")
    out: dict = {}
    if "name" in d:
        out["name"] = text(d["name"], "name")
    planets = integer(d["planets"], "planets", 1)
    if planets > MAX_PLANETS:
        raise ConfigError("planets", f"must be <= {MAX_PLANETS} (no planetary gear has more; "
                          "the limit keeps a solve within memory and minutes)", planets)
    out["planets"] = planets
    out["planet_angles_deg"] = _planet_angles(d.get("planet_angles_deg", _MISSING), planets)
    for key, p in parameters.GEAR_ANGLES.items():
        out[key] = _angle(d[key], key, p.low, p.high)
    for name in BODY_NAMES:
        out[name] = _body(d[name], name)
    out["sun_mesh"] = _mesh(d["sun_mesh"], "sun_mesh")
    out["ring_mesh"] = _mesh(d["ring_mesh"], "ring_mesh")
    out["planet_overrides"] = _overrides(d.get("planet_overrides", []), planets)
    for key in ("montecarlo", "sweep"):
        if key in d:
            out[key] = _plain_copy(_table(d[key], key), key)
    out.update(validate_tables(d, out))
    return out


# Resolution (the per-planet view) lives in `planetmodes.resolved`; re-exported here.
from .resolved import ResolvedGear, resolve, resolve_normalized  # noqa: E402, F401


def __getattr__(name: str):
    """`load_toml`, `loads_toml`, `dumps_toml` live in `planetmodes.toml`; re-exported here."""
    if name in _TOML_NAMES:
        from . import toml

        return getattr(toml, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
