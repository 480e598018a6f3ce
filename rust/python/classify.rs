//! Binding of the mode-type purities (`modal::purity::PurityBasis`): `_core.type_purities`,
//! the classification of the single-gear path by the batch engine's code.

use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::{matrix_col_major, run_detached, vector_f64};
use crate::modal::purity::PurityBasis;
use crate::model::{DOFS, FIRST_PLANET};

/// Purity of every mode (column) of `shapes` (n, N) for each type: (N, 3) float64, columns
/// RA, TT, P. `alpha`: the p planet angles (rad); `mass`: the n diagonal masses, 0 at the
/// held DOFs (n = 6 (p + 3)).
#[pyfunction]
pub(crate) fn type_purities<'py>(
    py: Python<'py>,
    alpha: &Bound<'py, PyAny>,
    mass: &Bound<'py, PyAny>,
    shapes: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let alpha = vector_f64(alpha, "alpha", None)?;
    let n = DOFS * (FIRST_PLANET + alpha.len());
    let m = vector_f64(mass, "mass", Some(n))?;
    let (q, rows, count) = matrix_col_major(shapes, "shapes", false, None)?;
    if rows != n {
        return Err(PyValueError::new_err(format!("shapes: expected {n} rows for {} planets, got shape ({rows}, {count})", alpha.len())));
    }
    let out = run_detached(py, move || {
        let basis = PurityBasis::new(&alpha, &m);
        let mut scratch = Vec::with_capacity(DOFS * alpha.len());
        let mut out = Vec::with_capacity(3 * count);
        for j in 0..count {
            out.extend(basis.purities(&q[j * n..(j + 1) * n], &m, &mut scratch));
        }
        Ok(out)
    })?;
    Ok(numpy::ndarray::Array2::from_shape_vec((count, 3), out).expect("3 per mode").into_pyarray(py))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(type_purities, m)?)
}
