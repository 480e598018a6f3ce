//! Stacks of independent dense symmetric eigenproblems, solved in parallel.
//!
//! `count` problems of one size `n`: the standard `A u = lambda u` (LAPACK `dsyev`'s
//! contract) or, with masses, `K q = lambda M q` with a diagonal positive `M` (`dsygv`,
//! itype 1, `B = M`). Each problem is one [`solve_scaled`] on a per-thread
//! [`EigenWorkspace::plain`]: the small dense solver of [`crate::linalg::symmetric`] for
//! `n <= FAST_MAX_N`, faer beyond it and for the rare matrix the small solver declines;
//! eigenvalues ascending and as computed (negative ones included, nothing zeroed),
//! vectors orthonormal (M-orthonormal with masses) with the sign rule of
//! [`crate::linalg::eigen`]. Every matrix is checked: finite entries, symmetric to
//! `SYM_TOL` of its largest entry, positive masses.
//!
//! Parallelism: rayon over the stack, in tasks of [`STACK_TASK`] problems, on
//! `threads` workers (capped at the cores) or the global pool. Results do not depend on
//! the thread count (every problem is solved alone, by the same code).

use rayon::prelude::*;

use super::eigen::{solve_scaled, EigenWorkspace};
use crate::error::SolveError;

/// Problems per rayon task.
pub const STACK_TASK: usize = 16;

/// The first failed problem of a stack: its index and why.
#[derive(Debug, Clone, PartialEq)]
pub struct StackError {
    pub index: usize,
    pub error: SolveError,
}

/// Solves `count = vals.len() / n` problems. `a`: the matrices, `n*n` each, one after
/// the other (each column-major; a symmetric matrix reads the same row-major); `m`:
/// `n` diagonal masses per problem, or None for the standard problem; `vals`: `count*n`
/// eigenvalues out; `vecs`: `count*n*n` eigenvectors out (column j of problem s for
/// `vals[s*n + j]`), or None for eigenvalues only. Lengths that do not fit are an error
/// with index `count` (no problem is blamed).
pub fn eigh_stack(a: &[f64], m: Option<&[f64]>, n: usize, vals: &mut [f64], vecs: Option<&mut [f64]>, threads: Option<usize>) -> Result<(), StackError> {
    let whole = |what: String| StackError { index: vals.len() / n.max(1), error: SolveError::InvalidInput(what) };
    let count = vals.len().checked_div(n).unwrap_or(0);
    if n == 0 || vals.len() != count * n || a.len() != count * n * n {
        if n == 0 && vals.is_empty() && a.is_empty() {
            return Ok(());
        }
        return Err(whole(format!("a: expected {count} matrices of {n} x {n} ({} entries), got {}", count * n * n, a.len())));
    }
    if let Some(m) = m {
        if m.len() != count * n {
            return Err(whole(format!("m: expected {} masses ({count} x {n}), got {}", count * n, m.len())));
        }
    }
    let vectors = vecs.is_some();
    if let Some(v) = vecs.as_deref() {
        if v.len() != count * n * n {
            return Err(whole(format!("vecs: expected {} entries, got {}", count * n * n, v.len())));
        }
    }
    let ones = vec![1.0; n];
    let task = STACK_TASK;
    let solve = |(t, (vals, mut vecs)): (usize, (&mut [f64], Option<&mut [f64]>)), ws: &mut EigenWorkspace| -> Result<(), StackError> {
        let first = t * task;
        for (j, vals) in vals.chunks_exact_mut(n).enumerate() {
            let s = first + j;
            let k = &a[s * n * n..(s + 1) * n * n];
            let mass = m.map_or(&ones[..], |m| &m[s * n..(s + 1) * n]);
            let q = vecs.as_deref_mut().map(|v| &mut v[j * n * n..(j + 1) * n * n]);
            solve_scaled(k, mass, ws, vals, q).map_err(|error| StackError { index: s, error })?;
        }
        Ok(())
    };
    let run = || -> Result<(), StackError> {
        let val_tasks = vals.par_chunks_mut(task * n);
        let results: Vec<Result<(), StackError>> = match vecs {
            Some(v) => val_tasks
                .zip(v.par_chunks_mut(task * n * n))
                .enumerate()
                .map_init(|| EigenWorkspace::plain(n, true), |ws, (t, (va, ve))| solve((t, (va, Some(ve))), ws))
                .collect(),
            None => val_tasks.enumerate().map_init(|| EigenWorkspace::plain(n, vectors), |ws, (t, va)| solve((t, (va, None)), ws)).collect(),
        };
        // the first failure in stack order, whatever order the tasks ran in
        results.into_iter().collect()
    };
    crate::parallel::install(threads, run).map_err(|error| StackError { index: count, error })?
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fixed LCG in [-1, 1) (no rand crate).
    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed.wrapping_add(0x9E3779B97F4A7C15);
        move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            2.0 * ((state >> 11) as f64 / (1u64 << 53) as f64) - 1.0
        }
    }

    fn random_stack(count: usize, n: usize, seed: u64) -> Vec<f64> {
        let mut next = lcg(seed);
        let mut a = vec![0.0; count * n * n];
        for s in 0..count {
            for j in 0..n {
                for i in j..n {
                    let v = next();
                    a[s * n * n + i + j * n] = v;
                    a[s * n * n + j + i * n] = v;
                }
            }
        }
        a
    }

    #[test]
    fn every_problem_is_an_eigen_decomposition_and_threads_do_not_matter() {
        for n in [1, 5, 42, 200] {
            let count = 37;
            let a = random_stack(count, n, n as u64);
            let (mut vals, mut vecs) = (vec![0.0; count * n], vec![0.0; count * n * n]);
            eigh_stack(&a, None, n, &mut vals, Some(&mut vecs), Some(2)).unwrap();
            for s in 0..count {
                let (k, w, q) = (&a[s * n * n..][..n * n], &vals[s * n..][..n], &vecs[s * n * n..][..n * n]);
                assert!(w.windows(2).all(|p| p[0] <= p[1]), "ascending");
                for j in 0..n {
                    for i in 0..n {
                        // (A q_j)_i - w_j q_ij, and q_i . q_j - delta_ij
                        let r: f64 = (0..n).map(|l| k[i + l * n] * q[l + j * n]).sum::<f64>() - w[j] * q[i + j * n];
                        let g: f64 = (0..n).map(|l| q[l + i * n] * q[l + j * n]).sum::<f64>() - f64::from(u8::from(i == j));
                        assert!(r.abs() < 1e-12 * n as f64 && g.abs() < 1e-12 * n as f64, "n={n} s={s}: {r:e} {g:e}");
                    }
                }
            }
            let mut one = vec![0.0; count * n];
            eigh_stack(&a, None, n, &mut one, None, Some(1)).unwrap();
            // values only agree with the vectors path to round-off (dsterf vs dsteqr)
            for (x, y) in one.iter().zip(&vals) {
                assert!((x - y).abs() <= 1e-13 * n as f64, "{x} vs {y}");
            }
            let mut again = vec![0.0; count * n];
            eigh_stack(&a, None, n, &mut again, None, None).unwrap();
            assert_eq!(one, again);
        }
    }

    #[test]
    fn negative_and_tiny_eigenvalues_are_kept_as_computed() {
        // diag(-3, 1e-30, 2): nothing zeroed, nothing refused
        let a = [-3.0, 0.0, 0.0, 0.0, 1e-30, 0.0, 0.0, 0.0, 2.0];
        let mut vals = vec![0.0; 3];
        eigh_stack(&a, None, 3, &mut vals, None, None).unwrap();
        assert_eq!(vals, vec![-3.0, 1e-30, 2.0]);
    }

    #[test]
    fn masses_scale_the_problem_and_the_vectors_are_m_orthonormal() {
        let (count, n) = (5, 12);
        let a = random_stack(count, n, 3);
        let mut next = lcg(9);
        let m: Vec<f64> = (0..count * n).map(|_| 1.5 + next()).collect();
        let (mut vals, mut vecs) = (vec![0.0; count * n], vec![0.0; count * n * n]);
        eigh_stack(&a, Some(&m), n, &mut vals, Some(&mut vecs), None).unwrap();
        for s in 0..count {
            let (k, w, q, ms) = (&a[s * n * n..][..n * n], &vals[s * n..][..n], &vecs[s * n * n..][..n * n], &m[s * n..][..n]);
            for j in 0..n {
                for i in 0..n {
                    let r: f64 = (0..n).map(|l| k[i + l * n] * q[l + j * n]).sum::<f64>() - w[j] * ms[i] * q[i + j * n];
                    let g: f64 = (0..n).map(|l| ms[l] * q[l + i * n] * q[l + j * n]).sum::<f64>() - f64::from(u8::from(i == j));
                    assert!(r.abs() < 1e-11 && g.abs() < 1e-12, "{r:e} {g:e}");
                }
            }
        }
    }

    #[test]
    fn the_first_bad_problem_is_named() {
        let (count, n) = (40, 4);
        let mut a = random_stack(count, n, 5);
        a[21 * n * n + 1] += 1.0; // asymmetric
        a[33 * n * n] = f64::NAN;
        let mut vals = vec![0.0; count * n];
        let e = eigh_stack(&a, None, n, &mut vals, None, Some(2)).unwrap_err();
        assert_eq!(e.index, 21);
        assert!(e.error.to_string().contains("not symmetric"), "{}", e.error);
        let m = vec![-1.0; count * n];
        assert_eq!(eigh_stack(&random_stack(count, n, 5), Some(&m), n, &mut vals, None, None).unwrap_err().index, 0);
        assert_eq!(eigh_stack(&a[..10], None, n, &mut vals, None, None).unwrap_err().index, count);
        assert!(eigh_stack(&[], None, 0, &mut [], None, None).is_ok());
    }
}
