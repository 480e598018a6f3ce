//! The batch engine: many perturbed copies of one gear, assembled and solved in
//! parallel over samples (rayon), one reusable workspace per thread.
//!
//! Each sample is the nominal flat parameter vector with `slots` overwritten by
//! that sample's row of `values`. A sample that is not physical (a check of
//! `Layout::check` fails, or two planets overlap) or whose solve fails (a
//! clearly negative eigenvalue) gets a non-zero status and a message, and its
//! output rows are left as zeros: callers must read `status`.
//!
//! Accuracy, per sample (the README's accuracy contract): every sample is first solved
//! by the fast path (K formed, dense solve, two samples interleaved). Its zero count is
//! the structural one ([`FactoredSolver::structural_zeros`], from the geometry of the
//! springs, never a threshold on eigenvalues), and its bound for the smallest non-zero
//! eigenvalue is `eps * lambda_max / lambda_min`. When that bound is at most
//! `BatchOptions::rtol` the fast result stands; otherwise (or when the fast solve fails
//! on round-off: a negative or zeroed real mode) the sample is solved again by the
//! accurate factored path. `BatchOutput::path` records which path ran and
//! `BatchOutput::bound` the largest relative error bound of the sample's eigenvalues.
//!
//! Held DOFs (`BatchOptions::held`, the same for every sample) are removed from every
//! solve: each sample has n_free modes, its shapes n_free columns on the full DOF list
//! (zeros at the held DOFs); purity is that of `classify.py` for held DOFs (the
//! pattern projections weighted by the masses with the held DOFs' set to zero) and
//! tracking runs over the free DOFs.
//!
//! A run can be cancelled from another thread (`solve_batch_cancellable`): every
//! worker checks the flag before each sample (pair), so a cancel takes effect
//! within one solve; the Python binding sets it on Ctrl-C.

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::SolveError;
use crate::modal::tracking::{Nominal, Tracker};
use crate::model::overlap::planets_overlap;
use crate::model::params::RankRole;
use crate::model::{Held, Layout};
use crate::modal::purity::{group_end, PurityBasis, GROUP_ATOL};
#[cfg(test)]
use crate::modal::purity::GROUP_RTOL;
use crate::modal::factored::FactoredSolver;
use crate::modal::full::FullSolver;

pub const OK: u8 = 0;
pub const INVALID: u8 = 1;
pub const OVERLAP: u8 = 2;
pub const NOT_STABLE: u8 = 3;
pub const SOLVER: u8 = 4;

/// [`BatchOutput::path`]: the fast path's result stands (its bound is within `rtol`).
pub const FAST: u8 = 0;
/// [`BatchOutput::path`]: the sample was solved by the accurate factored path.
pub const ACCURATE: u8 = 1;

/// A fast spectrum whose smallest eigenvalue is above `RESOLVED * n * eps * lambda_max`
/// has no structural zero (see `structural_zeros`); far above any backward error.
const RESOLVED: f64 = 1024.0;

/// The default relative accuracy a batch asks of every eigenvalue.
pub const DEFAULT_RTOL: f64 = 1e-6;

/// Samples handled by one task (one output chunk).
const TASK: usize = 32;

pub struct BatchOptions<'a> {
    pub shapes: bool,
    pub purity: bool,
    pub track: Option<&'a Nominal>,
    /// worker threads; None = rayon's default (all cores); capped at the machine's cores
    pub threads: Option<usize>,
    /// the relative error bound every eigenvalue must meet (see the module doc): the fast
    /// path's result stands only within it; `DEFAULT_RTOL` unless the study says otherwise
    pub rtol: f64,
    /// the DOFs held in every sample (`crate::model::Held`); None: nothing held
    pub held: Option<&'a Held>,
    /// the number of lowest modes whose shapes, purities and tracking are wanted (see the
    /// module doc); None: all n_free
    pub modes: Option<usize>,
}

impl Default for BatchOptions<'_> {
    fn default() -> Self {
        BatchOptions { shapes: false, purity: false, track: None, threads: None, rtol: DEFAULT_RTOL, held: None, modes: None }
    }
}

/// Row-major per-sample outputs (s = sample, n = DOFs; n_free modes per sample,
/// n_free = n when nothing is held: read n for n_free below where DOFs are held; k =
/// [`BatchOutput::modes`], n_free unless `BatchOptions::modes` asks for fewer).
#[derive(Default)]
pub struct BatchOutput {
    /// (s, n) ascending eigenvalues, rad^2/s^2 (always all n_free of them)
    pub eigenvalues: Vec<f64>,
    /// (s, k, n): per sample the n*k column-major shapes of the k lowest modes (if asked)
    pub shapes: Vec<f64>,
    /// (s, k) best type code and purity of each of the k lowest (sorted) modes (if asked)
    pub types: Vec<u8>,
    pub purity: Vec<f64>,
    /// (s, k) sample mode (one of the k lowest) matched to nominal mode j < k, and its
    /// MAC (if tracking)
    pub order: Vec<u32>,
    pub mac: Vec<f64>,
    /// k: the modes per sample of `shapes`, `types`, `purity`, `order`, `mac`
    pub modes: usize,
    /// (s,) status code, and a message for every failed sample
    pub status: Vec<u8>,
    pub messages: Vec<(usize, String)>,
    /// (s,) the path that solved each sample ([`FAST`] or [`ACCURATE`]; [`FAST`] for a
    /// failed sample) and the largest relative error bound of its eigenvalues (0 when failed)
    pub path: Vec<u8>,
    pub bound: Vec<f64>,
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
    /// the accurate path, for the structural zero count and the samples the fast path
    /// cannot resolve to `rtol`
    accurate: FactoredSolver,
    bounds: Vec<f64>,
    /// the structural zero count of the last sample and the zero pattern of its
    /// stiffness slots, reused while the pattern holds (see [`RankKey`])
    zeros: Option<(Vec<bool>, usize)>,
    /// purity basis of the last sample and the planet angles and masses it was built
    /// from: rebuilt only when those change (most studies perturb stiffnesses only)
    basis: Option<(Vec<f64>, Vec<f64>, PurityBasis)>,
    /// the held DOFs, and for them the masses with the held ones zeroed (purity) and
    /// the shapes and masses over the free DOFs (tracking)
    held: Held,
    masked: Vec<f64>,
    reduced: Vec<f64>,
    m_free: Vec<f64>,
    /// the lowest-modes path: the modes' labels before the k asked for are kept
    types_all: Vec<u8>,
    purity_all: Vec<f64>,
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
    let ns = slots.len();
    if let Some(&s) = slots.iter().find(|&&s| s >= l.len()) {
        return Err(SolveError::InvalidInput(format!("slots: {s} is out of range for a layout of {} parameters", l.len())));
    }
    if ns == 0 && !values.is_empty() || ns > 0 && !values.len().is_multiple_of(ns) {
        return Err(SolveError::InvalidInput(format!("values: length {} is not a multiple of {} slots", values.len(), ns)));
    }
    let samples = values.len().checked_div(ns).unwrap_or(0);
    if !(opts.rtol > 0.0) {
        return Err(SolveError::InvalidInput(format!("rtol: must be > 0, got {:?}", opts.rtol)));
    }
    let held = opts.held.cloned().unwrap_or_else(|| Held::none(l));
    if held.n() != l.n_dof() {
        return Err(SolveError::InvalidInput(format!("held: expected {} entries, got {}", l.n_dof(), held.n())));
    }
    // n DOFs, nm modes per sample
    let (n, nm) = (l.n_dof(), held.n_free());
    if let Some(nom) = opts.track {
        // tracked over the free DOFs: nm modes of nm (free) coordinates
        nom.check(nm)?;
    }
    let vectors = opts.shapes || opts.purity || opts.track.is_some();
    // k: the lowest modes wanted (whole nominal groups when tracking); fewer than all
    // take the lowest-modes path
    let k = match opts.modes {
        None => nm,
        Some(k) if (1..=nm).contains(&k) => k,
        Some(k) => return Err(SolveError::InvalidInput(format!("modes: must be in [1, {nm}], got {k}"))),
    };
    let k = opts.track.map_or(k, |nom| nom.closed(k));
    let lowest = vectors && k < nm;
    let key = RankKey::new(l, slots);
    let key = key.as_ref();
    let run = || {
        (0..samples.div_ceil(TASK))
            .into_par_iter()
            .map_init(
                || Worker {
                    solver: FullSolver::with_held(l, vectors && !lowest, &held),
                    x: nominal.to_vec(),
                    solver2: FullSolver::with_held(l, vectors && !lowest, &held),
                    x2: nominal.to_vec(),
                    vecs: vec![0.0; if vectors { n * nm } else { 0 }],
                    vecs2: vec![0.0; if vectors { n * nm } else { 0 }],
                    scratch: Vec::new(),
                    tracker: opts.track.map(Tracker::new),
                    accurate: FactoredSolver::with_held(l, &held),
                    bounds: vec![0.0; nm],
                    zeros: None,
                    held: held.clone(),
                    masked: Vec::new(),
                    reduced: Vec::new(),
                    m_free: Vec::new(),
                    basis: None,
                    types_all: vec![0; nm],
                    purity_all: vec![0.0; nm],
                },
                |w, t| {
                    let start = t * TASK;
                    let end = (start + TASK).min(samples);
                    Chunk { start, out: run_chunk(w, l, nominal, slots, &values[start * ns..end * ns], opts, Plan { key, modes: k, lowest }, start, cancel) }
                },
            )
            .collect::<Vec<Chunk>>()
    };
    let chunks = crate::parallel::install(opts.threads, run)?;
    if cancel.load(Ordering::Relaxed) {
        return Err(SolveError::InvalidInput(CANCELLED.into()));
    }
    let mut out = BatchOutput { modes: k, ..Default::default() };
    let total = |f: fn(&BatchOutput) -> usize| chunks.iter().map(|c| f(&c.out)).sum::<usize>();
    out.eigenvalues.reserve_exact(total(|o| o.eigenvalues.len()));
    out.shapes.reserve_exact(total(|o| o.shapes.len()));
    out.types.reserve_exact(total(|o| o.types.len()));
    out.purity.reserve_exact(total(|o| o.purity.len()));
    out.order.reserve_exact(total(|o| o.order.len()));
    out.mac.reserve_exact(total(|o| o.mac.len()));
    out.status.reserve_exact(samples);
    out.path.reserve_exact(samples);
    out.bound.reserve_exact(samples);
    for c in chunks {
        debug_assert_eq!(c.start, out.status.len());
        out.eigenvalues.extend(c.out.eigenvalues);
        out.shapes.extend(c.out.shapes);
        out.types.extend(c.out.types);
        out.purity.extend(c.out.purity);
        out.order.extend(c.out.order);
        out.mac.extend(c.out.mac);
        out.status.extend(c.out.status);
        out.path.extend(c.out.path);
        out.bound.extend(c.out.bound);
        out.messages.extend(c.out.messages);
    }
    Ok(out)
}

/// How a run solves its samples: the study's [`RankKey`], the k lowest modes wanted, and
/// whether their vectors come from the lowest-modes path (k below n_free).
#[derive(Clone, Copy)]
struct Plan<'a> {
    key: Option<&'a RankKey>,
    modes: usize,
    lowest: bool,
}

#[allow(clippy::too_many_arguments)]
fn run_chunk(w: &mut Worker, l: &Layout, nominal: &[f64], slots: &[usize], values: &[f64], opts: &BatchOptions, plan: Plan, first: usize, cancel: &AtomicBool) -> BatchOutput {
    // n: the modes per sample (n_free); km: the modes of the labels and shapes
    let n = w.held.n_free();
    let (key, km, nd) = (plan.key, plan.modes, l.n_dof());
    let k = slots.len();
    let rows = values.len() / k;
    let mut out = BatchOutput {
        eigenvalues: vec![0.0; rows * n],
        shapes: vec![0.0; if opts.shapes { rows * km * nd } else { 0 }],
        types: vec![0; if opts.purity { rows * km } else { 0 }],
        purity: vec![0.0; if opts.purity { rows * km } else { 0 }],
        order: vec![0; if opts.track.is_some() { rows * km } else { 0 }],
        mac: vec![0.0; if opts.track.is_some() { rows * km } else { 0 }],
        modes: km,
        status: vec![OK; rows],
        messages: Vec::new(),
        path: vec![FAST; rows],
        bound: vec![0.0; rows],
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
        // one sample, or two at a time with their QL/QR iterations interleaved
        let count = if r + 1 < rows { 2 } else { 1 };
        let loaded = [load_sample(l, nominal, slots, row(r), &mut w.x), if count == 2 { load_sample(l, nominal, slots, row(r + 1), &mut w.x2) } else { Ok(()) }];
        let fast = {
            let (head, tail) = out.eigenvalues.split_at_mut((r + 1) * n);
            let va = &mut head[r * n..];
            // the lowest-modes path solves for eigenvalues only here, its vectors below
            let full = vectors && !plan.lowest;
            let (qa, qb) = (full.then_some(&mut w.vecs[..]), full.then_some(&mut w.vecs2[..]));
            match &loaded {
                [Ok(()), Ok(())] if count == 2 => w.solver.solve_pair(&w.x, va, qa, &mut w.solver2, &w.x2, &mut tail[..n], qb),
                [a, b] => [
                    if a.is_ok() { w.solver.solve(&w.x, va, qa) } else { Ok(()) },
                    if b.is_ok() && count == 2 { w.solver2.solve(&w.x2, &mut tail[..n], qb) } else { Ok(()) },
                ],
            }
        };
        for (j, (ld, fast)) in loaded.into_iter().zip(fast).enumerate().take(count) {
            let i = r + j;
            let settled = ld.and_then(|_| {
                let x = if j == 1 { &w.x2 } else { &w.x };
                let q = vectors.then_some(if j == 1 { &mut w.vecs2[..] } else { &mut w.vecs[..] });
                let vals = &out.eigenvalues[i * n..(i + 1) * n];
                let n_zero = structural_zeros(&mut w.accurate, &mut w.zeros, key, row(i), x, fast.is_ok().then_some(vals)).map_err(solve_failure)?;
                let vals = &mut out.eigenvalues[i * n..(i + 1) * n];
                let (path, bound) = settle(&mut w.accurate, &mut w.bounds, x, n_zero, fast, opts.rtol, vals, q).map_err(solve_failure)?;
                // the vectors of the lowest modes, through the whole group of the last one
                let kk = if vectors { group_end(vals, km, GROUP_ATOL * vals.iter().fold(0.0f64, |a, v| a.max(v.abs()))) } else { 0 };
                if !(plan.lowest && path == FAST) {
                    return Ok((path, bound, kk));
                }
                let (solver, q) = if j == 1 { (&mut w.solver2, &mut w.vecs2) } else { (&mut w.solver, &mut w.vecs) };
                if solver.lowest(kk, &mut q[..nd * kk]).is_ok() {
                    return Ok((path, bound, kk));
                }
                // inverse iteration did not converge: the accurate path, all vectors
                w.accurate.solve(x, vals, Some(&mut q[..]), &mut w.bounds).map_err(solve_failure)?;
                Ok((ACCURATE, w.bounds.iter().fold(0.0f64, |a, &b| a.max(b)), kk))
            });
            match settled {
                Err(e) => fail(i, e, &mut out),
                Ok((path, bound, kk)) => {
                    out.path[i] = path;
                    out.bound[i] = bound;
                    if vectors {
                        post_process(w, j == 1, l, opts, (n, km, kk), i, &mut out);
                    }
                }
            }
        }
        r += count;
    }
    out
}

/// The path of a sample solved by the fast path into `vals` (and `vecs`), `fast` its
/// outcome: the structural zeros set to exactly 0 and `(FAST, bound)` when the fast
/// path's bound `eps * lambda_max / lambda_min` (lambda_min the smallest non-zero
/// eigenvalue) is within `rtol`; otherwise the sample solved again by the accurate path
/// into `vals` and `vecs`, and `(ACCURATE, its largest bound)`.
#[allow(clippy::too_many_arguments)]
fn settle(acc: &mut FactoredSolver, bounds: &mut [f64], x: &[f64], n_zero: usize, fast: Result<(), SolveError>, rtol: f64, vals: &mut [f64], vecs: Option<&mut [f64]>) -> Result<(u8, f64), SolveError> {
    let n = vals.len();
    if fast.is_ok() {
        if n_zero >= n {
            vals.fill(0.0);
            return Ok((FAST, 0.0));
        }
        let (low, top) = (vals[n_zero], vals[n - 1]);
        let bound = f64::EPSILON * top / low;
        if low > 0.0 && bound <= rtol {
            vals[..n_zero].fill(0.0);
            return Ok((FAST, bound));
        }
    }
    acc.solve(x, vals, vecs, bounds)?;
    Ok((ACCURATE, bounds.iter().fold(0.0f64, |a, &b| a.max(b))))
}

/// When a study's slots leave the geometry of the springs alone (stiffnesses, masses
/// and inertias only), the structural zero count of a sample depends only on which of
/// its stiffness slots are zero: `stiffness` holds their columns in a row of values.
struct RankKey {
    stiffness: Vec<usize>,
}

impl RankKey {
    /// None when a slot moves the geometry (angles, radii, positions): then every
    /// sample's count is computed (still cached by the factored solver on equal rows).
    fn new(l: &Layout, slots: &[usize]) -> Option<RankKey> {
        let params = l.slot_params();
        let mut stiffness = Vec::new();
        for (c, &s) in slots.iter().enumerate() {
            match params[s].rank_role() {
                RankRole::Geometry => return None,
                RankRole::Stiffness => stiffness.push(c),
                RankRole::Inertia => {}
            }
        }
        Some(RankKey { stiffness })
    }
}

/// The structural zero count of sample `x` (its values `row`): from `cache` when the
/// study's [`RankKey`] says the count cannot have changed; 0 without a computation when
/// the fast solve `fast` (if it succeeded) resolved every eigenvalue far above round-off
/// (a backward-stable dense solve computes a zero eigenvalue within a small multiple of
/// `n eps lambda_max`, so a spectrum above `RESOLVED * n eps lambda_max` has no zero);
/// otherwise from the structural rank of the factored solver.
fn structural_zeros(acc: &mut FactoredSolver, cache: &mut Option<(Vec<bool>, usize)>, key: Option<&RankKey>, row: &[f64], x: &[f64], fast: Option<&[f64]>) -> Result<usize, SolveError> {
    if let Some(vals) = fast {
        let (low, top) = (vals[0], vals[vals.len() - 1]);
        if low > RESOLVED * vals.len() as f64 * f64::EPSILON * top {
            return Ok(0);
        }
    }
    let Some(key) = key else { return acc.structural_zeros(x) };
    let same = |pattern: &[bool]| key.stiffness.iter().zip(pattern).all(|(&c, &z)| (row[c] == 0.0) == z);
    if let Some((pattern, n_zero)) = cache.as_ref() {
        if same(pattern) {
            return Ok(*n_zero);
        }
    }
    let n_zero = acc.structural_zeros(x)?;
    *cache = Some((key.stiffness.iter().map(|&c| row[c] == 0.0).collect(), n_zero));
    Ok(n_zero)
}

/// The shapes, purities and tracking the options ask for, of the solved sample in
/// row `r` of the chunk's outputs (the worker's second sample when `second`); `n`: the
/// modes per sample (n_free), `k` the lowest of them reported, `kk` >= k those whose
/// vectors are known (through the end of the degenerate group of mode k - 1).
fn post_process(w: &mut Worker, second: bool, l: &Layout, opts: &BatchOptions, (n, k, kk): (usize, usize, usize), r: usize, out: &mut BatchOutput) {
    let Worker { solver, x, solver2, x2, vecs, vecs2, scratch, tracker, basis, held, masked, reduced, m_free, types_all, purity_all, .. } = w;
    let (x, mut m, vecs) = if second { (&x2[..], solver2.masses(), &vecs2[..]) } else { (&x[..], solver.masses(), &vecs[..]) };
    let nd = l.n_dof();
    if opts.shapes {
        out.shapes[r * k * nd..(r + 1) * k * nd].copy_from_slice(&vecs[..k * nd]);
    }
    if !held.is_none() {
        masked.clear();
        masked.extend(m.iter().enumerate().map(|(d, &v)| if held.is_held(d) { 0.0 } else { v }));
        m = &masked[..];
    }
    if opts.purity {
        let alpha = &x[l.planet_angles()];
        let masses = &m[l.planet_dofs()];
        let fresh = matches!(basis, Some((a, pm, _)) if a[..] == alpha[..] && pm[..] == masses[..]);
        if !fresh {
            *basis = Some((alpha.to_vec(), masses.to_vec(), PurityBasis::new(alpha, m)));
        }
        let basis = &basis.as_ref().expect("built above").2;
        let (types, purity) = (&mut types_all[..kk], &mut purity_all[..kk]);
        basis.classify_lowest(&out.eigenvalues[r * n..(r + 1) * n], kk, &vecs[..kk * nd], m, types, purity, scratch);
        out.types[r * k..(r + 1) * k].copy_from_slice(&types[..k]);
        out.purity[r * k..(r + 1) * k].copy_from_slice(&purity[..k]);
    }
    if let (Some(nom), Some(tr)) = (opts.track, tracker.as_mut()) {
        let (q, m) = if held.is_none() {
            (&vecs[..k * nd], m)
        } else {
            // over the free DOFs: the shapes vanish at the held ones
            reduced.clear();
            reduced.extend(vecs.chunks_exact(nd).take(k).flat_map(|c| held.free().iter().map(move |&d| c[d])));
            m_free.clear();
            m_free.extend(held.free().iter().map(|&d| m[d]));
            (&reduced[..], &m_free[..])
        };
        tr.track_lowest(nom, k, q, m, &mut out.order[r * k..(r + 1) * k], &mut out.mac[r * k..(r + 1) * k]);
    }
}

/// The sample's parameters (`nominal` with `slots` set to `row`) into `x`; the
/// status and message when it is not physical.
pub(crate) fn load_sample(l: &Layout, nominal: &[f64], slots: &[usize], row: &[f64], x: &mut [f64]) -> Result<(), (u8, String)> {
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
pub(crate) fn solve_failure(e: SolveError) -> (u8, String) {
    match e {
        SolveError::NotStable { .. } => (NOT_STABLE, e.to_string()),
        _ => (SOLVER, e.to_string()),
    }
}

#[cfg(test)]
#[path = "batch_tests.rs"]
mod tests;

#[cfg(test)]
#[path = "batch_lowest_tests.rs"]
mod lowest_tests;
