//! Optimal assignment (the linear sum assignment problem) on dense f64 costs.
//!
//! Given `nr <= nc` rows and columns and a cost `c(i, j)`, find distinct columns
//! `col[i]` minimizing `sum_i c(i, col[i])`.
//!
//! Algorithm: shortest augmenting paths with dual potentials (Jonker & Volgenant
//! 1987, in the dense rectangular form of Crouse 2016, "On implementing 2D
//! rectangular assignment algorithms", the method of scipy's
//! `linear_sum_assignment`). The duals `u` (rows) and `v` (columns) keep every
//! reduced cost `c(i, j) - u[i] - v[j] >= 0`, with equality on assigned pairs. Each
//! unassigned row is added by a Dijkstra search over reduced costs for the nearest
//! free column; the duals are then updated and the path flipped. Each search is
//! O(nr nc), so the whole solve is O(nr^2 nc), O(n^3) for a square problem.
//!
//! Warm start (row reduction): `u[i]` = the row minimum, `v = 0`, and each row in
//! turn takes a free column attaining its minimum. That is a feasible dual with
//! complementary slackness on the partial assignment, so the augmentations that
//! follow (only for rows whose minimum columns were taken) still end at an optimum;
//! when no two rows compete for a column no search runs at all and the solve costs
//! two passes over the costs.
//!
//! Ties are broken deterministically, by index only: in the warm start rows go in
//! ascending order and take the lowest-index free column among their minimum-cost
//! columns; the searches add the left-over rows in ascending order and, among
//! columns at equal distance, take a free one first, then the lowest index.
//!
//! Costs must be finite (the caller's contract); a NaN cannot make the solve panic
//! or loop (every search step fixes one column), but the result is then arbitrary.

/// Reusable buffers of the assignment solver (no allocation once grown).
#[derive(Default)]
pub struct Assignment {
    u: Vec<f64>,
    v: Vec<f64>,
    shortest: Vec<f64>,
    path: Vec<usize>,
    col4row: Vec<usize>,
    row4col: Vec<usize>,
    row_seen: Vec<bool>,
    col_done: Vec<bool>,
}

const FREE: usize = usize::MAX;

impl Assignment {
    /// Minimizes `sum_i cost(i, col[i])` over distinct columns, `nr <= nc`, and
    /// writes `col[i]` (length `nr`), with the row-reduction warm start. Panics if
    /// `nr > nc` or `col.len() != nr`.
    pub fn solve(&mut self, nr: usize, nc: usize, cost: impl Fn(usize, usize) -> f64, col: &mut [usize]) {
        self.start(nr, nc);
        for i in 0..nr {
            let min = (0..nc).map(|j| cost(i, j)).fold(f64::INFINITY, f64::min);
            let j = (0..nc).find(|&j| self.row4col[j] == FREE && cost(i, j) == min);
            self.warm(i, min, j);
        }
        self.finish(nc, cost, col);
    }

    /// Starts a problem of `nr <= nc` rows and columns: nothing assigned, duals zero.
    pub fn start(&mut self, nr: usize, nc: usize) {
        assert!(nr <= nc, "assignment: {nr} rows, {nc} columns");
        self.reset(nr, nc);
    }

    /// Warm start of row `i` (the caller's own row reduction): `min` must be the
    /// smallest of the row's costs and `col`, if given, a free column attaining it.
    /// A caller that breaks this gets a valid assignment, not necessarily an optimal one.
    pub fn warm(&mut self, i: usize, min: f64, col: Option<usize>) {
        self.u[i] = min;
        if let Some(j) = col.filter(|&j| self.row4col[j] == FREE && self.col4row[i] == FREE) {
            self.col4row[i] = j;
            self.row4col[j] = i;
        }
    }

    /// Adds every row not yet assigned, in ascending order, and writes `col` (length `nr`).
    pub fn finish(&mut self, nc: usize, cost: impl Fn(usize, usize) -> f64, col: &mut [usize]) {
        let nr = self.col4row.len();
        assert!(nc == self.v.len() && col.len() == nr, "assignment: {nr} rows, {nc} columns, {} outputs", col.len());
        for i in 0..nr {
            if self.col4row[i] == FREE {
                self.augment(i, nc, &cost);
            }
        }
        col.copy_from_slice(&self.col4row);
    }

    fn reset(&mut self, nr: usize, nc: usize) {
        let fit = |v: &mut Vec<f64>, n| {
            v.clear();
            v.resize(n, 0.0)
        };
        fit(&mut self.u, nr);
        fit(&mut self.v, nc);
        fit(&mut self.shortest, nc);
        self.path.clear();
        self.path.resize(nc, FREE);
        self.col4row.clear();
        self.col4row.resize(nr, FREE);
        self.row4col.clear();
        self.row4col.resize(nc, FREE);
        self.row_seen.clear();
        self.row_seen.resize(nr, false);
        self.col_done.clear();
        self.col_done.resize(nc, false);
    }

    /// Adds row `root`: the shortest path over reduced costs to a free column, the
    /// dual update, and the flip of the path (Crouse 2016, Algorithm 1 and 2).
    fn augment(&mut self, root: usize, nc: usize, cost: &impl Fn(usize, usize) -> f64) {
        self.row_seen.fill(false);
        self.col_done.fill(false);
        self.shortest.fill(f64::INFINITY);
        self.path.fill(FREE);
        let (mut i, mut min_val) = (root, 0.0);
        let sink = loop {
            self.row_seen[i] = true;
            let mut pick = FREE;
            let mut lowest = f64::INFINITY;
            for j in 0..nc {
                if self.col_done[j] {
                    continue;
                }
                let r = min_val + cost(i, j) - self.u[i] - self.v[j];
                if r < self.shortest[j] {
                    self.path[j] = i;
                    self.shortest[j] = r;
                }
                let s = self.shortest[j];
                // ascending scan: a later column wins a tie only by being free
                let better = pick == FREE || s < lowest || (s == lowest && self.row4col[j] == FREE && self.row4col[pick] != FREE);
                if better {
                    pick = j;
                    lowest = s;
                }
            }
            // there is always an unfinished free column (nr <= nc), so `pick` is set
            let j = pick;
            if self.path[j] == FREE {
                // only with NaN costs: no finite distance was ever recorded
                self.path[j] = i;
            }
            min_val = lowest;
            self.col_done[j] = true;
            if self.row4col[j] == FREE {
                break j;
            }
            i = self.row4col[j];
        };
        self.u[root] += min_val;
        for r in 0..self.u.len() {
            if self.row_seen[r] && r != root {
                self.u[r] += min_val - self.shortest[self.col4row[r]];
            }
        }
        for j in 0..nc {
            if self.col_done[j] {
                self.v[j] -= min_val - self.shortest[j];
            }
        }
        let mut j = sink;
        loop {
            let i = self.path[j];
            self.row4col[j] = i;
            std::mem::swap(&mut self.col4row[i], &mut j);
            if i == root {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fixed LCG in [0, 1) (no rand crate).
    pub(crate) fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed.wrapping_add(0x9E3779B97F4A7C15);
        move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The smallest total over every injective assignment, by enumeration.
    fn brute_force(nr: usize, nc: usize, c: &[f64]) -> f64 {
        fn rec(i: usize, nr: usize, nc: usize, c: &[f64], used: &mut Vec<bool>) -> f64 {
            if i == nr {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            for j in 0..nc {
                if !used[j] {
                    used[j] = true;
                    best = best.min(c[i * nc + j] + rec(i + 1, nr, nc, c, used));
                    used[j] = false;
                }
            }
            best
        }
        rec(0, nr, nc, c, &mut vec![false; nc])
    }

    fn solve(nr: usize, nc: usize, c: &[f64]) -> Vec<usize> {
        let mut col = vec![0; nr];
        Assignment::default().solve(nr, nc, |i, j| c[i * nc + j], &mut col);
        col
    }

    fn is_injective(col: &[usize], nc: usize) -> bool {
        let mut seen = vec![false; nc];
        col.iter().all(|&j| j < nc && !std::mem::replace(&mut seen[j], true))
    }

    #[test]
    fn random_problems_reach_the_brute_force_optimum() {
        // dense random costs (conflicts everywhere), coarse costs (many ties), rectangular
        let mut next = lcg(7);
        for case in 0..400 {
            let nr = 1 + case % 6;
            let nc = nr + (case / 6) % 3;
            let coarse = case % 2 == 0;
            let c: Vec<f64> = (0..nr * nc).map(|_| if coarse { (next() * 4.0).floor() } else { next() - 0.5 }).collect();
            let col = solve(nr, nc, &c);
            assert!(is_injective(&col, nc), "case {case}: {col:?}");
            let total: f64 = col.iter().enumerate().map(|(i, &j)| c[i * nc + j]).sum();
            let best = brute_force(nr, nc, &c);
            assert!((total - best).abs() <= 1e-12, "case {case} ({nr}x{nc}): {total} vs optimum {best}");
        }
    }

    #[test]
    fn ties_go_to_the_lowest_free_index() {
        // all equal: the identity; repeated solves (reused buffers) give the same answer
        let mut a = Assignment::default();
        let mut col = vec![0; 4];
        for _ in 0..3 {
            a.solve(4, 6, |_, _| 1.0, &mut col);
            assert_eq!(col, vec![0, 1, 2, 3]);
        }
        // rows 0 and 1 both want column 2; row 1 then ties between 0 and 3: takes 0
        let c = [5.0, 5.0, 0.0, 5.0, /**/ 1.0, 9.0, 0.0, 1.0];
        assert_eq!(solve(2, 4, &c), vec![2, 0]);
    }

    #[test]
    fn empty_and_single() {
        assert_eq!(solve(0, 0, &[]), Vec::<usize>::new());
        assert_eq!(solve(0, 3, &[]), Vec::<usize>::new());
        assert_eq!(solve(1, 3, &[3.0, -1.0, 2.0]), vec![1]);
    }

    #[test]
    fn nan_costs_neither_panic_nor_loop() {
        let c = [f64::NAN, 1.0, f64::NAN, f64::NAN, 0.0, f64::NAN, f64::NAN, f64::NAN, f64::NAN];
        assert!(is_injective(&solve(3, 3, &c), 3));
        assert!(is_injective(&solve(2, 2, &[f64::NAN; 4]), 2));
    }
}
