//! Dense linear algebra that knows nothing of gears.
//!
//! * [`tridiag`]: Householder tridiagonalization and the implicit QL/QR iteration
//!   (LAPACK's dsytrd/dsteqr contracts), one matrix or two interleaved.
//! * `sterf`: the root-free QL/QR for eigenvalues only (dsterf's contract).
//! * [`hermitian`]: the Hermitian counterpart for the structured solver's complex blocks.
//! * [`eigen`]: K q = lambda M q with diagonal M (scaling, the fast kernel up to
//!   `FAST_MAX_N`, faer beyond), with LAPACK-style checks of inputs and outputs.

pub(crate) mod eigen;
pub(crate) mod hermitian;
pub(crate) mod jacobi;
pub(crate) mod sterf;
pub(crate) mod tridiag;
