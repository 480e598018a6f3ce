//! Binding of the modal superposition (`modal::response::modal_response`): `_core.modal_response`.

use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;

use super::{matrix_col_major, run_detached, vector_f64};
use crate::modal::response;

type ResponseResult<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// The steady response x (F, n) = re + i im to the force `force_re + i force_im` (n,) at
/// the angular frequencies `omega` (F,) (rad/s), by modal superposition over the
/// mass-normalized `shapes` (n, N) with `eigenvalues` (N,) and modal damping `damping` (N,)
/// (1/s). Returns (re, im), float64 (F, n).
#[pyfunction]
pub(crate) fn modal_response<'py>(
    py: Python<'py>,
    eigenvalues: &Bound<'py, PyAny>,
    shapes: &Bound<'py, PyAny>,
    damping: &Bound<'py, PyAny>,
    force_re: &Bound<'py, PyAny>,
    force_im: &Bound<'py, PyAny>,
    omega: &Bound<'py, PyAny>,
) -> PyResult<ResponseResult<'py>> {
    let lam = vector_f64(eigenvalues, "eigenvalues", None)?;
    let (phi, n, modes) = matrix_col_major(shapes, "shapes", false, None)?;
    let c = vector_f64(damping, "damping", Some(modes))?;
    let fr = vector_f64(force_re, "force_re", Some(n))?;
    let fi = vector_f64(force_im, "force_im", Some(n))?;
    let w = vector_f64(omega, "omega", None)?;
    let count = w.len();
    let (re, im) = run_detached(py, move || response::modal_response(n, &lam, &phi, &c, &fr, &fi, &w))?;
    let shape = |v: Vec<f64>| numpy::ndarray::Array2::from_shape_vec((count, n), v).expect("n per frequency");
    Ok((shape(re).into_pyarray(py), shape(im).into_pyarray(py)))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(modal_response, m)?)
}
