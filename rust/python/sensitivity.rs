//! Bindings of the sensitivities (`crate::model::derivative`,
//! `crate::modal::sensitivity`): exact dK/dx, dM/dx per slot and the projected
//! eigenvalue derivatives. Same rules as the other bindings (`super`): GIL released,
//! panics caught, errors name the argument.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::{col_major_to_py, gear_args, matrix_col_major, run_detached, vector_f64};
use crate::modal::sensitivity::{block_len, projected_derivatives};
use crate::model::derivative;
use crate::model::Layout;

fn slot_arg(l: &Layout, slot: usize) -> PyResult<usize> {
    if slot >= l.len() {
        return Err(PyValueError::new_err(format!("slot: must be < {} (the slots of this layout), got {slot}", l.len())));
    }
    Ok(slot)
}

/// dK/dx_slot, dense (n, n), exactly symmetric, per SI unit of the slot (per rad for angles).
#[pyfunction]
fn stiffness_derivative<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>, slot: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let slot = slot_arg(&l, slot)?;
    let n = l.n_dof();
    let dk = run_detached(py, move || {
        let mut out = vec![0.0; n * n];
        derivative::stiffness_derivative(&l, &x, slot, &mut out);
        Ok(out)
    })?;
    Ok(col_major_to_py(py, n, dk))
}

/// dM/dx_slot: the derivative of the mass diagonal, shape (n,).
#[pyfunction]
fn mass_derivative<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>, slot: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (l, _) = gear_args(planets, bearing_counts, params)?;
    let slot = slot_arg(&l, slot)?;
    let mut out = vec![0.0; l.n_dof()];
    derivative::mass_derivative(&l, slot, &mut out);
    Ok(out.into_pyarray(py))
}

/// The projected eigenvalue derivatives `Q_g^T (dK - lambda_g dM) Q_g` of every group
/// and slot: shape (len(slots), sum of g^2), each group's g x g block column-major.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn eigenvalue_derivatives<'py>(
    py: Python<'py>,
    planets: usize,
    bearing_counts: Vec<usize>,
    params: &Bound<'py, PyAny>,
    shapes: &Bound<'py, PyAny>,
    eigenvalues: &Bound<'py, PyAny>,
    group_sizes: Vec<usize>,
    slots: Vec<usize>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let lam = vector_f64(eigenvalues, "eigenvalues", None)?;
    let (q, _, _) = matrix_col_major(shapes, "shapes", false, Some((l.n_dof(), lam.len())))?;
    let width = block_len(&group_sizes);
    let rows = slots.len();
    let out = run_detached(py, move || projected_derivatives(&l, &x, &q, &lam, &group_sizes, &slots))?;
    Ok(Array2::from_shape_vec((rows, width), out).expect("rows*width").into_pyarray(py))
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(stiffness_derivative, m)?)?;
    m.add_function(wrap_pyfunction!(mass_derivative, m)?)?;
    m.add_function(wrap_pyfunction!(eigenvalue_derivatives, m)?)
}
