//! The gear as a flat parameter vector plus a layout.
//!
//! Every numeric field of a gear lives in one `f64` slot, so a batch of samples
//! is "copy the nominal vector, overwrite a few slots" with no allocation, and
//! a parameter path from Python becomes a slot index once. Angles in radians,
//! everything else SI. What the fields are (names, units, bounds) is the table of
//! [`crate::model::params`]; this module only says where they sit:
//!
//! ```text
//! [gear angles (3)] [planet angles (p)] [per body b = sun, ring, carrier, planet 1..p:
//!   body fields (5), then per bearing k: bearing fields (5)] [sun meshes (3 p)] [ring meshes (3 p)]
//! ```
//!
//! Bodies are numbered sun 0, ring 1, carrier 2, planet i (0-based) 3 + i; each has
//! the six DOFs (phi, theta, beta, x, y, z) at `6 b ..6 b + 6` of the DOF vector.

use std::ops::Range;

use crate::error::SolveError;
use crate::model::params::{self, BearingField, BodyField, GearAngle, MeshField, Param, BEARING, BODY, GEAR, MESH, PLANET_ANGLE};

pub const SUN: usize = 0;
pub const RING: usize = 1;
pub const CARRIER: usize = 2;
/// The central members, in body order.
pub const CENTRAL: [usize; 3] = [SUN, RING, CARRIER];
/// Body index of planet 0.
pub const FIRST_PLANET: usize = 3;

/// DOFs of a body, in order: rotations about E1, E2, E3 (rad), translations along them (m).
pub const PHI: usize = 0;
pub const THETA: usize = 1;
pub const BETA: usize = 2;
pub const X: usize = 3;
pub const Y: usize = 4;
pub const Z: usize = 5;
/// DOFs per body.
pub const DOFS: usize = 6;
/// Names of the DOFs of a body, in order.
pub const DOF_NAMES: [&str; DOFS] = ["phi", "theta", "beta", "x", "y", "z"];

/// Where each field of a gear with `p` planets and given bearing counts sits.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub planets: usize,
    /// bearings per body, bodies ordered sun, ring, carrier, planet 1..p
    pub bearing_counts: Vec<usize>,
    body_offsets: Vec<usize>,
    sun_mesh_offset: usize,
    ring_mesh_offset: usize,
    len: usize,
}

impl Layout {
    pub fn new(planets: usize, bearing_counts: &[usize]) -> Result<Self, SolveError> {
        if planets == 0 {
            return Err(SolveError::InvalidInput("planets: must be >= 1, got 0".into()));
        }
        if bearing_counts.len() != planets + FIRST_PLANET {
            return Err(SolveError::InvalidInput(format!(
                "bearing_counts: expected {} entries (sun, ring, carrier, {} planets), got {}",
                planets + FIRST_PLANET,
                planets,
                bearing_counts.len()
            )));
        }
        let mut off = GEAR.len() + planets;
        let mut body_offsets = Vec::with_capacity(planets + FIRST_PLANET);
        for &nb in bearing_counts {
            body_offsets.push(off);
            off += BODY.len() + BEARING.len() * nb;
        }
        let sun_mesh_offset = off;
        let ring_mesh_offset = off + MESH.len() * planets;
        let len = ring_mesh_offset + MESH.len() * planets;
        Ok(Layout { planets, bearing_counts: bearing_counts.to_vec(), body_offsets, sun_mesh_offset, ring_mesh_offset, len })
    }

    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    pub fn bodies(&self) -> usize {
        self.planets + FIRST_PLANET
    }
    pub fn n_dof(&self) -> usize {
        DOFS * self.bodies()
    }

    // ---- bodies and DOFs (no layout needed) ----------------------------------------

    /// Body index of planet `i` (0-based).
    pub const fn planet_body(i: usize) -> usize {
        FIRST_PLANET + i
    }
    /// The 0-based planet of body `b`, None for a central member.
    pub const fn planet_of(b: usize) -> Option<usize> {
        if b >= FIRST_PLANET { Some(b - FIRST_PLANET) } else { None }
    }
    /// Index of DOF `d` (PHI..Z) of body `b` in the DOF vector.
    pub const fn dof(b: usize, d: usize) -> usize {
        DOFS * b + d
    }
    /// The DOFs of body `b`.
    pub const fn body_dofs(b: usize) -> Range<usize> {
        DOFS * b..DOFS * (b + 1)
    }
    /// The DOFs of all planets (from planet 0's PHI to the end).
    pub fn planet_dofs(&self) -> Range<usize> {
        Self::dof(FIRST_PLANET, PHI)..self.n_dof()
    }

    // ---- slots --------------------------------------------------------------------

    /// Slot of a top-level angle.
    pub fn angle(&self, a: GearAngle) -> usize {
        a as usize
    }
    /// Slots of the three top-level angles (sun and ring pressure, helix).
    pub fn gear_angles(&self) -> Range<usize> {
        0..GEAR.len()
    }
    /// The sun and ring pressure angles and the helix angle of `x` (rad).
    pub fn pressure_and_helix_angles<T: Copy>(&self, x: &[T]) -> (T, T, T) {
        (x[self.angle(GearAngle::SunPressure)], x[self.angle(GearAngle::RingPressure)], x[self.angle(GearAngle::Helix)])
    }
    /// Slot of the angle of planet `i` (0-based).
    pub fn planet_angle(&self, i: usize) -> usize {
        GEAR.len() + i
    }
    /// Slots of all planet angles.
    pub fn planet_angles(&self) -> Range<usize> {
        self.planet_angle(0)..self.planet_angle(self.planets)
    }
    /// Slot of field `f` of body `b`.
    pub fn body(&self, b: usize, f: BodyField) -> usize {
        self.body_offsets[b] + f as usize
    }
    /// Slots of body `b`: its fields, then its bearings' fields (contiguous).
    pub fn body_slots(&self, b: usize) -> Range<usize> {
        let start = self.body_offsets[b];
        start..start + BODY.len() + BEARING.len() * self.bearing_counts[b]
    }
    /// Slot of field `f` of bearing `k` of body `b`.
    pub fn bearing(&self, b: usize, k: usize, f: BearingField) -> usize {
        self.body_offsets[b] + BODY.len() + BEARING.len() * k + f as usize
    }
    /// Slot of field `f` of the sun-planet mesh of planet `i` (0-based).
    pub fn sun_mesh(&self, i: usize, f: MeshField) -> usize {
        self.sun_mesh_offset + MESH.len() * i + f as usize
    }
    /// Slot of field `f` of the ring-planet mesh of planet `i` (0-based).
    pub fn ring_mesh(&self, i: usize, f: MeshField) -> usize {
        self.ring_mesh_offset + MESH.len() * i + f as usize
    }
    /// Slots of the sun-planet mesh of planet `i`.
    pub fn sun_mesh_slots(&self, i: usize) -> Range<usize> {
        let s = self.sun_mesh(i, MeshField::Stiffness);
        s..s + MESH.len()
    }
    /// Slots of the ring-planet mesh of planet `i`.
    pub fn ring_mesh_slots(&self, i: usize) -> Range<usize> {
        let s = self.ring_mesh(i, MeshField::Stiffness);
        s..s + MESH.len()
    }

    /// Every slot with its parameter path and table row, in slot order.
    fn for_each_slot(&self, mut f: impl FnMut(usize, String, &'static Param)) {
        for a in GearAngle::ALL {
            f(self.angle(a), a.param().name.to_string(), a.param());
        }
        for i in 0..self.planets {
            f(self.planet_angle(i), params::path(PLANET_ANGLE.name, Some(i)), &PLANET_ANGLE);
        }
        for b in 0..self.bodies() {
            for field in BodyField::ALL {
                f(self.body(b, field), params::body_path(b, field), field.param());
            }
            for k in 0..self.bearing_counts[b] {
                for field in BearingField::ALL {
                    f(self.bearing(b, k, field), params::bearing_path(b, k, field), field.param());
                }
            }
        }
        for ring in [false, true] {
            for i in 0..self.planets {
                for field in MeshField::ALL {
                    let slot = if ring { self.ring_mesh(i, field) } else { self.sun_mesh(i, field) };
                    f(slot, params::mesh_path(ring, i, field), field.param());
                }
            }
        }
    }

    /// The table row of every slot, in slot order.
    pub fn slot_params(&self) -> Vec<&'static Param> {
        let mut rows = vec![GearAngle::ALL[0].param(); self.len];
        self.for_each_slot(|slot, _, p| rows[slot] = p);
        rows
    }

    /// Slot names: the parameter paths of the studies, planets 1-based
    /// ("sun_mesh.stiffness@1", "planet.bearings[0].radial@2"); the contract with
    /// Python (docs/INTERNAL_INTERFACES.md). The carrier's unused base radius slot is
    /// "carrier.base_radius" (no config field).
    pub fn names(&self) -> Vec<String> {
        let mut names = vec![String::new(); self.len];
        self.for_each_slot(|slot, name, _| names[slot] = name);
        names
    }

    /// Physical checks on a parameter vector (every slot finite, then each field's
    /// bound of the table, in slot order); the error names the slot by its path and
    /// quotes the value in the config unit: "sun_mesh.stiffness@2: must be >= 0, got -1.0".
    pub fn check(&self, x: &[f64]) -> Result<(), SolveError> {
        if x.len() != self.len {
            return Err(SolveError::InvalidInput(format!(
                "params: expected {} values for this layout, got {}",
                self.len,
                x.len()
            )));
        }
        let bad = |slot: usize, rule: String| {
            let (mut name, mut value) = (String::new(), x[slot]);
            self.for_each_slot(|s, n, p| {
                if s == slot {
                    name = n;
                    value = p.to_config(x[slot]);
                }
            });
            SolveError::InvalidInput(format!("{name}: {rule}, got {value:?}"))
        };
        if let Some(slot) = x.iter().position(|v| !v.is_finite()) {
            return Err(bad(slot, "must be finite".into()));
        }
        match self.first_out_of_bounds(x) {
            Some((slot, p)) => Err(bad(slot, p.bound.rule())),
            None => Ok(()),
        }
    }

    /// The first slot (in the order gear angles, bodies with their bearings, meshes)
    /// whose finite value breaks its field's bound, with its table row.
    fn first_out_of_bounds(&self, x: &[f64]) -> Option<(usize, &'static Param)> {
        for a in GearAngle::ALL {
            if !a.param().admits(x[self.angle(a)]) {
                return Some((self.angle(a), a.param()));
            }
        }
        for b in 0..self.bodies() {
            let table = params::body_table(b).0;
            for f in BodyField::ALL {
                // the carrier has no base radius (slot kept, value unused)
                if f.param().in_table(table) && !f.param().admits(x[self.body(b, f)]) {
                    return Some((self.body(b, f), f.param()));
                }
            }
            for k in 0..self.bearing_counts[b] {
                for f in BearingField::ALL {
                    if !f.param().admits(x[self.bearing(b, k, f)]) {
                        return Some((self.bearing(b, k, f), f.param()));
                    }
                }
            }
        }
        for i in 0..self.planets {
            for f in MeshField::ALL {
                for slot in [self.sun_mesh(i, f), self.ring_mesh(i, f)] {
                    if !f.param().admits(x[slot]) {
                        return Some((slot, f.param()));
                    }
                }
            }
        }
        None
    }
}

/// Diagonal of M: (J^x, J^x, J^z, m, m, m) per body (kg m^2, kg).
pub fn mass_diagonal(layout: &Layout, x: &[f64], out: &mut [f64]) {
    for b in 0..layout.bodies() {
        let field = |f: BodyField| x[layout.body(b, f)];
        let (m, jx, jz) = (field(BodyField::Mass), field(BodyField::TiltInertia), field(BodyField::PolarInertia));
        out[Layout::body_dofs(b)].copy_from_slice(&[jx, jx, jz, m, m, m]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_are_a_bijection() {
        let l = Layout::new(3, &[2, 1, 0, 2, 2, 3]).unwrap();
        let names = l.names();
        assert_eq!(names.len(), l.len());
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "slot names must be unique");
        assert!(names.iter().all(|s| !s.is_empty()));
        assert_eq!(names[l.bearing(5, 2, BearingField::Torsional)], "planet.bearings[2].torsional@3");
        assert_eq!(names[l.ring_mesh(2, MeshField::StiffnessCenter)], "ring_mesh.stiffness_center@3");
        assert_eq!(names[l.planet_angle(0)], "planet_angles_deg@1");
        assert_eq!(names[l.angle(GearAngle::Helix)], "helix_angle_deg");
        assert_eq!(names[l.body(CARRIER, BodyField::Mass)], "carrier.mass");
        assert_eq!(l.body_slots(1).len(), 5 + 5);
        assert_eq!(l.body_slots(1).end, l.body_slots(2).start);
        assert_eq!(l.planet_angles(), 3..6);
    }

    #[test]
    fn wrong_counts_are_rejected() {
        assert!(Layout::new(0, &[]).is_err());
        assert!(Layout::new(2, &[1, 1, 1]).is_err());
    }

    #[test]
    fn check_names_the_slot() {
        let l = Layout::new(1, &[0, 0, 0, 1]).unwrap();
        let mut x = vec![1.0; l.len()];
        x[0] = 0.3;
        x[1] = 0.3;
        x[2] = 0.4;
        assert!(l.check(&x).is_ok());
        x[l.bearing(3, 0, BearingField::Radial)] = -5.0;
        let msg = l.check(&x).unwrap_err().to_string();
        assert!(msg.contains("planet.bearings[0].radial@1: must be >= 0, got -5.0"), "{msg}");
        x[l.bearing(3, 0, BearingField::Radial)] = 5.0;
        x[l.body(3, BodyField::BaseRadius)] = 0.0;
        assert!(l.check(&x).unwrap_err().to_string().contains("planet.base_radius@1: must be > 0, got 0.0"));
        x[l.body(3, BodyField::BaseRadius)] = 0.01;
        x[l.body(CARRIER, BodyField::BaseRadius)] = 0.0;
        assert!(l.check(&x).is_ok(), "the carrier has no radius");
        x[l.sun_mesh(0, MeshField::TiltStiffness)] = -1.0;
        assert!(l.check(&x).unwrap_err().to_string().contains("sun_mesh.tilt_stiffness@1: must be >= 0, got -1.0"));
        x[l.sun_mesh(0, MeshField::TiltStiffness)] = 1.0;
        x[l.planet_angle(0)] = f64::NAN;
        assert!(l.check(&x).unwrap_err().to_string().contains("planet_angles_deg@1: must be finite, got NaN"));
        x[l.planet_angle(0)] = 0.0;
        x[0] = std::f64::consts::FRAC_PI_2;
        // angles quoted in the config unit, as config.py words it
        let msg = l.check(&x).unwrap_err().to_string();
        assert!(msg.contains("sun_pressure_angle_deg: must be in (0, 90), got 90.0"), "{msg}");
        x[0] = 0.3;
        x[2] = -2.0;
        assert!(l.check(&x).unwrap_err().to_string().contains("helix_angle_deg: must be in (-90, 90), got -114.59"));
    }

    #[test]
    fn mass_diagonal_follows_the_dof_order() {
        let l = Layout::new(1, &[0, 0, 0, 0]).unwrap();
        let mut x = vec![0.0; l.len()];
        x[l.body(3, BodyField::Mass)] = 2.0;
        x[l.body(3, BodyField::TiltInertia)] = 3.0;
        x[l.body(3, BodyField::PolarInertia)] = 5.0;
        let mut m = vec![0.0; l.n_dof()];
        mass_diagonal(&l, &x, &mut m);
        let planet = |d: usize| m[Layout::dof(Layout::planet_body(0), d)];
        assert_eq!([PHI, THETA, BETA, X, Y, Z].map(planet), [3.0, 3.0, 5.0, 2.0, 2.0, 2.0]);
    }
}
