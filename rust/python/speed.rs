//! Bindings of the speed terms and the spinning solve (`rust/model/speed.rs`,
//! `rust/modal/spinning.rs`).

use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;

use super::{columns_to_py, gear_args, held_arg, run_detached, vector_f64};
use crate::modal::spinning::{solve_spinning, SpinPath, SpinningModes};
use crate::model::{Held, Layout};
use crate::modal::structured::not_tuned_reason;
use crate::modal::structured_speed::{held_reason, solve_structured_spinning};
use crate::model::speed::{body_terms, write_centripetal_force, write_centripetal_stiffness, write_gyroscopic};

type SpeedMatrices<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// (G (n, n) skew-symmetric, C (n, n) diagonal, c (n,)) of a gear whose bodies spin at
/// `body_speeds` (rad/s, body order) with the coordinates in the frame of the carrier
/// turning at `carrier_speed` (rad/s): M q'' + G q' + (K - C) q = c + f.
#[pyfunction]
fn speed_matrices<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>, body_speeds: &Bound<'py, PyAny>, carrier_speed: f64) -> PyResult<SpeedMatrices<'py>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let w = vector_f64(body_speeds, "body_speeds", Some(l.bodies()))?;
    if !carrier_speed.is_finite() || w.iter().any(|v| !v.is_finite()) {
        return Err(pyo3::exceptions::PyValueError::new_err(format!("body_speeds, carrier_speed: must be finite, got {w:?}, {carrier_speed}")));
    }
    let n = l.n_dof();
    let t = body_terms(&l, &x, &w, carrier_speed);
    let (mut g, mut c, mut f) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n]);
    write_gyroscopic(&t, &mut g);
    write_centripetal_stiffness(&t, &mut c);
    write_centripetal_force(&t, &mut f);
    Ok((columns_to_py(py, n, n, g), columns_to_py(py, n, n, c), f.into_pyarray(py)))
}

type SpinResult<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Option<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)>, &'static str);

/// Modes at speed: (frequencies rad/s (n_free,) ascending, growth rates 1/s (n_free,),
/// (real, imaginary) parts of the mass-normalized shapes (n, n_free) or None, path
/// "hermitian" | "general").
#[pyfunction]
#[pyo3(signature = (planets, bearing_counts, params, body_speeds, carrier_speed, vectors = true, held = None))]
#[allow(clippy::too_many_arguments)]
fn solve_spinning_modes<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>, body_speeds: &Bound<'py, PyAny>, carrier_speed: f64, vectors: bool, held: Option<Vec<bool>>) -> PyResult<SpinResult<'py>> {
    let (l, x, held, w) = spin_args(planets, bearing_counts, params, body_speeds, held)?;
    let nf = held.n_free();
    let r = run_detached(py, move || solve_spinning(&l, &x, &held, &w, carrier_speed, vectors))?;
    Ok(spin_result(py, nf, r, vectors))
}

/// The gear, its held DOFs and body speeds of a spinning solve's arguments.
fn spin_args(planets: usize, bearing_counts: Vec<usize>, params: &Bound<'_, PyAny>, body_speeds: &Bound<'_, PyAny>, held: Option<Vec<bool>>) -> PyResult<(Layout, Vec<f64>, Held, Vec<f64>)> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let held = held_arg(&l, held)?;
    let w = vector_f64(body_speeds, "body_speeds", Some(l.bodies()))?;
    Ok((l, x, held, w))
}

/// The Python tuple of spinning modes (`nf` free DOFs; the shapes only with `vectors`).
fn spin_result(py: Python<'_>, nf: usize, r: SpinningModes, vectors: bool) -> SpinResult<'_> {
    let n = r.n;
    let shapes = vectors.then(|| (columns_to_py(py, n, nf, r.shapes_re), columns_to_py(py, n, nf, r.shapes_im)));
    (r.frequencies.into_pyarray(py), r.growth.into_pyarray(py), shapes, path_name(r.path))
}

type StructuredSpinResult<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Option<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)>, &'static str, Bound<'py, PyArray1<u8>>);

fn path_name(p: SpinPath) -> &'static str {
    match p {
        SpinPath::Hermitian => "hermitian",
        SpinPath::General => "general",
    }
}

/// Modes at speed of a tuned, equally spaced gear from its reduced problems
/// (`rust/modal/structured_speed.rs`): as `solve_spinning_modes`, and the type of each
/// mode (n_free,) 0=RA 1=TT 2=P.
#[pyfunction]
#[pyo3(signature = (planets, bearing_counts, params, body_speeds, carrier_speed, vectors = true, held = None))]
#[allow(clippy::too_many_arguments)]
fn solve_structured_spinning_modes<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>, body_speeds: &Bound<'py, PyAny>, carrier_speed: f64, vectors: bool, held: Option<Vec<bool>>) -> PyResult<StructuredSpinResult<'py>> {
    let (l, x, held, w) = spin_args(planets, bearing_counts, params, body_speeds, held)?;
    let nf = held.n_free();
    let r = run_detached(py, move || solve_structured_spinning(&l, &x, &held, &w, carrier_speed, vectors))?;
    let (freq, growth, shapes, path) = spin_result(py, nf, r.modes, vectors);
    Ok((freq, growth, shapes, path, r.types.into_pyarray(py)))
}

/// Why the structured solve at speed does not apply to this gear with `held` held (the
/// mask of the spinning solve), or None if it does.
#[pyfunction]
#[pyo3(signature = (planets, bearing_counts, params, held = None))]
fn structured_speed_reason(planets: usize, bearing_counts: Vec<usize>, params: &Bound<'_, PyAny>, held: Option<Vec<bool>>) -> PyResult<Option<String>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let held = held_arg(&l, held)?;
    Ok(not_tuned_reason(&l, &x).or_else(|| held_reason(&l, &held)))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(speed_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(solve_spinning_modes, m)?)?;
    m.add_function(wrap_pyfunction!(solve_structured_spinning_modes, m)?)?;
    m.add_function(wrap_pyfunction!(structured_speed_reason, m)?)
}
