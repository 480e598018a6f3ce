//! planetmodes: vibration modes of helical planetary gears.
//!
//! The Rust core of the `planetmodes` Python package, in three layers:
//!
//! * [`model`](crate::Layout): the gear (parameter layout, kinematics, elements, assembly);
//! * `linalg`: dense eigen-solvers that know nothing of gears;
//! * `modal`: full and structured solves, purity, tracking;
//!
//! plus the batch engine (rayon) and the errors. The Python bindings (`python`, behind
//! the `python` cargo feature) are the only code that knows Python, so `cargo test` and
//! `cargo bench` need no interpreter. The modules are private; this page lists the
//! public API.

// `!(x > 0.0)` is how this crate rejects NaN along with the values out of range: the
// comparison is the check, so it stays written that way
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod batch;
mod batch_speed;
mod error;
mod linalg;
mod modal;
mod model;
mod parallel;

#[cfg(feature = "python")]
mod python;

pub use batch::{solve_batch, BatchOptions, BatchOutput};
pub use batch_speed::{body_speeds, solve_speed_batch, Operating, Ratios, SpeedOptions, SpeedOutput, SpinNominal, StaticLoad};
pub use error::SolveError;
pub use linalg::eigen::{solve_in_place, solve_scaled, EigenWorkspace, FAST_MAX_N};
pub use linalg::jacobi::{JacobiSvd, SvdInfo};
pub use linalg::stack::{eigh_stack, StackError};
pub use linalg::symmetric::SymEigen;
pub use modal::factored::{fast_path_bound, FactoredModes, FactoredSolver};
pub use modal::full::FullSolver;
pub use modal::purity::GROUP_RTOL;
pub use modal::response::modal_response;
pub use modal::sensitivity::{block_len, projected_derivatives};
pub use modal::spinning::{solve_spinning, SpinPath, SpinningModes, GROWTH_TOL};
pub use modal::structured_speed::{solve_structured_spinning, StructuredSpinningModes};
pub use modal::structured::{not_tuned_reason, not_tuned_reason_with, solve_structured, StructuredModes, StructuredSolver};
pub use modal::tracking::Nominal;
pub use model::assembly::{assemble, assemble_with, BlockMatrix};
pub use model::derivative::{for_each_element_derivative, mass_derivative, seeded, stiffness_derivative, ElementDerivative};
pub use model::dual::{Dual, Real};
pub use model::elements::{elements, for_each_element, Coupling, Element, Tag};
pub use model::speed::{body_terms, write_centripetal_force, write_centripetal_stiffness, write_gyroscopic, BodySpeedTerms};
pub use model::params::{table as parameter_table, Bound, Group, Omitted, Param};
pub use model::{example_gear, mass_diagonal, Held, BearingField, BodyField, GearAngle, Layout, MeshField};
