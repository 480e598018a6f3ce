//! Shared helpers of the benches: the Table 1 gear (Eritenel & Parker 2009) for
//! any planet count, built through the public flat-parameter API, and random
//! samples of it (the mistuning a Monte Carlo study draws).
#![allow(dead_code)]

use planetmodes::model::Layout;

/// The example gear with `p` equally spaced planets and two bearings per body
/// (the same values as `planetmodes.examples.eritenel_parker_2009`).
pub fn sample_gear(p: usize) -> (Layout, Vec<f64>) {
    let l = Layout::new(p, &vec![2; p + 3]).unwrap();
    let mut x = vec![0.0; l.len()];
    x[0] = 21.3f64.to_radians();
    x[1] = 21.3f64.to_radians();
    x[2] = 28.5f64.to_radians();
    for i in 0..p {
        x[l.planet_angle(i)] = 2.0 * std::f64::consts::PI * i as f64 / p as f64;
    }
    let bodies = [(0.024, 0.3, 5e-3, 10e-3), (0.056, 2.512, 10e-6, 20e-6), (0.0, 0.5, 4e-3, 8e-3)];
    for b in 0..p + 3 {
        let (r, m, jx, jz) = if b < 3 { bodies[b] } else { (0.016, 0.2, 50e-6, 100e-6) };
        for (f, v) in [r, m, jx, jz, 0.0].into_iter().enumerate() {
            x[l.body(b, f)] = v;
        }
        let tors = if b == 1 || b == 2 { 90e9 } else { 0.0 };
        let tilt = if b < 3 { 50e6 } else { 5e6 };
        for (k, z) in [-0.02, 0.02].into_iter().enumerate() {
            for (f, v) in [z, 0.5e9, 0.5e9, tilt, tors].into_iter().enumerate() {
                x[l.bearing(b, k, f)] = v;
            }
        }
    }
    for i in 0..p {
        for (f, v) in [6.19e9, 643e3, 0.0].into_iter().enumerate() {
            x[l.sun_mesh(i, f)] = v;
        }
        for (f, v) in [22.3e9, 2.31e6, 0.0].into_iter().enumerate() {
            x[l.ring_mesh(i, f)] = v;
        }
    }
    (l, x)
}

/// Slots of the per-planet mesh stiffnesses (sun and ring), the mistuned parameters.
pub fn mesh_slots(l: &Layout) -> Vec<usize> {
    (0..l.planets).flat_map(|i| [l.sun_mesh(i, 0), l.ring_mesh(i, 0)]).collect()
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
