"""The resolved gear: the per-planet view of a normalized config (`config.validate`), with
each planet's overrides applied and the angles in rad, as the assembly and the pure-numpy
reference model (`planetmodes.reference`) read it."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from . import parameters
from .schema import CENTRAL_MEMBERS, DOF_NAMES, FIXED, FIXED_DOFS, HELD_KEYS

_BODY_FIELDS = frozenset(parameters.BODY)


@dataclass(frozen=True)
class ResolvedGear:
    """Per-planet view of a gear, as used by the assembly.

    Angles are in rad.  ``bodies`` lists sun, ring, carrier, planet 1..p; each is
    a dict with ``base_radius`` (m; 0.0 for the carrier), ``mass`` (kg),
    ``tilt_inertia`` and ``polar_inertia`` (kg m^2), ``mass_center`` (m) and
    ``bearings`` (tuple of dicts with ``axial_position`` (m), ``radial`` and
    ``axial`` (N/m), ``tilt`` and ``torsional`` (N m/rad)).  ``sun_meshes`` and
    ``ring_meshes`` hold one dict per planet with ``stiffness`` (N/m),
    ``tilt_stiffness`` (N m/rad) and ``stiffness_center`` (m). ``held`` lists, per
    body in the same order, the names of its held DOFs (`schema.DOF_NAMES`, in DOF
    order; empty when none is held).
    """

    planets: int
    alpha: tuple[float, ...]      # (p,) planet angles, rad
    phi_sp: float                 # rad
    phi_rp: float                 # rad
    psi: float                    # rad
    bodies: tuple[dict, ...]      # 3 + p: sun, ring, carrier, planet 1..p
    sun_meshes: tuple[dict, ...]  # p
    ring_meshes: tuple[dict, ...] # p
    held: tuple[tuple[str, ...], ...] = ()  # 3 + p: held DOF names per body


def _resolved_body(body: Mapping, override: Mapping | None = None) -> dict:
    """Body dict of the resolved form: nominal fields merged with an override."""
    merged = {"base_radius": 0.0}
    merged.update({k: v for k, v in body.items() if k != "bearings" and k not in HELD_KEYS})
    bearings = body["bearings"]
    if override:
        merged.update({k: v for k, v in override.items() if k in _BODY_FIELDS})
        bearings = override.get("bearings", bearings)
    merged["bearings"] = tuple(dict(b) for b in bearings)
    return merged


def _held_dofs(body: Mapping, override: Mapping | None = None) -> tuple[str, ...]:
    """The held DOF names of a body (an override's keys replace the body's one by one)."""
    keys = {**{k: body[k] for k in HELD_KEYS if k in body},
            **{k: override[k] for k in HELD_KEYS if override and k in override}}
    if keys.get(FIXED, False):
        return tuple(DOF_NAMES)
    return tuple(d for d in DOF_NAMES if d in keys.get(FIXED_DOFS, ()))


def resolve(cfg: Mapping) -> ResolvedGear:
    """Apply the planet overrides and convert the angles to rad.

    ``cfg`` should be a normalized dict (from ``validate``/``load_toml``); it is
    validated again here (idempotent), so a raw dict works as well.  Planet i's
    body is the [planet] table merged with planet i's override (an override's
    ``bearings`` list replaces the nominal list); its meshes are the nominal
    meshes merged with the override's mesh tables.
    """
    from .config import validate

    return resolve_normalized(validate(cfg))


def resolve_normalized(cfg: Mapping) -> ResolvedGear:
    """`resolve` of a config already normalized by `validate` (not checked again)."""
    p = cfg["planets"]
    overrides = {o["planet"]: o for o in cfg["planet_overrides"]}
    bodies = [_resolved_body(cfg[name]) for name in CENTRAL_MEMBERS]
    held = [_held_dofs(cfg[name]) for name in CENTRAL_MEMBERS]
    sun_meshes, ring_meshes = [], []
    for i in range(1, p + 1):
        o = overrides.get(i, {})
        bodies.append(_resolved_body(cfg["planet"], o))
        held.append(_held_dofs(cfg["planet"], o))
        sun_meshes.append({**cfg["sun_mesh"], **o.get("sun_mesh", {})})
        ring_meshes.append({**cfg["ring_mesh"], **o.get("ring_mesh", {})})
    return ResolvedGear(
        planets=p,
        alpha=tuple(math.radians(a) for a in cfg["planet_angles_deg"]),
        phi_sp=math.radians(cfg["sun_pressure_angle_deg"]),
        phi_rp=math.radians(cfg["ring_pressure_angle_deg"]),
        psi=math.radians(cfg["helix_angle_deg"]),
        bodies=tuple(bodies),
        sun_meshes=tuple(sun_meshes),
        ring_meshes=tuple(ring_meshes),
        held=tuple(held),
    )
