//! Binding of one gear's modes in one call (`_core.gear_modes`, read by
//! `planetmodes.modes.solve_modes`): the accurate solve (structured or factored, the
//! solvers of `_core.solve_structured` and `_core.solve_factored`, kept per thread the
//! same way), the M-norm check's numbers and the canonical basis with its purities
//! (`modal::canonical`, as `_core.canonical_modes`) and, when asked, the types from those
//! purities (`modal::purity::mode_class`, as `_core.mode_classes`), without handing the
//! shapes to Python and back between the steps.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use super::classify::{check_classes_args, classes_to_py, Classes};
use super::factored::FACTORED;
use super::{cached, columns_to_py, gear_args, held_arg, run_detached, STRUCTURED};
use crate::modal::canonical;
use crate::modal::factored::FactoredSolver;
use crate::modal::structured::{self, StructuredSolver};
use crate::model;

type GearModes<'py> = (
    &'static str,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Option<Bound<'py, PyArray1<i64>>>,
    Option<Bound<'py, PyArray2<f64>>>,
    Bound<'py, PyArray1<f64>>,
    (usize, f64),
    Option<Classes<'py>>,
);

/// The modes of one gear: (method, eigenvalues (N,), shapes (n, N), multiplicity (N,) int64
/// or None, purities (N, 3) read-only or None, bounds (N,), (worst, its M-norm^2), classes
/// or None).
///
/// `method`: "structured", "full" or "auto" (structured when the gear qualifies: no DOF
/// held and `_core.tuned_reason` None; else full); the first item names the solver that
/// ran. `held`: optional mask over the n DOFs (True = held). The shapes are M-normalized
/// columns, zero at the held DOFs; `worst` is the mode whose squared M-norm is farthest
/// from 1 (the first NaN if any). When that distance is within `norm_tol`, the shapes are
/// the canonical basis of `_core.canonical_modes` (relative group tolerance `rtol`) with
/// the multiplicities and purities (RA, TT, P) of it; otherwise, or when a degenerate
/// group is not of one type, the solver's shapes and None, None.
///
/// `classes`: None, or (min_purity, names) to have the types of the canonical modes too:
/// then the last item is `_core.mode_classes(purities, min_purity, names)`, `Modes`'
/// (types, purity, best types); None with the purities.
#[pyfunction]
#[pyo3(signature = (planets, bearing_counts, params, method, held, rtol, norm_tol, classes=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn gear_modes<'py>(
    py: Python<'py>,
    planets: usize,
    bearing_counts: Vec<usize>,
    params: &Bound<'py, PyAny>,
    method: &str,
    held: Option<Vec<bool>>,
    rtol: f64,
    norm_tol: f64,
    classes: Option<(f64, Bound<'py, PyTuple>)>,
) -> PyResult<GearModes<'py>> {
    if let Some((min_purity, names)) = &classes {
        check_classes_args(*min_purity, names)?;
    }
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    let held = held_arg(&l, held)?;
    if rtol.is_nan() || rtol < 0.0 {
        return Err(PyValueError::new_err(format!("rtol: must be >= 0, got {rtol}")));
    }
    let structured = match method {
        "structured" => true,
        "full" => false,
        "auto" => held.is_none() && structured::not_tuned_reason(&l, &x).is_none(),
        _ => return Err(PyValueError::new_err(format!("method: must be 'auto', 'full' or 'structured', got {method:?}"))),
    };
    let (n, nf) = (l.n_dof(), held.n_free());
    let out = run_detached(py, move || {
        let mut m = vec![0.0; n];
        model::mass_diagonal(&l, &x, &mut m);
        let alpha = &x[l.planet_angles()];
        // the canonical basis of usable shapes only (the caller raises for the others)
        let usable = |worst: (usize, f64)| (worst.1 - 1.0).abs() <= norm_tol;
        // the dense rule on the shapes: the held DOFs weigh nothing in it
        let dense = |m: &mut [f64], vals: &[f64], q: &mut [f64]| {
            (0..n).filter(|&d| held.is_held(d)).for_each(|d| m[d] = 0.0);
            canonical::canonical_modes(alpha, m, vals, q, rtol)
        };
        if structured {
            // the structured solve's factors give the canonical basis (when no DOF is held)
            cached(&STRUCTURED, |s| s.layout() == &l, || StructuredSolver::new(&l), |s| {
                let r = s.modes(&x, true)?;
                let mut q = r.shapes.expect("vectors asked for");
                let worst = worst_norm(&q, &m, nf);
                let canon = if !usable(worst) {
                    None
                } else if held.n_free() == n {
                    s.canonical(&x, &r.eigenvalues, &mut q, rtol).map(|(multiplicity, purities)| canonical::Canonical { multiplicity, purities })
                } else {
                    dense(&mut m, &r.eigenvalues, &mut q)
                };
                Ok((r.eigenvalues, q, r.bounds, worst, canon))
            })
        } else {
            let r = cached(&FACTORED, |s| s.layout() == &l && s.held() == &held, || FactoredSolver::with_held(&l, &held), |s| s.modes(&x, true))?;
            let mut q = r.shapes.expect("vectors asked for");
            let worst = worst_norm(&q, &m, nf);
            let canon = if usable(worst) { dense(&mut m, &r.eigenvalues, &mut q) } else { None };
            Ok((r.eigenvalues, q, r.bounds, worst, canon))
        }
    })?;
    let (vals, q, bounds, worst, canon) = out;
    let count = vals.len();
    let (mult, pur, types) = match canon {
        Some(c) => {
            let types = match &classes {
                Some((min_purity, names)) => Some(classes_to_py(py, &c.purities, *min_purity, names)?),
                None => None,
            };
            let mult: Vec<i64> = c.multiplicity.iter().map(|&g| g as i64).collect();
            let pur: Vec<f64> = c.purities.iter().flatten().copied().collect();
            let pur = numpy::ndarray::Array2::from_shape_vec((count, 3), pur).expect("3 per mode").into_pyarray(py);
            // read-only, as `Modes` keeps them (a flag cleared here costs nothing; in Python
            // a cold `setflags` call cost 2 us)
            // SAFETY: the array was made just above and nothing else refers to it (what
            // `PyReadwriteArray::make_nonwriteable` does, without the borrow bookkeeping).
            unsafe { (*numpy::npyffi::objects::_PyArray_GET_ITEM_DATA(pur.as_array_ptr())).flags &= !numpy::npyffi::NPY_ARRAY_WRITEABLE };
            (Some(mult.into_pyarray(py)), Some(pur), types)
        }
        None => (None, None, None),
    };
    let name = if structured { "structured" } else { "full" };
    Ok((name, vals.into_pyarray(py), columns_to_py(py, n, count, q), mult, pur, bounds.into_pyarray(py), worst, types))
}

/// (j, q_j^T M q_j) of the column j (of the `count` columns of `q`, n = `m.len()` rows)
/// whose squared M-norm is farthest from 1, the first NaN if any (numpy's argmax of
/// |norms - 1|); (0, 1) for no columns. Compiled for AVX2 when the CPU has it (the same
/// bits: no FMA, the same eight partial sums).
fn worst_norm(q: &[f64], m: &[f64], count: usize) -> (usize, f64) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the feature was detected at run time.
            return unsafe { worst_norm_avx2(q, m, count) };
        }
    }
    worst_norm_any(q, m, count)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn worst_norm_avx2(q: &[f64], m: &[f64], count: usize) -> (usize, f64) {
    worst_norm_any(q, m, count)
}

#[inline(always)]
fn worst_norm_any(q: &[f64], m: &[f64], count: usize) -> (usize, f64) {
    let n = m.len();
    let mut worst = (0, 1.0f64);
    // four columns side by side (four independent sets of sums, each column's in its
    // own order), then judged in column order
    let mut j = 0;
    while j < count {
        let width = (count - j).min(4);
        let norms = m_norms4(&q[j * n..(j + width) * n], m, width);
        for (c, &norm) in norms[..width].iter().enumerate() {
            if norm.is_nan() {
                return (j + c, norm);
            }
            if (norm - 1.0).abs() > (worst.1 - 1.0).abs() {
                worst = (j + c, norm);
            }
        }
        j += width;
    }
    worst
}

/// [`m_norm2`] of the `width` (<= 4) columns of `x` (n = `m.len()` rows each), the
/// columns interleaved chunk by chunk so that their add chains overlap; each column's
/// sums are those of [`m_norm2`], the same bits.
#[inline(always)]
fn m_norms4(x: &[f64], m: &[f64], width: usize) -> [f64; 4] {
    let n = m.len();
    if width < 4 {
        let mut out = [0.0; 4];
        for (o, col) in out.iter_mut().zip(x.chunks_exact(n)) {
            *o = m_norm2(col, m);
        }
        return out;
    }
    let cols: [&[f64]; 4] = std::array::from_fn(|c| &x[c * n..(c + 1) * n]);
    let mut acc = [[0.0f64; 8]; 4];
    let body = n - n % 8;
    for at in (0..body).step_by(8) {
        let ms = &m[at..at + 8];
        for (a, col) in acc.iter_mut().zip(&cols) {
            for ((a, &v), &w) in a.iter_mut().zip(&col[at..at + 8]).zip(ms) {
                *a += v * v * w;
            }
        }
    }
    for (a, col) in acc.iter_mut().zip(&cols) {
        for ((a, &v), &w) in a.iter_mut().zip(&col[body..]).zip(&m[body..]) {
            *a += v * v * w;
        }
    }
    acc.map(|a| ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7])))
}

/// `sum_i x_i^2 m_i` in eight independent partial sums (a serial sum is one add chain
/// per column; the bits are those of this order on every machine).
#[inline(always)]
fn m_norm2(x: &[f64], m: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (xc, mc) = (x.chunks_exact(8), m.chunks_exact(8));
    let (xr, mr) = (xc.remainder(), mc.remainder());
    for (xs, ms) in xc.zip(mc) {
        for ((a, &v), &w) in acc.iter_mut().zip(xs).zip(ms) {
            *a += v * v * w;
        }
    }
    for ((a, &v), &w) in acc.iter_mut().zip(xr).zip(mr) {
        *a += v * v * w;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(gear_modes, m)?)
}
