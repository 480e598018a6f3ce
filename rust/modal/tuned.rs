//! Whether a gear qualifies for the structured solver (`structured`): at least three
//! identical planets, equally spaced, and only the couplings the reduction models
//! (central members to ground and to the planets). A reason in words when it does not,
//! so `method="auto"` can fall back to the full solve and say why.

use crate::model::elements::{Coupling, Element};
use crate::model::{Layout, FIRST_PLANET};
use std::f64::consts::PI;

/// Relative tolerance of "identical" planet parameters.
pub const TUNED_TOL: f64 = 1e-12;

/// Tolerance of equal spacing (rad), on each planet's angle from planet 1's. A tuned
/// gear is solved as if exactly tuned, so the tolerances are those of the accuracy the
/// structured solver promises (about 1e-12 relative on every eigenvalue: an angle off by
/// `delta` moves an eigenvalue by about `delta` relatively); the angles of an equally
/// spaced gear given in degrees are within a few 1e-15 rad.
pub const SPACING_TOL: f64 = 1e-12;

/// Why a gear does not qualify for the structured solver, or None if it does: the
/// parameters ([`parameter_reason`]; the couplings of the gear's own elements are all
/// ones the reduction models, [`unsupported_coupling`]).
pub fn not_tuned_reason(l: &Layout, x: &[f64]) -> Option<String> {
    not_tuned_reason_with(l, x, &[])
}

/// [`not_tuned_reason`] of the gear `x` with `extra` elements (`assemble_with`): the
/// structured solver reduces the gear's own elements only, so any extra element is a
/// reason (the one of its coupling if the reduction has no place for it).
pub fn not_tuned_reason_with(l: &Layout, x: &[f64], extra: &[Element]) -> Option<String> {
    if let Some(why) = parameter_reason(l, x) {
        return Some(why);
    }
    // the gear's own elements need no look: their tags couple a central member to ground
    // or to a planet (`Tag::coupling`; test `own_elements_are_reduced`), and the
    // structured solve checks each element it reduces again (`Virtual::for_each_element`)
    extra.first().map(|e| unsupported_coupling(e).unwrap_or_else(|| format!("reduces the gear's own elements only, not the extra element {}", e.tag.name())))
}

/// "sun", "ring", "carrier", "planet 2".
fn body_label(b: usize) -> String {
    match Layout::planet_of(b) {
        None => crate::model::params::body_table(b).0.to_string(),
        Some(i) => format!("planet {}", i + 1),
    }
}

/// Why the reduction has no place for element `e`, or None: it holds springs from a
/// central member to ground and between a central member and a planet (Eq. 18),
/// nothing else (`Virtual::entry` has no central-central term).
pub fn unsupported_coupling(e: &Element) -> Option<String> {
    let central = |b: usize| Layout::planet_of(b).is_none();
    let what = match e.coupling() {
        Coupling::Ground(b) if central(b) => return None,
        Coupling::Pair(a, b) if central(a) != central(b) => return None,
        Coupling::Ground(b) => format!("{} to ground", body_label(b)),
        Coupling::Pair(a, b) => format!("{} to {}", body_label(a), body_label(b)),
    };
    Some(format!("cannot reduce element {}, which couples {what} (it models central members joined to ground and to the planets only)", e.tag.name()))
}

/// Why the parameters of `x` do not qualify (fewer than 3 planets, mistuned, not
/// equally spaced), or None.
pub(crate) fn parameter_reason(l: &Layout, x: &[f64]) -> Option<String> {
    let p = l.planets;
    if p < 3 {
        return Some(format!("needs at least 3 planets, got {p}"));
    }
    // branch-free over a whole planet; a == b == 0 is the same, NaN differs
    let differs = |a: &[f64], b: &[f64]| a.iter().zip(b).fold(false, |bad, (&u, &v)| bad | !((u - v).abs() <= TUNED_TOL * u.abs().max(v.abs())));
    let nb = l.bearing_counts[FIRST_PLANET];
    // a body's fields and then its bearings' fields are contiguous slots
    let first = &x[l.body_slots(FIRST_PLANET)];
    let (sun0, ring0) = (&x[l.sun_mesh_slots(0)], &x[l.ring_mesh_slots(0)]);
    for i in 1..p {
        let b = Layout::planet_body(i);
        if l.bearing_counts[b] != nb {
            return Some(format!("planet {} has {} bearings, planet 1 has {nb}", i + 1, l.bearing_counts[b]));
        }
        let body = &x[l.body_slots(b)];
        let sun = &x[l.sun_mesh_slots(i)];
        let ring = &x[l.ring_mesh_slots(i)];
        if differs(first, body) | differs(sun0, sun) | differs(ring0, ring) {
            return Some(format!("planet {} differs from planet 1 (mistuned)", i + 1));
        }
        let gap = x[l.planet_angle(i)] - x[l.planet_angle(0)] - 2.0 * PI * i as f64 / p as f64;
        let wrapped = gap - 2.0 * PI * (gap / (2.0 * PI)).round();
        if wrapped.abs() > SPACING_TOL {
            return Some(format!("planet {} is not equally spaced", i + 1));
        }
    }
    None
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::elements::for_each_element;
    use crate::model::example_gear;

    /// Every element a gear's parameters generate (bearings of every body, both meshes,
    /// any planet count) is one the reduction models, so `not_tuned_reason` need not
    /// look at them.
    #[test]
    fn own_elements_are_reduced() {
        for p in [3, 4, 12] {
            let (l, x) = example_gear(p, if p > 6 { 0.1 } else { 0.024 });
            assert!(l.bearing_counts.iter().all(|&c| c > 0));
            let mut count = 0;
            for_each_element(&l, &x, |e| {
                count += 1;
                assert_eq!(unsupported_coupling(&e), None, "{}", e.tag.name());
            });
            assert!(count > 12 * p);
        }
    }
}
