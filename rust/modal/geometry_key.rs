//! The geometry key of a gear's parameters: what the rows of its springs, their
//! activity and the structural rank depend on, and nothing else.
//!
//! A spring's row (its directions and moment arms) depends on the geometry slots
//! (angles, radii, positions: [`RankRole::Geometry`]), and whether the spring enters at
//! all on the sign of its stiffness slot ([`RankRole::Stiffness`]: active unless
//! `k <= 0`, a NaN counting as active as the factored solves read it); masses and
//! inertias ([`RankRole::Inertia`]) do not enter. The key is one word per such slot: the
//! exact bits of a geometry slot, 0 or 1 for a stiffness slot. Two gears with equal keys
//! have the same rows, activities and geometry `G`, bit for bit, so a solver may keep
//! what it built from them (the factored solve's rows, the structured solve's reduced
//! factors).

use crate::model::params::RankRole;
use crate::model::Layout;

/// The key of the last gear recorded, for gears of one layout.
pub(crate) struct GeometryKey {
    /// the slots of the key and whether each is a stiffness (else geometry)
    slots: Vec<(usize, bool)>,
    key: Vec<u64>,
    recorded: bool,
}

impl GeometryKey {
    pub(crate) fn new(layout: &Layout) -> Self {
        let slots: Vec<(usize, bool)> = layout
            .slot_params()
            .iter()
            .enumerate()
            .filter_map(|(s, p)| match p.rank_role() {
                RankRole::Geometry => Some((s, false)),
                RankRole::Stiffness => Some((s, true)),
                RankRole::Inertia => None,
            })
            .collect();
        GeometryKey { key: vec![0; slots.len()], slots, recorded: false }
    }

    /// Records the key of the parameters `x`; returns whether it equals the key recorded
    /// before (false the first time).
    pub(crate) fn update(&mut self, x: &[f64]) -> bool {
        let mut same = self.recorded;
        for (k, &(s, stiffness)) in self.key.iter_mut().zip(&self.slots) {
            let v = x[s];
            let w = if stiffness { u64::from(!(v <= 0.0)) } else { v.to_bits() };
            same &= *k == w;
            *k = w;
        }
        self.recorded = true;
        same
    }
}
