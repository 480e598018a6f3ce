//! Bindings of the mode-type purities (`modal::purity::PurityBasis`): `_core.type_purities`,
//! the classification of the single-gear path by the batch engine's code; of the
//! canonical basis of degenerate groups (`modal::canonical`): `_core.canonical_modes`; and
//! of the types from the purities (`modal::purity::mode_class`, the rule of
//! `classify.classify`): `_core.mode_classes`, the one `_core.gear_modes` hands to `Modes`.

use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

use super::{columns_to_py, matrix_col_major, run_detached, vector_f64};
use crate::modal::canonical;
use crate::modal::purity::{mode_class, PurityBasis, MIXED};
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

/// `classify.classify`'s triple from the purities of the modes: (types list[str], purity
/// (N,) float64, best list[str]), by [`mode_class`]. `names`: the four names by code
/// (`schema.TYPES`, then `schema.MIXED`; the one source of them is Python's), put into
/// the lists as they are (no new strings).
pub(crate) type Classes<'py> = (Bound<'py, PyList>, Bound<'py, PyArray1<f64>>, Bound<'py, PyList>);

pub(crate) fn classes_to_py<'py>(py: Python<'py>, purities: &[[f64; 3]], min_purity: f64, names: &Bound<'py, PyTuple>) -> PyResult<Classes<'py>> {
    let names: Vec<Bound<'py, PyAny>> = names.iter().collect();
    let (mut types, mut purity, mut best) = (Vec::with_capacity(purities.len()), Vec::with_capacity(purities.len()), Vec::with_capacity(purities.len()));
    for p in purities {
        let (t, pu, b) = mode_class(p, min_purity);
        types.push(&names[t as usize]);
        purity.push(pu);
        best.push(&names[b as usize]);
    }
    Ok((PyList::new(py, types)?, purity.into_pyarray(py), PyList::new(py, best)?))
}

/// The arguments of a classification: `min_purity` in [0, 1] (`ValueError` naming it) and
/// the four `names` (`ValueError` naming them for another count).
pub(crate) fn check_classes_args(min_purity: f64, names: &Bound<'_, PyTuple>) -> PyResult<()> {
    if !(0.0..=1.0).contains(&min_purity) {
        return Err(PyValueError::new_err(format!("min_purity: must be in [0, 1], got {min_purity}")));
    }
    if names.len() != MIXED as usize + 1 {
        return Err(PyValueError::new_err(format!("names: expected {} type names (the types, then mixed), got {}", MIXED + 1, names.len())));
    }
    Ok(())
}

/// The types of modes from their purities `purities` (N, 3) (columns RA, TT, P):
/// (types list[str], purity (N,), best list[str]) by `classify.classify`'s rule (best type
/// the argmax, first on ties and NaN; "mixed" below `min_purity` or NaN), in the core
/// (`modal::purity::mode_class`). `names`: the type names by code, then "mixed".
#[pyfunction]
pub(crate) fn mode_classes<'py>(py: Python<'py>, purities: &Bound<'py, PyAny>, min_purity: f64, names: &Bound<'py, PyTuple>) -> PyResult<Classes<'py>> {
    check_classes_args(min_purity, names)?;
    let (q, rows, cols) = matrix_col_major(purities, "purities", false, None)?;
    if cols != 3 {
        return Err(PyValueError::new_err(format!("purities: expected an (N, 3) float64 array, got shape ({rows}, {cols})")));
    }
    // column-major: the purity of mode j for type t at q[t N + j]
    let pur: Vec<[f64; 3]> = (0..rows).map(|j| std::array::from_fn(|t| q[t * rows + j])).collect();
    classes_to_py(py, &pur, min_purity, names)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(type_purities, m)?)?;
    m.add_function(wrap_pyfunction!(mode_classes, m)?)?;
    m.add_function(wrap_pyfunction!(canonical_modes, m)?)
}
