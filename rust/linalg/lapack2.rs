//! LAPACK's scalar auxiliaries for the QL/QR iterations, and the machine constants
//! and safe range shared by every solver of `linalg`.
//!
//! * [`lae2_rt`] and [`laev2`]: eigenvalues (and the unit eigenvector) of a symmetric
//!   2x2 matrix, LAPACK `dlae2` and `dlaev2`, same formulas and branch order;
//! * [`lartg`]: a plane rotation, `dlartg`'s contract without its scaling (the callers
//!   keep their entries within [`SAFE_MIN`], [`SAFE_MAX`]);
//! * [`pythag1`]: `dlapy2(x, 1)`;
//! * [`pow2_scale`]: the exact power-of-two scaling of `dsyev` (out of range) and of
//!   `dsterf`'s block normalization;
//! * [`EPS`], [`SAFMIN`]: `dlamch('E')`, `dlamch('S')`.

/// Relative machine precision, LAPACK `dlamch('E')` (half of `f64::EPSILON`).
pub(crate) const EPS: f64 = f64::EPSILON * 0.5;
/// Smallest normal number, `dlamch('S')`.
pub(crate) const SAFMIN: f64 = f64::MIN_POSITIVE;

/// Largest |entry| for which the unscaled algorithms are safe (no overflow of
/// squares, no underflow of the rotations); the caller checks the range.
pub const SAFE_MAX: f64 = 1e150;
/// Smallest nonzero largest |entry| for which the unscaled algorithms are safe.
pub const SAFE_MIN: f64 = 1e-150;

/// A column (alpha, x) whose every entry is below `TINY` (so `|x|^2 < TINY^2`) has its
/// reflector computed on the column times `UP` (zlarfg's rescaling, by one exact power of
/// two): the squares of its entries may be subnormal or 0, and a norm summed from them
/// is wrong relative to the column itself, which makes H = I - tau v v^H far from
/// unitary however small the column (the reflector's shape does not depend on its
/// scale), and H A H^H then corrupts the large entries of the trailing matrix. The reductions
/// make such columns out of tiny couplings (a gear at nearly zero speed) even when the
/// input's tiny entries are flushed. Used by the Householder steps of `hermitian.rs` and
/// `householder.rs`.
pub const TINY: f64 = 4.909093465297727e-91; // 2^-300
pub const UP: f64 = 4.149515568880993e180; // 2^600

/// The power of two sigma that brings `x` (> 0) nearest to 1 (x sigma within about
/// [0.71, 1.42]; |log2 sigma| <= 1020, so sigma and 1 / sigma are normal): scaling by
/// it is exact. Used by `hermitian` (dsyev-style, out of range only) and `sterf`.
pub(crate) fn pow2_scale(x: f64) -> f64 {
    2f64.powi(-(x.log2().round() as i32).clamp(-1020, 1020))
}

/// Eigenvalues of [[a, b], [b, c]], |rt1| >= |rt2| (LAPACK dlae2), and its square-root term rt.
pub(crate) fn lae2_rt(a: f64, b: f64, c: f64) -> (f64, f64, f64) {
    let sm = a + c;
    let df = a - c;
    let adf = df.abs();
    let tb = b + b;
    let ab = tb.abs();
    let (acmx, acmn) = if a.abs() > c.abs() { (a, c) } else { (c, a) };
    let rt = if adf > ab {
        adf * (1.0 + (ab / adf).powi(2)).sqrt()
    } else if adf < ab {
        ab * (1.0 + (adf / ab).powi(2)).sqrt()
    } else {
        ab * std::f64::consts::SQRT_2
    };
    if sm < 0.0 {
        let rt1 = 0.5 * (sm - rt);
        (rt1, (acmx / rt1) * acmn - (b / rt1) * b, rt)
    } else if sm > 0.0 {
        let rt1 = 0.5 * (sm + rt);
        (rt1, (acmx / rt1) * acmn - (b / rt1) * b, rt)
    } else {
        (0.5 * rt, -0.5 * rt, rt)
    }
}

/// dlae2 plus the unit eigenvector (cs1, sn1) of rt1 (LAPACK dlaev2).
pub(crate) fn laev2(a: f64, b: f64, c: f64) -> (f64, f64, f64, f64) {
    let sm = a + c;
    let df = a - c;
    let tb = b + b;
    let ab = tb.abs();
    let (rt1, rt2, rt) = lae2_rt(a, b, c);
    let sgn1 = if sm < 0.0 { -1.0 } else { 1.0 };
    let (cs, sgn2) = if df >= 0.0 { (df + rt, 1.0) } else { (df - rt, -1.0) };
    let (mut cs1, mut sn1);
    if cs.abs() > ab {
        let ct = -tb / cs;
        sn1 = 1.0 / (1.0 + ct * ct).sqrt();
        cs1 = ct * sn1;
    } else if ab == 0.0 {
        cs1 = 1.0;
        sn1 = 0.0;
    } else {
        let tn = -cs / tb;
        cs1 = 1.0 / (1.0 + tn * tn).sqrt();
        sn1 = tn * cs1;
    }
    if sgn1 == sgn2 {
        let tn = cs1;
        cs1 = -sn1;
        sn1 = tn;
    }
    (rt1, rt2, cs1, sn1)
}

/// Plane rotation (c, s, r) with [c s; -s c] [f; g] = [r; 0] (LAPACK dlartg, unscaled:
/// entries are in the safe range).
#[inline(always)]
pub(crate) fn lartg(f: f64, g: f64) -> (f64, f64, f64) {
    if g == 0.0 {
        (1.0, 0.0, f)
    } else if f == 0.0 {
        (0.0, 1.0f64.copysign(g), g.abs())
    } else {
        // sqrt and reciprocal in parallel (not in series): 1/d = d / d^2
        let dd = f * f + g * g;
        let d = dd.sqrt();
        let inv = d * (1.0 / dd);
        (f.abs() * inv, g * inv.copysign(f), d.copysign(f))
    }
}

/// sqrt(x^2 + 1) (dlapy2(x, 1)) without overflow: beyond [`SAFE_MAX`] the 1 is
/// below rounding, and x^2 is not formed.
#[inline(always)]
pub(crate) fn pythag1(x: f64) -> f64 {
    let ax = x.abs();
    if ax > SAFE_MAX {
        ax
    } else {
        (ax * ax + 1.0).sqrt()
    }
}
