//! Every compliant element of the model as a spring `k (a_A . q_A + a_B . q_B)^2`.
//!
//! Bearings of central members connect to ground (one body), planet bearings
//! connect the planet to the carrier, meshes connect the sun or ring to a planet.
//! Geometry follows docs/model.md (corrections to Eqs. 7, 8 and 12 included).

use crate::model::kinematics::{point_along, rotation_about, Frame};
use crate::model::{Layout, CARRIER, RING, SUN};
use nalgebra::{Vector3, Vector6};

/// What an element is, for naming and energy bookkeeping.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tag {
    /// bearing `k` of body `body`, component 0..6 = x, y, z, phi, theta, beta
    Bearing { body: usize, k: usize, comp: usize },
    SunMesh { planet: usize },
    SunTilt { planet: usize },
    RingMesh { planet: usize },
    RingTilt { planet: usize },
}

const COMPONENTS: [&str; 6] = ["x", "y", "z", "phi", "theta", "beta"];

impl Tag {
    /// User-facing name, planets 1-based: "planet2.bearings[0].theta", "ring_mesh.planet3.tilt".
    pub fn name(&self) -> String {
        let body = |b: usize| match b {
            SUN => "sun".to_string(),
            RING => "ring".to_string(),
            CARRIER => "carrier".to_string(),
            _ => format!("planet{}", b - 2),
        };
        match *self {
            Tag::Bearing { body: b, k, comp } => format!("{}.bearings[{k}].{}", body(b), COMPONENTS[comp]),
            Tag::SunMesh { planet } => format!("sun_mesh.planet{}", planet + 1),
            Tag::SunTilt { planet } => format!("sun_mesh.planet{}.tilt", planet + 1),
            Tag::RingMesh { planet } => format!("ring_mesh.planet{}", planet + 1),
            Tag::RingTilt { planet } => format!("ring_mesh.planet{}.tilt", planet + 1),
        }
    }
}

/// One spring. `body_b` is None for a spring to ground.
#[derive(Clone, Copy, Debug)]
pub struct Element {
    pub tag: Tag,
    pub stiffness: f64,
    pub body_a: usize,
    pub row_a: Vector6<f64>,
    pub body_b: Option<usize>,
    pub row_b: Vector6<f64>,
}

/// Geometry of planet i shared by its bearings and meshes.
struct PlanetGeometry {
    frame: Frame,
    /// where the planet axis crosses the datum plane, in E (Eq. 4)
    axis: Vector3<f64>,
}

/// Calls `f` once per element, in a fixed order: central bearings (sun, ring,
/// carrier), then per planet its bearings, sun mesh, sun tilt, ring mesh, ring tilt.
#[inline(always)]
pub fn for_each_element(l: &Layout, x: &[f64], mut f: impl FnMut(Element)) {
    let (phi_sp, phi_rp, psi) = (x[0], x[1], x[2]);
    let s = phi_sp + phi_rp;
    let (cpsi, spsi) = (psi.cos(), psi.sin());
    // the same for every planet: computed once
    let (sin_sp, cos_sp) = phi_sp.sin_cos();
    let tan_sp = phi_sp.tan();
    let sec_rp = 1.0 / phi_rp.cos();
    let (sin_s, cos_s) = s.sin_cos();
    let r_s = x[l.body(SUN, 0)];
    let r_r = x[l.body(RING, 0)];
    let e = |b: usize| x[l.body(b, 4)];
    let centre = |b: usize, axis: Vector3<f64>| axis + Vector3::new(0.0, 0.0, e(b));
    let zero = Vector6::zeros();

    for h in [SUN, RING, CARRIER] {
        for k in 0..l.bearing_counts[h] {
            let (z, radial, axial, tilt, torsional) = bearing(l, x, h, k);
            let rho = Vector3::new(0.0, 0.0, z - e(h));
            for comp in 0..6 {
                let dir = unit(comp % 3);
                let (row, stiffness) = match comp {
                    0 | 1 => (point_along(Frame::FIXED, rho, dir), radial),
                    2 => (point_along(Frame::FIXED, rho, dir), axial),
                    3 | 4 => (rotation_about(Frame::FIXED, dir), tilt),
                    _ => (rotation_about(Frame::FIXED, dir), torsional),
                };
                f(Element { tag: Tag::Bearing { body: h, k, comp }, stiffness, body_a: h, row_a: row, body_b: None, row_b: zero });
            }
        }
    }

    for i in 0..l.planets {
        let b = 3 + i;
        let r_p = x[l.body(b, 0)];
        let d = r_s + r_p;
        let frame = Frame::turned(x[l.planet_angle(i)]);
        let g = PlanetGeometry { frame, axis: frame.to_global(Vector3::new(d * tan_sp, -d, 0.0)) };
        let c_carrier = centre(CARRIER, Vector3::zeros());
        let c_planet = centre(b, g.axis);

        for k in 0..l.bearing_counts[b] {
            let (z, radial, axial, tilt, torsional) = bearing(l, x, b, k);
            let p = g.axis + Vector3::new(0.0, 0.0, z);
            for comp in 0..6 {
                let dir = g.frame.to_global(unit(comp % 3));
                let (ra, rb, stiffness) = if comp < 3 {
                    let kk = if comp < 2 { radial } else { axial };
                    (point_along(Frame::FIXED, p - c_carrier, dir), point_along(g.frame, p - c_planet, dir), kk)
                } else {
                    let kk = if comp < 5 { tilt } else { torsional };
                    (rotation_about(Frame::FIXED, dir), rotation_about(g.frame, dir), kk)
                };
                // deflection = planet point minus carrier point
                f(Element { tag: Tag::Bearing { body: b, k, comp }, stiffness, body_a: CARRIER, row_a: -ra, body_b: Some(b), row_b: rb });
            }
        }

        // sun-planet mesh: pitch point (r_s tan Phi_sp, -r_s, c) in E^i, normal (cos psi, 0, -sin psi)
        let (ks, kappa_s, c_s) = mesh(x, l.sun_mesh(i, 0));
        let p = g.frame.to_global(Vector3::new(r_s * tan_sp, -r_s, c_s));
        let n = g.frame.to_global(Vector3::new(cpsi, 0.0, -spsi));
        let (c_sun, planet) = (centre(SUN, Vector3::zeros()), Some(b));
        f(Element { tag: Tag::SunMesh { planet: i }, stiffness: ks, body_a: SUN, row_a: point_along(Frame::FIXED, p - c_sun, n), body_b: planet, row_b: -point_along(g.frame, p - c_planet, n) });
        let ax = g.frame.to_global(Vector3::y());
        f(Element { tag: Tag::SunTilt { planet: i }, stiffness: kappa_s, body_a: SUN, row_a: rotation_about(Frame::FIXED, ax), body_b: planet, row_b: -rotation_about(g.frame, ax) });

        // ring-planet mesh: each body at its own pitch point on the line of centres
        let (kr, kappa_r, c_r) = mesh(x, l.ring_mesh(i, 0));
        let u = g.frame.to_global(Vector3::new(sin_sp, -cos_sp, 0.0));
        let zc = Vector3::new(0.0, 0.0, c_r);
        let p_ring = u * (r_r * sec_rp) + zc;
        let p_planet = g.axis + u * (r_p * sec_rp) + zc;
        let n = g.frame.to_global(Vector3::new(cos_s * cpsi, sin_s * cpsi, spsi));
        let c_ring = centre(RING, Vector3::zeros());
        f(Element { tag: Tag::RingMesh { planet: i }, stiffness: kr, body_a: RING, row_a: point_along(Frame::FIXED, p_ring - c_ring, n), body_b: planet, row_b: -point_along(g.frame, p_planet - c_planet, n) });
        let ax = g.frame.to_global(Vector3::new(-sin_s, cos_s, 0.0));
        f(Element { tag: Tag::RingTilt { planet: i }, stiffness: kappa_r, body_a: RING, row_a: rotation_about(Frame::FIXED, ax), body_b: planet, row_b: -rotation_about(g.frame, ax) });
    }
}

/// All elements in order (allocates; the hot path uses `for_each_element`).
pub fn elements(l: &Layout, x: &[f64]) -> Vec<Element> {
    let mut out = Vec::new();
    for_each_element(l, x, |e| out.push(e));
    out
}

fn unit(axis: usize) -> Vector3<f64> {
    // a match, not an indexed store: the store-then-load through the stack stalled assembly
    match axis {
        0 => Vector3::x(),
        1 => Vector3::y(),
        _ => Vector3::z(),
    }
}

fn bearing(l: &Layout, x: &[f64], b: usize, k: usize) -> (f64, f64, f64, f64, f64) {
    let s = l.bearing(b, k, 0);
    (x[s], x[s + 1], x[s + 2], x[s + 3], x[s + 4])
}

fn mesh(x: &[f64], s: usize) -> (f64, f64, f64) {
    (x[s], x[s + 1], x[s + 2])
}
