//! Bindings of the mode-type purities (`modal::purity::PurityBasis`): `_core.type_purities`,
//! the classification of the single-gear path by the batch engine's code; and of the
//! canonical basis of degenerate groups (`modal::canonical`): `_core.canonical_modes`.

use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::{columns_to_py, matrix_col_major, run_detached, vector_f64};
use crate::modal::canonical;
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

/// (shapes (n, N), multiplicity (N,) int64, purities (N, 3)): the canonical basis of the
/// modes `shapes` (n, N) with ascending `eigenvalues` (N,) (`modal::canonical`, the rule of
/// `classify.canonical_shapes`), the size of every mode's degenerate group (relative
/// tolerance `rtol`) and the type purities of the new shapes (columns RA, TT, P). `alpha`:
/// the p planet angles (rad); `mass`: the n diagonal masses, 0 at the held DOFs. None
/// when a degenerate group is not of one type (the caller splits it by type).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub(crate) fn canonical_modes<'py>(
    py: Python<'py>,
    alpha: &Bound<'py, PyAny>,
    mass: &Bound<'py, PyAny>,
    eigenvalues: &Bound<'py, PyAny>,
    shapes: &Bound<'py, PyAny>,
    rtol: f64,
) -> PyResult<Option<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray2<f64>>)>> {
    let alpha = vector_f64(alpha, "alpha", None)?;
    let n = DOFS * (FIRST_PLANET + alpha.len());
    let m = vector_f64(mass, "mass", Some(n))?;
    let vals = vector_f64(eigenvalues, "eigenvalues", None)?;
    let (mut q, rows, count) = matrix_col_major(shapes, "shapes", false, Some((n, vals.len())))?;
    debug_assert_eq!((rows, count), (n, vals.len()));
    if rtol.is_nan() || rtol < 0.0 {
        return Err(PyValueError::new_err(format!("rtol: must be >= 0, got {rtol}")));
    }
    let out = run_detached(py, move || Ok(canonical::canonical_modes(&alpha, &m, &vals, &mut q, rtol).map(|c| (q, c))))?;
    Ok(out.map(|(q, c)| {
        let mult: Vec<i64> = c.multiplicity.iter().map(|&g| g as i64).collect();
        let pur: Vec<f64> = c.purities.iter().flatten().copied().collect();
        (
            columns_to_py(py, n, count, q),
            mult.into_pyarray(py),
            numpy::ndarray::Array2::from_shape_vec((count, 3), pur).expect("3 per mode").into_pyarray(py),
        )
    }))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(type_purities, m)?)?;
    m.add_function(wrap_pyfunction!(canonical_modes, m)?)
}
