//! Forced response by modal superposition (`planetmodes.response`, method "modal").
//!
//! With mass-normalized modes phi_r (columns of Phi, n x N), eigenvalues lambda_r and
//! modal damping c_r (1/s), the steady response to the complex force f at angular
//! frequency w is
//!
//! ```text
//! x(w) = sum_r phi_r g_r / (lambda_r - w^2 + i w c_r),   g = Phi^T f,
//! ```
//!
//! computed for every frequency: g once (2 n N flops), then per frequency N complex
//! divisions and the real matrix Phi times the complex vector h (4 n N flops). Real and
//! imaginary parts are kept in separate real arrays (the binding's numpy layout).

use crate::error::SolveError;

/// The response `(re, im)`, each (F, n) row-major, of the modes `phi` (n x N column-major)
/// with eigenvalues `lam` (N) and modal damping `c` (N) to the force `(f_re, f_im)` (n) at
/// the angular frequencies `w` (F, rad/s). A frequency at an undamped eigenvalue (a zero
/// denominator) is an error naming it.
pub fn modal_response(n: usize, lam: &[f64], phi: &[f64], c: &[f64], f_re: &[f64], f_im: &[f64], w: &[f64]) -> Result<(Vec<f64>, Vec<f64>), SolveError> {
    let modes = lam.len();
    let size = |name: &str, got: usize, want: usize| match got == want {
        true => Ok(()),
        false => Err(SolveError::InvalidInput(format!("{name}: expected {want} entries, got {got}"))),
    };
    size("shapes", phi.len(), n * modes)?;
    size("damping", c.len(), modes)?;
    size("force_re", f_re.len(), n)?;
    size("force_im", f_im.len(), n)?;
    // g = Phi^T f
    let g: Vec<(f64, f64)> = phi
        .chunks_exact(n.max(1))
        .take(modes)
        .map(|col| col.iter().zip(f_re.iter().zip(f_im)).fold((0.0, 0.0), |(a, b), (p, (r, i))| (a + p * r, b + p * i)))
        .collect();
    let (mut re, mut im) = (vec![0.0; w.len() * n], vec![0.0; w.len() * n]);
    for (k, &wk) in w.iter().enumerate() {
        let (xr, xi) = (&mut re[k * n..(k + 1) * n], &mut im[k * n..(k + 1) * n]);
        for r in 0..modes {
            // h = g_r / (a + i b)
            let (a, b) = (lam[r] - wk * wk, wk * c[r]);
            let d = a * a + b * b;
            if !(d > 0.0) {
                return Err(SolveError::InvalidInput(format!("omega[{k}] = {wk}: at the undamped eigenvalue of mode {}, the response is unbounded", r + 1)));
            }
            let (gr, gi) = g[r];
            let (hr, hi) = ((gr * a + gi * b) / d, (gi * a - gr * b) / d);
            for ((x, y), &p) in xr.iter_mut().zip(xi.iter_mut()).zip(&phi[r * n..(r + 1) * n]) {
                *x += p * hr;
                *y += p * hi;
            }
        }
    }
    Ok((re, im))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_mode_is_the_single_degree_of_freedom_response() {
        // m = 1, k = 4, c = 0.2: x = f / (k - w^2 + i w c)
        let (re, im) = modal_response(1, &[4.0], &[1.0], &[0.2], &[1.0], &[0.0], &[1.0, 3.0]).unwrap();
        for (k, w) in [1.0f64, 3.0].iter().enumerate() {
            let (a, b) = (4.0 - w * w, w * 0.2);
            let d = a * a + b * b;
            assert!((re[k] - a / d).abs() < 1e-15 && (im[k] + b / d).abs() < 1e-15);
        }
        assert!(modal_response(1, &[4.0], &[1.0], &[0.0], &[1.0], &[0.0], &[2.0]).is_err());
        assert!(modal_response(2, &[4.0], &[1.0], &[0.0], &[1.0], &[0.0], &[2.0]).is_err());
    }
}
