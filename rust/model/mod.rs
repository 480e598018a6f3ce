//! The gear: what the model is, independent of how it is solved.
//!
//! * [`layout`]: the flat parameter vector (one `f64` slot per numeric field) and where
//!   each field sits; the physical checks on it; the diagonal of M.
//! * [`kinematics`]: the two primitives every deflection is made of (a point's
//!   displacement along a direction, a relative rotation about an axis).
//! * [`elements`]: every spring of the model as `k (a_A . q_A + a_B . q_B)^2`, with the
//!   bodies it couples.
//! * [`assembly`]: K as 6x6 blocks from the elements.
//! * [`example`]: the paper's Table 1 gear, for tests and benches.

pub(crate) mod assembly;
pub(crate) mod elements;
mod example;
pub(crate) mod kinematics;
mod layout;

pub use example::example_gear;
pub use layout::*;
