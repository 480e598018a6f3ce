//! The scalar the element rows are built from: `f64`, or a forward-mode dual number
//! for their exact derivatives.
//!
//! [`Real`] is the arithmetic the kinematics and elements use (field operations, sin,
//! cos, tan). [`Dual`] is `v + d eps` with `eps^2 = 0`: evaluating the row
//! construction on duals whose `d` parts are the seed direction gives the values in
//! `v` and their directional derivatives in `d`, exactly (to round-off of the
//! derivative formulas, not a finite difference). The `f64` instantiation is the
//! assembly's hot path, compiled as before.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar for the row construction (`f64` or [`Dual`]).
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// A constant (derivative 0).
    fn constant(v: f64) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn tan(self) -> Self;
    fn sin_cos(self) -> (Self, Self);
    #[inline(always)]
    fn zero() -> Self {
        Self::constant(0.0)
    }
    #[inline(always)]
    fn one() -> Self {
        Self::constant(1.0)
    }
}

impl Real for f64 {
    #[inline(always)]
    fn constant(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        f64::tan(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
}

/// `v + d eps`, `eps^2 = 0`: a value and its derivative along one direction.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Dual {
    pub v: f64,
    pub d: f64,
}

impl Dual {
    pub const fn new(v: f64, d: f64) -> Dual {
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.v + o.v, self.d + o.d)
    }
}
impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.v - o.v, self.d - o.d)
    }
}
impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.v * o.v, self.d * o.v + self.v * o.d)
    }
}
impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let q = self.v / o.v;
        Dual::new(q, (self.d - q * o.d) / o.v)
    }
}
impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual::new(-self.v, -self.d)
    }
}
impl AddAssign for Dual {
    #[inline]
    fn add_assign(&mut self, o: Dual) {
        *self = *self + o;
    }
}
impl SubAssign for Dual {
    #[inline]
    fn sub_assign(&mut self, o: Dual) {
        *self = *self - o;
    }
}
impl MulAssign for Dual {
    #[inline]
    fn mul_assign(&mut self, o: Dual) {
        *self = *self * o;
    }
}
impl DivAssign for Dual {
    #[inline]
    fn div_assign(&mut self, o: Dual) {
        *self = *self / o;
    }
}

impl Real for Dual {
    fn constant(v: f64) -> Self {
        Dual::new(v, 0.0)
    }
    fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Dual::new(s, c * self.d)
    }
    fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Dual::new(c, -s * self.d)
    }
    fn tan(self) -> Self {
        let t = self.v.tan();
        Dual::new(t, (1.0 + t * t) * self.d)
    }
    fn sin_cos(self) -> (Self, Self) {
        (Real::sin(self), Real::cos(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_rules_match_calculus() {
        let x = Dual::new(0.7, 1.0);
        let y = Real::sin(x) * Real::tan(x) / (x * x + Dual::constant(1.0)) - Real::cos(x);
        // d/dx [sin x tan x / (x^2 + 1) - cos x]
        let (s, c, t) = (0.7f64.sin(), 0.7f64.cos(), 0.7f64.tan());
        let g = s * t;
        let dg = c * t + s * (1.0 + t * t);
        let h = 0.49 + 1.0;
        let expect = (dg * h - g * 1.4) / (h * h) + s;
        assert!((y.v - (g / h - c)).abs() < 1e-15);
        assert!((y.d - expect).abs() < 1e-14, "{} vs {expect}", y.d);
    }
}
