//! Every compliant element of the model as a spring `k (a_A . q_A + a_B . q_B)^2`.
//!
//! Bearings of central members connect to ground (one body), planet bearings
//! connect the planet to the carrier, meshes connect the sun or ring to a planet.
//! Geometry follows docs/model.md (corrections to Eqs. 7, 8 and 12 included).

use crate::model::dual::Real;
use crate::model::kinematics::{point_along, rotation_about, Frame};
use crate::model::params::{self, BearingField, BodyField, MeshField};
use crate::model::{Layout, BETA, CARRIER, CENTRAL, DOF_NAMES, PHI, RING, SUN, THETA, X, Y, Z};
use nalgebra::{Vector3, Vector6};

/// The bodies an element's deflection depends on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coupling {
    /// a spring from body `b` to ground: deflection `a . q_b`
    Ground(usize),
    /// a spring between two different bodies: deflection `a . q_first + b . q_second`
    Pair(usize, usize),
}

impl Coupling {
    /// (first body, second body or None for ground).
    pub fn bodies(self) -> (usize, Option<usize>) {
        match self {
            Coupling::Ground(b) => (b, None),
            Coupling::Pair(a, b) => (a, Some(b)),
        }
    }
}

/// What an element is, for naming and energy bookkeeping; it also fixes which
/// bodies the element couples ([`Tag::coupling`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tag {
    /// bearing `k` of body `body` along or about its DOF `dof` (PHI..Z): a central
    /// member's bearing goes to ground, a planet's to the carrier
    Bearing { body: usize, k: usize, dof: usize },
    SunMesh { planet: usize },
    SunTilt { planet: usize },
    RingMesh { planet: usize },
    RingTilt { planet: usize },
    /// an element not generated from the gear's parameters (`assemble_with`, tests):
    /// its name and the bodies it couples
    Custom { name: &'static str, coupling: Coupling },
}

/// Bearing components in element order.
const BEARING_DOFS: [usize; 6] = [X, Y, Z, PHI, THETA, BETA];

impl Tag {
    /// User-facing element name, planets 1-based: "planet2.bearings[0].theta",
    /// "ring_mesh.planet3.tilt" (the parameter its stiffness comes from: [`Tag::parameter`]).
    pub fn name(&self) -> String {
        let body = |b: usize| match Layout::planet_of(b) {
            None => params::body_table(b).0.to_string(),
            Some(i) => format!("planet{}", i + 1),
        };
        match *self {
            Tag::Bearing { body: b, k, dof } => format!("{}.bearings[{k}].{}", body(b), DOF_NAMES[dof]),
            Tag::SunMesh { planet } => format!("sun_mesh.planet{}", planet + 1),
            Tag::SunTilt { planet } => format!("sun_mesh.planet{}.tilt", planet + 1),
            Tag::RingMesh { planet } => format!("ring_mesh.planet{}", planet + 1),
            Tag::RingTilt { planet } => format!("ring_mesh.planet{}.tilt", planet + 1),
            Tag::Custom { name, .. } => name.to_string(),
        }
    }

    /// Path of the parameter the element's stiffness is ("planet.bearings[0].tilt@2"
    /// for "planet2.bearings[0].theta", "ring_mesh.tilt_stiffness@3" for
    /// "ring_mesh.planet3.tilt"); None for a custom element.
    pub fn parameter(&self) -> Option<String> {
        Some(match *self {
            Tag::Bearing { body, k, dof } => params::bearing_path(body, k, BearingField::stiffness_for(dof)),
            Tag::SunMesh { planet } => params::mesh_path(false, planet, MeshField::Stiffness),
            Tag::SunTilt { planet } => params::mesh_path(false, planet, MeshField::TiltStiffness),
            Tag::RingMesh { planet } => params::mesh_path(true, planet, MeshField::Stiffness),
            Tag::RingTilt { planet } => params::mesh_path(true, planet, MeshField::TiltStiffness),
            Tag::Custom { .. } => return None,
        })
    }

    /// The slot of that parameter in the flat vector of `l` (the element's stiffness is
    /// `x[slot]`); None for a custom element.
    pub fn stiffness_slot(&self, l: &Layout) -> Option<usize> {
        Some(match *self {
            Tag::Bearing { body, k, dof } => l.bearing(body, k, BearingField::stiffness_for(dof)),
            Tag::SunMesh { planet } => l.sun_mesh(planet, MeshField::Stiffness),
            Tag::SunTilt { planet } => l.sun_mesh(planet, MeshField::TiltStiffness),
            Tag::RingMesh { planet } => l.ring_mesh(planet, MeshField::Stiffness),
            Tag::RingTilt { planet } => l.ring_mesh(planet, MeshField::TiltStiffness),
            Tag::Custom { .. } => return None,
        })
    }

    /// The bodies the element couples: central bearings to ground, planet bearings
    /// (carrier, planet), meshes (sun or ring, planet).
    #[inline(always)]
    pub fn coupling(&self) -> Coupling {
        match *self {
            Tag::Bearing { body, .. } => match Layout::planet_of(body) {
                None => Coupling::Ground(body),
                Some(_) => Coupling::Pair(CARRIER, body),
            },
            Tag::SunMesh { planet } | Tag::SunTilt { planet } => Coupling::Pair(SUN, Layout::planet_body(planet)),
            Tag::RingMesh { planet } | Tag::RingTilt { planet } => Coupling::Pair(RING, Layout::planet_body(planet)),
            Tag::Custom { coupling, .. } => coupling,
        }
    }
}

/// One spring `k (a_A . q_A + a_B . q_B)^2`, A and B the bodies of `tag.coupling()`
/// (`row_b` is zero for a spring to ground). Rows are over the body's DOFs
/// (PHI..Z) in its own basis; k in N/m for a displacement, N m/rad for a rotation.
/// The scalar is `f64` (assembly) or a dual number (exact derivatives,
/// `crate::model::derivative`).
#[derive(Clone, Copy, Debug)]
pub struct Element<T = f64> {
    pub tag: Tag,
    pub stiffness: T,
    pub row_a: Vector6<T>,
    pub row_b: Vector6<T>,
}

impl<T> Element<T> {
    #[inline(always)]
    pub fn coupling(&self) -> Coupling {
        self.tag.coupling()
    }
}

/// Geometry of planet i shared by its bearings and meshes.
struct PlanetGeometry<T> {
    frame: Frame<T>,
    /// where the planet axis crosses the datum plane, in E (Eq. 4)
    axis: Vector3<T>,
}

/// Calls `f` once per element, in a fixed order: central bearings (sun, ring,
/// carrier), then per planet its bearings, sun mesh, sun tilt, ring mesh, ring tilt;
/// each bearing's components in the order x, y, z, phi, theta, beta. Any scalar
/// ([`Real`]): `x` of duals gives every row with its derivative.
#[inline(always)]
pub fn for_each_element<T: Real>(l: &Layout, x: &[T], mut f: impl FnMut(Element<T>)) {
    let (phi_sp, phi_rp, psi) = l.pressure_and_helix_angles(x);
    let s = phi_sp + phi_rp;
    let (cpsi, spsi) = (psi.cos(), psi.sin());
    // the same for every planet: computed once
    let (sin_sp, cos_sp) = phi_sp.sin_cos();
    let tan_sp = phi_sp.tan();
    let sec_rp = T::one() / phi_rp.cos();
    let (sin_s, cos_s) = s.sin_cos();
    let r_s = x[l.body(SUN, BodyField::BaseRadius)];
    let r_r = x[l.body(RING, BodyField::BaseRadius)];
    let e = |b: usize| x[l.body(b, BodyField::MassCenter)];
    let centre = |b: usize, axis: Vector3<T>| axis + Vector3::new(T::zero(), T::zero(), e(b));
    let zero = Vector6::from_element(T::zero());

    for h in CENTRAL {
        for k in 0..l.bearing_counts[h] {
            let field = |f: BearingField| x[l.bearing(h, k, f)];
            let rho = Vector3::new(T::zero(), T::zero(), field(BearingField::AxialPosition) - e(h));
            for dof in BEARING_DOFS {
                let dir = unit(dof % 3);
                let row = if dof >= X { point_along(Frame::fixed(), rho, dir) } else { rotation_about(Frame::fixed(), dir) };
                let stiffness = field(BearingField::stiffness_for(dof));
                f(Element { tag: Tag::Bearing { body: h, k, dof }, stiffness, row_a: row, row_b: zero });
            }
        }
    }

    for i in 0..l.planets {
        let b = Layout::planet_body(i);
        let r_p = x[l.body(b, BodyField::BaseRadius)];
        let d = r_s + r_p;
        let frame = Frame::turned(x[l.planet_angle(i)]);
        let g = PlanetGeometry { frame, axis: frame.to_global(Vector3::new(d * tan_sp, -d, T::zero())) };
        let c_carrier = centre(CARRIER, Vector3::from_element(T::zero()));
        let c_planet = centre(b, g.axis);

        for k in 0..l.bearing_counts[b] {
            let field = |f: BearingField| x[l.bearing(b, k, f)];
            let p = g.axis + Vector3::new(T::zero(), T::zero(), field(BearingField::AxialPosition));
            for dof in BEARING_DOFS {
                let dir = g.frame.to_global(unit(dof % 3));
                let (ra, rb) = if dof >= X {
                    (point_along(Frame::fixed(), p - c_carrier, dir), point_along(g.frame, p - c_planet, dir))
                } else {
                    (rotation_about(Frame::fixed(), dir), rotation_about(g.frame, dir))
                };
                let stiffness = field(BearingField::stiffness_for(dof));
                // deflection = planet point minus carrier point (Coupling::Pair(CARRIER, planet))
                f(Element { tag: Tag::Bearing { body: b, k, dof }, stiffness, row_a: -ra, row_b: rb });
            }
        }

        // sun-planet mesh: pitch point (r_s tan Phi_sp, -r_s, c) in E^i, normal (cos psi, 0, -sin psi)
        let sun = |f: MeshField| x[l.sun_mesh(i, f)];
        let (ks, kappa_s, c_s) = (sun(MeshField::Stiffness), sun(MeshField::TiltStiffness), sun(MeshField::StiffnessCenter));
        let p = g.frame.to_global(Vector3::new(r_s * tan_sp, -r_s, c_s));
        let n = g.frame.to_global(Vector3::new(cpsi, T::zero(), -spsi));
        let c_sun = centre(SUN, Vector3::from_element(T::zero()));
        f(Element { tag: Tag::SunMesh { planet: i }, stiffness: ks, row_a: point_along(Frame::fixed(), p - c_sun, n), row_b: -point_along(g.frame, p - c_planet, n) });
        let ax = g.frame.to_global(unit(1));
        f(Element { tag: Tag::SunTilt { planet: i }, stiffness: kappa_s, row_a: rotation_about(Frame::fixed(), ax), row_b: -rotation_about(g.frame, ax) });

        // ring-planet mesh: each body at its own pitch point on the line of centres
        let ring = |f: MeshField| x[l.ring_mesh(i, f)];
        let (kr, kappa_r, c_r) = (ring(MeshField::Stiffness), ring(MeshField::TiltStiffness), ring(MeshField::StiffnessCenter));
        let u = g.frame.to_global(Vector3::new(sin_sp, -cos_sp, T::zero()));
        let zc = Vector3::new(T::zero(), T::zero(), c_r);
        let p_ring = u * (r_r * sec_rp) + zc;
        let p_planet = g.axis + u * (r_p * sec_rp) + zc;
        let n = g.frame.to_global(Vector3::new(cos_s * cpsi, sin_s * cpsi, spsi));
        let c_ring = centre(RING, Vector3::from_element(T::zero()));
        f(Element { tag: Tag::RingMesh { planet: i }, stiffness: kr, row_a: point_along(Frame::fixed(), p_ring - c_ring, n), row_b: -point_along(g.frame, p_planet - c_planet, n) });
        let ax = g.frame.to_global(Vector3::new(-sin_s, cos_s, T::zero()));
        f(Element { tag: Tag::RingTilt { planet: i }, stiffness: kappa_r, row_a: rotation_about(Frame::fixed(), ax), row_b: -rotation_about(g.frame, ax) });
    }
}

/// All elements in order (allocates; the hot path uses `for_each_element`).
pub fn elements(l: &Layout, x: &[f64]) -> Vec<Element> {
    let mut out = Vec::new();
    for_each_element(l, x, |e| out.push(e));
    out
}

fn unit<T: Real>(axis: usize) -> Vector3<T> {
    // a match, not an indexed store: the store-then-load through the stack stalled assembly
    let (o, z) = (T::one(), T::zero());
    match axis {
        0 => Vector3::new(o, z, z),
        1 => Vector3::new(z, o, z),
        _ => Vector3::new(z, z, o),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stiffness_is_the_slot_its_tag_names() {
        let (l, mut x) = crate::model::example_gear(4, 0.024);
        // distinct values, so a wrong slot cannot match by accident
        for (s, v) in x.iter_mut().enumerate() {
            if *v > 1e3 {
                *v *= 1.0 + 1e-3 * s as f64;
            }
        }
        let names = l.names();
        let els = elements(&l, &x);
        assert_eq!(els.len(), 6 * l.bearing_counts.iter().sum::<usize>() + 4 * l.planets);
        for e in &els {
            let path = e.tag.parameter().unwrap();
            let slot = names.iter().position(|n| *n == path).unwrap_or_else(|| panic!("{path}"));
            assert_eq!(e.stiffness, x[slot], "{} <- {path}", e.tag.name());
            assert_eq!(e.tag.stiffness_slot(&l), Some(slot), "{path}");
        }
        let tilt = els.iter().find(|e| e.tag.name() == "planet2.bearings[0].theta").unwrap();
        assert_eq!(tilt.tag.parameter().unwrap(), "planet.bearings[0].tilt@2");
        assert_eq!(tilt.coupling(), Coupling::Pair(CARRIER, Layout::planet_body(1)));
        let ring = els.iter().find(|e| e.tag.name() == "ring_mesh.planet3.tilt").unwrap();
        assert_eq!(ring.tag.parameter().unwrap(), "ring_mesh.tilt_stiffness@3");
        assert_eq!(ring.coupling(), Coupling::Pair(RING, Layout::planet_body(2)));
        let z = els.iter().find(|e| e.tag.name() == "carrier.bearings[1].z").unwrap();
        assert_eq!((z.coupling(), z.tag.parameter().unwrap().as_str()), (Coupling::Ground(CARRIER), "carrier.bearings[1].axial"));
    }
}
