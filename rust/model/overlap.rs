//! The overlap rule: planets whose pitch circles intersect cannot be assembled.
//!
//! Planet centres sit at radius `(r_s + r_p) / cos(Phi_sp)` from the sun axis (base
//! radii over the cosine of the sun-planet pressure angle are pitch radii); planets i
//! and j overlap when their centre distance (law of cosines over the angle between
//! them) is below the sum of their pitch radii `r_p / cos(Phi_sp)`. The batch engine
//! rejects such samples; Python checks a gear with it when the gear is built.

use super::{BodyField, GearAngle, Layout, SUN};

/// The first two planets (0-based, i < j) whose pitch circles intersect, with the
/// numbers of the rule: planet centres sit at radius (r_s + r_p) / cos(Phi_sp) from the
/// axis, and planets i and j overlap when their centre distance (law of cosines over
/// the angle between them) is below the sum of their pitch radii r_p / cos(Phi_sp).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overlap {
    pub i: usize,
    pub j: usize,
    /// centre distance, m
    pub distance: f64,
    /// the sum of the two pitch radii, m
    pub needed: f64,
    /// the smallest angle between the two planets at which they clear, rad
    pub min_angle: f64,
}

/// The overlap rule (see [`Overlap`]) on a flat parameter vector: the first pair of
/// planets that overlap, in the order (1, 2), (1, 3), ..., (2, 3), ..., or None.
pub fn planet_overlap(l: &Layout, x: &[f64]) -> Option<Overlap> {
    let p = l.planets;
    if p < 2 {
        return None;
    }
    let r_s = x[l.body(SUN, BodyField::BaseRadius)];
    let c = x[l.angle(GearAngle::SunPressure)].cos();
    let radius = |i: usize| x[l.body(Layout::planet_body(i), BodyField::BaseRadius)];
    for i in 0..p {
        for j in i + 1..p {
            let (ri, rj) = (radius(i), radius(j));
            // planet centres sit at radius (r_s + r_p) / cos(Phi_sp) from the sun axis
            let (ai, aj) = ((r_s + ri) / c, (r_s + rj) / c);
            let gap = x[l.planet_angle(i)] - x[l.planet_angle(j)];
            let distance = (ai * ai + aj * aj - 2.0 * ai * aj * gap.cos()).max(0.0).sqrt();
            let needed = (ri + rj) / c;
            if distance < needed {
                let cos_min = ((ai * ai + aj * aj - needed * needed) / (2.0 * ai * aj)).clamp(-1.0, 1.0);
                return Some(Overlap { i, j, distance, needed, min_angle: cos_min.acos() });
            }
        }
    }
    None
}

/// The batch engine's rejection message of [`planet_overlap`].
pub fn planets_overlap(l: &Layout, x: &[f64]) -> Option<String> {
    planet_overlap(l, x).map(|o| {
        format!(
            "planets {} and {} overlap: centres {:.6e} m apart, pitch circles need {:.6e} m",
            o.i + 1,
            o.j + 1,
            o.distance,
            o.needed
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::assembly::tests::sample_gear;

    #[test]
    fn overlapping_planets_are_rejected() {
        let (l, mut x) = sample_gear(4);
        x[l.planet_angle(1)] = x[l.planet_angle(0)] + 0.01;
        assert!(planets_overlap(&l, &x).is_some());
        let (l, x) = sample_gear(4);
        assert!(planets_overlap(&l, &x).is_none());
    }

    #[test]
    fn overlap_reports_the_pair_and_the_clearing_angle() {
        let (l, mut x) = sample_gear(4);
        x[l.planet_angle(2)] = x[l.planet_angle(1)] + 0.05;
        let o = planet_overlap(&l, &x).expect("planets 2 and 3 overlap");
        assert_eq!((o.i, o.j), (1, 2));
        assert!(o.distance < o.needed);
        // at the clearing angle the centre distance is exactly the pitch-circle sum
        x[l.planet_angle(2)] = x[l.planet_angle(1)] + o.min_angle * (1.0 + 1e-9);
        assert!(planet_overlap(&l, &x).is_none());
        x[l.planet_angle(2)] = x[l.planet_angle(1)] + o.min_angle * (1.0 - 1e-9);
        assert_eq!(planet_overlap(&l, &x).map(|o| (o.i, o.j)), Some((1, 2)));
    }
}
