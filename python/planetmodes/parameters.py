"""The gear's parameters: the one table of the Rust core (`_core.parameter_table()`).

Every numeric field of a gear config has one `Parameter`: its name as the config
writes it, its unit in the config (SI; angles in deg), its bound, its default and a
one-line description. Config validation (`config.py`), the flat packing for the core
(`gear.py`) and the parameter paths of the studies (`paths.py`) read their field
lists from here, so a field is added in one place (`rust/model/params.rs`).

Parameter paths name one value of one gear, planets 1-based after ``@``:
``helix_angle_deg``, ``planet_angles_deg@2``, ``sun.mass``, ``carrier.bearings[1].radial``,
``planet.polar_inertia@3``, ``planet.bearings[0].radial@2``, ``sun_mesh.stiffness@1``.
They are also the core's slot names (`_core.param_names`) and what its errors quote.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from . import _core

__all__ = ["Parameter", "TABLE", "GEAR_ANGLES", "PLANET_ANGLES", "BODY", "BEARING", "MESH",
           "path", "comment", "slot_names", "slot_index"]


@dataclass(frozen=True)
class Parameter:
    """One numeric config field (a row of `rust/model/params.rs`)."""

    name: str
    """The key as the config writes it."""
    group: str
    """"gear" (top level), "planet_angle", "body", "bearing" or "mesh"."""
    unit: str
    """SI unit in the config ("deg" for angles; the core's slots hold rad)."""
    bound: str
    """"positive" (> 0), "nonneg" (>= 0), "finite" or "range" (open, `low`..`high`)."""
    low: float | None
    high: float | None
    default: float | None
    """The value when the config omits the field (None: required, or computed)."""
    required: bool
    tables: tuple[str, ...]
    """The config tables that have the field (the carrier has no base_radius)."""
    description: str


TABLE: tuple[Parameter, ...] = tuple(
    Parameter(**{**row, "tables": tuple(row["tables"])}) for row in _core.parameter_table()
)


def _group(name: str) -> dict[str, Parameter]:
    return {p.name: p for p in TABLE if p.group == name}


#: The top-level angles, in config order.
GEAR_ANGLES: dict[str, Parameter] = _group("gear")
#: The planet angles (one value per planet).
PLANET_ANGLES: Parameter = next(p for p in TABLE if p.group == "planet_angle")
#: Fields of a body table ([sun], [ring], [carrier], [planet]), in slot order.
BODY: dict[str, Parameter] = _group("body")
#: Fields of a bearing table, in slot order.
BEARING: dict[str, Parameter] = _group("bearing")
#: Fields of a mesh table ([sun_mesh], [ring_mesh]), in slot order.
MESH: dict[str, Parameter] = _group("mesh")


def path(base: str, planet: int | None = None) -> str:
    """The parameter path of `base` ("sun_mesh.stiffness"), for planet `planet` (1-based)."""
    return base if planet is None else f"{base}@{planet}"


def comment(p: Parameter) -> str:
    """The config comment of a field: "N/m, axial stiffness"."""
    return f"{p.unit}, {p.description}"


@lru_cache(maxsize=256)
def slot_names(planets: int, bearing_counts: tuple[int, ...]) -> tuple[str, ...]:
    """The paths of the core's flat parameter slots of a layout (`_core.param_names`), in
    slot order; cached per layout (planet count and bearings per body)."""
    return tuple(_core.param_names(planets, list(bearing_counts)))


@lru_cache(maxsize=256)
def slot_index(planets: int, bearing_counts: tuple[int, ...]) -> dict[str, int]:
    """{parameter path: slot} of a layout (`slot_names`); the cached dict is shared, so
    callers read it and never change it."""
    return {n: i for i, n in enumerate(slot_names(planets, bearing_counts))}
