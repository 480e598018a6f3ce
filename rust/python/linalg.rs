//! Binding of the stacked eigen-solver (`crate::linalg::stack`): `_core.eigh_stack`.
//! Same rules as the other bindings (`super`): GIL released, panics caught, errors name
//! the argument (here the problem of the stack).

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::run_detached;
use crate::error::SolveError;
use crate::linalg::stack::eigh_stack as solve_stack;

type StackResult<'py> = (Bound<'py, PyArray2<f64>>, Option<Bound<'py, PyArray3<f64>>>);

/// Eigenvalues (count, n) ascending and, if `vectors`, eigenvectors (count, n, n) with
/// column j for eigenvalue j, of the symmetric `a` (count, n, n) float64 C-contiguous,
/// with diagonal masses `m` (count, n) (K q = lambda M q, M-orthonormal vectors) or
/// without (orthonormal). `threads`: workers (None: all cores).
#[pyfunction]
#[pyo3(signature = (a, m = None, vectors = true, threads = None))]
fn eigh_stack<'py>(py: Python<'py>, a: PyReadonlyArray3<'py, f64>, m: Option<PyReadonlyArray2<'py, f64>>, vectors: bool, threads: Option<usize>) -> PyResult<StackResult<'py>> {
    let &[count, n, n2] = a.shape() else { unreachable!("a 3-D array") };
    if n != n2 {
        return Err(PyValueError::new_err(format!("a: expected square matrices, got shape ({count}, {n}, {n2})")));
    }
    let a = a.as_slice().map_err(|_| PyValueError::new_err("a: must be C-contiguous"))?;
    let m = match &m {
        Some(m) => {
            if m.shape() != [count, n] {
                return Err(PyValueError::new_err(format!("m: expected shape ({count}, {n}), got {:?}", m.shape())));
            }
            Some(m.as_slice().map_err(|_| PyValueError::new_err("m: must be C-contiguous"))?)
        }
        None => None,
    };
    let (vals, vecs) = run_detached(py, move || {
        let mut vals = vec![0.0; count * n];
        let mut vecs = if vectors { vec![0.0; count * n * n] } else { Vec::new() };
        solve_stack(a, m, n, &mut vals, vectors.then_some(&mut vecs[..]), threads).map_err(|e| {
            if e.index < count {
                SolveError::InvalidInput(format!("problem {} of the stack: {}", e.index, e.error))
            } else {
                e.error
            }
        })?;
        Ok((vals, vecs))
    })?;
    let vals = numpy::ndarray::Array2::from_shape_vec((count, n), vals).expect("count*n").into_pyarray(py);
    // per problem column-major: [s, col, row]; numpy gets the transposed (strided) view
    let vecs = vectors.then(|| Array3::from_shape_vec((count, n, n), vecs).expect("count*n*n").permuted_axes([0, 2, 1]).into_pyarray(py));
    Ok((vals, vecs))
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(eigh_stack, m)?)
}
