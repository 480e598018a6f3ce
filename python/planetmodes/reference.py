"""Pure-numpy reference model: M and K of Eritenel & Parker (2009), Eqs. (5)-(14).

Written independently of the Rust core, straight from the deflection
definitions with the corrections of docs/model.md, so property tests can hold
the Rust assembly against it. Slow on purpose: one element at a time, global
3-vectors, no block tricks.

DOF order (Eqs. 15-16): bodies sun, ring, carrier, planet 1..p; per body
(phi, theta, beta, x, y, z). Central members use the fixed basis E, planet i
the basis E^i (E turned by alpha_i about E3).

Every spring is named as the Rust core names its elements ("sun_mesh.planet1",
"planet3.bearings[1].z", planets 1-based) and carries the parameter path of its
stiffness ("sun_mesh.stiffness@1", "planet.bearings[1].axial@3"), the syntax of the
studies and of the core's slot names.
"""

from __future__ import annotations

import numpy as np

from .config import ResolvedGear
from .schema import CENTRAL_MEMBERS

__all__ = ["mass_matrix", "stiffness_matrix", "elements", "gyroscopic_matrix",
           "centripetal_stiffness_matrix", "centripetal_force"]

SUN, RING, CARRIER = 0, 1, 2


def _rot_z(angle: float) -> np.ndarray:
    """Columns: E^i basis vectors expressed in E."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _basis(gear: ResolvedGear, body: int) -> np.ndarray:
    return np.eye(3) if body < 3 else _rot_z(gear.alpha[body - 3])


def _axis_point(gear: ResolvedGear, body: int) -> np.ndarray:
    """Where a body's axis crosses the datum plane, in E (m); Eq. (4) for planets."""
    if body < 3:
        return np.zeros(3)
    d = gear.bodies[SUN]["base_radius"] + gear.bodies[body]["base_radius"]
    return _basis(gear, body) @ np.array([d * np.tan(gear.phi_sp), -d, 0.0])


def _mass_centre(gear: ResolvedGear, body: int) -> np.ndarray:
    """Position of a body's mass centre in E (m)."""
    return _axis_point(gear, body) + np.array([0.0, 0.0, gear.bodies[body]["mass_center"]])


def _point_row(gear, body, point, direction):
    """6-vector a with a . q_body = direction . (displacement of `point` on `body`)."""
    basis = _basis(gear, body)
    rho = point - _mass_centre(gear, body)
    # u(P) = t + w x rho, so n . u = n . t + w . (rho x n)
    return np.concatenate([basis.T @ np.cross(rho, direction), basis.T @ direction])


def _rotation_row(gear, body, axis):
    """6-vector a with a . q_body = axis . (small rotation of `body`)."""
    return np.concatenate([_basis(gear, body).T @ axis, np.zeros(3)])


def elements(gear: ResolvedGear):
    """Every spring as (name, parameter, stiffness, [(body, row6), ...]), in the core's
    element order; deflection = sum row . q_body."""
    out = []
    p = gear.planets
    for h, hname in enumerate(CENTRAL_MEMBERS):
        for k, br in enumerate(gear.bodies[h]["bearings"]):
            pt = np.array([0.0, 0.0, br["axial_position"]])
            tag = f"{hname}.bearings[{k}]"
            for comp, axis, stiff in (("x", 0, "radial"), ("y", 1, "radial"), ("z", 2, "axial")):
                e = np.eye(3)[axis]
                out.append((f"{tag}.{comp}", f"{tag}.{stiff}", br[stiff], [(h, _point_row(gear, h, pt, e))]))
            for comp, axis, stiff in (("phi", 0, "tilt"), ("theta", 1, "tilt"), ("beta", 2, "torsional")):
                e = np.eye(3)[axis]
                out.append((f"{tag}.{comp}", f"{tag}.{stiff}", br[stiff], [(h, _rotation_row(gear, h, e))]))
    r_s = gear.bodies[SUN]["base_radius"]
    r_r = gear.bodies[RING]["base_radius"]
    S = gear.phi_sp + gear.phi_rp
    cpsi, spsi = np.cos(gear.psi), np.sin(gear.psi)
    for i in range(p):
        b = 3 + i
        Ei = _basis(gear, b)
        body = gear.bodies[b]
        r_p = body["base_radius"]
        centre = _axis_point(gear, b)
        # planet bearings: planet point minus carrier point, at the planet centre, in E^i
        for k, br in enumerate(body["bearings"]):
            pt = centre + np.array([0.0, 0.0, br["axial_position"]])
            tag = f"planet{i + 1}.bearings[{k}]"
            param = f"planet.bearings[{k}].{{}}@{i + 1}"
            for comp, axis, stiff in (("x", 0, "radial"), ("y", 1, "radial"), ("z", 2, "axial")):
                e = Ei[:, axis]
                out.append((f"{tag}.{comp}", param.format(stiff), br[stiff],
                            [(b, _point_row(gear, b, pt, e)), (CARRIER, -_point_row(gear, CARRIER, pt, e))]))
            for comp, axis, stiff in (("phi", 0, "tilt"), ("theta", 1, "tilt"), ("beta", 2, "torsional")):
                e = Ei[:, axis]
                out.append((f"{tag}.{comp}", param.format(stiff), br[stiff],
                            [(b, _rotation_row(gear, b, e)), (CARRIER, -_rotation_row(gear, CARRIER, e))]))
        # sun-planet mesh: pitch point (r_s tan Phi_sp, -r_s, c) in E^i, normal (cos psi, 0, -sin psi)
        sm = gear.sun_meshes[i]
        pt = Ei @ np.array([r_s * np.tan(gear.phi_sp), -r_s, sm["stiffness_center"]])
        n = Ei @ np.array([cpsi, 0.0, -spsi])
        out.append((f"sun_mesh.planet{i + 1}", f"sun_mesh.stiffness@{i + 1}", sm["stiffness"],
                    [(SUN, _point_row(gear, SUN, pt, n)), (b, -_point_row(gear, b, pt, n))]))
        ax = Ei[:, 1]
        out.append((f"sun_mesh.planet{i + 1}.tilt", f"sun_mesh.tilt_stiffness@{i + 1}", sm["tilt_stiffness"],
                    [(SUN, _rotation_row(gear, SUN, ax)), (b, -_rotation_row(gear, b, ax))]))
        # ring-planet mesh: each body at its own pitch point on the line of centres
        rm = gear.ring_meshes[i]
        u = Ei @ np.array([np.sin(gear.phi_sp), -np.cos(gear.phi_sp), 0.0])
        z = np.array([0.0, 0.0, rm["stiffness_center"]])
        pt_ring = r_r / np.cos(gear.phi_rp) * u + z
        pt_planet = centre + r_p / np.cos(gear.phi_rp) * u + z
        n = Ei @ np.array([np.cos(S) * cpsi, np.sin(S) * cpsi, spsi])
        out.append((f"ring_mesh.planet{i + 1}", f"ring_mesh.stiffness@{i + 1}", rm["stiffness"],
                    [(RING, _point_row(gear, RING, pt_ring, n)), (b, -_point_row(gear, b, pt_planet, n))]))
        ax = Ei @ np.array([-np.sin(S), np.cos(S), 0.0])
        out.append((f"ring_mesh.planet{i + 1}.tilt", f"ring_mesh.tilt_stiffness@{i + 1}", rm["tilt_stiffness"],
                    [(RING, _rotation_row(gear, RING, ax)), (b, -_rotation_row(gear, b, ax))]))
    return out


def stiffness_matrix(gear: ResolvedGear) -> np.ndarray:
    """K, shape (n, n) with n = 6 (p + 3), in N/m, N/rad and N m/rad."""
    n = 6 * (gear.planets + 3)
    K = np.zeros((n, n))
    for _, _, k, rows in elements(gear):
        a = np.zeros(n)
        for body, row in rows:
            a[6 * body:6 * body + 6] += row
        K += k * np.outer(a, a)
    return K


def mass_matrix(gear: ResolvedGear) -> np.ndarray:
    """M = diag(J^x, J^x, J^z, m, m, m) per body, shape (n, n), kg and kg m^2."""
    d = []
    for b in gear.bodies:
        d += [b["tilt_inertia"], b["tilt_inertia"], b["polar_inertia"], b["mass"], b["mass"], b["mass"]]
    return np.diag(np.array(d, dtype=float))


# ---- speed terms (docs/model.md "At speed") --------------------------------------------
# Tensor form of the linearized equations of a rigid body with inertia tensor I (its
# body basis), coordinates in the frame turning at Omega_f = Omega_c E3, spinning at
# omega_0 = Omega_b E3, with W = skew(Omega_f):
#   rotations:    G = W I + I W - skew(I omega_0),   C = -W I W + W skew(I omega_0)
#   translations: G = 2 m W,                         C = -m W W,   c = -m W W X_0
# (X_0 the mass centre's position in the body's basis). C is subtracted from K.


def _skew(v) -> np.ndarray:
    """skew(v) u = v x u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _speed_blocks(gear: ResolvedGear, body_speeds, carrier_speed):
    """Per body: (G 6x6, C 6x6, c 6) in (phi, theta, beta, x, y, z)."""
    e3 = np.array([0.0, 0.0, 1.0])
    W = _skew(carrier_speed * e3)   # E3 is also E3^i: the same in every body's basis
    out = []
    for b, body in enumerate(gear.bodies):
        inertia = np.diag([body["tilt_inertia"], body["tilt_inertia"], body["polar_inertia"]])
        m = body["mass"]
        h = _skew(inertia @ (body_speeds[b] * e3))
        G, C, c = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros(6)
        G[:3, :3] = W @ inertia + inertia @ W - h
        C[:3, :3] = -W @ inertia @ W + W @ h
        G[3:, 3:] = 2.0 * m * W
        C[3:, 3:] = -m * W @ W
        x0 = _basis(gear, b).T @ _mass_centre(gear, b)
        c[3:] = -m * W @ W @ x0
        out.append((G, C, c))
    return out


def _block_diagonal(gear: ResolvedGear, body_speeds, carrier_speed: float, which: int) -> np.ndarray:
    """The (n, n) block-diagonal matrix of block `which` (0: G, 1: C) of every body."""
    n = 6 * (gear.planets + 3)
    out = np.zeros((n, n))
    for b, blocks in enumerate(_speed_blocks(gear, body_speeds, carrier_speed)):
        out[6 * b:6 * b + 6, 6 * b:6 * b + 6] = blocks[which]
    return out


def gyroscopic_matrix(gear: ResolvedGear, body_speeds, carrier_speed: float) -> np.ndarray:
    """G, shape (n, n): body_speeds (p + 3,) rad/s absolute about E3, carrier_speed rad/s."""
    return _block_diagonal(gear, body_speeds, carrier_speed, 0)


def centripetal_stiffness_matrix(gear: ResolvedGear, body_speeds, carrier_speed: float) -> np.ndarray:
    """C, shape (n, n), the matrix subtracted from K."""
    return _block_diagonal(gear, body_speeds, carrier_speed, 1)


def centripetal_force(gear: ResolvedGear, body_speeds, carrier_speed: float) -> np.ndarray:
    """c, shape (n,), N."""
    return np.concatenate([c for _, _, c in _speed_blocks(gear, body_speeds, carrier_speed)])
