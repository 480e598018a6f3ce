//! The example gear of Eritenel & Parker (2009), Table 1, for tests and benches.

use super::{BearingField, BodyField, GearAngle, Layout, MeshField, CARRIER, RING};

/// The example gear of Eritenel & Parker (2009), Table 1 (ring mass 2.512 kg), as flat
/// parameters: `p` equally spaced planets, two bearings per body at -20 and +20 mm,
/// sun base radius `sun_radius` (0.024 m in the paper) and ring `sun_radius + 0.032`.
/// The same values as `planetmodes.examples.eritenel_parker_2009` (tests and benches).
pub fn example_gear(p: usize, sun_radius: f64) -> (Layout, Vec<f64>) {
    let l = Layout::new(p, &vec![2; p + 3]).expect("p >= 1");
    let mut x = vec![0.0; l.len()];
    x[l.angle(GearAngle::SunPressure)] = 21.3f64.to_radians();
    x[l.angle(GearAngle::RingPressure)] = 21.3f64.to_radians();
    x[l.angle(GearAngle::Helix)] = 28.5f64.to_radians();
    for i in 0..p {
        x[l.planet_angle(i)] = 2.0 * std::f64::consts::PI * i as f64 / p as f64;
    }
    // (base radius, mass, tilt inertia, polar inertia) of sun, ring, carrier
    let central = [(sun_radius, 0.3, 5e-3, 10e-3), (sun_radius + 0.032, 2.512, 10e-6, 20e-6), (0.0, 0.5, 4e-3, 8e-3)];
    for b in 0..l.bodies() {
        let (r, m, jx, jz) = if Layout::planet_of(b).is_none() { central[b] } else { (0.016, 0.2, 50e-6, 100e-6) };
        for (f, v) in BodyField::ALL.into_iter().zip([r, m, jx, jz, 0.0]) {
            x[l.body(b, f)] = v;
        }
        let tors = if b == RING || b == CARRIER { 90e9 } else { 0.0 };
        let tilt = if Layout::planet_of(b).is_none() { 50e6 } else { 5e6 };
        for (k, z) in [-0.02, 0.02].into_iter().enumerate() {
            for (f, v) in BearingField::ALL.into_iter().zip([z, 0.5e9, 0.5e9, tilt, tors]) {
                x[l.bearing(b, k, f)] = v;
            }
        }
    }
    for i in 0..p {
        for (f, v) in MeshField::ALL.into_iter().zip([6.19e9, 643e3, 0.0]) {
            x[l.sun_mesh(i, f)] = v;
        }
        for (f, v) in MeshField::ALL.into_iter().zip([22.3e9, 2.31e6, 0.0]) {
            x[l.ring_mesh(i, f)] = v;
        }
    }
    (l, x)
}
