//! Python bindings (`planetmodes._core`), compiled only with the `python` feature.
//!
//! Rules for every binding here:
//! * inputs are converted with the helpers below (any array-like, any strides or
//!   memory order, cast to float64), with `ValueError`s that name the argument;
//! * numerical work runs with the GIL released (`py.detach`) and inside
//!   `catch_unwind`, so no Rust panic crosses into Python (-> `RuntimeError`);
//! * the batch runs on a helper thread while the calling thread checks for signals
//!   every `POLL`: Ctrl-C cancels it within one solve and raises `KeyboardInterrupt`;
//! * `crate::error::SolveError` becomes `planetmodes._core.SolveError(ValueError)`.

use numpy::ndarray::{Array2, ArrayViewD, Ix2, ShapeBuilder};
use std::cell::RefCell;
use std::thread::LocalKey;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::model::assembly::{assemble, BlockMatrix};
use crate::linalg::eigen::{self, EigenWorkspace};
use crate::batch::{self, BatchOptions};
use crate::error;
use crate::modal::tracking::Nominal;
use crate::model::{self, Held, Layout};
use crate::modal::full::FullSolver;
use crate::modal::structured::{self, StructuredSolver};

mod batch_speed;
mod classify;
mod factored;
mod linalg;
mod modes;
mod overlap;
mod response;
mod schema;
mod sensitivity;
mod speed;
mod tracking;

pyo3::create_exception!(
    planetmodes._core,
    SolveError,
    PyValueError,
    "The eigen-solve failed: unstable (negative eigenvalue), non-finite or invalid input."
);

impl From<error::SolveError> for PyErr {
    fn from(e: error::SolveError) -> PyErr {
        SolveError::new_err(e.to_string())
    }
}

/// Python-style shape text: `(3,)`, `(3, 4)`.
fn shape_str(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Any array-like -> a float64 numpy view (no copy if it already is float64).
fn as_f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    obj.extract()
        .map_err(|e: PyErr| PyTypeError::new_err(format!("{name}: expected a float64 array: {e}")))
}

/// A 2-D array-like -> (column-major `Vec<f64>`, rows, cols), for any strides or
/// memory order. `want` optionally fixes (rows, cols); `square` requires rows == cols.
/// Errors name the argument: `"k: expected a square (n, n) float64 array, got shape (3, 4)"`.
pub(crate) fn matrix_col_major(
    obj: &Bound<'_, PyAny>,
    name: &str,
    square: bool,
    want: Option<(usize, usize)>,
) -> PyResult<(Vec<f64>, usize, usize)> {
    let arr = as_f64_array(obj, name)?;
    let shape = arr.shape().to_vec();
    let ok = shape.len() == 2
        && (!square || shape[0] == shape[1])
        && want.is_none_or(|w| (shape[0], shape[1]) == w);
    if !ok {
        let expected = match (want, square) {
            (Some((r, c)), _) => format!("a ({r}, {c})"),
            (None, true) => "a square (n, n)".to_string(),
            (None, false) => "a 2-D".to_string(),
        };
        return Err(PyValueError::new_err(format!(
            "{name}: expected {expected} float64 array, got shape {}",
            shape_str(&shape)
        )));
    }
    let view: ArrayViewD<'_, f64> = arr.as_array();
    let (r, c) = (shape[0], shape[1]);
    // Column-major copy through the strided 2-D view (the transpose iterated in
    // logical order): correct for C, F or sliced input, and no per-element
    // dynamic-dimension indexing (which cost ~10 ns an entry).
    let view = view.into_dimensionality::<Ix2>().expect("checked 2-D above");
    if let Some(f) = view.t().as_slice() {
        // Fortran order: the buffer is already column-major
        return Ok((f.to_vec(), r, c));
    }
    if let Some(rm) = view.as_slice() {
        // C order (numpy's default): a transpose of the row-major buffer
        let mut out = vec![0.0; r * c];
        for (i, row) in rm.chunks_exact(c).enumerate() {
            for (j, &x) in row.iter().enumerate() {
                out[i + j * r] = x;
            }
        }
        return Ok((out, r, c));
    }
    Ok((view.t().iter().copied().collect(), r, c))
}

/// A 1-D array-like -> `Vec<f64>`, optionally of a fixed length.
/// The (samples, k) `values` of a batch, row-major for the engine, and the sample count;
/// a ValueError naming `values` unless it has one column per slot.
pub(crate) fn sample_values(values: &Bound<'_, PyAny>, k: usize) -> PyResult<(Vec<f64>, usize)> {
    let (vals_cm, rows, cols) = matrix_col_major(values, "values", false, None)?;
    if cols != k {
        return Err(PyValueError::new_err(format!("values: expected {k} columns (one per slot), got shape ({rows}, {cols})")));
    }
    let mut v = vec![0.0; rows * k];
    for c in 0..k {
        for r in 0..rows {
            v[r * k + c] = vals_cm[c * rows + r];
        }
    }
    Ok((v, rows))
}

pub(crate) fn vector_f64(
    obj: &Bound<'_, PyAny>,
    name: &str,
    len: Option<usize>,
) -> PyResult<Vec<f64>> {
    let arr = as_f64_array(obj, name)?;
    let shape = arr.shape().to_vec();
    if shape.len() != 1 || len.is_some_and(|l| l != shape[0]) {
        let expected = len.map_or("a 1-D".to_string(), |l| format!("a ({l},)"));
        return Err(PyValueError::new_err(format!(
            "{name}: expected {expected} float64 array, got shape {}",
            shape_str(&shape)
        )));
    }
    let view = arr.as_array();
    // contiguous (the usual case): one copy, not the dynamic-dimension iteration
    // (about 10 ns an entry)
    Ok(match view.as_slice() {
        Some(x) => x.to_vec(),
        None => view.iter().copied().collect(),
    })
}

// One solver of each kind per thread, kept while the problem size or gear layout
// stays the same: repeated calls from Python then allocate only their outputs.
// Every solve overwrites all of a solver's buffers, so reuse cannot change results.
thread_local! {
    static WORKSPACE: RefCell<Option<EigenWorkspace>> = const { RefCell::new(None) };
    static FULL: RefCell<Option<(bool, FullSolver)>> = const { RefCell::new(None) };
    // shared with `_core.gear_modes` (modes.rs)
    static STRUCTURED: RefCell<Option<StructuredSolver>> = const { RefCell::new(None) };
}

/// Runs `f` on this thread's cached solver, made anew by `make` unless `fits`.
fn cached<S, R>(cell: &'static LocalKey<RefCell<Option<S>>>, fits: impl Fn(&S) -> bool, make: impl FnOnce() -> S, f: impl FnOnce(&mut S) -> R) -> R {
    cell.with(|c| {
        let mut c = c.borrow_mut();
        if !c.as_ref().is_some_and(&fits) {
            *c = Some(make());
        }
        f(c.as_mut().expect("made above"))
    })
}

/// Run `f` without the GIL, turning a Rust panic into a Python `RuntimeError`.
pub(crate) fn run_detached<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce() -> Result<T, error::SolveError> + Send,
    T: Send,
{
    let r = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    match r {
        Ok(res) => res.map_err(PyErr::from),
        Err(payload) => Err(PyRuntimeError::new_err(format!(
            "internal error in the Rust core (panic): {}",
            panic_message(payload.as_ref())
        ))),
    }
}

/// How often a running batch checks for Ctrl-C (Python's pending signals).
const POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// The text of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}

/// Run `f` on a helper thread without the GIL while this thread checks Python's
/// signals every `POLL`. On a pending signal whose handler raises (Ctrl-C:
/// `KeyboardInterrupt`), the flag given to `f` is set, `f` is waited for (it stops at
/// its next sample) and the handler's exception is returned. Panics -> `RuntimeError`.
fn run_interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce(&std::sync::atomic::AtomicBool) -> Result<T, error::SolveError> + Send,
    T: Send,
{
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::mpsc::{channel, RecvTimeoutError};
    let cancel = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let (tx, rx) = channel();
        let flag = &cancel;
        scope.spawn(move || {
            let _ = tx.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(flag))));
        });
        let mut rx = rx;
        loop {
            let (back, got) = py.detach(move || {
                let got = rx.recv_timeout(POLL);
                (rx, got)
            });
            rx = back;
            match got {
                Ok(Ok(res)) => return res.map_err(PyErr::from),
                Ok(Err(payload)) => {
                    return Err(PyRuntimeError::new_err(format!(
                        "internal error in the Rust core (panic): {}",
                        panic_message(payload.as_ref())
                    )))
                }
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(signal) = py.check_signals() {
                        cancel.store(true, Ordering::Relaxed);
                        let _ = py.detach(move || rx.recv());
                        return Err(signal);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err("internal error in the Rust core: the batch thread ended without a result"))
                }
            }
        }
    })
}

/// `(eigenvalues, eigenvectors or None)` as returned to Python.
type EighResult<'py> = (Bound<'py, PyArray1<f64>>, Option<Bound<'py, PyArray2<f64>>>);

/// Eigenvalues (ascending) and, if `vectors`, M-orthonormal modes (columns) of K q = lambda M q.
#[pyfunction]
#[pyo3(signature = (k, m, vectors = true))]
fn eigh_scaled<'py>(
    py: Python<'py>,
    k: &Bound<'py, PyAny>,
    m: &Bound<'py, PyAny>,
    vectors: bool,
) -> PyResult<EighResult<'py>> {
    let (k, n, _) = matrix_col_major(k, "k", true, None)?;
    let m = vector_f64(m, "m", Some(n))?;
    let (vals, vecs) = run_detached(py, move || {
        let mut vals = vec![0.0; n];
        let mut vecs = if vectors {
            vec![0.0; n * n]
        } else {
            Vec::new()
        };
        cached(&WORKSPACE, |w| w.n() == n && w.vectors() == vectors, || EigenWorkspace::new(n, vectors), |ws| {
            eigen::solve_scaled(&k, &m, ws, &mut vals, vectors.then_some(vecs.as_mut_slice()))
        })?;
        Ok((vals, vecs))
    })?;
    let vecs = if vectors {
        // Column-major buffer -> Fortran-ordered (n, n) array without a copy.
        let a = Array2::from_shape_vec((n, n).f(), vecs).expect("n*n buffer");
        Some(a.into_pyarray(py))
    } else {
        None
    };
    Ok((vals.into_pyarray(py), vecs))
}

// ---- the gear model ---------------------------------------------------------------

/// Layout and checked flat parameters from Python arguments.
pub(crate) fn gear_args(planets: usize, bearing_counts: Vec<usize>, params: &Bound<'_, PyAny>) -> PyResult<(Layout, Vec<f64>)> {
    let layout = Layout::new(planets, &bearing_counts).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let x = vector_f64(params, "params", Some(layout.len()))?;
    layout.check(&x).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((layout, x))
}

fn col_major_to_py<'py>(py: Python<'py>, n: usize, data: Vec<f64>) -> Bound<'py, PyArray2<f64>> {
    columns_to_py(py, n, n, data)
}

/// A column-major (rows, cols) buffer as a Fortran-ordered numpy array, no copy.
pub(crate) fn columns_to_py<'py>(py: Python<'py>, rows: usize, cols: usize, data: Vec<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_vec((rows, cols).f(), data).expect("rows*cols buffer").into_pyarray(py)
}

/// The held DOFs from the optional `held` argument (a mask over the n DOFs, `True` =
/// held); `ValueError` naming `held` for a mask of the wrong length or holding every DOF.
pub(crate) fn held_arg(layout: &Layout, held: Option<Vec<bool>>) -> PyResult<Held> {
    match held {
        None => Ok(Held::none(layout)),
        Some(mask) => Held::from_mask(layout, &mask).map_err(|e| PyValueError::new_err(e.to_string())),
    }
}

/// Names of the flat parameter slots of a gear layout.
#[pyfunction]
fn param_names(planets: usize, bearing_counts: Vec<usize>) -> PyResult<Vec<String>> {
    Ok(Layout::new(planets, &bearing_counts).map_err(|e| PyValueError::new_err(e.to_string()))?.names())
}

/// Diagonal of M, shape (n,).
#[pyfunction]
fn mass_diagonal<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let mut m = vec![0.0; l.n_dof()];
    model::mass_diagonal(&l, &x, &mut m);
    Ok(m.into_pyarray(py))
}

/// Dense K, shape (n, n).
#[pyfunction]
fn stiffness_matrix<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let n = l.n_dof();
    let k = run_detached(py, move || {
        let mut blocks = BlockMatrix::zeros(l.planets);
        assemble(&l, &x, &mut blocks)?;
        let mut k = vec![0.0; n * n];
        blocks.write_dense(&mut k);
        Ok(k)
    })?;
    Ok(col_major_to_py(py, n, k))
}

type ElementArrays<'py> = (Vec<String>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<i64>>, Bound<'py, numpy::PyArray3<f64>>);

/// Every spring: (names, stiffness (E,), bodies (E, 2) with -1 for ground, rows (E, 2, 6)).
#[pyfunction]
fn elements<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>) -> PyResult<ElementArrays<'py>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let els = crate::model::elements::elements(&l, &x);
    let e = els.len();
    let names = els.iter().map(|el| el.tag.name()).collect();
    let k: Vec<f64> = els.iter().map(|el| el.stiffness).collect();
    let mut bodies = numpy::ndarray::Array2::<i64>::zeros((e, 2));
    let mut rows = numpy::ndarray::Array3::<f64>::zeros((e, 2, 6));
    for (i, el) in els.iter().enumerate() {
        let (a, b) = el.coupling().bodies();
        bodies[[i, 0]] = a as i64;
        bodies[[i, 1]] = b.map_or(-1, |b| b as i64);
        for d in 0..6 {
            rows[[i, 0, d]] = el.row_a[d];
            rows[[i, 1, d]] = el.row_b[d];
        }
    }
    Ok((names, k.into_pyarray(py), bodies.into_pyarray(py), rows.into_pyarray(py)))
}

/// Full solve of one gear: (eigenvalues (n_free,), modes (n, n_free) columns or None);
/// `held`: optional mask over the n DOFs (True = held, removed from the eigenproblem).
#[pyfunction]
#[pyo3(signature = (planets, bearing_counts, params, vectors = true, held = None))]
fn solve<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>, vectors: bool, held: Option<Vec<bool>>) -> PyResult<EighResult<'py>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let held = held_arg(&l, held)?;
    let (n, nf) = (l.n_dof(), held.n_free());
    let (vals, vecs) = run_detached(py, move || {
        let mut vals = vec![0.0; nf];
        let mut vecs = vec![0.0; if vectors { n * nf } else { 0 }];
        cached(&FULL, |(v, s)| *v == vectors && s.layout() == &l && s.held() == &held, || (vectors, FullSolver::with_held(&l, vectors, &held)), |(_, s)| {
            s.solve(&x, &mut vals, vectors.then_some(vecs.as_mut_slice()))
        })?;
        Ok((vals, vecs))
    })?;
    Ok((vals.into_pyarray(py), vectors.then(|| columns_to_py(py, n, nf, vecs))))
}

type StructuredResult<'py> = (Bound<'py, PyArray1<f64>>, Option<Bound<'py, PyArray2<f64>>>, Bound<'py, PyArray1<u8>>, usize, Bound<'py, PyArray1<f64>>);

/// Structured solve of a tuned, equally spaced gear, every reduced problem factored:
/// (eigenvalues (n,) ascending with the structural zeros first, modes (n, n) columns or
/// None, types (n,) 0=RA 1=TT 2=P, the structural zero count, relative error bounds (n,)).
#[pyfunction]
#[pyo3(signature = (planets, bearing_counts, params, vectors = true))]
fn solve_structured<'py>(py: Python<'py>, planets: usize, bearing_counts: Vec<usize>, params: &Bound<'py, PyAny>, vectors: bool) -> PyResult<StructuredResult<'py>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let n = l.n_dof();
    let r = run_detached(py, move || cached(&STRUCTURED, |s| s.layout() == &l, || StructuredSolver::new(&l), |s| s.modes(&x, vectors)))?;
    Ok((r.eigenvalues.into_pyarray(py), r.shapes.map(|s| col_major_to_py(py, n, s)), r.types.into_pyarray(py), r.n_zero, r.bounds.into_pyarray(py)))
}

/// Why the structured solver does not apply to this gear, or None if it does.
#[pyfunction]
fn tuned_reason(planets: usize, bearing_counts: Vec<usize>, params: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    Ok(structured::not_tuned_reason(&l, &x))
}

// ---- the batch engine ---------------------------------------------------------------

/// Many perturbed copies of one gear: every row of `values` (samples, k) overwrites the
/// flat parameter `slots` (k,) of `nominal`. Returns a dict of arrays (see _core.pyi).
#[pyfunction]
#[pyo3(signature = (planets, bearing_counts, nominal, slots, values, shapes = false, purity = false, nominal_shapes = None, group_of = None, threads = None, rtol = crate::batch::DEFAULT_RTOL, held = None, modes = None))]
#[allow(clippy::too_many_arguments)]
fn solve_batch<'py>(
    py: Python<'py>,
    planets: usize,
    bearing_counts: Vec<usize>,
    nominal: &Bound<'py, PyAny>,
    slots: Vec<usize>,
    values: &Bound<'py, PyAny>,
    shapes: bool,
    purity: bool,
    nominal_shapes: Option<&Bound<'py, PyAny>>,
    group_of: Option<Vec<usize>>,
    threads: Option<usize>,
    rtol: f64,
    held: Option<Vec<bool>>,
    modes: Option<usize>,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let (l, x) = gear_args(planets, bearing_counts, nominal)?;
    let held = held_arg(&l, held)?;
    // n DOFs, nm modes per sample
    let (n, nm) = (l.n_dof(), held.n_free());
    let k = slots.len();
    let (v, _) = sample_values(values, k)?;
    let track = match (nominal_shapes, group_of) {
        (Some(s), Some(g)) => {
            let (shapes, _, _) = matrix_col_major(s, "nominal_shapes", false, Some((n, nm)))?;
            if g.len() != nm {
                return Err(PyValueError::new_err(format!("group_of: expected {nm} entries, got {}", g.len())));
            }
            let groups = g.iter().max().map_or(0, |m| m + 1);
            // tracked over the free DOFs (the shapes vanish at the held ones)
            let shapes = shapes.chunks_exact(n).flat_map(|c| held.free().iter().map(move |&d| c[d])).collect();
            Some(Nominal { n: nm, shapes, group_of: g, groups })
        }
        (None, None) => None,
        _ => return Err(PyValueError::new_err("nominal_shapes and group_of: give both or neither")),
    };
    let tracking = track.is_some();
    let out = run_interruptible(py, move |cancel| {
        let opts = BatchOptions { shapes, purity, track: track.as_ref(), threads, rtol, held: Some(&held), modes };
        batch::solve_batch_cancellable(&l, &x, &slots, &v, &opts, cancel)
    })?;
    let d = pyo3::types::PyDict::new(py);
    let s = out.status.len();
    // km: the lowest modes of the shapes and labels (all nm unless `modes` asks for fewer)
    let km = out.modes;
    d.set_item("eigenvalues", Array2::from_shape_vec((s, nm), out.eigenvalues).expect("s*nm").into_pyarray(py))?;
    if shapes {
        // per sample column-major (n, nm): the buffer is [s, col, row]; hand numpy a
        // transposed (strided) view of it instead of copying
        let a = numpy::ndarray::Array3::from_shape_vec((s, km, n), out.shapes).expect("s*km*n");
        d.set_item("shapes", a.permuted_axes([0, 2, 1]).into_pyarray(py))?;
    }
    if purity {
        d.set_item("types", Array2::from_shape_vec((s, km), out.types).expect("s*km").into_pyarray(py))?;
        d.set_item("purity", Array2::from_shape_vec((s, km), out.purity).expect("s*km").into_pyarray(py))?;
    }
    if tracking {
        d.set_item("order", Array2::from_shape_vec((s, km), out.order.iter().map(|&o| o as i64).collect()).expect("s*km").into_pyarray(py))?;
        d.set_item("mac", Array2::from_shape_vec((s, km), out.mac).expect("s*km").into_pyarray(py))?;
    }
    d.set_item("status", out.status.into_pyarray(py))?;
    d.set_item("path", out.path.into_pyarray(py))?;
    d.set_item("bound", out.bound.into_pyarray(py))?;
    let (idx, msg): (Vec<i64>, Vec<String>) = out.messages.into_iter().map(|(i, m)| (i as i64, m)).unzip();
    d.set_item("failed_index", idx.into_pyarray(py))?;
    d.set_item("failed_message", msg)?;
    Ok(d)
}

/// The compiled core of planetmodes.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SolveError", m.py().get_type::<SolveError>())?;
    // the tolerances Python shares with the core (read by planetmodes.schema)
    m.add("GROUP_RTOL", crate::modal::purity::GROUP_RTOL)?;
    m.add("GROUP_ATOL", crate::modal::purity::GROUP_ATOL)?;
    m.add("SPLIT_TOL", crate::modal::purity::SPLIT_TOL)?;
    m.add("TIE", crate::modal::canonical::TIE)?;
    m.add("BATCH_RTOL", crate::batch::DEFAULT_RTOL)?;
    m.add_function(wrap_pyfunction!(eigh_scaled, m)?)?;
    m.add_function(wrap_pyfunction!(param_names, m)?)?;
    m.add_function(wrap_pyfunction!(mass_diagonal, m)?)?;
    m.add_function(wrap_pyfunction!(stiffness_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(elements, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(solve_structured, m)?)?;
    m.add_function(wrap_pyfunction!(tuned_reason, m)?)?;
    m.add_function(wrap_pyfunction!(solve_batch, m)?)?;
    classify::register(m)?;
    response::register(m)?;
    factored::register(m)?;
    modes::register(m)?;
    linalg::register(m)?;
    sensitivity::register(m)?;
    speed::register(m)?;
    batch_speed::register(m)?;
    m.add_function(wrap_pyfunction!(overlap::planet_overlap, m)?)?;
    m.add_function(wrap_pyfunction!(tracking::track, m)?)?;
    m.add_function(wrap_pyfunction!(tracking::assign, m)?)?;
    m.add_function(wrap_pyfunction!(tracking::track_stack, m)?)?;
    schema::register(m)
}
