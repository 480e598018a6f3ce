//! Householder tridiagonalization of a real symmetric matrix held in aligned 8-row
//! lanes (LAPACK `dsytd2`'s algorithm and contract, lower storage: A = Q T Q^T with
//! the reflectors below the subdiagonal and tau), and Q formed from the reflectors
//! by backward accumulation (`dorg2r`, as `dorgtr` calls it).
//!
//! Tuned for matrices that live in L1/L2 cache (n ~ 20..200): the full symmetric
//! matrix is kept, and the rank-2 update of step k is fused with the matrix-vector
//! product of step k+1, so that every step is one pass over the trailing columns,
//! lane by lane, with aligned loads and stores; the product accumulates as a sum of
//! columns in registers (no horizontal sums), and the reflector and w are formed in
//! whole lanes with 0/1 masks ([`rows_from`]). Q is formed in lanes too, four columns
//! at a time. The callers compile these kernels with and without FMA (`F`) and pick
//! one at run time.

use crate::linalg::lanes::{fma, hsum, lanes_as_f64, lanes_as_f64_ref, Lane, ZERO};
use crate::linalg::lapack2::{TINY, UP};

/// A = Q T Q^T, `a` holding the full symmetric matrix in `la` aligned 8-row lanes per
/// column (rows n.. zero): diagonal d, subdiagonal e[..n-1], reflector k in rows k+2..n
/// of column k with tau[k] (v[k+1] = 1). The rank-2 update of step k is fused with the
/// product of step k+1 in one pass over the trailing columns, lane by lane
/// ([`update_lanes`]): all loads and stores are aligned lanes, and the product y = A v
/// accumulates in registers as a sum of columns times v_j (no horizontal sums). The
/// reflector and w are formed in whole lanes with 0/1 masks. `vo`, `wo`, `vn`, `y`
/// (la lanes) are scratch.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn tridiagonalize_lanes<const F: bool>(n: usize, la: usize, a: &mut [Lane], d: &mut [f64], e: &mut [f64], tau: &mut [f64], vo: &mut [Lane], wo: &mut [Lane], vn: &mut [Lane], y: &mut [Lane]) {
    let (mut vo, mut vn) = (vo, vn);
    vo.fill(ZERO);
    vn.fill(ZERO);
    wo.fill(ZERO);
    e.fill(0.0);
    tau.fill(0.0);
    let ld = la * 8;
    for s in 0..n {
        // column s: the pending update of step s-1 (zero for s = 0), and the squares of
        // its rows below s+1 (the reflector's norm), all in whole lanes
        let (l0, r1) = (s / 8, s + 1);
        // a scalar sum of per-lane sums: an [f64; 8] accumulator carried across lanes
        // gets vectorized across lanes instead (deinterleaving shuffles), 3x slower
        let mut ss = 0.0;
        {
            let (vs, ws) = (lanes_as_f64_ref(vo)[s], lanes_as_f64_ref(wo)[s]);
            for l in l0..la {
                // on local copies: the vectorizer cannot tell that a, vo, wo do not alias
                let (v, w, mut c) = (vo[l].0, wo[l].0, a[s * la + l].0);
                for k in 0..8 {
                    c[k] = fma::<F>(w[k], -vs, fma::<F>(v[k], -ws, c[k]));
                }
                a[s * la + l].0 = c;
            }
            // a loop of its own: fused into the one above, the lanes get split in two
            for l in l0..la {
                let (c, below) = (&a[s * la + l].0, rows_from(r1 + 1, l));
                ss += hsum(std::array::from_fn(|k| c[k] * below[k] * c[k]));
            }
        }
        let af = lanes_as_f64(a);
        d[s] = af[s * ld + s];
        if s + 1 == n {
            break;
        }
        // Householder reflector of rows s+1.. (LAPACK dlarfg): v (v[s+1] = 1) into vn
        // and into the column below beta
        let alpha = af[s * ld + r1];
        // a tiny column (every entry below TINY): its reflector from the column times UP,
        // exact powers of two (`lapack2::TINY`: a norm summed from subnormal squares
        // would make the reflector far from orthogonal); `pre` = 1 otherwise, the same bits
        let (alpha_s, ss, pre) = if ss < TINY * TINY && alpha.abs() < TINY {
            let mut up = 0.0;
            for l in l0..la {
                let (c, below) = (&a[s * la + l].0, rows_from(r1 + 1, l));
                up += hsum(std::array::from_fn(|k| (c[k] * below[k] * UP) * (c[k] * below[k] * UP)));
            }
            (alpha * UP, up, UP)
        } else {
            (alpha, ss, 1.0)
        };
        let (t, beta, scale) = if ss == 0.0 {
            (0.0, alpha, 0.0)
        } else {
            let beta = -(alpha_s * alpha_s + ss).sqrt().copysign(alpha_s);
            ((beta - alpha_s) / beta, beta / pre, 1.0 / (alpha_s - beta))
        };
        tau[s] = t;
        e[s] = beta;
        for l in l0..la {
            // 0/1 masks: exact selects (the entries are finite), each applied before any
            // scaling, so that rows outside the reflector cannot overflow into NaN
            let (mut c, mut v, below, from) = (a[s * la + l].0, [0.0f64; 8], rows_from(r1 + 1, l), rows_from(r1, l));
            for k in 0..8 {
                let (x, at) = ((c[k] * below[k] * pre) * scale, from[k] - below[k]);
                v[k] = x + at;
                c[k] = fma::<F>(c[k], 1.0 - from[k], fma::<F>(beta, at, x));
            }
            vn[l].0 = v;
            a[s * la + l].0 = c;
        }
        // columns s+1..n: update of step s-1, then y += A_j v_j (v of step s); rows
        // of y above s+1 are not used
        update_lanes::<F>(a, la, n, s + 1, l0, vo, wo, vn, y);
        // next pending update: v, w = tau y - (tau^2 / 2) (y . v) v, rows s+1.. (zero
        // when tau = 0); v is zero above s+1, so the lanes' other rows add nothing
        if t == 0.0 {
            wo[l0..la].fill(ZERO);
        } else {
            let mut yv = 0.0;
            for l in l0..la {
                let p: [f64; 8] = std::array::from_fn(|k| y[l].0[k] * vn[l].0[k]);
                yv += hsum(p);
            }
            let alpha = -0.5 * t * t * yv;
            for l in l0..la {
                let (yl, vl) = (y[l].0, vn[l].0);
                let (mut w, from) = ([0.0f64; 8], rows_from(r1, l));
                for k in 0..8 {
                    w[k] = fma::<F>(alpha, vl[k], t * (yl[k] * from[k]));
                }
                wo[l].0 = w;
            }
        }
        // v of step s becomes the pending one (the buffers trade places, no copy)
        std::mem::swap(&mut vo, &mut vn);
        if t == 0.0 {
            vo.fill(ZERO);
        }
    }
}

/// 1.0 for the rows >= r of lane l (rows 8l..8l+8), else 0.0: a mask that selects by
/// multiplication, which vectorizes (index compares do not, here).
#[inline(always)]
fn rows_from(r: usize, l: usize) -> [f64; 8] {
    const STEP: [[f64; 8]; 9] = {
        let mut t = [[0.0; 8]; 9];
        let mut m = 0;
        while m < 9 {
            let mut k = m;
            while k < 8 {
                t[m][k] = 1.0;
                k += 1;
            }
            m += 1;
        }
        t
    };
    STEP[r.saturating_sub(8 * l).min(8)]
}

/// Columns j0..n of `a`, lane by lane from l0: c -= vo w_c + wo v_c with (v_c, w_c)
/// the entries of vo, wo at row c, and y = sum_c c vn_c. Lane-major, so that each
/// lane's sum stays in registers (four partial sums, a short chain).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn update_lanes<const F: bool>(a: &mut [Lane], la: usize, n: usize, j0: usize, l0: usize, vo: &[Lane], wo: &[Lane], vn: &[Lane], y: &mut [Lane]) {
    let (vf, wf, pf) = (&lanes_as_f64_ref(vo)[..n], &lanes_as_f64_ref(wo)[..n], &lanes_as_f64_ref(vn)[..n]);
    // checked once here, so that the loops below (front-end bound) have no bounds checks
    assert!(l0 <= la && la <= vo.len() && la <= wo.len() && la <= y.len() && n * la <= a.len());
    let base = a.as_mut_ptr();
    for l in l0..la {
        let (v, w) = (vo[l].0, wo[l].0);
        let mut acc = [[0.0f64; 8]; 4];
        let column = |j: usize, acc: &mut [f64; 8]| {
            // SAFETY: j < n <= the lengths of vf, wf, pf; j * la + l < n * la <= a.len()
            let (nv, nw, p, col) = unsafe { (-*vf.get_unchecked(j), -*wf.get_unchecked(j), *pf.get_unchecked(j), &mut (*base.add(j * la + l)).0) };
            for k in 0..8 {
                let x = fma::<F>(w[k], nv, fma::<F>(v[k], nw, col[k]));
                col[k] = x;
                acc[k] = fma::<F>(x, p, acc[k]);
            }
        };
        let mut j = j0;
        while j + 4 <= n {
            // unrolled by hand: indexing acc by j % 4 would keep it in memory
            let [a0, a1, a2, a3] = &mut acc;
            column(j, a0);
            column(j + 1, a1);
            column(j + 2, a2);
            column(j + 3, a3);
            j += 4;
        }
        while j < n {
            column(j, &mut acc[0]);
            j += 1;
        }
        y[l].0 = std::array::from_fn(|k| (acc[0][k] + acc[1][k]) + (acc[2][k] + acc[3][k]));
    }
}

/// Q = H_0 H_1 ... H_{n-3} into z (`lanes` 8-row lanes per column, rows n.. zero),
/// backward accumulation (`dorg2r`). `v` (`lanes` long) is scratch for the reflector,
/// zero-padded so that every column is processed in whole aligned lanes.
#[inline(always)]
pub(crate) fn form_q<const F: bool>(n: usize, ld: usize, a: &[f64], tau: &[f64], z: &mut [Lane], lanes: usize, v: &mut [Lane]) {
    z.fill(ZERO);
    let zf = lanes_as_f64(z);
    for i in 0..n {
        zf[i * lanes * 8 + i] = 1.0;
    }
    if n < 3 {
        return;
    }
    v.fill(ZERO);
    for s in (0..n - 2).rev() {
        let t = tau[s];
        let refl = &a[s * ld + s + 2..s * ld + n];
        {
            // v = [1, reflector] on rows s+1..n (row s+2 of the last step's v is overwritten)
            let vf = lanes_as_f64(v);
            vf[s + 1] = 1.0;
            vf[s + 2..n].copy_from_slice(refl);
        }
        if t != 0.0 {
            // columns s+2..n of the block: z_j -= t (v . z_j) v, four columns at a time
            let l0 = (s + 1) / 8;
            let mut j = s + 2;
            while j + 4 <= n {
                reflect_columns::<F, 4>(z, lanes, j, l0, v, t);
                j += 4;
            }
            while j < n {
                reflect_columns::<F, 1>(z, lanes, j, l0, v, t);
                j += 1;
            }
        }
        // column s+1 of the block was e_0: becomes e_0 - tau v
        let col = &mut lanes_as_f64(z)[(s + 1) * lanes * 8 + s + 1..(s + 1) * lanes * 8 + n];
        col[0] = 1.0 - t;
        for (r, &vi) in col[1..].iter_mut().zip(refl) {
            *r = -t * vi;
        }
        lanes_as_f64(v)[s + 1] = 0.0;
    }
}

/// Columns j..j+G of z: z_c -= t (v . z_c) v over lanes l0.. (v zero outside its rows).
#[inline(always)]
fn reflect_columns<const F: bool, const G: usize>(z: &mut [Lane], lanes: usize, j: usize, l0: usize, v: &[Lane], t: f64) {
    let mut acc = [[0.0f64; 8]; G];
    for l in l0..lanes {
        let vl = v[l].0;
        for (c, a) in acc.iter_mut().enumerate() {
            let zl = z[(j + c) * lanes + l].0;
            for k in 0..8 {
                a[k] = fma::<F>(vl[k], zl[k], a[k]);
            }
        }
    }
    let h: [f64; G] = std::array::from_fn(|c| -t * hsum(acc[c]));
    for l in l0..lanes {
        let vl = v[l].0;
        for (c, &hc) in h.iter().enumerate() {
            let mut zl = z[(j + c) * lanes + l].0;
            for k in 0..8 {
                zl[k] = fma::<F>(hc, vl[k], zl[k]);
            }
            z[(j + c) * lanes + l].0 = zl;
        }
    }
}

/// z_j <- Q z_j for the `k` columns of z (`lanes` 8-row lanes per column, rows n..
/// zero), Q = H_0 H_1 ... H_{n-3} the reflectors of [`tridiagonalize_lanes`] (as
/// [`form_q`] forms it, `dormtr`'s back-transformation of a few eigenvectors of T to
/// those of A): H_{n-3} first, four columns at a time. `v` (`lanes` long) is scratch.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn apply_q<const F: bool>(n: usize, ld: usize, a: &[f64], tau: &[f64], z: &mut [Lane], lanes: usize, k: usize, v: &mut [Lane]) {
    if n < 3 {
        return;
    }
    v.fill(ZERO);
    for s in (0..n - 2).rev() {
        let t = tau[s];
        if t == 0.0 {
            continue;
        }
        {
            let vf = lanes_as_f64(v);
            vf[..s + 1].fill(0.0);
            vf[s + 1] = 1.0;
            vf[s + 2..n].copy_from_slice(&a[s * ld + s + 2..s * ld + n]);
        }
        let l0 = (s + 1) / 8;
        let mut j = 0;
        while j + 4 <= k {
            reflect_columns::<F, 4>(z, lanes, j, l0, v, t);
            j += 4;
        }
        while j < k {
            reflect_columns::<F, 1>(z, lanes, j, l0, v, t);
            j += 1;
        }
    }
}
