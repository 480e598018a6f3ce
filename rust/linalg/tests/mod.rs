//! Tests of the dense linear algebra, one file per module (against faer, the real
//! doubled form of Hermitian matrices, analytic spectra and extreme scales), and
//! the deterministic random numbers they share.

mod eigen;
mod hermitian;
mod stein;
mod sterf;
mod symmetric;
mod tridiag_dc;

/// Deterministic LCG in [0, 1) for the tests (no rand crate).
pub(crate) struct Lcg(pub(crate) u64);

impl Lcg {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}
