//! Householder tridiagonalization of a real symmetric matrix held in aligned 8-row
//! lanes (LAPACK `dsytd2`'s algorithm and contract, lower storage: A = Q T Q^T with
//! the reflectors below the subdiagonal and tau), and Q formed from the reflectors
//! by backward accumulation (`dorg2r`, as `dorgtr` calls it; the QL/QR path), or
//! blocked by [`QB`] reflectors (`dorgqr`, [`form_q_blocked`]; the divide and conquer
//! path, where Q is formed before its product with the tridiagonal's eigenvectors).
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
        accumulate_one::<F>(n, ld, a, tau[s], s, z, lanes, v, n);
    }
}

/// One step of the unblocked backward accumulation (`dorg2r`): reflector `s` (from
/// column `s` of `a`, `tau = t`) applied to the columns `s + 2..j_end` of `z` (`z_j -= t
/// (v . z_j) v`, four columns at a time), and column `s + 1`, which was `e_0` of the
/// block, set to `e_0 - t v`. `v` is the scratch lane vector (zero outside the rows of
/// the last reflector; left zero at row `s + 1`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn accumulate_one<const F: bool>(n: usize, ld: usize, a: &[f64], t: f64, s: usize, z: &mut [Lane], lanes: usize, v: &mut [Lane], j_end: usize) {
    let refl = &a[s * ld + s + 2..s * ld + n];
    {
        // v = [1, reflector] on rows s+1..n (row s+2 of the last step's v is overwritten)
        let vf = lanes_as_f64(v);
        vf[s + 1] = 1.0;
        vf[s + 2..n].copy_from_slice(refl);
    }
    if t != 0.0 {
        reflect_range::<F>(z, lanes, s + 2, j_end, (s + 1) / 8, v, t);
    }
    let col = &mut lanes_as_f64(z)[(s + 1) * lanes * 8 + s + 1..(s + 1) * lanes * 8 + n];
    col[0] = 1.0 - t;
    for (r, &vi) in col[1..].iter_mut().zip(refl) {
        *r = -t * vi;
    }
    lanes_as_f64(v)[s + 1] = 0.0;
}

/// Columns `j0..j1` of z: z_c -= t (v . z_c) v over lanes l0.., four columns at a time,
/// then one by one.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn reflect_range<const F: bool>(z: &mut [Lane], lanes: usize, j0: usize, j1: usize, l0: usize, v: &[Lane], t: f64) {
    let mut j = j0;
    while j + 4 <= j1 {
        reflect_columns::<F, 4>(z, lanes, j, l0, v, t);
        j += 4;
    }
    while j < j1 {
        reflect_columns::<F, 1>(z, lanes, j, l0, v, t);
        j += 1;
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
        reflect_range::<F>(z, lanes, 0, k, (s + 1) / 8, v, t);
    }
}

/// Reflectors per block of [`form_q_blocked`]. Measured (best of 400, interleaved):
/// n = 90, 4: ~73-78 us, 8: ~71-75, 16: ~76-80, 32: ~90-93 (its blocks' own columns
/// take the unblocked accumulation longer); n = 192, 4: ~600 us, 8: ~570, 16: ~585,
/// 32: ~647. 8 is not taken: with it the Jacobi SVD of the p = 12 mistuned gear factor
/// needed one seeded sweep more than the unseeded ones (3 against 2; the sweep count is
/// a matter of one pair near the rotation threshold, V0 is as orthogonal with every
/// block size: max |V^T V - I| 4.5-5.5 eps against 5.0 unblocked).
pub(crate) const QB: usize = 4;

/// Scratch of [`form_q_blocked`] for blocks of up to `nb` reflectors.
pub(crate) struct BlockScratch {
    /// the block's reflectors in lanes (zero outside their rows)
    v: Vec<Lane>,
    /// V^T V of the block (nb x nb, c < c'), and Y = V^T C then X (row c at c * nc)
    s: Vec<f64>,
    x: Vec<f64>,
}

impl BlockScratch {
    pub(crate) fn new(n: usize, nb: usize) -> Self {
        BlockScratch { v: vec![ZERO; nb * n.div_ceil(8)], s: vec![0.0; nb * nb], x: vec![0.0; nb * n] }
    }
}

/// [`form_q`]'s Q = H_0 H_1 ... H_{n-3} into z, blocked (`dorgqr`): the reflectors in
/// blocks of `nb` from the last, each block applied at once to the columns after it
/// (rows j1.. only are not zero there), C <- C - V X with Y = V^T C and X by the
/// back-substitution x_c = tau_c (y_c - sum_{c' > c} (v_c . v_c') x_c'), which is the
/// product H_{s0} ... H_{s0+b-1} C (no T formed); then the block's own columns by the
/// unblocked accumulation. The unblocked accumulation is bound by the loads and stores
/// of its rank-1 updates (each column pass does four flops per element); here the two
/// products keep four columns (or two reflectors by four columns) in registers over
/// the block's reflectors. Measured at n = 90: ~73-78 us against ~93-97 us (n = 192:
/// ~600 against ~855). The
/// same Q to rounding (the sums in another order; within 4 eps of the unblocked one
/// entrywise, measured), orthonormal to O(n eps) as the unblocked one.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn form_q_blocked<const F: bool>(n: usize, ld: usize, a: &[f64], tau: &[f64], z: &mut [Lane], lanes: usize, v: &mut [Lane], ws: &mut BlockScratch, nb: usize) {
    z.fill(ZERO);
    let zf = lanes_as_f64(z);
    for i in 0..n {
        zf[i * lanes * 8 + i] = 1.0;
    }
    if n < 3 {
        return;
    }
    let k = n - 2;
    let nblocks = k.div_ceil(nb);
    v.fill(ZERO);
    for blk in (0..nblocks).rev() {
        let s0 = blk * nb;
        let b = nb.min(k - s0);
        let j1 = s0 + b + 1;
        let nc = n - j1;
        if nc > 0 {
            let vb = &mut ws.v[..b * lanes];
            vb.fill(ZERO);
            {
                let vf = lanes_as_f64(vb);
                for c in 0..b {
                    let s = s0 + c;
                    vf[c * lanes * 8 + s + 1] = 1.0;
                    vf[c * lanes * 8 + s + 2..c * lanes * 8 + n].copy_from_slice(&a[s * ld + s + 2..s * ld + n]);
                }
            }
            let lv = (s0 + 1) / 8;
            let sb = &mut ws.s[..b * b];
            for c in 0..b {
                for c2 in c + 1..b {
                    let mut acc = [0.0f64; 8];
                    for l in (s0 + c2 + 1) / 8..lanes {
                        let (x, y) = (vb[c * lanes + l].0, vb[c2 * lanes + l].0);
                        for q in 0..8 {
                            acc[q] = fma::<F>(x[q], y[q], acc[q]);
                        }
                    }
                    sb[c * b + c2] = hsum(acc);
                }
            }
            let xb = &mut ws.x[..b * nc];
            gemm_tn::<F>(z, lanes, j1, nc, vb, b, j1 / 8, xb);
            for c in (0..b).rev() {
                let t = tau[s0 + c];
                for c2 in c + 1..b {
                    let scc = sb[c * b + c2];
                    let (lo, hi) = xb.split_at_mut(c2 * nc);
                    let (row, other) = (&mut lo[c * nc..(c + 1) * nc], &hi[..nc]);
                    for (r, &o) in row.iter_mut().zip(other) {
                        *r = fma::<F>(-scc, o, *r);
                    }
                }
                xb[c * nc..(c + 1) * nc].iter_mut().for_each(|r| *r *= t);
            }
            gemm_nn_sub::<F>(z, lanes, j1, nc, vb, b, lv, xb);
        }
        for s in (s0..s0 + b).rev() {
            accumulate_one::<F>(n, ld, a, tau[s], s, z, lanes, v, j1);
        }
    }
}

/// y[c * nc + jj] = v_c . z_{j1 + jj} over lanes l0.. (two reflectors by four columns
/// at a time, in half lanes: sixteen 4-wide sums in flight).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gemm_tn<const F: bool>(z: &[Lane], lanes: usize, j1: usize, nc: usize, v: &[Lane], b: usize, l0: usize, y: &mut [f64]) {
    let zf = lanes_as_f64_ref(z);
    let vf = lanes_as_f64_ref(v);
    let ld = lanes * 8;
    let (r0, r1) = (l0 * 8, ld);
    let mut c = 0;
    while c < b {
        let cb = (b - c).min(2);
        let mut jj = 0;
        while jj < nc {
            let jb = (nc - jj).min(4);
            let mut acc = [[[0.0f64; 4]; 4]; 2];
            let m = (r1 - r0) / 4;
            let vc: [&[[f64; 4]]; 2] = std::array::from_fn(|p| {
                let o = (c + p.min(cb - 1)) * ld + r0;
                &vf[o..o + 4 * m].as_chunks::<4>().0[..m]
            });
            let zc: [&[[f64; 4]]; 4] = std::array::from_fn(|q| {
                let o = (j1 + jj + q.min(jb - 1)) * ld + r0;
                &zf[o..o + 4 * m].as_chunks::<4>().0[..m]
            });
            for r in 0..m {
                for p in 0..2 {
                    let vv = vc[p][r];
                    for q in 0..4 {
                        let zz = zc[q][r];
                        for t in 0..4 {
                            acc[p][q][t] = fma::<F>(vv[t], zz[t], acc[p][q][t]);
                        }
                    }
                }
            }
            for p in 0..cb {
                for q in 0..jb {
                    let s = acc[p][q];
                    y[(c + p) * nc + jj + q] = (s[0] + s[2]) + (s[1] + s[3]);
                }
            }
            jj += 4;
        }
        c += 2;
    }
}

/// z_{j1 + jj} -= sum_c v_c x[c * nc + jj] over lanes l0.. (four columns by one lane
/// at a time, kept in registers over the b reflectors: one store per element and block).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gemm_nn_sub<const F: bool>(z: &mut [Lane], lanes: usize, j1: usize, nc: usize, v: &[Lane], b: usize, l0: usize, x: &[f64]) {
    let mut jj = 0;
    while jj + 4 <= nc {
        for l in l0..lanes {
            let mut acc: [[f64; 8]; 4] = std::array::from_fn(|q| z[(j1 + jj + q) * lanes + l].0);
            for c in 0..b {
                let vl = v[c * lanes + l].0;
                for (q, a) in acc.iter_mut().enumerate() {
                    let xq = -x[c * nc + jj + q];
                    for t in 0..8 {
                        a[t] = fma::<F>(vl[t], xq, a[t]);
                    }
                }
            }
            for (q, a) in acc.iter().enumerate() {
                z[(j1 + jj + q) * lanes + l].0 = *a;
            }
        }
        jj += 4;
    }
    while jj < nc {
        for l in l0..lanes {
            let mut a = z[(j1 + jj) * lanes + l].0;
            for c in 0..b {
                let vl = v[c * lanes + l].0;
                let xq = -x[c * nc + jj];
                for t in 0..8 {
                    a[t] = fma::<F>(vl[t], xq, a[t]);
                }
            }
            z[(j1 + jj) * lanes + l].0 = a;
        }
        jj += 1;
    }
}
