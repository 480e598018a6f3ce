//! Held DOFs: members (or single DOFs of members) held exactly, as constraints.
//!
//! A held DOF is a coordinate fixed at zero (`q_d = 0`, against ground: for a planet
//! too, not relative to the carrier). Held DOFs are removed from the eigenproblem:
//! the solvers work on the free DOFs only (the free rows and columns of K; the free
//! columns of the spring factor F), so a gear with `n_free` free DOFs has `n_free`
//! modes, and their shapes are returned on the full DOF list with exact zeros at the
//! held DOFs. Like the planet count, which DOFs are held is structure, not a
//! parameter: it is not part of the flat parameter vector and is the same for every
//! sample of a batch.

use crate::error::SolveError;
use crate::model::Layout;

/// Which DOFs of a gear are held (see the module docs); the free DOF indices, ascending.
#[derive(Clone, Debug, PartialEq)]
pub struct Held {
    n: usize,
    free: Vec<usize>,
}

impl Held {
    /// Nothing held: every DOF of the layout is free.
    pub fn none(layout: &Layout) -> Self {
        let n = layout.n_dof();
        Held { n, free: (0..n).collect() }
    }

    /// From a mask over the n DOFs of the layout (`true` = held). Errors name the
    /// argument `held`: a mask of the wrong length, or every DOF held.
    pub fn from_mask(layout: &Layout, mask: &[bool]) -> Result<Self, SolveError> {
        let n = layout.n_dof();
        if mask.len() != n {
            return Err(SolveError::InvalidInput(format!("held: expected {n} entries (one per DOF), got {}", mask.len())));
        }
        let free: Vec<usize> = (0..n).filter(|&d| !mask[d]).collect();
        if free.is_empty() {
            return Err(SolveError::InvalidInput(format!("held: every one of the {n} DOFs is held, the gear has no free DOF")));
        }
        Ok(Held { n, free })
    }

    /// Number of DOFs of the gear (held or not).
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of free DOFs: the size of the eigenproblem and the number of modes.
    pub fn n_free(&self) -> usize {
        self.free.len()
    }

    /// Whether no DOF is held.
    pub fn is_none(&self) -> bool {
        self.free.len() == self.n
    }

    /// The free DOF indices, ascending.
    pub fn free(&self) -> &[usize] {
        &self.free
    }

    /// Whether DOF `d` is held.
    pub fn is_held(&self, d: usize) -> bool {
        self.free.binary_search(&d).is_err()
    }

    /// The mask over the n DOFs (`true` = held).
    pub fn mask(&self) -> Vec<bool> {
        (0..self.n).map(|d| self.is_held(d)).collect()
    }

    /// Column `reduced` (n_free entries, over the free DOFs) on the full DOF list
    /// (`full`, n entries, zeros at the held DOFs).
    pub fn scatter(&self, reduced: &[f64], full: &mut [f64]) {
        full.fill(0.0);
        for (&d, &v) in self.free.iter().zip(reduced) {
            full[d] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mask_round_trip_and_errors() {
        let l = Layout::new(3, &[0; 6]).unwrap();
        let mut mask = vec![false; l.n_dof()];
        mask[Layout::dof(1, 2)] = true;
        let h = Held::from_mask(&l, &mask).unwrap();
        assert_eq!((h.n(), h.n_free()), (36, 35));
        assert!(h.is_held(8) && !h.is_held(7) && !h.is_none());
        assert_eq!(h.mask(), mask);
        let mut full = vec![1.0; 36];
        h.scatter(&(0..35).map(|i| i as f64 + 1.0).collect::<Vec<_>>(), &mut full);
        assert_eq!((full[7], full[8], full[9]), (8.0, 0.0, 9.0));
        assert!(Held::none(&l).is_none());
        assert!(Held::from_mask(&l, &mask[1..]).unwrap_err().to_string().contains("held: expected 36 entries"));
        assert!(Held::from_mask(&l, &[true; 36]).unwrap_err().to_string().contains("no free DOF"));
    }
}
