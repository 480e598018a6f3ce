//! Binding of the mode tracking (`modal::tracking::track`): `_core.track`.

use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::{matrix_col_major, run_detached, vector_f64};
use crate::modal::tracking;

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
