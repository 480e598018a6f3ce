//! Modal analysis: from a gear's parameters to its modes.
//!
//! * [`full`]: assembly plus the dense generalized eigen-solve, any gear.
//! * [`structured`]: tuned, equally spaced gears reduced to the rotational-axial,
//!   translational-tilting and planet problems of the paper's Section 3, each factored
//!   ([`structured_factor`]; basis and virtual gear in [`structured_basis`], the formed-K
//!   fast path in [`structured_fast`]).
//! * [`spinning`]: modes at speed (gyroscopic problem: Hermitian 2n form, general past divergence).
//! * [`structured_speed`]: the structured solver at speed (the reduced problems with their own G and C blocks).
//! * [`spinning_basis`]: the basis of a spinning solve (the accurate static eigenvectors; rigid motions at speed by structure).
//! * [`purity`]: how much of each mode lies in each type's ideal subspace.
//! * [`canonical`]: the deterministic basis inside every degenerate group (single-gear path).
//! * [`response`]: the forced response by modal superposition.
//! * [`tracking`]: matching modes to nominal modes by the mass-weighted MAC.
//! * [`assignment`]: the optimal assignment (Jonker-Volgenant) tracking uses.
//! * [`factored`]: every mode to high relative accuracy from the spring factor, zero modes from structure.
//! * [`geometry_key`]: what a gear's spring rows and structural rank depend on, as a key solvers keep their rows by.
//! * [`sensitivity`]: eigenvalue derivatives (and degenerate groups' projected derivatives) per parameter slot.

pub(crate) mod assignment;
#[cfg_attr(not(feature = "python"), allow(dead_code))]
pub(crate) mod canonical;
pub(crate) mod factored;
pub(crate) mod full;
pub(crate) mod geometry_key;
pub(crate) mod purity;
pub(crate) mod response;
pub(crate) mod sensitivity;
pub(crate) mod spinning;
pub(crate) mod spinning_basis;
pub(crate) mod structured;
pub(crate) mod structured_basis;
pub(crate) mod structured_canonical;
pub(crate) mod structured_factor;
pub(crate) mod structured_fast;
pub(crate) mod structured_speed;
pub(crate) mod tracking;
pub(crate) mod tuned;
