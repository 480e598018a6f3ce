//! The gear's parameter table (`crate::model::params`) for Python:
//! `_core.parameter_table()`, read by `planetmodes.parameters`.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::model::params::{self, Omitted};

/// Every numeric field of a gear config, in slot order: a list of dicts with keys
/// name, group ("gear", "planet_angle", "body", "bearing", "mesh"), unit (config
/// unit, "deg" for angles), bound ("positive", "nonneg", "finite", "range"), low and
/// high (the open range for "range", else None), default (the value when omitted, or
/// None: required, or planet angles equally spaced), required, tables (config tables having the
/// field) and description.
#[pyfunction]
fn parameter_table(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    params::table()
        .map(|p| {
            let d = PyDict::new(py);
            let (low, high) = match p.bound {
                params::Bound::Open { low, high } => (Some(low), Some(high)),
                _ => (None, None),
            };
            d.set_item("name", p.name)?;
            d.set_item("group", p.group.name())?;
            d.set_item("unit", p.unit)?;
            d.set_item("bound", p.bound.kind())?;
            d.set_item("low", low)?;
            d.set_item("high", high)?;
            d.set_item("default", p.default.value())?;
            d.set_item("required", p.default == Omitted::Required)?;
            d.set_item("tables", p.tables.to_vec())?;
            d.set_item("description", p.description)?;
            Ok(d)
        })
        .collect()
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(parameter_table, m)?)
}
