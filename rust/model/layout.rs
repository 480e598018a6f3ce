//! The gear as a flat parameter vector plus a layout.
//!
//! Every numeric field of a gear lives in one `f64` slot, so a batch of samples
//! is "copy the nominal vector, overwrite a few slots" with no allocation, and
//! a parameter path from Python becomes a slot index once. Angles in radians,
//! everything else SI.

use crate::error::SolveError;

/// Fields of one body, in slot order.
pub const BODY_FIELDS: [&str; 5] = ["base_radius", "mass", "tilt_inertia", "polar_inertia", "mass_center"];
/// Fields of one bearing, in slot order.
pub const BEARING_FIELDS: [&str; 5] = ["axial_position", "radial", "axial", "tilt", "torsional"];
/// Fields of one mesh, in slot order.
pub const MESH_FIELDS: [&str; 3] = ["stiffness", "tilt_stiffness", "stiffness_center"];

pub const SUN: usize = 0;
pub const RING: usize = 1;
pub const CARRIER: usize = 2;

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
        if bearing_counts.len() != planets + 3 {
            return Err(SolveError::InvalidInput(format!(
                "bearing_counts: expected {} entries (sun, ring, carrier, {} planets), got {}",
                planets + 3,
                planets,
                bearing_counts.len()
            )));
        }
        let mut off = 3 + planets;
        let mut body_offsets = Vec::with_capacity(planets + 3);
        for &nb in bearing_counts {
            body_offsets.push(off);
            off += BODY_FIELDS.len() + BEARING_FIELDS.len() * nb;
        }
        let sun_mesh_offset = off;
        let ring_mesh_offset = off + MESH_FIELDS.len() * planets;
        let len = ring_mesh_offset + MESH_FIELDS.len() * planets;
        Ok(Layout { planets, bearing_counts: bearing_counts.to_vec(), body_offsets, sun_mesh_offset, ring_mesh_offset, len })
    }

    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    pub fn bodies(&self) -> usize {
        self.planets + 3
    }
    pub fn n_dof(&self) -> usize {
        6 * self.bodies()
    }
    pub fn planet_angle(&self, i: usize) -> usize {
        3 + i
    }
    /// Slot of field `f` (index into BODY_FIELDS) of body `b`.
    pub fn body(&self, b: usize, f: usize) -> usize {
        self.body_offsets[b] + f
    }
    /// Slot of field `f` (index into BEARING_FIELDS) of bearing `k` of body `b`.
    pub fn bearing(&self, b: usize, k: usize, f: usize) -> usize {
        self.body_offsets[b] + BODY_FIELDS.len() + BEARING_FIELDS.len() * k + f
    }
    pub fn sun_mesh(&self, i: usize, f: usize) -> usize {
        self.sun_mesh_offset + MESH_FIELDS.len() * i + f
    }
    pub fn ring_mesh(&self, i: usize, f: usize) -> usize {
        self.ring_mesh_offset + MESH_FIELDS.len() * i + f
    }

    /// Slot names, the contract with Python (docs/INTERNAL_INTERFACES.md).
    pub fn names(&self) -> Vec<String> {
        let mut names = vec![String::new(); self.len];
        names[0] = "sun_pressure_angle".into();
        names[1] = "ring_pressure_angle".into();
        names[2] = "helix_angle".into();
        for i in 0..self.planets {
            names[self.planet_angle(i)] = format!("planet_angle[{i}]");
        }
        for b in 0..self.bodies() {
            let body = body_name(b);
            for (f, field) in BODY_FIELDS.iter().enumerate() {
                names[self.body(b, f)] = format!("{body}.{field}");
            }
            for k in 0..self.bearing_counts[b] {
                for (f, field) in BEARING_FIELDS.iter().enumerate() {
                    names[self.bearing(b, k, f)] = format!("{body}.bearings[{k}].{field}");
                }
            }
        }
        for i in 0..self.planets {
            for (f, field) in MESH_FIELDS.iter().enumerate() {
                names[self.sun_mesh(i, f)] = format!("sun_mesh[{i}].{field}");
                names[self.ring_mesh(i, f)] = format!("ring_mesh[{i}].{field}");
            }
        }
        names
    }

    /// Physical checks on a parameter vector; the error names the slot.
    pub fn check(&self, x: &[f64]) -> Result<(), SolveError> {
        if x.len() != self.len {
            return Err(SolveError::InvalidInput(format!(
                "params: expected {} values for this layout, got {}",
                self.len,
                x.len()
            )));
        }
        let bad = |slot: usize, rule: &str| {
            SolveError::InvalidInput(format!("{}: {rule}, got {}", self.names()[slot], x[slot]))
        };
        if let Some(slot) = x.iter().position(|v| !v.is_finite()) {
            return Err(bad(slot, "must be finite"));
        }
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (slot, lo) in [(0, 0.0), (1, 0.0), (2, -half_pi)] {
            if !(x[slot] > lo && x[slot] < half_pi) {
                let range = if lo == 0.0 { "(0, 90) deg" } else { "(-90, 90) deg" };
                return Err(bad(slot, &format!("must be in {range} (rad)")));
            }
        }
        for b in 0..self.bodies() {
            // the carrier has no base radius (slot kept, value unused)
            let first = if b == CARRIER { 1 } else { 0 };
            for f in first..4 {
                if x[self.body(b, f)] <= 0.0 {
                    return Err(bad(self.body(b, f), "must be > 0"));
                }
            }
            for k in 0..self.bearing_counts[b] {
                for f in 1..BEARING_FIELDS.len() {
                    if x[self.bearing(b, k, f)] < 0.0 {
                        return Err(bad(self.bearing(b, k, f), "must be >= 0"));
                    }
                }
            }
        }
        for i in 0..self.planets {
            for f in 0..2 {
                for slot in [self.sun_mesh(i, f), self.ring_mesh(i, f)] {
                    if x[slot] < 0.0 {
                        return Err(bad(slot, "must be >= 0"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// "sun", "ring", "carrier", "planet[i]" (0-based).
pub fn body_name(b: usize) -> String {
    match b {
        SUN => "sun".into(),
        RING => "ring".into(),
        CARRIER => "carrier".into(),
        _ => format!("planet[{}]", b - 3),
    }
}

/// Diagonal of M: (J^x, J^x, J^z, m, m, m) per body.
pub fn mass_diagonal(layout: &Layout, x: &[f64], out: &mut [f64]) {
    for b in 0..layout.bodies() {
        let (m, jx, jz) = (x[layout.body(b, 1)], x[layout.body(b, 2)], x[layout.body(b, 3)]);
        out[6 * b..6 * b + 6].copy_from_slice(&[jx, jx, jz, m, m, m]);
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
        assert_eq!(names[l.bearing(5, 2, 4)], "planet[2].bearings[2].torsional");
        assert_eq!(names[l.ring_mesh(2, 2)], "ring_mesh[2].stiffness_center");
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
        x[l.bearing(3, 0, 1)] = -5.0;
        let msg = l.check(&x).unwrap_err().to_string();
        assert!(msg.contains("planet[0].bearings[0].radial: must be >= 0, got -5"), "{msg}");
        x[l.bearing(3, 0, 1)] = 5.0;
        x[l.body(3, 0)] = 0.0;
        assert!(l.check(&x).unwrap_err().to_string().contains("planet[0].base_radius: must be > 0"));
        x[l.body(3, 0)] = 0.01;
        x[l.body(CARRIER, 0)] = 0.0;
        assert!(l.check(&x).is_ok(), "the carrier has no radius");
        x[0] = std::f64::consts::FRAC_PI_2;
        assert!(l.check(&x).unwrap_err().to_string().contains("sun_pressure_angle: must be in (0, 90) deg"));
    }
}
