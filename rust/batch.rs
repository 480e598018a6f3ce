//! The batch engine: many perturbed copies of one gear, assembled and solved in
//! parallel over samples (rayon), one reusable workspace per thread.
//!
//! Each sample is the nominal flat parameter vector with `slots` overwritten by
//! that sample's row of `values`. A sample that is not physical (a check of
//! `Layout::check` fails, or two planets overlap) or whose solve fails (a
//! clearly negative eigenvalue) gets a non-zero status and a message, and its
//! output rows are left as zeros: callers must read `status`.
//!
//! A run can be cancelled from another thread (`solve_batch_cancellable`): every
//! worker checks the flag before each sample (pair), so a cancel takes effect
//! within one solve; the Python binding sets it on Ctrl-C.

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use crate::error::SolveError;
use crate::modal::tracking::{Nominal, Tracker};
use crate::model::{BodyField, GearAngle, Layout, SUN};
use crate::modal::purity::PurityBasis;
use crate::modal::full::FullSolver;

pub const OK: u8 = 0;
pub const INVALID: u8 = 1;
pub const OVERLAP: u8 = 2;
pub const NOT_STABLE: u8 = 3;
pub const SOLVER: u8 = 4;

/// Samples handled by one task (one output chunk).
const TASK: usize = 32;

pub struct BatchOptions<'a> {
    pub shapes: bool,
    pub purity: bool,
    pub track: Option<&'a Nominal>,
    /// worker threads; None = rayon's default (all cores); capped at the machine's cores
    pub threads: Option<usize>,
}

/// Row-major per-sample outputs (s = sample, n = DOFs).
#[derive(Default)]
pub struct BatchOutput {
    /// (s, n) ascending eigenvalues, rad^2/s^2
    pub eigenvalues: Vec<f64>,
    /// (s, n, n): per sample the n*n column-major shapes (if asked)
    pub shapes: Vec<f64>,
    /// (s, n) best type code and purity of each (sorted) mode (if asked)
    pub types: Vec<u8>,
    pub purity: Vec<f64>,
    /// (s, n) sample mode matched to nominal mode j, and its MAC (if tracking)
    pub order: Vec<u32>,
    pub mac: Vec<f64>,
    /// (s,) status code, and a message for every failed sample
    pub status: Vec<u8>,
    pub messages: Vec<(usize, String)>,
}

/// The first two planets (0-based, i < j) whose pitch circles intersect, with the
/// numbers of the rule: planet centres sit at radius (r_s + r_p) / cos(Phi_sp) from the
/// axis, and planets i and j overlap when their centre distance (law of cosines over
/// the angle between them) is below the sum of their pitch radii r_p / cos(Phi_sp).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overlap {
    pub i: usize,
    pub j: usize,
    /// centre distance, m
    pub distance: f64,
    /// the sum of the two pitch radii, m
    pub needed: f64,
    /// the smallest angle between the two planets at which they clear, rad
    pub min_angle: f64,
}

/// The overlap rule (see [`Overlap`]) on a flat parameter vector: the first pair of
/// planets that overlap, in the order (1, 2), (1, 3), ..., (2, 3), ..., or None.
pub fn planet_overlap(l: &Layout, x: &[f64]) -> Option<Overlap> {
    let p = l.planets;
    if p < 2 {
        return None;
    }
    let r_s = x[l.body(SUN, BodyField::BaseRadius)];
    let c = x[l.angle(GearAngle::SunPressure)].cos();
    let radius = |i: usize| x[l.body(Layout::planet_body(i), BodyField::BaseRadius)];
    for i in 0..p {
        for j in i + 1..p {
            let (ri, rj) = (radius(i), radius(j));
            // planet centres sit at radius (r_s + r_p) / cos(Phi_sp) from the sun axis
            let (ai, aj) = ((r_s + ri) / c, (r_s + rj) / c);
            let gap = x[l.planet_angle(i)] - x[l.planet_angle(j)];
            let distance = (ai * ai + aj * aj - 2.0 * ai * aj * gap.cos()).max(0.0).sqrt();
            let needed = (ri + rj) / c;
            if distance < needed {
                let cos_min = ((ai * ai + aj * aj - needed * needed) / (2.0 * ai * aj)).clamp(-1.0, 1.0);
                return Some(Overlap { i, j, distance, needed, min_angle: cos_min.acos() });
            }
        }
    }
    None
}

/// The batch engine's rejection message of [`planet_overlap`].
pub fn planets_overlap(l: &Layout, x: &[f64]) -> Option<String> {
    planet_overlap(l, x).map(|o| {
        format!(
            "planets {} and {} overlap: centres {:.6e} m apart, pitch circles need {:.6e} m",
            o.i + 1,
            o.j + 1,
            o.distance,
            o.needed
        )
    })
}

struct Worker {
    solver: FullSolver,
    x: Vec<f64>,
    /// the second sample of a pair
    solver2: FullSolver,
    x2: Vec<f64>,
    vecs: Vec<f64>,
    vecs2: Vec<f64>,
    scratch: Vec<f64>,
    tracker: Option<Tracker>,
    /// purity basis of the last sample and the planet angles and masses it was built
    /// from: rebuilt only when those change (most studies perturb stiffnesses only)
    basis: Option<(Vec<f64>, Vec<f64>, PurityBasis)>,
}

struct Chunk {
    start: usize,
    out: BatchOutput,
}

/// Solve every sample. `values`: (samples, slots.len()) row-major.
pub fn solve_batch(l: &Layout, nominal: &[f64], slots: &[usize], values: &[f64], opts: &BatchOptions) -> Result<BatchOutput, SolveError> {
    solve_batch_cancellable(l, nominal, slots, values, opts, &AtomicBool::new(false))
}

/// The message of the error a cancelled run returns.
pub const CANCELLED: &str = "the batch was cancelled";

/// `solve_batch` that stops early, with `SolveError::InvalidInput(CANCELLED)`, once
/// `cancel` is set (checked before every sample or pair of samples).
pub fn solve_batch_cancellable(l: &Layout, nominal: &[f64], slots: &[usize], values: &[f64], opts: &BatchOptions, cancel: &AtomicBool) -> Result<BatchOutput, SolveError> {
    l.check(nominal)?;
    let k = slots.len();
    if let Some(&s) = slots.iter().find(|&&s| s >= l.len()) {
        return Err(SolveError::InvalidInput(format!("slots: {s} is out of range for a layout of {} parameters", l.len())));
    }
    if k == 0 && !values.is_empty() || k > 0 && values.len() % k != 0 {
        return Err(SolveError::InvalidInput(format!("values: length {} is not a multiple of {} slots", values.len(), k)));
    }
    let samples = if k == 0 { 0 } else { values.len() / k };
    let n = l.n_dof();
    if let Some(nom) = opts.track {
        nom.check(n)?;
    }
    let vectors = opts.shapes || opts.purity || opts.track.is_some();
    let run = || {
        (0..samples.div_ceil(TASK))
            .into_par_iter()
            .map_init(
                || Worker {
                    solver: FullSolver::new(l, vectors),
                    x: nominal.to_vec(),
                    solver2: FullSolver::new(l, vectors),
                    x2: nominal.to_vec(),
                    vecs: vec![0.0; if vectors { n * n } else { 0 }],
                    vecs2: vec![0.0; if vectors { n * n } else { 0 }],
                    scratch: Vec::new(),
                    tracker: opts.track.map(Tracker::new),
                    basis: None,
                },
                |w, t| {
                    let start = t * TASK;
                    let end = (start + TASK).min(samples);
                    Chunk { start, out: run_chunk(w, l, nominal, slots, &values[start * k..end * k], opts, n, start, cancel) }
                },
            )
            .collect::<Vec<Chunk>>()
    };
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let chunks = match opts.threads {
        // more threads than cores only add overhead (and 1e5 OS threads exhaust the machine)
        Some(t) => pool(t.clamp(1, cores))?.install(run),
        None => run(),
    };
    if cancel.load(Ordering::Relaxed) {
        return Err(SolveError::InvalidInput(CANCELLED.into()));
    }
    let mut out = BatchOutput::default();
    let total = |f: fn(&BatchOutput) -> usize| chunks.iter().map(|c| f(&c.out)).sum::<usize>();
    out.eigenvalues.reserve_exact(total(|o| o.eigenvalues.len()));
    out.shapes.reserve_exact(total(|o| o.shapes.len()));
    out.types.reserve_exact(total(|o| o.types.len()));
    out.purity.reserve_exact(total(|o| o.purity.len()));
    out.order.reserve_exact(total(|o| o.order.len()));
    out.mac.reserve_exact(total(|o| o.mac.len()));
    out.status.reserve_exact(samples);
    for c in chunks {
        debug_assert_eq!(c.start, out.status.len());
        out.eigenvalues.extend(c.out.eigenvalues);
        out.shapes.extend(c.out.shapes);
        out.types.extend(c.out.types);
        out.purity.extend(c.out.purity);
        out.order.extend(c.out.order);
        out.mac.extend(c.out.mac);
        out.status.extend(c.out.status);
        out.messages.extend(c.out.messages);
    }
    Ok(out)
}

/// The rayon pool of `threads` threads, built on first use and kept: building one per
/// call (threads spawned, their allocator arenas and stacks faulted in) cost about
/// 1 ms, a fifth of a 256-sample batch on two threads.
fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, SolveError> {
    type Pools = Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>>;
    static POOLS: OnceLock<Pools> = OnceLock::new();
    let mut pools = POOLS.get_or_init(|| Mutex::new(Vec::new())).lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(t, _)| *t == threads) {
        return Ok(p.clone());
    }
    let p = Arc::new(rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| SolveError::InvalidInput(format!("threads: {e}")))?);
    pools.push((threads, p.clone()));
    Ok(p)
}

#[allow(clippy::too_many_arguments)]
fn run_chunk(w: &mut Worker, l: &Layout, nominal: &[f64], slots: &[usize], values: &[f64], opts: &BatchOptions, n: usize, first: usize, cancel: &AtomicBool) -> BatchOutput {
    let k = slots.len();
    let rows = values.len() / k;
    let mut out = BatchOutput {
        eigenvalues: vec![0.0; rows * n],
        shapes: vec![0.0; if opts.shapes { rows * n * n } else { 0 }],
        types: vec![0; if opts.purity { rows * n } else { 0 }],
        purity: vec![0.0; if opts.purity { rows * n } else { 0 }],
        order: vec![0; if opts.track.is_some() { rows * n } else { 0 }],
        mac: vec![0.0; if opts.track.is_some() { rows * n } else { 0 }],
        status: vec![OK; rows],
        messages: Vec::new(),
    };
    let vectors = !w.vecs.is_empty();
    let fail = |r: usize, (code, msg): (u8, String), out: &mut BatchOutput| {
        out.status[r] = code;
        out.messages.push((first + r, msg));
        out.eigenvalues[r * n..(r + 1) * n].fill(0.0);
    };
    let row = |r: usize| &values[r * k..(r + 1) * k];
    let mut r = 0;
    while r < rows {
        if cancel.load(Ordering::Relaxed) {
            break; // the whole output is discarded
        }
        if r + 1 < rows {
            // two samples at a time, their QL/QR iterations interleaved
            let loaded = [load_sample(l, nominal, slots, row(r), &mut w.x), load_sample(l, nominal, slots, row(r + 1), &mut w.x2)];
            let (head, tail) = out.eigenvalues.split_at_mut((r + 1) * n);
            let (va, vb) = (&mut head[r * n..], &mut tail[..n]);
            let (qa, qb) = (vectors.then_some(&mut w.vecs[..]), vectors.then_some(&mut w.vecs2[..]));
            let solved = match &loaded {
                [Ok(()), Ok(())] => w.solver.solve_pair(&w.x, va, qa, &mut w.solver2, &w.x2, vb, qb),
                [a, b] => [
                    if a.is_ok() { w.solver.solve(&w.x, va, qa) } else { Ok(()) },
                    if b.is_ok() { w.solver2.solve(&w.x2, vb, qb) } else { Ok(()) },
                ],
            };
            for (j, (ld, sv)) in loaded.into_iter().zip(solved).enumerate() {
                match ld.and_then(|_| sv.map_err(solve_failure)) {
                    Err(e) => fail(r + j, e, &mut out),
                    Ok(()) if vectors => post_process(w, j == 1, l, opts, n, r + j, &mut out),
                    Ok(()) => {}
                }
            }
            r += 2;
        } else {
            let solved = load_sample(l, nominal, slots, row(r), &mut w.x).and_then(|_| {
                let vals = &mut out.eigenvalues[r * n..(r + 1) * n];
                w.solver.solve(&w.x, vals, vectors.then_some(&mut w.vecs[..])).map_err(solve_failure)
            });
            match solved {
                Err(e) => fail(r, e, &mut out),
                Ok(()) if vectors => post_process(w, false, l, opts, n, r, &mut out),
                Ok(()) => {}
            }
            r += 1;
        }
    }
    out
}

/// The shapes, purities and tracking the options ask for, of the solved sample in
/// row `r` of the chunk's outputs (the worker's second sample when `second`).
fn post_process(w: &mut Worker, second: bool, l: &Layout, opts: &BatchOptions, n: usize, r: usize, out: &mut BatchOutput) {
    let Worker { solver, x, solver2, x2, vecs, vecs2, scratch, tracker, basis } = w;
    let (x, m, vecs) = if second { (&x2[..], solver2.masses(), &vecs2[..]) } else { (&x[..], solver.masses(), &vecs[..]) };
    if opts.shapes {
        out.shapes[r * n * n..(r + 1) * n * n].copy_from_slice(vecs);
    }
    if opts.purity {
        let alpha = &x[l.planet_angles()];
        let masses = &m[l.planet_dofs()];
        let fresh = matches!(basis, Some((a, pm, _)) if a[..] == alpha[..] && pm[..] == masses[..]);
        if !fresh {
            *basis = Some((alpha.to_vec(), masses.to_vec(), PurityBasis::new(alpha, m)));
        }
        let basis = &basis.as_ref().expect("built above").2;
        let (types, purity) = (&mut out.types[r * n..(r + 1) * n], &mut out.purity[r * n..(r + 1) * n]);
        basis.classify_modes(&out.eigenvalues[r * n..(r + 1) * n], vecs, m, types, purity, scratch);
    }
    if let (Some(nom), Some(tr)) = (opts.track, tracker.as_mut()) {
        tr.track(nom, vecs, m, &mut out.order[r * n..(r + 1) * n], &mut out.mac[r * n..(r + 1) * n]);
    }
}

/// The sample's parameters (`nominal` with `slots` set to `row`) into `x`; the
/// status and message when it is not physical.
fn load_sample(l: &Layout, nominal: &[f64], slots: &[usize], row: &[f64], x: &mut [f64]) -> Result<(), (u8, String)> {
    x.copy_from_slice(nominal);
    for (&s, &v) in slots.iter().zip(row) {
        x[s] = v;
    }
    l.check(x).map_err(|e| (INVALID, e.to_string()))?;
    match planets_overlap(l, x) {
        Some(msg) => Err((OVERLAP, msg)),
        None => Ok(()),
    }
}

/// Status and message of a failed solve.
fn solve_failure(e: SolveError) -> (u8, String) {
    match e {
        SolveError::NotStable { .. } => (NOT_STABLE, e.to_string()),
        _ => (SOLVER, e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::assembly::tests::sample_gear;
    use crate::model::MeshField;

    #[test]
    fn batch_equals_single_solves_and_flags_bad_samples() {
        let (l, x) = sample_gear(4);
        let slot = l.sun_mesh(1, MeshField::Stiffness);
        let values = [6.19e9, 7.0e9, -1.0, 5.0e9];
        let opts = BatchOptions { shapes: false, purity: true, track: None, threads: Some(2) };
        let out = solve_batch(&l, &x, &[slot], &values, &opts).unwrap();
        assert_eq!(out.status, vec![OK, OK, INVALID, OK]);
        assert_eq!(out.messages.len(), 1);
        assert!(out.messages[0].1.contains("sun_mesh.stiffness@2: must be >= 0, got -1.0"), "{}", out.messages[0].1);
        let n = l.n_dof();
        // purity needs the vectors: the batch ran the vectors path, so compare with it
        let mut s = FullSolver::new(&l, true);
        let mut vecs = vec![0.0; n * n];
        for (r, &v) in values.iter().enumerate().filter(|(r, _)| *r != 2) {
            let mut xs = x.clone();
            xs[slot] = v;
            let mut vals = vec![0.0; n];
            s.solve(&xs, &mut vals, Some(&mut vecs)).unwrap();
            assert_eq!(&out.eigenvalues[r * n..(r + 1) * n], &vals[..]);
        }
        // the tuned sample is pure
        assert!(out.purity[..n].iter().all(|&p| p > 1.0 - 1e-9));
    }

    #[test]
    fn paired_frequencies_equal_single_solves() {
        // pairs (0, 1), (2, 3) with a bad sample in the second, then a single one
        let (l, x) = sample_gear(4);
        let slot = l.ring_mesh(2, MeshField::Stiffness);
        let values = [20e9, 21e9, 22e9, -5.0, 23e9];
        let opts = BatchOptions { shapes: false, purity: false, track: None, threads: Some(1) };
        let out = solve_batch(&l, &x, &[slot], &values, &opts).unwrap();
        assert_eq!(out.status, vec![OK, OK, OK, INVALID, OK]);
        assert_eq!(out.messages.iter().map(|m| m.0).collect::<Vec<_>>(), vec![3]);
        let n = l.n_dof();
        let mut s = FullSolver::new(&l, false);
        for (r, &v) in values.iter().enumerate() {
            let mut vals = vec![0.0; n];
            let mut xs = x.clone();
            xs[slot] = v;
            if r != 3 {
                s.solve(&xs, &mut vals, None).unwrap();
            }
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&out.eigenvalues[r * n..(r + 1) * n]), bits(&vals), "sample {r}");
        }
    }

    #[test]
    fn paired_shapes_equal_single_solves() {
        // with vectors: pairs (0, 1), (2, 3), then a single one; shapes bit-identical
        let (l, x) = sample_gear(4);
        let slot = l.sun_mesh(3, MeshField::Stiffness);
        let values = [5.5e9, 6.0e9, 6.5e9, 7.0e9, 7.5e9];
        let opts = BatchOptions { shapes: true, purity: false, track: None, threads: Some(1) };
        let out = solve_batch(&l, &x, &[slot], &values, &opts).unwrap();
        assert!(out.status.iter().all(|&s| s == OK));
        let n = l.n_dof();
        let mut s = FullSolver::new(&l, true);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (r, &v) in values.iter().enumerate() {
            let mut xs = x.clone();
            xs[slot] = v;
            let (mut vals, mut vecs) = (vec![0.0; n], vec![0.0; n * n]);
            s.solve(&xs, &mut vals, Some(&mut vecs)).unwrap();
            assert_eq!(bits(&out.eigenvalues[r * n..(r + 1) * n]), bits(&vals), "sample {r}");
            assert_eq!(bits(&out.shapes[r * n * n..(r + 1) * n * n]), bits(&vecs), "sample {r}");
        }
    }

    #[test]
    fn overlapping_planets_are_rejected() {
        let (l, mut x) = sample_gear(4);
        x[l.planet_angle(1)] = x[l.planet_angle(0)] + 0.01;
        assert!(planets_overlap(&l, &x).is_some());
        let (l, x) = sample_gear(4);
        assert!(planets_overlap(&l, &x).is_none());
    }

    #[test]
    fn a_set_cancel_flag_stops_the_batch() {
        let (l, x) = sample_gear(3);
        let slot = l.ring_mesh(0, MeshField::Stiffness);
        let values: Vec<f64> = (0..70).map(|i| 20e9 + 1e8 * i as f64).collect();
        let opts = BatchOptions { shapes: false, purity: false, track: None, threads: Some(2) };
        let err = solve_batch_cancellable(&l, &x, &[slot], &values, &opts, &AtomicBool::new(true)).err();
        assert_eq!(err, Some(SolveError::InvalidInput(CANCELLED.into())));
        // a huge thread count is capped at the machine's cores
        let opts = BatchOptions { threads: Some(1 << 40), ..opts };
        assert_eq!(solve_batch(&l, &x, &[slot], &values, &opts).unwrap().status, vec![OK; 70]);
    }

    #[test]
    fn overlap_reports_the_pair_and_the_clearing_angle() {
        let (l, mut x) = sample_gear(4);
        x[l.planet_angle(2)] = x[l.planet_angle(1)] + 0.05;
        let o = planet_overlap(&l, &x).expect("planets 2 and 3 overlap");
        assert_eq!((o.i, o.j), (1, 2));
        assert!(o.distance < o.needed);
        // at the clearing angle the centre distance is exactly the pitch-circle sum
        x[l.planet_angle(2)] = x[l.planet_angle(1)] + o.min_angle * (1.0 + 1e-9);
        assert!(planet_overlap(&l, &x).is_none());
        x[l.planet_angle(2)] = x[l.planet_angle(1)] + o.min_angle * (1.0 - 1e-9);
        assert_eq!(planet_overlap(&l, &x).map(|o| (o.i, o.j)), Some((1, 2)));
    }

    #[test]
    fn thread_count_does_not_change_results() {
        let (l, x) = sample_gear(3);
        let slot = l.ring_mesh(0, MeshField::Stiffness);
        let values: Vec<f64> = (0..70).map(|i| 20e9 + 1e8 * i as f64).collect();
        let one = solve_batch(&l, &x, &[slot], &values, &BatchOptions { shapes: false, purity: false, track: None, threads: Some(1) }).unwrap();
        let two = solve_batch(&l, &x, &[slot], &values, &BatchOptions { shapes: false, purity: false, track: None, threads: Some(2) }).unwrap();
        assert_eq!(one.eigenvalues, two.eigenvalues);
    }
}
