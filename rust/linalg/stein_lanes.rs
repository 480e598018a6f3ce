//! The lane kernels of inverse iteration ([`crate::linalg::stein`]): the LU factorization
//! of T - lambda_l I (`dlagtf`) and the solve with its factors (`dlagts`, job = -1) for
//! [`LANES`] shifts lambda_l at once, one per SIMD lane. Each lane performs exactly the
//! operations of the single-shift code (`Stein::factor`, `Stein::solve`), the pivot choice
//! a select per lane, so each lane's result is bit for bit the single-shift one; the
//! callers compile them without FMA for that reason.

use crate::linalg::lapack2::EPS;

/// Eigenvalues iterated together, one per lane (two AVX-512 registers: two independent
/// chains in every step of the recurrences).
pub(crate) const LANES: usize = 16;

/// One row of the [`LANES`] iterates or factors, 64-byte aligned.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct Lanes(pub(crate) [f64; LANES]);

pub(crate) const ZERO: Lanes = Lanes([0.0; LANES]);

/// The factors of the lanes: 1 / U's diagonal, U's superdiagonals, L's
/// multipliers, the pivots.
pub(crate) type LaneFactors<'a> = (&'a mut [Lanes], &'a mut [Lanes], &'a mut [Lanes], &'a mut [Lanes], &'a mut [[bool; LANES]]);

/// `Stein::factor` of T - lambda_l I in every lane l (the same operations, the pivot
/// choice a select per lane); returns |u_nn| per lane.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // one index per lane, across several arrays
pub(crate) fn factor_lanes(n: usize, td: &[f64], te: &[f64], lambda: [f64; LANES], (a, b, c, d, piv): LaneFactors) -> [f64; LANES] {
    a[0].0 = std::array::from_fn(|l| td[0] - lambda[l]);
    for kk in 0..n {
        b[kk].0 = [if kk + 1 < n { te[kk] } else { 0.0 }; LANES];
        d[kk] = ZERO;
    }
    let mut scale1: [f64; LANES] = std::array::from_fn(|l| a[0].0[l].abs() + te[0].abs());
    // a_k and b_k of the step, carried in registers from the last
    let (mut ak, mut bk) = (a[0].0, b[0].0);
    for kk in 0..n - 1 {
        // c_k (still T's off-diagonal) and b_{k+1} (still T's) are the same in every lane
        let ck = te[kk];
        let bk1 = if kk + 2 < n { te[kk + 1] } else { 0.0 };
        let ak1: [f64; LANES] = std::array::from_fn(|l| td[kk + 1] - lambda[l]);
        let scale2: [f64; LANES] = std::array::from_fn(|l| ck.abs() + ak1[l].abs() + bk1.abs());
        if ck == 0.0 {
            piv[kk] = [false; LANES];
            c[kk].0 = [ck; LANES];
            (a[kk].0, b[kk].0) = (ak, bk);
            (ak, bk) = (ak1, [bk1; LANES]);
            scale1 = scale2;
            continue;
        }
        let (mut na, mut na1, mut nb, mut nc, mut nd, mut nb1, mut sw) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES], [false; LANES]);
        for l in 0..LANES {
            let swap = ck.abs() * scale1[l] > ak[l].abs() * scale2[l];
            // no interchange: the multiplier c / a; interchange: a / c, rows swapped
            let m = ck / ak[l];
            let mult = ak[l] / ck;
            na[l] = if swap { ck } else { ak[l] };
            na1[l] = if swap { bk[l] - mult * ak1[l] } else { ak1[l] - m * bk[l] };
            nb[l] = if swap { ak1[l] } else { bk[l] };
            nc[l] = if swap { mult } else { m };
            nd[l] = if swap { bk1 } else { 0.0 };
            nb1[l] = if swap { -mult * bk1 } else { bk1 };
            scale1[l] = if swap { scale1[l] } else { scale2[l] };
            sw[l] = swap;
        }
        (a[kk].0, b[kk].0, c[kk].0, piv[kk]) = (na, nb, nc, sw);
        if kk + 2 < n {
            d[kk].0 = nd;
        }
        (ak, bk) = (na1, nb1);
    }
    (a[n - 1].0, b[n - 1].0) = (ak, [0.0; LANES]);
    let last: [f64; LANES] = std::array::from_fn(|l| a[n - 1].0[l].abs());
    let mut t = [0.0f64; LANES];
    for kk in 0..n {
        for l in 0..LANES {
            t[l] = t[l].max(a[kk].0[l].abs()).max(b[kk].0[l].abs()).max(d[kk].0[l].abs());
        }
    }
    let tol: [f64; LANES] = std::array::from_fn(|l| if t[l] * EPS > 0.0 { t[l] * EPS } else { EPS });
    for x in a[..n].iter_mut() {
        for l in 0..LANES {
            let u = if x.0[l].abs() < tol[l] { tol[l].copysign(x.0[l]) } else { x.0[l] };
            x.0[l] = 1.0 / u;
        }
    }
    last
}

/// The factors of [`factor_lanes`], read.
pub(crate) type Factors<'a> = (&'a [Lanes], &'a [Lanes], &'a [Lanes], &'a [Lanes], &'a [[bool; LANES]]);

/// `Stein::solve` in every lane: y <- (T - lambda_l I)^-1 y from [`factor_lanes`]'s factors.
#[inline(always)]
pub(crate) fn solve_lanes(n: usize, (r, b, c, d, piv): Factors, y: &mut [Lanes]) {
    // the running row carried in registers
    let mut p = y[0].0;
    for kk in 1..n {
        let (q, ck, pv) = (y[kk].0, c[kk - 1].0, piv[kk - 1]);
        let mut lo = [0.0; LANES];
        for l in 0..LANES {
            lo[l] = if pv[l] { q[l] } else { p[l] };
            let other = if pv[l] { p[l] } else { q[l] };
            p[l] = other - ck[l] * lo[l];
        }
        y[kk - 1].0 = lo;
    }
    y[n - 1].0 = p;
    let (mut y1, mut y2) = ([0.0f64; LANES], [0.0f64; LANES]);
    for kk in (0..n).rev() {
        let (bk, dk, rk) = (b[kk].0, d[kk].0, r[kk].0);
        let mut v = y[kk].0;
        for l in 0..LANES {
            v[l] = (v[l] - bk[l] * y1[l] - dk[l] * y2[l]) * rk[l];
        }
        y[kk].0 = v;
        (y1, y2) = (v, y1);
    }
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::stein::Stein;
    use crate::linalg::tests::Lcg;

    /// Every lane's factors and solve are those of the single-shift code, bit for bit, on
    /// tridiagonals that pivot, have zero off-diagonals, and shifts at and between
    /// eigenvalues (tiny pivots perturbed).
    #[test]
    fn each_lane_is_the_single_shift_code() {
        let mut r = Lcg(5);
        for (case, n) in [(0, 9), (1, 17), (2, 42), (3, 2)] {
            let diag: Vec<f64> = (0..n).map(|i| if case == 1 { (i % 3) as f64 } else { r.next() - 0.5 }).collect();
            let off: Vec<f64> = (0..n - 1).map(|i| if case == 1 && i % 4 == 1 { 0.0 } else { r.next() - 0.5 }).collect();
            // shifts: random, an entry of the diagonal, repeated
            let lambda: [f64; LANES] = std::array::from_fn(|l| match l % 4 {
                0 => diag[l % n],
                1 => 0.0,
                _ => 2.0 * r.next() - 1.0,
            });
            let z = || vec![ZERO; n];
            let (mut a, mut b, mut c, mut d, mut piv) = (z(), z(), z(), z(), vec![[false; LANES]; n]);
            let last = factor_lanes(n, &diag, &off, lambda, (&mut a, &mut b, &mut c, &mut d, &mut piv));
            let x0: Vec<f64> = (0..n).map(|_| r.next() - 0.5).collect();
            let mut y: Vec<Lanes> = x0.iter().map(|&v| Lanes([v; LANES])).collect();
            solve_lanes(n, (&a, &b, &c, &d, &piv), &mut y);
            let mut s = Stein::new(n);
            for (l, &lam) in lambda.iter().enumerate() {
                let ([sr, sb, sc, sd], spiv, slast) = s.scalar_factors(&diag, &off, lam);
                let same = |lanes: &[Lanes], v: &[f64], rows: usize| (0..rows).all(|i| lanes[i].0[l].to_bits() == v[i].to_bits());
                assert_eq!(last[l].to_bits(), slast.to_bits(), "case {case}, lane {l}");
                assert!(same(&a, &sr, n) && same(&b, &sb, n) && same(&d, &sd, n) && same(&c, &sc, n - 1), "case {case}, lane {l}: factors");
                assert!((0..n - 1).all(|i| piv[i][l] == spiv[i]), "case {case}, lane {l}: pivots");
                assert!(same(&y, &s.scalar_solve(&x0), n), "case {case}, lane {l}: solve");
            }
        }
    }
}
