//! The gear: what the model is, independent of how it is solved.
//!
//! * [`params`]: the one table of the gear's parameters (name as the config writes
//!   it, unit, bound, default, description) and their paths (`sun_mesh.stiffness@1`).
//! * [`layout`]: the flat parameter vector (one `f64` slot per numeric field) and where
//!   each field sits; the physical checks on it (from the table); the diagonal of M;
//!   body and DOF indices (`PHI`..`Z`).
//! * [`kinematics`]: the two primitives every deflection is made of (a point's
//!   displacement along a direction, a relative rotation about an axis).
//! * [`elements`]: every spring of the model as `k (a_A . q_A + a_B . q_B)^2`, with the
//!   bodies it couples ([`elements::Coupling`]).
//! * [`assembly`]: K as 6x6 blocks from the elements (and extra elements).
//! * [`overlap`]: the rule that planets' pitch circles must not intersect.
//! * [`example`]: the paper's Table 1 gear, for tests and benches.
//! * [`held`]: the DOFs held exactly (constraints), removed from the eigenproblem.
//! * [`dual`], [`derivative`]: the exact derivatives of the element rows, K and M with
//!   respect to every parameter slot (forward-mode dual numbers over the rows).
//! * [`speed`]: the speed terms G, C, c of the equation of motion at speed.
//!
//! How to add an element or a parameter: docs/extending.md.

pub(crate) mod assembly;
pub(crate) mod derivative;
pub(crate) mod dual;
pub(crate) mod elements;
mod example;
#[cfg(test)]
mod extension_tests;
mod held;
pub(crate) mod kinematics;
mod layout;
pub(crate) mod overlap;
pub(crate) mod params;
pub(crate) mod speed;

pub use example::example_gear;
pub use held::Held;
pub use layout::*;
pub use params::{BearingField, BodyField, GearAngle, MeshField};
