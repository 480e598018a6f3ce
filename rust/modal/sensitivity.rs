//! Eigenvalue sensitivities: the derivative of every eigenvalue with respect to
//! parameter slots, from the mass-normalized modes and the exact dK, dM of
//! [`crate::model::derivative`].
//!
//! For a simple eigenvalue with `q^T M q = 1`, `d lambda / dx = q^T (dK - lambda dM) q`.
//! For a degenerate group (modes `Q`, n x g, `Q^T M Q = I`, eigenvalue `lambda`), the
//! derivatives of the g eigenvalues (one-sided, along +dx) are the eigenvalues of the
//! projected derivative `Q^T (dK - lambda dM) Q`, g x g: this module returns that
//! matrix per group and slot (a 1 x 1 block is the derivative of a simple eigenvalue);
//! the caller diagonalizes it (splitting rates and the basis that splits).
//!
//! No dense dK is formed: `q^T dK q = sum_e dk (a.q)^2 + 2 k (a.q)(da.q)` over the
//! elements that depend on the slot, so the cost per slot is one pass of the rows over
//! duals plus a few dot products per mode. `lambda` of a group is its mean eigenvalue.

use crate::error::SolveError;
use crate::model::derivative::{for_each_element_derivative, mass_derivative, seeded};
use crate::model::Layout;
use nalgebra::Vector6;

/// Size of the packed output per slot: the sum of the squared group sizes.
pub fn block_len(group_sizes: &[usize]) -> usize {
    group_sizes.iter().map(|g| g * g).sum()
}

/// `Q_g^T (dK/dx_s - lambda_g dM/dx_s) Q_g` for every group g and slot s.
///
/// * `shapes`: the modes, (n, N) column-major, M-normalized (zeros at held DOFs);
/// * `eigenvalues`: (N,), rad^2/s^2, ascending within groups;
/// * `group_sizes`: consecutive groups of modes (sum N);
/// * `slots`: the parameter slots.
///
/// Returns, per slot in order, the groups' g x g blocks (column-major, exactly
/// symmetric) one after the other: `slots.len() * block_len(group_sizes)` values, in
/// rad^2/s^2 per SI unit of the slot (per rad for angles).
pub fn projected_derivatives(l: &Layout, x: &[f64], shapes: &[f64], eigenvalues: &[f64], group_sizes: &[usize], slots: &[usize]) -> Result<Vec<f64>, SolveError> {
    let n = l.n_dof();
    let nm = eigenvalues.len();
    let bad = |what: String| Err(SolveError::InvalidInput(what));
    if shapes.len() != n * nm {
        return bad(format!("shapes: expected ({n}, {nm}) values for {nm} eigenvalues, got {}", shapes.len()));
    }
    if group_sizes.contains(&0) || group_sizes.iter().sum::<usize>() != nm {
        return bad(format!("group_sizes: must be positive and sum to {nm} (the modes), got {group_sizes:?}"));
    }
    if let Some(&s) = slots.iter().find(|&&s| s >= l.len()) {
        return bad(format!("slots: {s} is not a slot of this layout ({} slots)", l.len()));
    }
    if let Some(v) = eigenvalues.iter().chain(shapes.iter()).find(|v| !v.is_finite()) {
        return bad(format!("eigenvalues and shapes: must be finite, got {v:?}"));
    }
    let starts: Vec<usize> = group_sizes.iter().scan(0, |acc, &g| {
        let s = *acc;
        *acc += g;
        Some(s)
    }).collect();
    let lambda: Vec<f64> = starts.iter().zip(group_sizes).map(|(&s, &g)| eigenvalues[s..s + g].iter().sum::<f64>() / g as f64).collect();
    let per_slot = block_len(group_sizes);
    let mut out = vec![0.0; slots.len() * per_slot];
    let mut dm = vec![0.0; n];
    let (mut delta, mut ddelta) = (vec![0.0; nm], vec![0.0; nm]);
    let body = |q: usize, b: usize| Vector6::from_column_slice(&shapes[q * n + 6 * b..q * n + 6 * b + 6]);
    for (si, &slot) in slots.iter().enumerate() {
        let blocks = &mut out[si * per_slot..(si + 1) * per_slot];
        // -lambda Q^T dM Q (dM diagonal, non-zero only at a mass or inertia slot's DOFs)
        mass_derivative(l, slot, &mut dm);
        let mass_dofs: Vec<usize> = (0..n).filter(|&d| dm[d] != 0.0).collect();
        let mut off = 0;
        for ((&s, &g), &lam) in starts.iter().zip(group_sizes).zip(&lambda) {
            for j in 0..g {
                for i in 0..g {
                    let m: f64 = mass_dofs.iter().map(|&d| dm[d] * (shapes[(s + i) * n + d] * shapes[(s + j) * n + d])).sum();
                    blocks[off + j * g + i] -= lam * m;
                }
            }
            off += g * g;
        }
        // Q^T dK Q from the elements that depend on the slot
        let xd = seeded(x, slot);
        for_each_element_derivative(l, &xd, |e| {
            let (a, b) = e.coupling().bodies();
            for q in 0..nm {
                let (mut d, mut dd) = (e.row_a.dot(&body(q, a)), e.drow_a.dot(&body(q, a)));
                if let Some(b) = b {
                    let qb = body(q, b);
                    d += e.row_b.dot(&qb);
                    dd += e.drow_b.dot(&qb);
                }
                delta[q] = d;
                ddelta[q] = dd;
            }
            let mut off = 0;
            for (&s, &g) in starts.iter().zip(group_sizes) {
                for j in 0..g {
                    for i in 0..g {
                        let (di, dj) = (delta[s + i], delta[s + j]);
                        // symmetric in (i, j) to the bit
                        blocks[off + j * g + i] += e.dk * (di * dj) + e.k * (ddelta[s + i] * dj + di * ddelta[s + j]);
                    }
                }
                off += g * g;
            }
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::factored::FactoredSolver;
    use crate::model::{BodyField, GearAngle, MeshField, BearingField, SUN};

    fn solve(l: &Layout, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = l.n_dof();
        // the accurate solve: every eigenvalue to high relative accuracy, so the central
        // differences below are limited by their O(h^2) truncation only
        let mut s = FactoredSolver::new(l);
        let (mut vals, mut vecs, mut bounds) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n]);
        s.solve(x, &mut vals, Some(&mut vecs), &mut bounds).unwrap();
        (vals, vecs)
    }

    /// Unequally spaced, mistuned: every eigenvalue simple.
    fn mistuned() -> (Layout, Vec<f64>) {
        let (l, mut x) = crate::model::example_gear(3, 0.024);
        for (s, v) in x.iter_mut().enumerate() {
            *v *= 1.0 + 0.02 * ((s * 7919) % 13) as f64 / 13.0;
        }
        x[l.planet_angle(1)] += 0.05;
        x[l.planet_angle(2)] -= 0.03;
        x[l.body(4, BodyField::MassCenter)] = 0.002;
        x[l.sun_mesh(1, MeshField::StiffnessCenter)] = 0.003;
        (l, x)
    }

    #[test]
    fn simple_eigenvalue_derivatives_match_central_differences() {
        let (l, x) = mistuned();
        let n = l.n_dof();
        let (vals, vecs) = solve(&l, &x);
        let slots = [l.angle(GearAngle::Helix), l.angle(GearAngle::RingPressure), l.planet_angle(1), l.body(SUN, BodyField::BaseRadius),
                     l.body(3, BodyField::Mass), l.body(4, BodyField::PolarInertia), l.body(4, BodyField::MassCenter),
                     l.bearing(3, 0, BearingField::AxialPosition), l.bearing(SUN, 0, BearingField::Radial), l.sun_mesh(1, MeshField::StiffnessCenter),
                     l.ring_mesh(2, MeshField::Stiffness)];
        let groups = vec![1; n];
        let d = projected_derivatives(&l, &x, &vecs, &vals, &groups, &slots).unwrap();
        for (si, &s) in slots.iter().enumerate() {
            let unit = if x[s] == 0.0 { 1e-2 } else { x[s].abs() };
            let h = 1e-5 * unit;
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[s] += h;
            xm[s] -= h;
            let (vp, vm) = (solve(&l, &xp).0, solve(&l, &xm).0);
            for q in 0..n {
                if vals[q] < 1e-6 * vals[n - 1] {
                    continue; // rigid-body modes: zero by structure
                }
                let fd = (vp[q] - vm[q]) / (2.0 * h);
                let an = d[si * n + q];
                // relative 1e-6, plus the difference's noise (eigenvalues to ~1e-14 relative,
                // over 2h) and the analytic sums' round-off (1e-10 lambda per unit of the slot)
                let tol = 1e-6 * fd.abs() + 1e-14 * vals[q] / h + 1e-10 * vals[q] / unit;
                assert!((fd - an).abs() <= tol, "{} mode {q}: analytic {an:e}, central difference {fd:e}; {:?}", l.names()[s], &vals[q.saturating_sub(2)..(q + 3).min(n)]);
            }
        }
    }

    #[test]
    fn arguments_are_checked() {
        let (l, x) = mistuned();
        let n = l.n_dof();
        let (vals, vecs) = solve(&l, &x);
        assert!(projected_derivatives(&l, &x, &vecs[1..], &vals, &vec![1; n], &[0]).is_err());
        assert!(projected_derivatives(&l, &x, &vecs, &vals, &vec![2; n], &[0]).is_err());
        assert!(projected_derivatives(&l, &x, &vecs, &vals, &vec![1; n], &[l.len()]).unwrap_err().to_string().contains("slots"));
    }
}
