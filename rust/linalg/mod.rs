//! Dense linear algebra that knows nothing of gears.
//!
//! * [`eigen`]: K q = lambda M q with diagonal M (scaling, the fast solver or faer, checks).
//! * [`stack`]: stacks of independent problems of one size, in parallel (rayon).
//! * [`symmetric`]: the real symmetric driver (`dsyev`'s contract), one matrix or a pair.
//! * [`householder`]: real tridiagonalization and Q in aligned lanes (`dsytd2`, `dorg2r`).
//! * [`qlqr`]: the QL/QR block control shared by `dsteqr` and `dsterf`, and paired runs.
//! * [`steqr`]: Givens QL/QR, rotations applied to Q as they come (`dsteqr`), and `dstev`.
//! * [`stein`]: inverse iteration for the eigenvectors of given eigenvalues (`dstein`), its
//!   lane kernels in [`stein_lanes`].
//! * [`sterf`]: the root-free QL/QR for eigenvalues only (`dsterf`).
//! * [`tridiag_dc`]: divide and conquer for a tridiagonal's eigenvectors (`dstedc`).
//! * [`hermitian`]: small Hermitian and real eigenproblems (`zhetd2`, then QL/QR).
//! * [`lapack2`]: 2x2 eigen (`dlae2`, `dlaev2`), `dlartg`, `dlapy2`, exact scaling, constants.
//! * [`jacobi`]: the one-sided Jacobi SVD of high relative accuracy (`dgejsv`), its sweeps
//!   and their eigenvector preconditioner in [`jacobi_sweeps`], its blocked pivoted QR
//!   (`dgeqp3`) in [`jacobi_qr`], the multi-column dot and axpy kernels in
//!   [`jacobi_kernels`] and the register-blocked product in [`jacobi_gemm`]; its complex
//!   counterpart for Hermitian factors in [`jacobi_complex`].
//! * [`lanes`]: aligned 8-row column storage and the lane kernels' arithmetic.

pub(crate) mod eigen;
pub(crate) mod hermitian;
pub(crate) mod householder;
pub(crate) mod jacobi;
pub(crate) mod jacobi_complex;
pub(crate) mod jacobi_gemm;
pub(crate) mod jacobi_kernels;
pub(crate) mod jacobi_qr;
pub(crate) mod jacobi_sweeps;
pub(crate) mod lanes;
pub(crate) mod lapack2;
pub(crate) mod qlqr;
pub(crate) mod stack;
pub(crate) mod stein;
pub(crate) mod stein_lanes;
pub(crate) mod steqr;
pub(crate) mod sterf;
pub(crate) mod symmetric;
pub(crate) mod tridiag_dc;

#[cfg(test)]
pub(crate) mod tests;
