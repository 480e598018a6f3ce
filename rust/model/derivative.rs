//! Exact derivatives of the element rows, of K and of M with respect to one slot of
//! the flat parameter vector.
//!
//! Every spring is `k (a . q)^2` with `a` the element's rows over the DOFs of the
//! bodies it couples ([`crate::model::elements`]), so
//!
//! ```text
//! dK/dx_s = sum over elements of  dk a a^T + k (da a^T + a da^T)
//! ```
//!
//! `dk` and `da` come from one pass of the row construction over dual numbers
//! ([`crate::model::dual::Dual`]) with slot `s` seeded: a stiffness slot gives `dk = 1`
//! on the elements that read it and `da = 0`; a geometric slot (angles, radii, axial
//! positions, mass centres) gives `da` through the kinematics, exactly. M is linear
//! in its slots: `dM/dx_s` is the mass diagonal of the unit vector `e_s` (1 at the
//! DOFs whose mass or inertia slot `s` is, 0 elsewhere). Slots in SI (angles in rad).

use crate::model::dual::Dual;
use crate::model::elements::{for_each_element, Coupling, Tag};
use crate::model::{mass_diagonal, Layout};
use nalgebra::Vector6;

/// One element and its derivative along a slot: value rows `row_a`, `row_b`, stiffness
/// `k`, and their derivatives `drow_a`, `drow_b`, `dk` (units of the slot's SI unit^-1).
#[derive(Clone, Copy, Debug)]
pub struct ElementDerivative {
    pub tag: Tag,
    pub k: f64,
    pub dk: f64,
    pub row_a: Vector6<f64>,
    pub row_b: Vector6<f64>,
    pub drow_a: Vector6<f64>,
    pub drow_b: Vector6<f64>,
}

impl ElementDerivative {
    pub fn coupling(&self) -> Coupling {
        self.tag.coupling()
    }
}

/// `x` as duals with slot `slot` seeded (derivative part 1 there, 0 elsewhere).
pub fn seeded(x: &[f64], slot: usize) -> Vec<Dual> {
    x.iter().enumerate().map(|(s, &v)| Dual::new(v, if s == slot { 1.0 } else { 0.0 })).collect()
}

/// Calls `f` once per element whose stiffness or rows depend on slot `slot` (every other
/// element has a zero derivative and is skipped), in the order of `for_each_element`.
/// `xd` is `x` as duals with the slot seeded ([`seeded`]).
pub fn for_each_element_derivative(l: &Layout, xd: &[Dual], mut f: impl FnMut(&ElementDerivative)) {
    for_each_element(l, xd, |e| {
        let v = |r: &Vector6<Dual>| r.map(|c| c.v);
        let d = |r: &Vector6<Dual>| r.map(|c| c.d);
        let (drow_a, drow_b) = (d(&e.row_a), d(&e.row_b));
        let dk = e.stiffness.d;
        if dk == 0.0 && drow_a.iter().chain(drow_b.iter()).all(|&c| c == 0.0) {
            return;
        }
        f(&ElementDerivative { tag: e.tag, k: e.stiffness.v, dk, row_a: v(&e.row_a), row_b: v(&e.row_b), drow_a, drow_b });
    });
}

/// dM/dx_slot: the derivative of the mass diagonal (n,), 1 at the DOFs the slot's mass
/// or inertia sits on, 0 elsewhere (all 0 for a slot that is not a mass or inertia).
pub fn mass_derivative(l: &Layout, slot: usize, out: &mut [f64]) {
    let mut unit = vec![0.0; l.len()];
    unit[slot] = 1.0;
    mass_diagonal(l, &unit, out);
}


/// dK/dx_slot, dense (n, n) column-major into `out` (len n*n), exactly symmetric.
pub fn stiffness_derivative(l: &Layout, x: &[f64], slot: usize, out: &mut [f64]) {
    let n = l.n_dof();
    assert_eq!(out.len(), n * n, "dense buffer has the wrong size");
    out.fill(0.0);
    let xd = seeded(x, slot);
    for_each_element_derivative(l, &xd, |e| {
        let (a, b) = e.coupling().bodies();
        let parts: Vec<(usize, Vector6<f64>, Vector6<f64>)> =
            std::iter::once((a, e.row_a, e.drow_a)).chain(b.map(|b| (b, e.row_b, e.drow_b))).collect();
        for &(bi, ri, dri) in &parts {
            for &(bj, rj, drj) in &parts {
                for j in 0..6 {
                    for i in 0..6 {
                        // the same expression for (i, j) and (j, i): symmetric to the bit
                        let v = e.dk * (ri[i] * rj[j]) + e.k * (dri[i] * rj[j] + ri[i] * drj[j]);
                        out[(6 * bj + j) * n + 6 * bi + i] += v;
                    }
                }
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::assembly::{assemble, BlockMatrix};
    use crate::model::elements::elements;
    use crate::model::{BodyField, GearAngle, MeshField, BearingField, RING, SUN};

    fn dense_k(l: &Layout, x: &[f64]) -> Vec<f64> {
        let mut k = BlockMatrix::zeros(l.planets);
        assemble(l, x, &mut k).unwrap();
        let mut out = vec![0.0; l.n_dof() * l.n_dof()];
        k.write_dense(&mut out);
        out
    }

    /// A mistuned, unequally spaced gear with mass centres, stiffness centres and
    /// bearings off the datum: every geometric slot matters.
    fn mistuned() -> (Layout, Vec<f64>) {
        let (l, mut x) = crate::model::example_gear(3, 0.024);
        for (s, v) in x.iter_mut().enumerate() {
            *v *= 1.0 + 0.01 * ((s * 7919) % 13) as f64 / 13.0;
        }
        x[l.planet_angle(1)] += 0.05;
        for b in 0..l.bodies() {
            x[l.body(b, BodyField::MassCenter)] = 0.001 * (b as f64 - 2.0);
        }
        for i in 0..3 {
            x[l.sun_mesh(i, MeshField::StiffnessCenter)] = 0.002;
            x[l.ring_mesh(i, MeshField::StiffnessCenter)] = -0.001 * i as f64;
        }
        (l, x)
    }

    #[test]
    fn dual_rows_have_the_f64_values_bit_for_bit() {
        let (l, x) = mistuned();
        let plain = elements(&l, &x);
        let xd = seeded(&x, 0);
        let mut i = 0;
        for_each_element(&l, &xd, |e| {
            assert_eq!(e.tag, plain[i].tag);
            assert_eq!(e.stiffness.v.to_bits(), plain[i].stiffness.to_bits());
            for c in 0..6 {
                assert_eq!(e.row_a[c].v.to_bits(), plain[i].row_a[c].to_bits());
                assert_eq!(e.row_b[c].v.to_bits(), plain[i].row_b[c].to_bits());
            }
            i += 1;
        });
        assert_eq!(i, plain.len());
    }

    #[test]
    fn dk_matches_a_central_difference_for_every_slot() {
        let (l, x) = mistuned();
        let n = l.n_dof();
        let names = l.names();
        let mut dk = vec![0.0; n * n];
        for s in 0..l.len() {
            stiffness_derivative(&l, &x, s, &mut dk);
            // K is a polynomial of degree <= 3 in stiffness-like and position slots and
            // smooth in the angles: a central difference with h ~ 1e-5 relative agrees
            // to about 1e-9 of the largest entry
            let h = 1e-5 * x[s].abs().max(1e-3);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[s] += h;
            xm[s] -= h;
            let (kp, km) = (dense_k(&l, &xp), dense_k(&l, &xm));
            let fd: Vec<f64> = kp.iter().zip(&km).map(|(a, b)| (a - b) / (2.0 * h)).collect();
            let scale = fd.iter().chain(dk.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
            let err = fd.iter().zip(&dk).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            // plus the difference's own round-off: eps |K| / h
            let kmax = kp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let rounding = 64.0 * f64::EPSILON * kmax / h;
            assert!(err <= 1e-6 * scale + rounding, "{}: |dK - FD| = {err:e} of {scale:e}", names[s]);
            for j in 0..n {
                for i in 0..n {
                    assert_eq!(dk[j * n + i], dk[i * n + j], "{}: not symmetric", names[s]);
                }
            }
        }
    }

    #[test]
    fn slots_that_enter_k_are_the_expected_ones() {
        let (l, x) = mistuned();
        let n = l.n_dof();
        let mut dk = vec![0.0; n * n];
        let nonzero = |s: usize, dk: &mut Vec<f64>| {
            stiffness_derivative(&l, &x, s, dk);
            dk.iter().any(|&v| v != 0.0)
        };
        // masses and inertias do not enter K; the geometry and stiffnesses do
        for s in [l.body(SUN, BodyField::Mass), l.body(RING, BodyField::PolarInertia), l.body(3, BodyField::TiltInertia)] {
            assert!(!nonzero(s, &mut dk));
        }
        for s in [l.angle(GearAngle::Helix), l.angle(GearAngle::SunPressure), l.planet_angle(2), l.body(SUN, BodyField::BaseRadius),
                  l.body(4, BodyField::MassCenter), l.bearing(3, 0, BearingField::AxialPosition), l.ring_mesh(1, MeshField::StiffnessCenter),
                  l.sun_mesh(0, MeshField::Stiffness), l.bearing(SUN, 0, BearingField::Radial)] {
            assert!(nonzero(s, &mut dk), "{}", l.names()[s]);
        }
        let mut dm = vec![0.0; n];
        mass_derivative(&l, l.body(4, BodyField::TiltInertia), &mut dm);
        let at: Vec<usize> = (0..n).filter(|&d| dm[d] != 0.0).collect();
        assert_eq!(at, vec![Layout::dof(4, crate::model::PHI), Layout::dof(4, crate::model::THETA)]);
        mass_derivative(&l, l.angle(GearAngle::Helix), &mut dm);
        assert!(dm.iter().all(|&v| v == 0.0));
    }
}
