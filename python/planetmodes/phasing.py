"""Mesh phasing: what each mesh harmonic excites, from tooth counts and planet angles.

**Mesh phases.** A mesh's transmission error repeats with the mesh cycle (one tooth).
The sun-planet mesh of planet i, at angle alpha_i, sees the sun's teeth that the mesh of
planet 1 saw when the sun, turning relative to the carrier, was alpha_i behind: its phase
relative to planet 1's sun-planet mesh is, in mesh cycles,

    gamma_s[i] = sigma_s z_s alpha_i / (2 pi)   (mod 1),

sigma_s the sign of Omega_s - Omega_c (+1 when the sun turns about +E3 relative to the
carrier). Likewise the ring-planet meshes, gamma_r[i] = sigma_r z_r alpha_i / (2 pi),
with sigma_r = -sigma_s (the ring turns the other way relative to the carrier). The phase
of planet 1's ring-planet mesh relative to its sun-planet mesh, gamma_rs, depends on the
tooth geometry (tooth thickness, addenda, profile shift), which the lumped model does not
hold: it is an input (`sun_ring_phase`, cycles, default 0).

**Excitation.** Harmonic l of a transmission error of amplitude e (m) along a mesh's line
of action adds the force k e_j exp(-2 pi i l gamma_j) B_j^T to the DOFs (k the mesh
stiffness, B_j the mesh spring's row of `gear.elements()`): the spring's force is
k (deflection - e). `MeshExcitation` builds this force vector (n,), complex.

**Participation.** The generalized force of harmonic l on mode r is phi_r^T f_l (phi_r
mass-normalized). For equally spaced planets the pattern exp(-2 pi i l z_s alpha_i /
(2 pi)) across the planets has wavenumber k_l = l z_s mod p, and the cyclic symmetry
gives Parker's phasing rules: rotational-axial modes are excited only when k_l = 0,
translational-tilting modes only when k_l = +-1 (mod p), planet modes otherwise. The code
computes the participations; the rules are a consequence the tests check.

**Assembly.** Planets can be assembled at angle alpha_i only when (z_s + z_r) alpha_i /
(2 pi) is an integer (the sun and ring teeth must both mesh with identical planets);
`assembly_check` reports each planet's value without making it an error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import ConfigError, integer, number

__all__ = ["MeshPhases", "MeshExcitation", "MeshParticipation", "mesh_phases", "assembly_check",
           "mesh_participation", "MESHES", "ASSEMBLY_TOL"]

MESHES = ("both", "sun", "ring")
"""Which meshes a `MeshExcitation` drives."""
ASSEMBLY_TOL = 1e-6
"""How far (z_s + z_r) alpha_i / 2 pi may be from an integer for planet i to assemble."""


def _teeth(gear) -> dict:
    teeth = gear._config.get("teeth")
    if not teeth:
        raise ConfigError("teeth", "mesh phasing needs the tooth counts: add a [teeth] table "
                          "(sun, ring, planet) to the config")
    return teeth


def _sun_sign(gear, operating) -> float:
    """sigma_s: the sign of Omega_s - Omega_c at `operating` (+1 without one)."""
    if operating is None:
        return 1.0
    op = operating if operating.speed_rpm != 0.0 else operating.at(1.0)
    s = gear.speeds(op)
    rel = s.sun - s.carrier
    return 1.0 if rel >= 0.0 else -1.0


@dataclass(frozen=True)
class MeshPhases:
    """Mesh phases in mesh cycles, in [0, 1): sun (p,) sun-planet meshes relative to planet
    1's; ring (p,) ring-planet meshes relative to planet 1's; sun_ring: planet 1's ring-planet
    mesh relative to its sun-planet mesh (the given `sun_ring_phase`); sign: sigma_s."""

    sun: np.ndarray
    ring: np.ndarray
    sun_ring: float
    sign: float


def mesh_phases(gear, operating=None, sun_ring_phase: float = 0.0) -> MeshPhases:
    """The mesh phases of `gear` (module documentation), from its ``[teeth]`` and planet
    angles; `operating` (an `OperatingPoint`) sets the direction of the sun relative to
    the carrier (default: +E3). Raises ConfigError without tooth counts."""
    teeth = _teeth(gear)
    srp = number(sun_ring_phase, "sun_ring_phase")
    sign = _sun_sign(gear, operating)
    alpha = np.asarray(gear.planet_angles_rad, dtype=float)
    alpha = alpha - alpha[0]
    turns = alpha / (2.0 * math.pi)
    return MeshPhases(np.mod(sign * teeth["sun"] * turns, 1.0), np.mod(-sign * teeth["ring"] * turns, 1.0),
                      float(np.mod(srp, 1.0)), sign)


def assembly_check(gear) -> list[dict]:
    """Per planet (1-based): its angle (deg, from planet 1), (z_s + z_r) alpha_i / 2 pi,
    whether that is an integer within `ASSEMBLY_TOL` (``ok``) and the nearest angle that
    assembles (deg). Never an error: unequal spacing that cannot be assembled is reported."""
    teeth = _teeth(gear)
    total = teeth["sun"] + teeth["ring"]
    alpha = np.asarray(gear.planet_angles_rad, dtype=float)
    out = []
    for i, a in enumerate(alpha - alpha[0]):
        value = total * a / (2.0 * math.pi)
        near = round(value)
        out.append({"planet": i + 1, "angle_deg": math.degrees(a), "value": value,
                    "ok": abs(value - near) <= ASSEMBLY_TOL, "nearest_deg": 360.0 * near / total})
    return out


@dataclass(frozen=True)
class MeshExcitation:
    """Harmonic `harmonic` (l >= 1) of a transmission error of amplitude `amplitude` (m)
    along the line of action of every mesh (``meshes`` "both", "sun" or "ring"), phased by
    `mesh_phases` (`operating`: the direction of rotation; `sun_ring_phase`: gamma_rs)."""

    harmonic: int = 1
    amplitude: float = 1e-6
    meshes: str = "both"
    operating: object = None
    sun_ring_phase: float = 0.0

    def __post_init__(self):
        integer(self.harmonic, "harmonic", 1)
        number(self.amplitude, "amplitude")
        number(self.sun_ring_phase, "sun_ring_phase")
        if self.meshes not in MESHES:
            raise ConfigError("meshes", f"must be one of {', '.join(MESHES)}", self.meshes)

    def vector(self, gear) -> np.ndarray:
        """The force vector f (n,) complex of this excitation on `gear` (N, N m)."""
        ph = mesh_phases(gear, self.operating, self.sun_ring_phase)
        names, k, bodies, rows = gear.elements()
        index = {name: e for e, name in enumerate(names)}
        f = np.zeros((gear.planets + 3, 6), dtype=complex)
        l = self.harmonic
        for side, phases, extra in (("sun", ph.sun, 0.0), ("ring", ph.ring, ph.sun_ring)):
            if self.meshes not in ("both", side):
                continue
            for i in range(gear.planets):
                e = index[f"{side}_mesh.planet{i + 1}"]
                force = k[e] * self.amplitude * np.exp(-2j * math.pi * l * (phases[i] + extra))
                for s in range(2):
                    if bodies[e, s] >= 0:
                        f[bodies[e, s]] += force * rows[e, s]
        return f.ravel()


@dataclass
class MeshParticipation:
    """Generalized forces of the mesh harmonics on the modes.

    harmonics: (L,) the harmonics l; forces: (L, N) complex phi_r^T f_l of the modes
    (N m^-1 ... in the units of f over sqrt(kg): mass-normalized modes), per unit
    transmission error amplitude (1 m); relative: (L, N) |forces| over the largest of
    that harmonic (0 where a harmonic excites nothing); types: the modes' types;
    frequencies_hz: (N,); wavenumber: (L,) l z_s mod p (meaningful for equal spacing).
    """

    harmonics: np.ndarray
    forces: np.ndarray
    relative: np.ndarray
    types: list
    frequencies_hz: np.ndarray
    wavenumber: np.ndarray

    def by_type(self) -> dict:
        """{type: (L,) share of |forces|^2 on the modes of that type}, per harmonic."""
        energy = np.abs(self.forces) ** 2
        total = energy.sum(axis=1)
        total = np.where(total > 0, total, 1.0)
        return {t: energy[:, [x == t for x in self.types]].sum(axis=1) / total for t in dict.fromkeys(self.types)}

    def table(self, top: int = 3) -> str:
        """Per harmonic: k_l and the share of each type, and the `top` most excited modes."""
        shares = self.by_type()
        lines = ["harmonic  k    " + "  ".join(f"{t[:14]:>14s}" for t in shares) + "  most excited modes"]
        for j, l in enumerate(self.harmonics):
            order = np.argsort(-np.abs(self.forces[j]), kind="stable")[:top]
            best = ", ".join(f"{r + 1} ({self.frequencies_hz[r]:.1f} Hz)" for r in order if self.relative[j, r] > 0)
            lines.append(f"{l:8d}  {self.wavenumber[j]:<3d}  " + "  ".join(f"{shares[t][j]:14.3f}" for t in shares)
                         + f"  {best}")
        return "\n".join(lines)


def mesh_participation(gear, harmonics=range(1, 6), operating=None, sun_ring_phase: float = 0.0,
                       meshes: str = "both") -> MeshParticipation:
    """`MeshParticipation` of the harmonics (an iterable of ints >= 1) on the modes of the
    gear at rest (`gear.modes()`), per unit transmission error (1 m)."""
    hs = np.array([integer(h, f"harmonics[{i}]", 1) for i, h in enumerate(harmonics)], dtype=int)
    if hs.size == 0:
        raise ConfigError("harmonics", "needs at least one harmonic", list(harmonics))
    modes = gear.modes()
    forces = np.array([modes.shapes.T @ MeshExcitation(int(h), 1.0, meshes, operating, sun_ring_phase).vector(gear)
                       for h in hs])
    top = np.abs(forces).max(axis=1, keepdims=True)
    relative = np.divide(np.abs(forces), top, out=np.zeros(forces.shape), where=top > 0)
    k = np.mod(hs * _teeth(gear)["sun"], gear.planets)
    return MeshParticipation(hs, forces, relative, list(modes.types), modes.frequencies_hz, k)
