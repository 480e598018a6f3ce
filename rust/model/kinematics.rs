//! The two primitives every deflection of Eqs. (5)-(14) is built from.
//!
//! A body's displacement at a point P is `t + w x rho` (t its translation, w its
//! small rotation, rho = P minus its mass centre). Both primitives return the
//! 6-vector `a` over the body's DOFs (phi, theta, beta, x, y, z), expressed in
//! the body's own basis (E for central members, E^i for planet i).

//!
//! Generic over the scalar ([`Real`]): `f64` for assembly, [`crate::model::dual::Dual`]
//! for the exact derivatives of the rows (`crate::model::derivative`).

use crate::model::dual::Real;
use nalgebra::{Vector3, Vector6};

/// A body basis: E turned by an angle about E3 (identity for central members).
#[derive(Clone, Copy, Debug)]
pub struct Frame<T = f64> {
    pub cos: T,
    pub sin: T,
}

impl<T: Real> Frame<T> {
    /// The identity (central members), in any scalar.
    #[inline(always)]
    pub fn fixed() -> Frame<T> {
        Frame { cos: T::one(), sin: T::zero() }
    }
    pub fn turned(angle: T) -> Frame<T> {
        Frame { cos: angle.cos(), sin: angle.sin() }
    }
    /// Components in E of a vector given in this frame.
    pub fn to_global(self, v: Vector3<T>) -> Vector3<T> {
        Vector3::new(self.cos * v.x - self.sin * v.y, self.sin * v.x + self.cos * v.y, v.z)
    }
    /// Components in this frame of a vector given in E.
    pub fn to_local(self, v: Vector3<T>) -> Vector3<T> {
        Vector3::new(self.cos * v.x + self.sin * v.y, -self.sin * v.x + self.cos * v.y, v.z)
    }
}

/// `a . q = n . u(P)`: displacement of point P along the unit direction n.
/// `rho` = P minus the body's mass centre; `rho` and `n` in E.
pub fn point_along<T: Real>(frame: Frame<T>, rho: Vector3<T>, n: Vector3<T>) -> Vector6<T> {
    // n . (t + w x rho) = n . t + w . (rho x n)
    let r = frame.to_local(rho.cross(&n));
    let t = frame.to_local(n);
    Vector6::new(r.x, r.y, r.z, t.x, t.y, t.z)
}

/// `a . q = axis . w`: the body's small rotation about `axis` (in E).
pub fn rotation_about<T: Real>(frame: Frame<T>, axis: Vector3<T>) -> Vector6<T> {
    let r = frame.to_local(axis);
    Vector6::new(r.x, r.y, r.z, T::zero(), T::zero(), T::zero())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_bearing_matches_eq5() {
        // Eq. (5), E1 component: x - (e + L^A) theta, with the bearing at z = -L^A.
        let (e, la) = (0.003, 0.02);
        let a = point_along(Frame::fixed(), Vector3::new(0.0, 0.0, -la - e), Vector3::x());
        assert_eq!(a, Vector6::new(0.0, -(e + la), 0.0, 1.0, 0.0, 0.0));
        let a = point_along(Frame::fixed(), Vector3::new(0.0, 0.0, -la - e), Vector3::y());
        assert_eq!(a, Vector6::new(e + la, 0.0, 0.0, 0.0, 1.0, 0.0));
    }

    #[test]
    fn frames_are_inverse_rotations() {
        let f = Frame::turned(0.7);
        let v = Vector3::new(0.3, -1.2, 2.0);
        assert!((f.to_local(f.to_global(v)) - v).norm() < 1e-15);
        // E1^i expressed in E is (cos, sin, 0)
        assert!((f.to_global(Vector3::x()) - Vector3::new(0.7f64.cos(), 0.7f64.sin(), 0.0)).norm() < 1e-15);
    }

    #[test]
    fn rigid_motion_of_a_body_is_seen_by_point_rows() {
        // translation t and rotation w: displacement of P is t + w x rho
        let f = Frame::turned(-1.1);
        let (t, w) = (Vector3::new(0.1, 0.2, -0.3), Vector3::new(-0.5, 0.4, 0.9));
        let rho = Vector3::new(0.02, -0.01, 0.03);
        let n = Vector3::new(1.0, 2.0, -2.0) / 3.0;
        let (tl, wl) = (f.to_local(t), f.to_local(w));
        let q = Vector6::new(wl.x, wl.y, wl.z, tl.x, tl.y, tl.z);
        let expect = n.dot(&(t + w.cross(&rho)));
        assert!((point_along(f, rho, n).dot(&q) - expect).abs() < 1e-15);
        assert!((rotation_about(f, n).dot(&q) - n.dot(&w)).abs() < 1e-15);
    }
}
