//! planetmodes: vibration modes of helical planetary gears.
//!
//! The Rust core: assembly of the lumped-parameter model and the generalized
//! symmetric eigen-solve. Python bindings live in `python.rs` behind the
//! `python` cargo feature, so `cargo test` / `cargo bench` need no interpreter.

pub mod assembly;
pub mod batch;
pub mod eigen;
pub mod elements;
pub mod error;
pub mod hermitian;
pub mod kinematics;
pub mod mac;
pub mod model;
pub mod purity;
mod sterf;
pub mod solve;
pub mod structured;
pub mod tridiag;

#[cfg(feature = "python")]
mod python;
