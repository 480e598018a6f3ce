//! Binding of the factored solve (`crate::modal::factored`): every mode to high
//! relative accuracy, rigid-body modes from structure. Same rules as the other
//! bindings (`super`): GIL released, panics caught, errors name the argument.

use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use std::cell::RefCell;

use super::{cached, columns_to_py, gear_args, held_arg, run_detached};
use crate::modal::factored::FactoredSolver;

thread_local! {
    // shared with `_core.gear_modes` (super::modes): one factored solver per thread
    pub(super) static FACTORED: RefCell<Option<FactoredSolver>> = const { RefCell::new(None) };
}

type FactoredResult<'py> = (Bound<'py, PyArray1<f64>>, Option<Bound<'py, PyArray2<f64>>>, usize, Bound<'py, PyArray1<f64>>);

/// Factored solve of one gear: (eigenvalues (n_free,), modes (n, n_free) or None, n_zero,
/// bounds (n_free,)); `held`: optional mask over the n DOFs (True = held).
#[pyfunction]
#[pyo3(signature = (planets, bearing_counts, params, vectors = true, held = None))]
fn solve_factored<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>, vectors: bool, held: Option<Vec<bool>>) -> PyResult<FactoredResult<'py>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let held = held_arg(&l, held)?;
    let (n, nf) = (l.n_dof(), held.n_free());
    let r = run_detached(py, move || cached(&FACTORED, |s| s.layout() == &l && s.held() == &held, || FactoredSolver::with_held(&l, &held), |s| s.modes(&x, vectors)))?;
    Ok((r.eigenvalues.into_pyarray(py), r.shapes.map(|s| columns_to_py(py, n, nf, s)), r.n_zero, r.bounds.into_pyarray(py)))
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve_factored, m)?)
}
