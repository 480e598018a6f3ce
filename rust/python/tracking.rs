//! Binding of the mode tracking (`modal::tracking::track`): `_core.track`, and
//! `_core.track_stack` for a stack of pairs (the points of a sweep against their previous).

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

use super::{matrix_col_major, run_detached, vector_f64};
use crate::error::SolveError;
use crate::modal::tracking;
use crate::parallel;

type TrackResult<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>);

/// Match every mode (column) of `shapes_a` (n, na) to a distinct one of `shapes_b`
/// (n, nb), na <= nb, by the MAC under the mass diagonal `mass` (n,), the modes of
/// `shapes_b` labelled by `group_of` (nb,) (degenerate groups, labels < nb).
/// Returns (permutation (na,) int64, mac (na,) float64 in [0, 1]).
#[pyfunction]
pub(crate) fn track<'py>(
    py: Python<'py>,
    shapes_a: &Bound<'py, PyAny>,
    shapes_b: &Bound<'py, PyAny>,
    mass: &Bound<'py, PyAny>,
    group_of: Vec<usize>,
) -> PyResult<TrackResult<'py>> {
    let (a, n, na) = matrix_col_major(shapes_a, "shapes_a", false, None)?;
    let (b, rows, nb) = matrix_col_major(shapes_b, "shapes_b", false, None)?;
    if rows != n {
        return Err(PyValueError::new_err(format!("shapes_b: expected {n} rows (DOFs) like shapes_a, got shape ({rows}, {nb})")));
    }
    let m = vector_f64(mass, "mass", Some(n))?;
    let (perm, mac) = run_detached(py, move || tracking::track(n, na, nb, &a, &b, &m, &group_of))?;
    let perm: Vec<i64> = perm.into_iter().map(|j| j as i64).collect();
    Ok((perm.into_pyarray(py), mac.into_pyarray(py)))
}

type StackTrackResult<'py> = (Bound<'py, PyArray2<i64>>, Bound<'py, PyArray2<f64>>);

/// `track` of every pair of a stack: the modes of `modes_a[s]` (na, n) against those of
/// `modes_b[s]` (nb, n) labelled by `group_of[s]` (nb,), for s < S, under one mass
/// diagonal `mass` (n,). Each mode is a row (the transpose of an (n, modes) shapes
/// matrix: the batch engine's shapes (S, n, N) transposed to (S, N, n) without a copy);
/// the arrays are C-contiguous. `threads`: workers (None: all cores). Returns
/// (permutations (S, na) int64, mac (S, na) float64); an error names the pair.
#[pyfunction]
#[pyo3(signature = (modes_a, modes_b, mass, group_of, threads = None))]
pub(crate) fn track_stack<'py>(
    py: Python<'py>,
    modes_a: PyReadonlyArray3<'py, f64>,
    modes_b: PyReadonlyArray3<'py, f64>,
    mass: &Bound<'py, PyAny>,
    group_of: PyReadonlyArray2<'py, i64>,
    threads: Option<usize>,
) -> PyResult<StackTrackResult<'py>> {
    let &[count, na, n] = modes_a.shape() else { unreachable!("a 3-D array") };
    let &[count_b, nb, dofs] = modes_b.shape() else { unreachable!("a 3-D array") };
    if count_b != count || dofs != n {
        return Err(PyValueError::new_err(format!("modes_b: expected shape ({count}, nb, {n}) like modes_a, got ({count_b}, {nb}, {dofs})")));
    }
    if group_of.shape() != [count, nb] {
        return Err(PyValueError::new_err(format!("group_of: expected shape ({count}, {nb}), got {:?}", group_of.shape())));
    }
    let m = vector_f64(mass, "mass", Some(n))?;
    let contiguous = |name: &str| PyValueError::new_err(format!("{name}: must be C-contiguous"));
    let a = modes_a.as_slice().map_err(|_| contiguous("modes_a"))?;
    let b = modes_b.as_slice().map_err(|_| contiguous("modes_b"))?;
    let labels = group_of.as_slice().map_err(|_| contiguous("group_of"))?;
    let (perm, mac) = run_detached(py, move || {
        let mut perm = vec![0i64; count * na];
        let mut mac = vec![0.0; count * na];
        let one = |pair: &mut tracking::PairTracker, g: &mut Vec<usize>, s: usize| {
            g.clear();
            g.extend(labels[s * nb..(s + 1) * nb].iter().map(|&l| usize::try_from(l).unwrap_or(usize::MAX)));
            let (qa, qb) = (&a[s * n * na..(s + 1) * n * na], &b[s * n * nb..(s + 1) * n * nb]);
            pair.track(n, na, nb, qa, qb, &m, g).map_err(|e| SolveError::InvalidInput(format!("pair {s} of the stack: {e}")))
        };
        if na == 0 {
            // no rows to write: every pair is still checked
            let (mut pair, mut g) = (tracking::PairTracker::default(), Vec::new());
            (0..count).try_for_each(|s| one(&mut pair, &mut g, s))?;
        } else {
            // one tracker (buffers) per worker, each pair written into its own rows
            parallel::install(threads, || {
                perm.par_chunks_mut(na).zip(mac.par_chunks_mut(na)).enumerate().try_for_each_init(
                    || (tracking::PairTracker::default(), Vec::new()),
                    |(pair, g), (s, (perm, mac))| {
                        one(pair, g, s)?;
                        for (p, &j) in perm.iter_mut().zip(&pair.nominal_of) {
                            *p = j as i64;
                        }
                        mac.copy_from_slice(&pair.score);
                        Ok::<(), SolveError>(())
                    },
                )
            })??;
        }
        Ok((perm, mac))
    })?;
    let perm = numpy::ndarray::Array2::from_shape_vec((count, na), perm).expect("na per pair");
    let mac = numpy::ndarray::Array2::from_shape_vec((count, na), mac).expect("na per pair");
    Ok((perm.into_pyarray(py), mac.into_pyarray(py)))
}

/// The optimal one-to-one assignment maximizing the total score: `score` (nr, nc),
/// nr <= nc, finite. Returns col (nr,) int64: the column of each row
/// (`modal::assignment`, ties by index only).
#[pyfunction]
pub(crate) fn assign<'py>(py: Python<'py>, score: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let (s, nr, nc) = matrix_col_major(score, "score", false, None)?;
    if nr > nc {
        return Err(PyValueError::new_err(format!("score: expected no more rows than columns, got shape ({nr}, {nc})")));
    }
    if let Some(bad) = s.iter().find(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!("score: must be finite, got {bad}")));
    }
    // minimize the negated score: finite for every finite score
    let mut col = vec![0usize; nr];
    crate::modal::assignment::Assignment::default().solve(nr, nc, |i, j| -s[j * nr + i], &mut col);
    Ok(col.into_iter().map(|j| j as i64).collect::<Vec<_>>().into_pyarray(py))
}
