//! Mode tracking against nominal modes by the mass-weighted MAC.
//!
//! Degenerate nominal groups are matched as subspaces: the score of sample mode i
//! against group g is the sum of its MACs with the group's members (basis
//! independent). Assignment is greedy by descending score, which is exact when
//! every sample mode's best group has room (the common case) and a documented
//! approximation of the optimal assignment otherwise.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// Nominal modes to track against.
pub struct Nominal {
    pub n: usize,
    /// n*n column-major nominal shapes
    pub shapes: Vec<f64>,
    /// group index of each nominal mode (groups are contiguous, ascending)
    pub group_of: Vec<usize>,
    pub groups: usize,
}

/// Per-thread buffers for tracking.
pub struct Tracker {
    mq: Vec<f64>,
    cross: Vec<f64>,
    score: Vec<f64>,
    norms: Vec<f64>,
    /// best score of each sample mode so far (fast path)
    best: Vec<f64>,
    pairs: Vec<(f64, usize, usize)>,
    assigned: Vec<usize>,
    room: Vec<usize>,
    members: Vec<Vec<usize>>,
    next: Vec<usize>,
    /// the masses `mq` and `norms` were computed for (most studies keep them fixed)
    m_of: Vec<f64>,
}

impl Tracker {
    pub fn new(nom: &Nominal) -> Self {
        let n = nom.n;
        Tracker {
            mq: vec![0.0; n * n],
            cross: vec![0.0; n * n],
            score: vec![0.0; n * nom.groups],
            norms: vec![0.0; n],
            best: vec![0.0; n],
            pairs: Vec::with_capacity(n * nom.groups),
            assigned: vec![usize::MAX; n],
            room: vec![0; nom.groups],
            members: vec![Vec::new(); nom.groups],
            next: vec![0; nom.groups],
            m_of: Vec::new(),
        }
    }

    /// Writes `order[j]` = sample mode matched to nominal mode j and `mac[j]` its score.
    /// `q`: sample shapes (n*n column-major, M-orthonormal under `m`).
    pub fn track(&mut self, nom: &Nominal, q: &[f64], m: &[f64], order: &mut [u32], mac: &mut [f64]) {
        let n = nom.n;
        // M Qn and 1 / (column norms of Qn under the sample's M), kept while M is unchanged
        if self.m_of[..] != m[..] {
            for j in 0..n {
                let mut s = 0.0;
                for i in 0..n {
                    let v = nom.shapes[j * n + i];
                    self.mq[j * n + i] = m[i] * v;
                    s += m[i] * v * v;
                }
                self.norms[j] = 1.0 / if s > 0.0 { s } else { 1.0 };
            }
            self.m_of.clear();
            self.m_of.extend_from_slice(m);
        }
        // cross = Q^T (M Qn), (sample i, nominal j)
        matmul(
            MatMut::from_column_major_slice_mut(&mut self.cross, n, n),
            Accum::Replace,
            MatRef::from_column_major_slice(q, n, n).transpose(),
            MatRef::from_column_major_slice(&self.mq, n, n),
            1.0,
            Par::Seq,
        );
        self.score.fill(0.0);
        for j in 0..n {
            let (g, inv) = (nom.group_of[j], self.norms[j]);
            let (col, score) = (&self.cross[j * n..(j + 1) * n], &mut self.score[g * n..(g + 1) * n]);
            for (s, &c) in score.iter_mut().zip(col) {
                *s += c * c * inv;
            }
        }
        self.room.fill(0);
        for &g in &nom.group_of {
            self.room[g] += 1;
        }
        self.members.iter_mut().for_each(|v| v.clear());
        // fast path: every sample mode to its best group (the last best on ties), the
        // groups in the outer loop so that the inner one runs over contiguous scores
        self.best.copy_from_slice(&self.score[..n]);
        self.assigned.fill(0);
        for g in 1..nom.groups {
            let row = &self.score[g * n..(g + 1) * n];
            // 8 at a time on local copies, branch-free, so that it vectorizes
            let body = n - n % 8;
            let (bh, bt) = self.best.split_at_mut(body);
            let (ah, at) = self.assigned.split_at_mut(body);
            for ((b, a), x) in bh.chunks_exact_mut(8).zip(ah.chunks_exact_mut(8)).zip(row[..body].chunks_exact(8)) {
                let (mut bb, mut aa): ([f64; 8], [usize; 8]) = ((*b).try_into().unwrap(), (*a).try_into().unwrap());
                for l in 0..8 {
                    let take = x[l] >= bb[l];
                    bb[l] = if take { x[l] } else { bb[l] };
                    aa[l] = if take { g } else { aa[l] };
                }
                b.copy_from_slice(&bb);
                a.copy_from_slice(&aa);
            }
            for ((b, a), &x) in bt.iter_mut().zip(at.iter_mut()).zip(&row[body..]) {
                if x >= *b {
                    *b = x;
                    *a = g;
                }
            }
        }
        let mut fits = true;
        for (i, &g) in self.assigned.iter().enumerate() {
            self.members[g].push(i);
            fits &= self.members[g].len() <= self.room[g];
        }
        if !fits {
            self.members.iter_mut().for_each(|v| v.clear());
            self.pairs.clear();
            for g in 0..nom.groups {
                for i in 0..n {
                    self.pairs.push((self.score[g * n + i], i, g));
                }
            }
            self.pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
            self.assigned.fill(usize::MAX);
            for &(_, i, g) in &self.pairs {
                if self.assigned[i] == usize::MAX && self.members[g].len() < self.room[g] {
                    self.assigned[i] = g;
                    self.members[g].push(i);
                }
            }
        }
        // nominal members of each group, ascending, get the group's sample modes, ascending
        let next = &mut self.next;
        next.fill(0);
        for g in 0..nom.groups {
            self.members[g].sort_unstable();
        }
        for j in 0..n {
            let g = nom.group_of[j];
            let i = self.members[g][next[g]];
            next[g] += 1;
            order[j] = i as u32;
            mac[j] = self.score[g * n + i].clamp(0.0, 1.0);
        }
    }
}
