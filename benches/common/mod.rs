//! Shared helpers of the benches: the Table 1 gear (Eritenel & Parker 2009) for
//! any planet count, built through the public flat-parameter API, and random
//! samples of it (the mistuning a Monte Carlo study draws).
#![allow(dead_code)]

use planetmodes::{Layout, MeshField};

/// Sun base radius that leaves room for `p` planets of base radius 0.016 m: the
/// Table 1 value 0.024 m up to p = 6; above, 15 % more than the touching limit
/// r_s = r_p (1 / sin(pi / p) - 1) (else the batch engine rejects every sample as
/// overlapping). The ring keeps r_r = r_s + 2 r_p. Same rule in benches/*.py.
pub fn sun_radius(p: usize) -> f64 {
    let rp = 0.016;
    let need = 1.15 * rp * (1.0 / (std::f64::consts::PI / p as f64).sin() - 1.0);
    if p <= 6 { 0.024 } else { need.max(0.024) }
}

/// The example gear with `p` equally spaced planets (`model::example_gear`), sun and
/// ring radii from [`sun_radius`] for p > 6.
pub fn sample_gear(p: usize) -> (Layout, Vec<f64>) {
    planetmodes::example_gear(p, sun_radius(p))
}

/// Slots of the per-planet mesh stiffnesses (sun and ring), the mistuned parameters.
pub fn mesh_slots(l: &Layout) -> Vec<usize> {
    (0..l.planets).flat_map(|i| [l.sun_mesh(i, MeshField::Stiffness), l.ring_mesh(i, MeshField::Stiffness)]).collect()
}

/// `samples` rows of mesh stiffnesses, each +-5 % uniform around the nominal (fixed LCG).
pub fn mesh_samples(l: &Layout, x: &[f64], samples: usize, seed: u64) -> Vec<f64> {
    let slots = mesh_slots(l);
    let mut state = seed.wrapping_add(0x9E3779B97F4A7C15);
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(samples * slots.len());
    for _ in 0..samples {
        for &s in &slots {
            out.push(x[s] * (1.0 + 0.1 * (next() - 0.5)));
        }
    }
    out
}

/// Random SPD K = B^T B + n I and masses in [0.5, 2.5), from a fixed LCG (no rand crate).
pub fn random_problem(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let b: Vec<f64> = (0..n * n).map(|_| next() - 0.5).collect();
    let mut k = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            let dot: f64 = (0..n).map(|l| b[l + i * n] * b[l + j * n]).sum();
            k[i + j * n] = dot + if i == j { n as f64 } else { 0.0 };
        }
    }
    let m = (0..n).map(|_| 0.5 + 2.0 * next()).collect();
    (k, m)
}

/// Planet counts of the benches (n = 6 (p + 3) = 36, 42, 54, 66, 90).
pub const PLANETS: [usize; 5] = [3, 4, 6, 8, 12];

/// The dense scaled matrix A = M^-1/2 K M^-1/2 of a gear (column-major) and M^-1/2.
pub fn scaled_matrix(l: &Layout, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    use planetmodes::{assemble, BlockMatrix};
    let n = l.n_dof();
    let mut k = BlockMatrix::zeros(l.planets);
    assemble(l, x, &mut k).expect("the example gear assembles");
    let mut m = vec![0.0; n];
    planetmodes::mass_diagonal(l, x, &mut m);
    let s: Vec<f64> = m.iter().map(|v| 1.0 / v.sqrt()).collect();
    let mut a = vec![0.0; n * n];
    k.write_scaled_dense(&s, &mut a);
    (a, s)
}

/// Nominal modes of the gear for MAC tracking, grouped as Python groups them
/// (`classify.degenerate_groups`, rtol 1e-8).
pub fn nominal(l: &Layout, x: &[f64]) -> planetmodes::Nominal {
    let n = l.n_dof();
    let mut s = planetmodes::FullSolver::new(l, true);
    let (mut vals, mut shapes) = (vec![0.0; n], vec![0.0; n * n]);
    s.solve(x, &mut vals, Some(&mut shapes)).unwrap();
    let atol = 1e-12 * vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut group_of = vec![0usize; n];
    for j in 1..n {
        let same = (vals[j] - vals[j - 1]).abs() <= 1e-8 * vals[j].abs() + atol;
        group_of[j] = group_of[j - 1] + usize::from(!same);
    }
    let groups = group_of[n - 1] + 1;
    planetmodes::Nominal { n, shapes, group_of, groups }
}
