//! The blocked pivoted QR against the unblocked one (`dlaqp2`, the reference kept here):
//! the same pivots and `R` to rounding on graded, rank-deficient and wide matrices.

use super::{pivot, qr_pivoted, reflector, QrBuffers};
use crate::linalg::jacobi::tests::{graded, Lcg};
use crate::linalg::jacobi_kernels::{axpy, dot};

/// Unblocked Householder QR with column pivoting (`dlaqp2` with the Drmac-Bujanovic
/// recompute test), one reflector applied to the whole trailing block at a time.
pub(crate) fn qr_unblocked(a: &mut [f64], m: usize, n: usize, perm: &mut [usize]) {
    let tol3z = f64::EPSILON.sqrt();
    let (mut cn, mut cn0) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        perm[j] = j;
        let c = &a[j * m..(j + 1) * m];
        cn[j] = dot(c, c).sqrt();
        cn0[j] = cn[j];
    }
    for i in 0..m.min(n) {
        pivot(a, m, n, i, perm, &mut cn, &mut cn0);
        if cn[i] == 0.0 {
            for j in i..n {
                a[j * m + i..(j + 1) * m].fill(0.0);
            }
            break;
        }
        let (left, right) = a.split_at_mut((i + 1) * m);
        let col = &mut left[i * m + i..(i + 1) * m];
        let tau = reflector(col);
        for c in right.chunks_exact_mut(m) {
            let c = &mut c[i..];
            let w = tau * (c[0] + dot(&col[1..], &c[1..]));
            c[0] -= w;
            axpy(-w, &col[1..], &mut c[1..]);
        }
        for j in i + 1..n {
            if cn[j] == 0.0 {
                continue;
            }
            let c = &a[j * m..(j + 1) * m];
            let t = (1.0 - (c[i].abs() / cn[j]).powi(2)).max(0.0);
            if t * (cn[j] / cn0[j]).powi(2) <= tol3z {
                cn[j] = dot(&c[i + 1..], &c[i + 1..]).sqrt();
                cn0[j] = cn[j];
            } else {
                cn[j] *= t.sqrt();
            }
        }
    }
}

/// Column-major `m x n` test matrices: graded rows and columns, a rank-deficient one
/// (exact zero columns and a repeated column), wide and tall.
fn cases() -> Vec<(Vec<f64>, usize, usize)> {
    let mut rng = Lcg(31);
    let mut out = Vec::new();
    for (m, n, spread) in [(202, 90, 1e6), (90, 42, 1e10), (40, 40, 1e3), (17, 33, 1e2), (70, 37, 1.0)] {
        let d1 = graded(m, spread, &mut rng);
        let d2 = graded(n, spread.sqrt(), &mut rng);
        out.push(((0..m * n).map(|e| d1[e % m] * rng.next() * d2[e / m]).collect(), m, n));
    }
    let (m, n) = (50, 30);
    let mut a: Vec<f64> = (0..m * n).map(|_| rng.next()).collect();
    for j in [3, 20] {
        a[j * m..(j + 1) * m].fill(0.0);
    }
    let (c5, c9) = (a[5 * m..6 * m].to_vec(), a[9 * m..10 * m].to_vec());
    a[12 * m..13 * m].copy_from_slice(&c5);
    for (e, x) in a[25 * m..26 * m].iter_mut().enumerate() {
        *x = 0.5 * c5[e] - 2.0 * c9[e];
    }
    out.push((a, m, n));
    out
}

#[test]
fn blocked_qr_matches_unblocked_to_rounding() {
    for (a0, m, n) in cases() {
        let (mut a1, mut a2) = (a0.clone(), a0.clone());
        let (mut p1, mut p2) = (vec![0; n], vec![0; n]);
        let (mut cn, mut cn0, mut b) = (vec![0.0; n], vec![0.0; n], QrBuffers::new());
        qr_pivoted(&mut a1, m, n, &mut p1, &mut cn, &mut cn0, &mut b);
        qr_unblocked(&mut a2, m, n, &mut p2);
        let k = m.min(n);
        // the leading pivots agree (the tail of a rank-deficient matrix is noise)
        let full = (0..k).take_while(|&i| a2[i * m + i].abs() > 1e-12 * a2[0].abs()).count();
        assert_eq!(p1[..full], p2[..full], "{m}x{n}: pivots");
        for i in 0..full {
            let row: f64 = (i..n).map(|j| a2[j * m + i] * a2[j * m + i]).sum::<f64>().sqrt();
            for j in i..n {
                let d = (a1[j * m + i] - a2[j * m + i]).abs();
                // rounding differences grow with the grading (both are backward stable)
                assert!(d <= 1e-9 * row, "{m}x{n}: R[{i}, {j}] {} vs {}", a1[j * m + i], a2[j * m + i]);
            }
        }
        // backward stable: R^T R = P^T A^T A P to eps-sized multiples of the column norms
        for j in 0..n {
            let cj = &a0[p1[j] * m..(p1[j] + 1) * m];
            for l in 0..=j {
                let cl = &a0[p1[l] * m..(p1[l] + 1) * m];
                let want = dot(cj, cl);
                let got: f64 = (0..=l.min(k - 1)).map(|i| a1[j * m + i] * a1[l * m + i]).sum();
                let scale = dot(cj, cj).sqrt() * dot(cl, cl).sqrt();
                assert!((got - want).abs() <= 1e-13 * scale, "{m}x{n}: (R^T R)[{j}, {l}] {got} vs {want}");
            }
        }
    }
}

#[test]
fn blocked_qr_is_deterministic_and_zero_safe() {
    for (a0, m, n) in cases() {
        let mut out = Vec::new();
        for _ in 0..2 {
            let mut a = a0.clone();
            let (mut p, mut cn, mut cn0, mut b) = (vec![0; n], vec![0.0; n], vec![0.0; n], QrBuffers::new());
            qr_pivoted(&mut a, m, n, &mut p, &mut cn, &mut cn0, &mut b);
            assert!(a.iter().all(|x| x.is_finite()));
            out.push((a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), p));
        }
        assert_eq!(out[0], out[1], "{m}x{n}");
    }
    let (m, n) = (9, 5);
    let mut a = vec![0.0; m * n];
    let (mut p, mut cn, mut cn0, mut b) = (vec![0; n], vec![0.0; n], vec![0.0; n], QrBuffers::new());
    qr_pivoted(&mut a, m, n, &mut p, &mut cn, &mut cn0, &mut b);
    assert!(a.iter().all(|&x| x == 0.0));
    assert_eq!(p, vec![0, 1, 2, 3, 4]);
}

/// Wall time of the blocked and the unblocked QR, interleaved (`--ignored --nocapture`).
#[test]
#[ignore]
fn report_qr_time() {
    #[target_feature(enable = "avx2")]
    unsafe fn both(a0: &[f64], m: usize, n: usize, reps: usize) -> (f64, f64) {
        let (mut t1, mut t2) = (f64::INFINITY, f64::INFINITY);
        let (mut p, mut cn, mut cn0, mut b) = (vec![0; n], vec![0.0; n], vec![0.0; n], QrBuffers::new());
        let mut a = a0.to_vec();
        for _ in 0..reps {
            a.copy_from_slice(a0);
            let t0 = std::time::Instant::now();
            qr_pivoted(&mut a, m, n, &mut p, &mut cn, &mut cn0, &mut b);
            t1 = t1.min(t0.elapsed().as_secs_f64() * 1e6);
            a.copy_from_slice(a0);
            let t0 = std::time::Instant::now();
            qr_unblocked(&mut a, m, n, &mut p);
            t2 = t2.min(t0.elapsed().as_secs_f64() * 1e6);
        }
        (t1, t2)
    }
    for (a, m, n) in cases().into_iter().take(2) {
        // SAFETY: probes run on x86_64 machines with AVX2 only
        let (t1, t2) = unsafe { both(&a, m, n, 400) };
        println!("{m}x{n}: blocked (NB = {}) {t1:.1} us, unblocked {t2:.1} us", super::NB);
    }
    // panel widths, interleaved
    #[target_feature(enable = "avx2")]
    unsafe fn widths(a0: &[f64], m: usize, n: usize, reps: usize) -> [f64; 5] {
        let mut t = [f64::INFINITY; 5];
        let (mut p, mut cn, mut cn0, mut b) = (vec![0; n], vec![0.0; n], vec![0.0; n], QrBuffers::new());
        let mut a = a0.to_vec();
        for _ in 0..reps {
            for (w, tw) in t.iter_mut().enumerate() {
                a.copy_from_slice(a0);
                let t0 = std::time::Instant::now();
                match w {
                    0 => super::qr_pivoted_nb::<8>(&mut a, m, n, &mut p, &mut cn, &mut cn0, &mut b),
                    1 => super::qr_pivoted_nb::<12>(&mut a, m, n, &mut p, &mut cn, &mut cn0, &mut b),
                    2 => super::qr_pivoted_nb::<16>(&mut a, m, n, &mut p, &mut cn, &mut cn0, &mut b),
                    3 => super::qr_pivoted_nb::<24>(&mut a, m, n, &mut p, &mut cn, &mut cn0, &mut b),
                    _ => super::qr_pivoted_nb::<32>(&mut a, m, n, &mut p, &mut cn, &mut cn0, &mut b),
                }
                *tw = tw.min(t0.elapsed().as_secs_f64() * 1e6);
            }
        }
        t
    }
    for (a, m, n) in cases().into_iter().take(2) {
        // SAFETY: as above
        let t = unsafe { widths(&a, m, n, 400) };
        println!("{m}x{n}: NB 8 / 12 / 16 / 24 / 32: {:.1} / {:.1} / {:.1} / {:.1} / {:.1} us", t[0], t[1], t[2], t[3], t[4]);
    }
}
