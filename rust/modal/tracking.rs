//! Mode tracking against nominal modes by the mass-weighted MAC: the one algorithm
//! of the batch engine ([`Tracker`]) and of Python (`_core.track`, through [`track`]).
//!
//! MAC(i, j) = (a_i^T M b_j)^2 / ((a_i^T M a_i)(b_j^T M b_j)) for sample mode a_i,
//! nominal mode b_j and diagonal M (a zero-norm mode has MAC 0 with everything).
//!
//! Degenerate nominal groups are matched as subspaces: the score of sample mode i
//! against group g is the sum of its MACs with the group's members, which does not
//! depend on the basis chosen inside the group (for M-orthogonal members it is the
//! fraction of a_i's M-norm in the group's span). Then, both times optimally
//! ([`assignment`](super::assignment), Jonker-Volgenant, O(n^3)):
//!
//! 1. every sample mode gets a distinct nominal mode, the cost of (i, j) being minus
//!    the score of i against j's group: this maximizes the total subspace score and
//!    fixes which group each sample mode goes to;
//! 2. inside each group, the sample modes matched to it get the group's members by
//!    their individual MACs (maximum total MAC), so an exact relabelling of the
//!    nominal modes maps every mode to itself.
//!
//! The reported score of a match is the subspace score, clamped to [0, 1].
//!
//! Shortcuts, both exact: stage 1 starts from each sample mode on a free member of
//! its best group (the assignment's warm start, here in O(n groups)); when no group
//! is over-subscribed that is optimal, every sample mode having its largest score, and
//! no search runs. Likewise in stage 2, when the sample modes of a group have distinct
//! best members they take them without a search. Ties are broken by index: the lowest
//! group label, the lowest member, then the assignment module's rule (lowest free
//! index first); the result depends on the inputs only, never on threads or reused
//! buffers.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

use super::assignment::Assignment;
use crate::error::SolveError;
use crate::linalg::lanes::{all_finite, dot};

/// Nominal modes to track against.
pub struct Nominal {
    pub n: usize,
    /// n*n column-major nominal shapes
    pub shapes: Vec<f64>,
    /// group label of each nominal mode, each below `groups` (any order: members of a
    /// group need not be neighbours)
    pub group_of: Vec<usize>,
    pub groups: usize,
}

impl Nominal {
    /// Checks sizes (n modes of `n` DOFs), labels (each below `groups` and `n`) and
    /// that every shape entry is finite; errors name the Python argument.
    pub fn check(&self, n: usize) -> Result<(), SolveError> {
        if self.n != n || self.shapes.len() != n * n || self.group_of.len() != n {
            return Err(SolveError::InvalidInput(format!("nominal: expected {n} modes of {n} DOFs")));
        }
        check_labels(&self.group_of, self.groups.min(n))?;
        check_finite("nominal_shapes", &self.shapes, n)
    }

    /// The smallest k' >= `k` (at most n) such that no group has members both below and
    /// at or above k': the number of lowest modes tracked when `k` are asked for.
    pub fn closed(&self, k: usize) -> usize {
        let mut k = k.min(self.n);
        loop {
            let below = |g: usize| self.group_of[..k].contains(&g);
            match (k..self.n).rev().find(|&j| below(self.group_of[j])) {
                Some(j) => k = j + 1,
                None => return k,
            }
        }
    }
}

/// Every label below `bound`.
fn check_labels(group_of: &[usize], bound: usize) -> Result<(), SolveError> {
    match group_of.iter().position(|&g| g >= bound) {
        Some(j) => Err(SolveError::InvalidInput(format!("group_of[{j}]: must be below {bound}, got {}", group_of[j]))),
        None => Ok(()),
    }
}

/// Every entry of the column-major `a` (`rows` rows) finite; the error names the entry.
fn check_finite(name: &str, a: &[f64], rows: usize) -> Result<(), SolveError> {
    if all_finite(a) {
        return Ok(());
    }
    match a.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) if name == "mass" => Err(SolveError::NonFinite { what: format!("{name}[{k}] ({})", a[k]) }),
        Some(k) => Err(SolveError::NonFinite { what: format!("{name}[{}, {}] ({})", k % rows, k / rows, a[k]) }),
    }
}

/// The two-stage optimal assignment on a MAC matrix, with reusable buffers.
#[derive(Default)]
pub struct Matcher {
    /// subspace scores, (samples, groups) column-major
    score: Vec<f64>,
    samples: usize,
    lap: Assignment,
    col: Vec<usize>,
    /// nominal modes sorted by group (ascending inside): group g is members[start[g]..start[g + 1]]
    start: Vec<usize>,
    members: Vec<usize>,
    /// sample modes matched to each group, ascending, in the same slots
    rows: Vec<usize>,
    fill: Vec<usize>,
    sub: Vec<usize>,
    /// best score and its group per sample mode (the warm start)
    best: Vec<f64>,
    best_group: Vec<usize>,
    /// one group's individual MAC costs
    local: Vec<f64>,
}

/// The cost of a score (maximize the score); a NaN score (never from finite inputs)
/// costs as a score of -1, below every real one.
#[inline]
fn cost(score: f64) -> f64 {
    if score.is_nan() {
        1.0
    } else {
        -score
    }
}

/// Index of the first largest of `values` (a NaN counts as -1, the cost rule).
fn first_max(values: impl Iterator<Item = f64>) -> usize {
    let (mut arg, mut top) = (0, f64::NEG_INFINITY);
    for (k, x) in values.enumerate() {
        let x = -cost(x);
        if x > top {
            (arg, top) = (k, x);
        }
    }
    arg
}

/// `best[i] = row[i]`, `arg[i] = g` where `row[i] > best[i]` (false for a NaN); 8
/// lanes at a time on local copies, branch-free, so that it vectorizes.
fn running_max(best: &mut [f64], arg: &mut [usize], row: &[f64], g: usize) {
    let body = row.len() - row.len() % 8;
    let (bh, bt) = best.split_at_mut(body);
    let (ah, at) = arg.split_at_mut(body);
    for ((b, a), x) in bh.chunks_exact_mut(8).zip(ah.chunks_exact_mut(8)).zip(row[..body].chunks_exact(8)) {
        let (mut bb, mut aa): ([f64; 8], [usize; 8]) = ((*b).try_into().expect("8 lanes"), (*a).try_into().expect("8 lanes"));
        for l in 0..8 {
            let take = x[l] > bb[l];
            bb[l] = if take { x[l] } else { bb[l] };
            aa[l] = if take { g } else { aa[l] };
        }
        b.copy_from_slice(&bb);
        a.copy_from_slice(&aa);
    }
    for ((b, a), &x) in bt.iter_mut().zip(at.iter_mut()).zip(&row[body..]) {
        if x > *b {
            *b = x;
            *a = g;
        }
    }
}

impl Matcher {
    /// Matches `ns` sample modes to distinct ones of `nn >= ns` nominal modes:
    /// `nominal_of[i]` = the nominal mode of sample mode i. `mac`: (ns, nn)
    /// column-major; `group_of` (nn,): group labels, each below `groups`.
    pub fn assign(&mut self, ns: usize, nn: usize, mac: &[f64], group_of: &[usize], groups: usize, nominal_of: &mut [usize]) {
        debug_assert!(mac.len() == ns * nn && group_of.len() == nn);
        self.clear_scores(ns, groups);
        for (j, &g) in group_of.iter().enumerate() {
            for (s, &c) in self.score[g * ns..(g + 1) * ns].iter_mut().zip(&mac[j * ns..(j + 1) * ns]) {
                *s += c;
            }
        }
        self.assign_scored(ns, nn, mac, group_of, groups, nominal_of);
    }

    /// Zero scores for `ns` sample modes and `groups` groups (to be summed by the caller).
    fn clear_scores(&mut self, ns: usize, groups: usize) {
        self.samples = ns;
        self.score.clear();
        self.score.resize(ns * groups, 0.0);
    }

    /// [`Matcher::assign`] once the scores are summed.
    fn assign_scored(&mut self, ns: usize, nn: usize, mac: &[f64], group_of: &[usize], groups: usize, nominal_of: &mut [usize]) {
        debug_assert!(ns <= nn && mac.len() == ns * nn && group_of.len() == nn && nominal_of.len() == ns);
        debug_assert!(self.samples == ns && self.score.len() == ns * groups);
        let Matcher { score, lap, col, start, members, rows, fill, sub, best, best_group, local, .. } = self;
        // counting sort of the nominal modes by group
        start.clear();
        start.resize(groups + 1, 0);
        for &g in group_of {
            start[g + 1] += 1;
        }
        for g in 0..groups {
            start[g + 1] += start[g];
        }
        fill.clear();
        fill.resize(groups, 0);
        members.resize(nn, 0);
        for (j, &g) in group_of.iter().enumerate() {
            members[start[g] + fill[g]] = j;
            fill[g] += 1;
        }
        // 1. sample modes to groups, through their columns. Warm start: every sample
        // mode's best non-empty group (the lowest label on ties) and in it the lowest
        // free member, the row reduction of these costs in O(ns groups)
        let mut nonempty = (0..groups).filter(|&g| start[g + 1] > start[g]);
        best.clear();
        best_group.clear();
        if let Some(g0) = nonempty.next() {
            // the first group's scores (a NaN as -1), then a strict running maximum, in
            // which a NaN never wins (as a score of -1 would not)
            best.extend(score[g0 * ns..(g0 + 1) * ns].iter().map(|&x| -cost(x)));
            best_group.resize(ns, g0);
            for g in nonempty {
                running_max(best, best_group, &score[g * ns..(g + 1) * ns], g);
            }
        }
        lap.start(ns, nn);
        fill.fill(0);
        for (i, (&b, &g)) in best.iter().zip(best_group.iter()).enumerate() {
            let room = start[g] + fill[g] < start[g + 1];
            lap.warm(i, -b, room.then(|| members[start[g] + fill[g]]));
            fill[g] += usize::from(room);
        }
        col.resize(ns, 0);
        let score = &*score;
        lap.finish(nn, |i, j| cost(score[group_of[j] * ns + i]), col);
        // 2. inside each group, by the individual MACs
        fill.fill(0);
        rows.resize(nn, 0);
        for (i, &j) in col.iter().enumerate() {
            let g = group_of[j];
            rows[start[g] + fill[g]] = i;
            fill[g] += 1;
        }
        for g in 0..groups {
            let (mem, rs) = (&members[start[g]..start[g + 1]], &rows[start[g]..start[g] + fill[g]]);
            if let ([i], [j]) = (rs, mem) {
                nominal_of[*i] = *j;
            } else if !rs.is_empty() {
                // each sample mode's best member (the first on ties): if they are all
                // distinct, that is the optimum and no search is needed
                sub.clear();
                sub.extend(rs.iter().map(|&i| first_max(mem.iter().map(|&j| mac[j * ns + i]))));
                if (1..sub.len()).all(|a| !sub[..a].contains(&sub[a])) {
                    for (&i, &b) in rs.iter().zip(sub.iter()) {
                        nominal_of[i] = mem[b];
                    }
                    continue;
                }
                // the group's costs, dense and row-major, read many times by the search
                local.clear();
                local.extend(rs.iter().flat_map(|&i| mem.iter().map(move |&j| cost(mac[j * ns + i]))));
                sub.resize(rs.len(), 0);
                let (k, local) = (mem.len(), &*local);
                lap.solve(rs.len(), k, |a, b| local[a * k + b], sub);
                for (&i, &b) in rs.iter().zip(sub.iter()) {
                    nominal_of[i] = mem[b];
                }
            }
        }
    }

    /// Subspace score of sample mode `i` against group `g` (after [`Matcher::assign`]).
    pub fn score(&self, i: usize, g: usize) -> f64 {
        self.score[g * self.samples + i]
    }
}

/// MAC tracking of `ns` sample modes against `nn >= ns` nominal modes of `n` DOFs.
///
/// `sample` (n, ns) and `nominal` (n, nn): column-major shapes, columns are modes, any
/// scaling; `m` (n,): the mass diagonal of the MAC (kg, kg m^2); `group_of` (nn,):
/// group label of each nominal mode, each below nn. Returns `nominal_of` (ns,), the
/// nominal mode matched to each sample mode, and its subspace score (ns,) in [0, 1].
#[cfg_attr(not(feature = "python"), allow(dead_code))] // the binding's, and the tests'
pub fn track(n: usize, ns: usize, nn: usize, sample: &[f64], nominal: &[f64], m: &[f64], group_of: &[usize]) -> Result<(Vec<usize>, Vec<f64>), SolveError> {
    let mut pair = PairTracker::default();
    pair.track(n, ns, nn, sample, nominal, m, group_of)?;
    Ok((pair.nominal_of, pair.score))
}

/// The buffers of [`track`], reused from one pair to the next (a sweep's chain of points:
/// one per worker).
#[derive(Default)]
#[cfg_attr(not(feature = "python"), allow(dead_code))]
pub struct PairTracker {
    mb: Vec<f64>,
    /// one sample column times the masses
    wa: Vec<f64>,
    mac: Vec<f64>,
    na: Vec<f64>,
    nb: Vec<f64>,
    matcher: Matcher,
    /// the result of the last [`PairTracker::track`]: the nominal mode of each sample mode
    /// and its subspace score
    pub nominal_of: Vec<usize>,
    pub score: Vec<f64>,
}

#[cfg_attr(not(feature = "python"), allow(dead_code))]
impl PairTracker {
    /// [`track`] into this tracker's `nominal_of` and `score` (ns each), the same numbers.
    #[allow(clippy::too_many_arguments)]
    pub fn track(&mut self, n: usize, ns: usize, nn: usize, sample: &[f64], nominal: &[f64], m: &[f64], group_of: &[usize]) -> Result<(), SolveError> {
        let size = |name: &str, got: usize, want: usize| match got == want {
            true => Ok(()),
            false => Err(SolveError::InvalidInput(format!("{name}: expected {want} entries, got {got}"))),
        };
        size("shapes_a", sample.len(), n * ns)?;
        size("shapes_b", nominal.len(), n * nn)?;
        size("mass", m.len(), n)?;
        size("group_of", group_of.len(), nn)?;
        if ns > nn {
            return Err(SolveError::InvalidInput(format!("shapes_a: {ns} modes cannot each get a distinct one of the {nn} modes of shapes_b")));
        }
        check_finite("shapes_a", sample, n)?;
        check_finite("shapes_b", nominal, n)?;
        check_finite("mass", m, n)?;
        check_labels(group_of, nn)?;
        let groups = group_of.iter().max().map_or(0, |g| g + 1);
        // cross = A^T (M B), (sample i, nominal j)
        self.mb.clear();
        self.mb.resize(n * nn, 0.0);
        for (mb, b) in self.mb.chunks_exact_mut(n.max(1)).zip(nominal.chunks_exact(n.max(1))) {
            for ((o, &x), &w) in mb.iter_mut().zip(b).zip(m) {
                *o = w * x;
            }
        }
        self.mac.clear();
        self.mac.resize(ns * nn, 0.0);
        if n > 0 {
            matmul(
                MatMut::from_column_major_slice_mut(&mut self.mac, ns, nn),
                Accum::Replace,
                MatRef::from_column_major_slice(sample, n, ns).transpose(),
                MatRef::from_column_major_slice(&self.mb, n, nn),
                1.0,
                Par::Seq,
            );
        }
        // squared M-norms q^T M q (eight partial sums), 1 for a zero column (then its MAC is 0)
        let positive = |s: f64| if s > 0.0 { s } else { 1.0 };
        self.nb.clear();
        self.nb.extend(nominal.chunks_exact(n.max(1)).zip(self.mb.chunks_exact(n.max(1))).map(|(b, mb)| positive(dot(b, mb))));
        self.nb.resize(nn, 1.0);
        self.na.clear();
        let wa = &mut self.wa;
        wa.resize(n, 0.0);
        self.na.extend(sample.chunks_exact(n.max(1)).map(|a| {
            for ((o, &x), &w) in wa.iter_mut().zip(a).zip(m) {
                *o = w * x;
            }
            positive(dot(a, wa))
        }));
        self.na.resize(ns, 1.0);
        // MAC = cross^2 / (|a|^2 |b|^2), by the reciprocals (products vectorize, quotients do not)
        self.na.iter_mut().for_each(|v| *v = 1.0 / *v);
        for (column, &nb) in self.mac.chunks_exact_mut(ns.max(1)).zip(&self.nb) {
            let inv_nb = 1.0 / nb;
            for (c, &inv_na) in column.iter_mut().zip(&self.na) {
                *c = (*c * *c) * (inv_na * inv_nb);
            }
        }
        self.nominal_of.clear();
        self.nominal_of.resize(ns, 0);
        self.matcher.assign(ns, nn, &self.mac, group_of, groups, &mut self.nominal_of);
        let (matcher, nominal_of) = (&self.matcher, &self.nominal_of);
        self.score.clear();
        self.score.extend(nominal_of.iter().enumerate().map(|(i, &j)| matcher.score(i, group_of[j]).clamp(0.0, 1.0)));
        Ok(())
    }
}

/// Per-thread buffers for tracking in the batch engine.
pub struct Tracker {
    mq: Vec<f64>,
    /// cross products, then MACs (sample i, nominal j) column-major
    mac: Vec<f64>,
    norms: Vec<f64>,
    matcher: Matcher,
    nominal_of: Vec<usize>,
    /// the masses `mq` and `norms` were computed for (most studies keep them fixed)
    m_of: Vec<f64>,
}

impl Tracker {
    pub fn new(nom: &Nominal) -> Self {
        let n = nom.n;
        Tracker { mq: vec![0.0; n * n], mac: vec![0.0; n * n], norms: vec![0.0; n], matcher: Matcher::default(), nominal_of: vec![0; n], m_of: Vec::new() }
    }

    /// Writes `order[j]` = sample mode matched to nominal mode j and `mac[j]` its score.
    /// `q`: sample shapes (n*n column-major, M-orthonormal under `m`, so only the
    /// nominal modes are normalized).
    #[cfg_attr(not(test), allow(dead_code))] // the batch calls track_lowest
    pub fn track(&mut self, nom: &Nominal, q: &[f64], m: &[f64], order: &mut [u32], mac: &mut [f64]) {
        self.track_lowest(nom, nom.n, q, m, order, mac)
    }

    /// [`Tracker::track`] of the `k` lowest sample modes against the `k` lowest nominal
    /// modes (`q`: n*k; `order`, `mac`: k). `k` must close every nominal group it cuts
    /// ([`Nominal::closed`]), so that each group is matched as a whole subspace; with
    /// k = n it is `track`.
    pub fn track_lowest(&mut self, nom: &Nominal, k: usize, q: &[f64], m: &[f64], order: &mut [u32], mac: &mut [f64]) {
        let n = nom.n;
        debug_assert!(k <= n && q.len() == n * k && order.len() == k && mac.len() == k);
        // M Qn and 1 / (column norms of Qn under the sample's M), kept while M is unchanged
        if self.m_of[..] != m[..] {
            for ((mq, b), norm) in self.mq.chunks_exact_mut(n).zip(nom.shapes.chunks_exact(n)).zip(&mut self.norms) {
                let mut s = 0.0;
                for ((o, &v), &w) in mq.iter_mut().zip(b).zip(m) {
                    *o = w * v;
                    s += w * v * v;
                }
                *norm = 1.0 / if s > 0.0 { s } else { 1.0 };
            }
            self.m_of.clear();
            self.m_of.extend_from_slice(m);
        }
        if k == 0 {
            return;
        }
        let (group_of, cross) = (&nom.group_of[..k], &mut self.mac[..k * k]);
        // cross = Q^T (M Qn), (sample i, nominal j): faer's product for all modes; for a
        // few, k^2 dot products (faer's dispatch costs more than the product there)
        if k == n {
            matmul(
                MatMut::from_column_major_slice_mut(cross, k, k),
                Accum::Replace,
                MatRef::from_column_major_slice(q, n, k).transpose(),
                MatRef::from_column_major_slice(&self.mq[..n * k], n, k),
                1.0,
                Par::Seq,
            );
        } else {
            for (column, b) in cross.chunks_exact_mut(k).zip(self.mq.chunks_exact(n)) {
                for (c, a) in column.iter_mut().zip(q.chunks_exact(n)) {
                    *c = dot(a, b);
                }
            }
        }
        // squared and normalized in place, summed into the group scores in the same pass
        self.matcher.clear_scores(k, nom.groups);
        for ((column, &inv), &g) in cross.chunks_exact_mut(k).zip(&self.norms).zip(group_of) {
            for (c, s) in column.iter_mut().zip(&mut self.matcher.score[g * k..(g + 1) * k]) {
                *c = *c * *c * inv;
                *s += *c;
            }
        }
        let nominal_of = &mut self.nominal_of[..k];
        self.matcher.assign_scored(k, k, cross, group_of, nom.groups, nominal_of);
        for (i, &j) in nominal_of.iter().enumerate() {
            order[j] = i as u32;
            mac[j] = self.matcher.score(i, nom.group_of[j]).clamp(0.0, 1.0);
        }
    }
}

#[cfg(test)]
#[path = "tracking_tests.rs"]
mod tests;
