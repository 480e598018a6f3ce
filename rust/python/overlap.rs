//! The planet overlap rule (`model::overlap::planet_overlap`), for Python:
//! `PlanetaryGear` refuses a gear whose planets' pitch circles intersect with the same
//! rule that rejects such Monte Carlo samples.

use pyo3::prelude::*;

use super::gear_args;

/// (i, j, centre distance, sum of pitch radii, clearing angle) of an overlapping pair.
type Overlap = (usize, usize, f64, f64, f64);

/// The first overlapping pair of planets: (i, j) 1-based, their centre distance and the
/// sum of their pitch radii (m), and the smallest angle between them that clears (rad);
/// None when no two planets overlap.
#[pyfunction]
pub(crate) fn planet_overlap(planets: usize, bearing_counts: Vec<usize>, params: &Bound<'_, PyAny>) -> PyResult<Option<Overlap>> {
    let (l, x) = gear_args(planets, bearing_counts, params)?;
    Ok(crate::model::overlap::planet_overlap(&l, &x).map(|o| (o.i + 1, o.j + 1, o.distance, o.needed, o.min_angle)))
}
