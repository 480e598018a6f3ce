//! The speed terms of the equation of motion (the paper's Eq. 15):
//! `M q'' + G q' + (K - C) q = c + f`, with G, C and c already scaled by the speeds.
//!
//! Every coordinate (translations and tilts) is measured in the frame turning with the
//! carrier at Omega_c about E3, and body b spins at its absolute speed Omega_b. The
//! second-order expansion of the exact kinetic energy of an axisymmetric rigid body
//! (tilt inertia J_d = J^x, polar inertia J_p = J^z, mass m) gives, per body
//! (docs/model.md "At speed"; derived again, not the printed Eqs. 19-24):
//!
//! ```text
//! tilts:         J_d phi''   - g_b theta' - (J_d Omega_c^2 - J_p Omega_b Omega_c) phi
//!                J_d theta'' + g_b phi'   - (J_d Omega_c^2 - J_p Omega_b Omega_c) theta
//!                g_b = 2 J_d Omega_c - J_p Omega_b
//! translations:  m x'' - 2 m Omega_c y' - m Omega_c^2 x
//!                m y'' + 2 m Omega_c x' - m Omega_c^2 y
//! beta, z:       no speed terms
//! ```
//!
//! so G is block diagonal and skew-symmetric (`G[phi, theta] = -g_b`,
//! `G[x, y] = -2 m Omega_c`), C is diagonal (`J_d Omega_c^2 - J_p Omega_b Omega_c` on the
//! tilts, `m Omega_c^2` on x and y) and the constant centripetal load c is
//! `m Omega_c^2` times the mass centre's in-plane position: zero for the central
//! members, `m_p Omega_c^2 ((r_s + r_p) tan Phi_sp, -(r_s + r_p))` in E^i for planet i
//! (outward, from the planet centre of Eq. 4).

use crate::model::{BodyField, Layout, DOFS, PHI, THETA, X, Y};

/// The speed terms of one body: the two skew entries of its G block and the two
/// diagonal entries of its C block, and its centripetal load (x, y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodySpeedTerms {
    /// g_b: `G[theta, phi] = g_b`, `G[phi, theta] = -g_b` (N m s/rad)
    pub tilt_gyro: f64,
    /// 2 m Omega_c: `G[y, x]`, and `-G[x, y]` (N s/m)
    pub coriolis: f64,
    /// C on phi and theta: J_d Omega_c^2 - J_p Omega_b Omega_c (N m/rad)
    pub tilt_softening: f64,
    /// C on x and y: m Omega_c^2 (N/m)
    pub centripetal: f64,
    /// c on (x, y) in the body's basis (N)
    pub force: [f64; 2],
}

/// The speed terms of every body. `body_speeds`: absolute spin speed of each body
/// about E3 (rad/s, layout body order); `carrier_speed`: Omega_c (rad/s).
pub fn body_terms(layout: &Layout, x: &[f64], body_speeds: &[f64], carrier_speed: f64) -> Vec<BodySpeedTerms> {
    assert_eq!(body_speeds.len(), layout.bodies(), "one speed per body");
    let (phi_sp, _, _) = layout.pressure_and_helix_angles(x);
    let r_s = x[layout.body(crate::model::SUN, BodyField::BaseRadius)];
    let wc = carrier_speed;
    (0..layout.bodies())
        .map(|b| {
            let f = |fld: BodyField| x[layout.body(b, fld)];
            let (m, jd, jp) = (f(BodyField::Mass), f(BodyField::TiltInertia), f(BodyField::PolarInertia));
            let wb = body_speeds[b];
            let force = match Layout::planet_of(b) {
                Some(_) => {
                    let d = r_s + f(BodyField::BaseRadius);
                    [m * wc * wc * d * phi_sp.tan(), -m * wc * wc * d]
                }
                None => [0.0, 0.0],
            };
            BodySpeedTerms {
                tilt_gyro: 2.0 * jd * wc - jp * wb,
                coriolis: 2.0 * m * wc,
                tilt_softening: jd * wc * wc - jp * wb * wc,
                centripetal: m * wc * wc,
                force,
            }
        })
        .collect()
}

/// Dense G (n*n column-major, overwritten): skew-symmetric, block diagonal.
pub fn write_gyroscopic(terms: &[BodySpeedTerms], out: &mut [f64]) {
    let n = terms.len() * DOFS;
    assert_eq!(out.len(), n * n);
    out.fill(0.0);
    for (b, t) in terms.iter().enumerate() {
        let o = b * DOFS;
        let mut set = |r: usize, c: usize, v: f64| {
            out[(o + c) * n + o + r] = v;
            out[(o + r) * n + o + c] = -v;
        };
        set(THETA, PHI, t.tilt_gyro);
        set(Y, X, t.coriolis);
    }
}

/// Dense C (n*n column-major, overwritten): diagonal, the matrix subtracted from K.
pub fn write_centripetal_stiffness(terms: &[BodySpeedTerms], out: &mut [f64]) {
    let n = terms.len() * DOFS;
    assert_eq!(out.len(), n * n);
    out.fill(0.0);
    for (b, t) in terms.iter().enumerate() {
        for (d, v) in [(PHI, t.tilt_softening), (THETA, t.tilt_softening), (X, t.centripetal), (Y, t.centripetal)] {
            let i = b * DOFS + d;
            out[i * n + i] = v;
        }
    }
}

/// The centripetal load c (n entries, overwritten), N.
pub fn write_centripetal_force(terms: &[BodySpeedTerms], out: &mut [f64]) {
    assert_eq!(out.len(), terms.len() * DOFS);
    out.fill(0.0);
    for (b, t) in terms.iter().enumerate() {
        out[b * DOFS + X] = t.force[0];
        out[b * DOFS + Y] = t.force[1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::example_gear;

    #[test]
    fn gyroscopic_is_skew_and_zero_at_rest() {
        let (l, x) = example_gear(4, 0.024);
        let n = l.n_dof();
        let speeds: Vec<f64> = (0..l.bodies()).map(|b| 100.0 * b as f64 - 250.0).collect();
        let t = body_terms(&l, &x, &speeds, 31.0);
        let mut g = vec![0.0; n * n];
        write_gyroscopic(&t, &mut g);
        for i in 0..n {
            for j in 0..n {
                assert_eq!(g[i * n + j], -g[j * n + i]);
            }
        }
        assert!(g.iter().any(|&v| v != 0.0));
        let t0 = body_terms(&l, &x, &vec![0.0; l.bodies()], 0.0);
        write_gyroscopic(&t0, &mut g);
        assert!(g.iter().all(|&v| v == 0.0));
        let mut c = vec![0.0; n];
        write_centripetal_force(&t0, &mut c);
        assert!(c.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn planet_load_points_outward() {
        let (l, x) = example_gear(3, 0.024);
        let t = body_terms(&l, &x, &vec![0.0; l.bodies()], 10.0);
        // planet centre is at (d tan phi_sp, -d): the load has the same direction
        let f = t[3].force;
        assert!(f[1] < 0.0 && f[0] > 0.0);
        assert_eq!(t[0].force, [0.0, 0.0]);
    }
}
