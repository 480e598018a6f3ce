"""Quantity strings in configs: ``stiffness = "6.19 kN/um"``, ``base_radius = "24 mm"``.

A numeric config field may be written as a string holding a number and a unit; it is
converted once, at validation, to the field's unit (`schema.FIELD_UNITS`: SI, angles in
degrees) with pint, after checking that the unit measures the right thing (a length for
``base_radius``, a translational stiffness for ``stiffness``, ...). Plain numbers are
taken as they are, in those units. pint is imported only when a string value is met.

Conversion is exact in the sense of pint's unit definitions: "6.19 kN/um" gives
6.19e9 N/m, "200 g" 0.2 kg, "50 kg mm^2" 5e-5 kg m^2, "1 N mm/rad" 1e-3 N m/rad,
"0.5 rad" 28.6479 deg. A radian is dimensionless in pint, so a rotational stiffness may
also be written in N m (per radian understood).

Public API: `to_si(value, unit, path)` for one value, `convert_quantities(config)` for a
whole config (a copy with every quantity string replaced by its number).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import lru_cache

from .config import ConfigError
from .schema import FIELD_UNITS, UNIT_QUANTITIES

__all__ = ["to_si", "convert_quantities", "PINT_HINT"]

PINT_HINT = "pip install pint"

_NUMBER_FIRST = re.compile(r"^[+-]?(\d|\.\d)")
"""A quantity string starts with its number ("24 mm"; "mm" alone is not a value)."""

# the pint spelling of the config units of schema.FIELD_UNITS
_PINT_UNITS = {"deg": "degree", "m": "meter", "kg": "kilogram", "kg m^2": "kilogram * meter ** 2",
               "N/m": "newton / meter", "N m/rad": "newton * meter / radian"}


@lru_cache(maxsize=1)
def _registry():
    try:
        import pint
    except ImportError as exc:  # a declared dependency: only a broken install gets here
        raise ImportError(f"quantity strings in a config need pint: {PINT_HINT}") from exc
    return pint.UnitRegistry()


def _expected(unit: str) -> str:
    quantity = UNIT_QUANTITIES.get(unit, "quantity")
    return f"{'an' if quantity[0] in 'aeiou' else 'a'} {quantity} (e.g. in {unit})"


def to_si(value, unit: str, path: str) -> float:
    """A quantity string converted to `unit` (a unit of `schema.FIELD_UNITS`); a number is
    returned unchanged. Raises ConfigError naming `path` for a string that is not a number
    with a unit, or whose unit does not measure what `unit` measures."""
    if not isinstance(value, str):
        return value
    ureg = _registry()
    import pint

    text = value.strip()
    if not _NUMBER_FIRST.match(text):
        raise ConfigError(path, f"must be a number, or a quantity with its unit: {_expected(unit)}", value)
    try:
        q = ureg.Quantity(text)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError, SyntaxError,
            AssertionError, KeyError, IndexError):
        raise ConfigError(path, f"must be a number, or a quantity with its unit: {_expected(unit)}",
                          value) from None
    if not isinstance(q, ureg.Quantity) or not hasattr(q, "magnitude"):
        raise ConfigError(path, f"must be a number, or a quantity with its unit: {_expected(unit)}", value)
    target = ureg.Unit(_PINT_UNITS[unit])
    if q.unitless and not target.dimensionless:
        raise ConfigError(path, f"must be a number, or a quantity with its unit: this string has "
                          f"no unit (plain numbers are in {unit})", value)
    if q.unitless and unit == "deg":
        raise ConfigError(path, "must be a number, or a quantity with its unit: this string has "
                          "no unit (plain numbers are in deg)", value)
    try:
        out = q.to(target).magnitude
    except pint.errors.DimensionalityError:
        raise ConfigError(path, f"wrong dimension {q.dimensionality}: expected {_expected(unit)}, "
                          f"of dimension {target.dimensionality}", value) from None
    try:
        return float(out)
    except (TypeError, ValueError):
        raise ConfigError(path, f"must be a number, or a quantity with its unit: {_expected(unit)}",
                          value) from None


def _has_string(value) -> bool:
    """True when a string is anywhere in the (nested) config data `value` (an explicit
    stack of containers: no call and no push per number)."""
    stack = [value]
    pop, push = stack.pop, stack.append
    while stack:
        v = pop()
        kind = type(v)
        if kind is dict or (kind is not list and kind is not tuple and isinstance(v, Mapping)):
            items = v.values()
        elif kind is list or kind is tuple or isinstance(v, (list, tuple)):
            items = v
        elif kind is str or isinstance(v, str):
            return True
        else:
            continue
        for x in items:
            t = type(x)
            if t is float or t is int or t is bool:
                continue
            if t is str:
                return True
            push(x)
    return False


def _convert_table(table, path: str):
    """A copy of a body, bearing or mesh table (or an override) with its quantity strings
    converted; other keys and values untouched (validation judges them)."""
    if not isinstance(table, Mapping):
        return table
    out = {}
    for key, value in table.items():
        where = f"{path}.{key}" if path else str(key)
        if key in ("bearings",) and isinstance(value, (list, tuple)):
            out[key] = [_convert_table(b, f"{where}[{k}]") for k, b in enumerate(value)]
        elif key in ("sun_mesh", "ring_mesh") and isinstance(value, Mapping):
            out[key] = _convert_table(value, where)
        elif isinstance(value, str) and key in FIELD_UNITS:
            out[key] = to_si(value, FIELD_UNITS[key], where)
        else:
            out[key] = value
    return out


def convert_quantities(config):
    """The config with every quantity string of a numeric field converted to that field's
    unit (`schema.FIELD_UNITS`); the config itself when it holds no string numbers. Keys
    that are not numeric fields (``name``, study tables) are left as they are."""
    if not isinstance(config, Mapping) or not _has_string(
            {k: v for k, v in config.items() if k not in ("name", "montecarlo", "sweep")}):
        return config
    out = dict(config)
    for key, value in config.items():
        if key in ("name", "montecarlo", "sweep", "planets"):
            continue
        if key == "planet_angles_deg" and isinstance(value, (list, tuple)):
            out[key] = [to_si(a, "deg", f"{key}[{i}]") for i, a in enumerate(value)]
        elif key in FIELD_UNITS and isinstance(value, str):
            out[key] = to_si(value, FIELD_UNITS[key], key)
        elif key == "planet_overrides" and isinstance(value, (list, tuple)):
            out[key] = [_convert_table(o, f"{key}[{k}]") for k, o in enumerate(value)]
        elif isinstance(value, Mapping):
            out[key] = _convert_table(value, key)
    return out
