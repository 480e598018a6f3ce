"""TOML input and output of gear configurations.

Reading parses with the standard library's ``tomllib`` and validates with
`config.validate`; writing is our own small writer: tables as ``[a.b]``, lists of
tables as ``[[a.b]]``, everything else inline, floats by ``repr`` so that every
value loads back exactly. Validated configs round-trip:
``loads_toml(dumps_toml(cfg)) == validate(cfg)``.

Public API
----------
``load_toml(path)`` / ``loads_toml(text)``
    Read a TOML file / string and return the validated, normalized dict.
``dumps_toml(cfg, header_comment=None, comments=False)``
    Write a configuration back to TOML text.

`planetmodes.config` re-exports the three.
"""

from __future__ import annotations

import datetime
import numbers
import os
import re
import tomllib
from collections.abc import Mapping
from typing import Any, Callable

from . import parameters
from ._files import read_regular
from .config import BODY_NAMES, ConfigError, validate
from .schema import DOF_NAMES, FIXED, FIXED_DOFS, MAX_CONFIG_BYTES

__all__ = ["load_toml", "loads_toml", "dumps_toml"]


# --------------------------------------------------------------------------
# Field descriptions (unit, meaning): the comments of a commented TOML config
# --------------------------------------------------------------------------

_COMMENTS = {
    "name": "label of this configuration",
    "planets": "number of planets",
    **{p.name: parameters.comment(p) for p in parameters.TABLE},
    "planet": "which planet (1-based)",
    "bearings": "no bearings",
    FIXED: "held exactly (all six DOFs; a constraint, not a spring)",
    FIXED_DOFS: f"DOFs held exactly (any of {', '.join(DOF_NAMES)})",
}
_HEADER_COMMENTS = {
    "sun": "sun gear",
    "ring": "ring gear",
    "carrier": "carrier (no base radius)",
    "planet": "nominal planet (all planets unless overridden)",
    "sun_mesh": "nominal sun-planet mesh",
    "ring_mesh": "nominal ring-planet mesh",
    "sun.bearings": "sun bearing to ground",
    "ring.bearings": "ring bearing to ground",
    "carrier.bearings": "carrier bearing to ground",
    "planet.bearings": "planet bearing to the carrier",
    "planet_overrides": "mistuned planet: replaces the nominal values",
    "planet_overrides.bearings": "replaces the nominal planet bearings",
}


# --------------------------------------------------------------------------
# TOML reading
# --------------------------------------------------------------------------


def loads_toml(text: str, source: str = "<string>") -> dict:
    """Parse TOML text and return the validated, normalized configuration.

    A TOML syntax error (or nesting too deep for the parser) becomes a ``ConfigError``
    whose path is ``source``.
    """
    if not isinstance(text, str):
        raise ConfigError(source, "TOML text must be a string", type(text).__name__)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(source, f"invalid TOML ({exc})") from exc
    except RecursionError:
        raise ConfigError(source, "invalid TOML (arrays or tables nested too deeply)") from None
    return validate(data)


def load_toml(path: str | os.PathLike) -> dict:
    """Read a TOML configuration file and return the validated, normalized dict.

    A TOML syntax error becomes a ``ConfigError`` whose path is the file name
    (as given), and so does a path that is not a regular file (a FIFO or a device is
    refused at once, never read) or a file above `schema.MAX_CONFIG_BYTES`; errors
    opening the file (``OSError``) propagate unchanged.
    """
    raw = read_regular(path, "TOML config file", MAX_CONFIG_BYTES)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(os.fspath(path), f"invalid TOML (not UTF-8: {exc})") from exc
    return loads_toml(text, source=os.fspath(path))


# --------------------------------------------------------------------------
# TOML writing
# --------------------------------------------------------------------------

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n",
            "\f": "\\f", "\r": "\\r"}


def _toml_key(key: Any) -> str:
    """A TOML key: bare when possible, else a quoted basic string."""
    key = str(key)
    return key if _BARE_KEY.match(key) else _toml_string(key)


def _toml_string(s: str) -> str:
    """A TOML basic string with the required escapes."""
    parts = []
    for ch in s:
        if ch in _ESCAPES:
            parts.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            parts.append(f"\\u{ord(ch):04X}")
        else:
            parts.append(ch)
    return '"' + "".join(parts) + '"'


def _toml_value(value: Any) -> str:
    """A TOML value written inline (scalar, array or inline table).

    Floats use ``repr`` so they round-trip exactly (nan/inf included).
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (datetime.datetime, datetime.date, datetime.time)):
        return value.isoformat()
    if isinstance(value, Mapping):
        inner = ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items())
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML: {value!r}")


def _is_table_array(value: Any) -> bool:
    """True for a non-empty list whose items are all tables (written as [[...]])."""
    return (isinstance(value, (list, tuple)) and len(value) > 0
            and all(isinstance(v, Mapping) for v in value))


def _line(key: Any, value: Any, comment: str | None) -> str:
    """One ``key = value`` line, with an optional trailing comment."""
    text = f"{_toml_key(key)} = {_toml_value(value)}"
    return f"{text}  # {comment}" if comment else text


def _header(path: list, array: bool, comment: str | None) -> str:
    """A table header line ``[a.b]`` or ``[[a.b]]`` with an optional comment."""
    name = ".".join(_toml_key(k) for k in path)
    text = f"[[{name}]]" if array else f"[{name}]"
    return f"{text}  # {comment}" if comment else text


def _write_table(out: list, path: list, table: Mapping, array: bool = False,
                 comment: Callable[[list, Any], str | None] | None = None) -> None:
    """Append a table (header, its key/value lines, then its sub-tables) to ``out``.

    Generic: nested mappings become ``[a.b]`` tables, non-empty lists of mappings
    become ``[[a.b]]`` arrays of tables, everything else is written inline.
    ``comment(path, value)`` gives an optional trailing comment for a line or header.
    """
    note = comment or (lambda p, v: None)
    if out:
        out.append("")
    out.append(_header(path, array, note(path, None)))
    nested = []
    for key, value in table.items():
        if isinstance(value, Mapping) or _is_table_array(value):
            nested.append((key, value))
        else:
            out.append(_line(key, value, note(path + [key], value)))
    for key, value in nested:
        if isinstance(value, Mapping):
            _write_table(out, path + [key], value, comment=comment)
        else:
            for item in value:
                _write_table(out, path + [key], item, array=True, comment=comment)


def _config_comment(path: list, value: Any) -> str | None:
    """Comment for a config line (``value`` given) or header (``value`` None)."""
    if value is None:
        return _HEADER_COMMENTS.get(".".join(str(k) for k in path))
    if path[-1] == "bearings" and value != []:
        return None
    if path[-1] == "sun_mesh":
        return "this planet's sun-planet mesh (fields as in [sun_mesh])"
    if path[-1] == "ring_mesh":
        return "this planet's ring-planet mesh (fields as in [ring_mesh])"
    return _COMMENTS.get(path[-1])


def dumps_toml(cfg: Mapping, header_comment: str | None = None, *,
               comments: bool = False) -> str:
    """Write a configuration as TOML text that loads back to an equal normalized dict.

    ``cfg`` is validated (and so normalized) first; ``montecarlo`` and ``sweep``
    are written generically.  ``header_comment`` (may span several lines) is
    written first as ``#`` comment lines.  With ``comments=True`` each field
    gets a short ``# unit, meaning`` comment (for commented starting configs).
    Override meshes are written as inline tables.
    """
    cfg = validate(cfg)
    note = _config_comment if comments else None
    out: list[str] = []
    if header_comment:
        out += [f"# {ln}".rstrip() for ln in header_comment.splitlines()]
        out.append("")
    for key in ("name", "planets", "planet_angles_deg", "sun_pressure_angle_deg",
                "ring_pressure_angle_deg", "helix_angle_deg"):
        if key in cfg:
            out.append(_line(key, cfg[key], note([key], cfg[key]) if note else None))
    for key in (*BODY_NAMES, "sun_mesh", "ring_mesh"):
        _write_table(out, [key], cfg[key], comment=note)
    for override in cfg["planet_overrides"]:
        flat = {k: v for k, v in override.items() if k != "bearings"}
        # Write the mesh tables inline: keep them out of _write_table's nesting.
        meshes = {k: flat.pop(k) for k in ("sun_mesh", "ring_mesh") if k in flat}
        _write_table(out, ["planet_overrides"], flat, array=True, comment=note)
        for k, mesh in meshes.items():
            out.append(_line(k, mesh, note(["planet_overrides", k], mesh) if note else None))
        if "bearings" in override:
            if override["bearings"]:
                for b in override["bearings"]:
                    _write_table(out, ["planet_overrides", "bearings"], b, array=True,
                                 comment=note)
            else:
                out.append(_line("bearings", [], "no bearings on this planet" if note else None))
    for key in ("operating", "teeth", "montecarlo", "sweep"):
        if key in cfg:
            _write_table(out, [key], cfg[key])
    return "\n".join(out) + "\n"
