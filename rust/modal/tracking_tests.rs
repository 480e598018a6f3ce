//! Tests of `modal::tracking` (a separate file to keep the module short).

use super::*;
use crate::modal::full::FullSolver;
use crate::modal::purity::GROUP_RTOL;
use crate::model::assembly::tests::sample_gear;
use crate::model::MeshField;

/// Fixed LCG in [0, 1) (no rand crate).
fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed.wrapping_add(0x9E3779B97F4A7C15);
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Modes of the example gear with p planets (mesh stiffness of planet 1 scaled by
/// `mistune`): (shapes, masses, group labels of the ascending eigenvalues).
fn gear_modes(p: usize, mistune: f64) -> (usize, Vec<f64>, Vec<f64>, Vec<usize>) {
    let (l, mut x) = sample_gear(p);
    x[l.sun_mesh(0, MeshField::Stiffness)] *= mistune;
    let n = l.n_dof();
    let mut s = FullSolver::new(&l, true);
    let (mut vals, mut q) = (vec![0.0; n], vec![0.0; n * n]);
    s.solve(&x, &mut vals, Some(&mut q)).unwrap();
    let atol = 1e-12 * vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut group_of = vec![0usize; n];
    for j in 1..n {
        let same = (vals[j] - vals[j - 1]).abs() <= GROUP_RTOL * vals[j].abs() + atol;
        group_of[j] = group_of[j - 1] + usize::from(!same);
    }
    (n, q, s.masses().to_vec(), group_of)
}

fn nominal(n: usize, shapes: &[f64], group_of: &[usize]) -> Nominal {
    let groups = group_of.iter().max().map_or(0, |g| g + 1);
    Nominal { n, shapes: shapes.to_vec(), group_of: group_of.to_vec(), groups }
}

/// A fixed pseudo-random permutation of 0..n.
fn shuffle(n: usize, seed: u64) -> Vec<usize> {
    let mut next = lcg(seed);
    let mut p: Vec<usize> = (0..n).collect();
    for k in (1..n).rev() {
        p.swap(k, (next() * (k + 1) as f64) as usize);
    }
    p
}

/// `q` with every group's columns mixed by a random orthogonal matrix (Gram-Schmidt).
fn rotate_in_groups(n: usize, q: &[f64], group_of: &[usize], seed: u64) -> Vec<f64> {
    let mut next = lcg(seed);
    let mut out = q.to_vec();
    for g in 0..=*group_of.iter().max().unwrap() {
        let cols: Vec<usize> = (0..n).filter(|&j| group_of[j] == g).collect();
        let k = cols.len();
        let mut o: Vec<Vec<f64>> = Vec::new();
        while o.len() < k {
            let mut v: Vec<f64> = (0..k).map(|_| next() - 0.5).collect();
            for u in &o {
                let d: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(u).for_each(|(a, b)| *a -= d * b);
            }
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm > 1e-3 {
                o.push(v.iter().map(|a| a / norm).collect());
            }
        }
        for (c, u) in cols.iter().zip(&o) {
            for i in 0..n {
                out[c * n + i] = cols.iter().zip(u).map(|(&s, w)| w * q[s * n + i]).sum();
            }
        }
    }
    out
}

#[test]
fn relabelled_modes_map_to_themselves() {
    // p = 6: TT pairs and a triple of planet modes; sample mode k is nominal mode perm[k]
    let (n, q, m, group_of) = gear_modes(6, 1.0);
    assert!(group_of.windows(2).filter(|w| w[0] == w[1]).count() > 10, "the gear has degenerate groups");
    let nom = nominal(n, &q, &group_of);
    let perm = shuffle(n, 3);
    let sample: Vec<f64> = perm.iter().flat_map(|&j| q[j * n..(j + 1) * n].to_vec()).collect();
    let (mut order, mut mac) = (vec![0u32; n], vec![0.0; n]);
    Tracker::new(&nom).track(&nom, &sample, &m, &mut order, &mut mac);
    for (k, &j) in perm.iter().enumerate() {
        assert_eq!(order[j] as usize, k, "nominal mode {j}");
    }
    assert!(mac.iter().all(|&v| v > 1.0 - 1e-9), "{mac:?}");
    // the free function, with sign and scale changes of the sample modes
    let scaled: Vec<f64> = sample.iter().enumerate().map(|(k, v)| v * if (k / n) % 2 == 0 { -3.0 } else { 0.5 }).collect();
    let (nominal_of, score) = track(n, n, n, &scaled, &q, &m, &group_of).unwrap();
    assert_eq!(nominal_of, perm);
    assert!(score.iter().all(|&v| v > 1.0 - 1e-9));
}

#[test]
fn groups_are_matched_as_subspaces_in_any_basis() {
    // a mistuned sample against the nominal modes and against a rotated basis of every
    // nominal group: the same group for every sample mode, the same scores
    let (n, q, m, group_of) = gear_modes(5, 1.0);
    let (_, qs, ms, _) = gear_modes(5, 1.05);
    let rotated = rotate_in_groups(n, &q, &group_of, 11);
    assert!(rotated.iter().zip(&q).any(|(a, b)| (a - b).abs() > 1e-3), "the basis changed");
    let (a, sa) = track(n, n, n, &qs, &q, &ms, &group_of).unwrap();
    let (b, sb) = track(n, n, n, &qs, &rotated, &ms, &group_of).unwrap();
    for i in 0..n {
        assert_eq!(group_of[a[i]], group_of[b[i]], "sample mode {i}");
        assert!((sa[i] - sb[i]).abs() <= 1e-12, "sample mode {i}: {} vs {}", sa[i], sb[i]);
    }
    assert!(sa.iter().any(|&v| v < 0.999), "the mistuning moves some modes out of their group");
    // rotated sample modes inside the groups: each lands in its own group, score 1
    let (c, sc) = track(n, n, n, &rotated, &q, &m, &group_of).unwrap();
    assert!((0..n).all(|i| group_of[c[i]] == group_of[i]));
    assert!(sc.iter().all(|&v| v > 1.0 - 1e-9));
}

/// Sample shapes whose MACs with the M-orthogonal nominal modes e_j / sqrt(m_j) are the
/// rows of `target` (each summing to 1): a_j = sqrt(target_j / m_j).
fn with_macs(target: &[[f64; 3]], m: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let sample = target.iter().flat_map(|row| (0..3).map(|j| (row[j] / m[j]).sqrt()).collect::<Vec<_>>()).collect();
    let nominal = (0..3).flat_map(|j| (0..3).map(move |i| if i == j { 1.0 / m[j].sqrt() } else { 0.0 })).collect();
    (sample, nominal)
}

#[test]
fn optimal_where_greedy_is_not() {
    let target = [[0.6, 0.4, 0.0], [0.55, 0.0, 0.45], [0.0, 0.1, 0.9]];
    let m = [2.0, 0.5, 1.5];
    let (sample, nom) = with_macs(&target, &m);
    // greedy by descending MAC: 0.9 (2, 2), 0.6 (0, 0), then 0.0 (1, 1): total 1.5
    let mut pairs: Vec<(f64, usize, usize)> = (0..3).flat_map(|i| (0..3).map(move |j| (target[i][j], i, j))).collect();
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut row_used, mut col_used, mut greedy) = ([false; 3], [false; 3], 0.0);
    for (v, i, j) in pairs {
        if !row_used[i] && !col_used[j] {
            (row_used[i], col_used[j], greedy) = (true, true, greedy + v);
        }
    }
    assert!((greedy - 1.5).abs() < 1e-12);
    // the optimum is unique: 0.4 + 0.55 + 0.9 = 1.85
    let (nominal_of, score) = track(3, 3, 3, &sample, &nom, &m, &[0, 1, 2]).unwrap();
    assert_eq!(nominal_of, vec![1, 0, 2]);
    for (s, want) in score.iter().zip([0.4, 0.55, 0.9]) {
        assert!((s - want).abs() < 1e-12, "{score:?}");
    }
    // the batch tracker (order = inverse) agrees
    let nm = nominal(3, &nom, &[0, 1, 2]);
    let (mut order, mut mac) = (vec![0u32; 3], vec![0.0; 3]);
    Tracker::new(&nm).track(&nm, &sample, &m, &mut order, &mut mac);
    assert_eq!(order, vec![1, 0, 2]);
}

/// All permutations of 0..n.
fn permutations(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![vec![]];
    }
    permutations(n - 1).into_iter().flat_map(|p| (0..n).map(move |k| { let mut q = p.clone(); q.insert(k, n - 1); q })).collect()
}

#[test]
fn random_cases_reach_the_brute_force_optimum_of_both_stages() {
    // random (non-orthogonal) shapes and masses, random group labels, some empty groups
    let mut next = lcg(5);
    for case in 0..150 {
        let n = 1 + case % 6;
        let dofs = n + case % 3;
        let sample: Vec<f64> = (0..dofs * n).map(|_| next() - 0.5).collect();
        let nom: Vec<f64> = (0..dofs * n).map(|_| next() - 0.5).collect();
        let m: Vec<f64> = (0..dofs).map(|_| 0.5 + next()).collect();
        let group_of: Vec<usize> = (0..n).map(|_| (next() * n as f64 * 0.7) as usize).collect();
        let (got, _) = track(dofs, n, n, &sample, &nom, &m, &group_of).unwrap();
        // the MACs and group scores by hand
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).zip(&m).map(|((x, y), w)| x * y * w).sum::<f64>();
        let col = |q: &[f64], j: usize| q[j * dofs..(j + 1) * dofs].to_vec();
        let mac = |i: usize, j: usize| {
            let (a, b) = (col(&sample, i), col(&nom, j));
            dot(&a, &b).powi(2) / (dot(&a, &a) * dot(&b, &b))
        };
        let score = |i: usize, g: usize| (0..n).filter(|&j| group_of[j] == g).map(|j| mac(i, j)).sum::<f64>();
        let total = |p: &[usize]| p.iter().enumerate().map(|(i, &j)| score(i, group_of[j])).sum::<f64>();
        let macs = |p: &[usize]| p.iter().enumerate().map(|(i, &j)| mac(i, j)).sum::<f64>();
        let all = permutations(n);
        let best = all.iter().map(|p| total(p)).fold(f64::NEG_INFINITY, f64::max);
        assert!((total(&got) - best).abs() <= 1e-12, "case {case}: {} vs {best}", total(&got));
        // among permutations with the same group of every sample mode, the best MACs
        let same_groups = all.iter().filter(|p| p.iter().zip(&got).all(|(&a, &b)| group_of[a] == group_of[b]));
        let best_mac = same_groups.map(|p| macs(p)).fold(f64::NEG_INFINITY, f64::max);
        assert!((macs(&got) - best_mac).abs() <= 1e-12, "case {case}: {} vs {best_mac}", macs(&got));
    }
}

#[test]
fn ties_are_broken_by_index_and_buffers_do_not_matter() {
    // three identical sample modes against e_0, e_1, e_2: every assignment ties
    let m = [1.0; 3];
    let same = [1.0; 9];
    let eye = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    // (with labels [1, 0, 1] the warm start gives rows 0 and 1 the two columns of group 1
    // and the search moves row 2, the last, to group 0)
    for (labels, want) in [([0, 1, 2], [0, 1, 2]), ([0, 0, 0], [0, 1, 2]), ([1, 0, 1], [0, 2, 1])] {
        let (got, score) = track(3, 3, 3, &same, &eye, &m, &labels).unwrap();
        assert_eq!(got, want, "labels {labels:?}");
        let size = |j: usize| labels.iter().filter(|&&g| g == labels[j]).count() as f64;
        assert!(score.iter().zip(&got).all(|(s, &j)| (s - size(j) / 3.0).abs() < 1e-12));
    }
    // a tracker reused across different samples answers as a fresh one
    let (n, q, _, group_of) = gear_modes(4, 1.0);
    let nom = nominal(n, &q, &group_of);
    let samples: Vec<(Vec<f64>, Vec<f64>)> = [1.07, 0.9, 1.07].iter().map(|&f| { let (_, s, m, _) = gear_modes(4, f); (s, m) }).collect();
    let run = |t: &mut Tracker, (s, m): &(Vec<f64>, Vec<f64>)| {
        let (mut order, mut mac) = (vec![0u32; n], vec![0.0; n]);
        t.track(&nom, s, m, &mut order, &mut mac);
        (order, mac.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
    };
    let mut reused = Tracker::new(&nom);
    let first = run(&mut reused, &samples[0]);
    run(&mut reused, &samples[1]);
    assert_eq!(run(&mut reused, &samples[2]), first);
    assert_eq!(run(&mut Tracker::new(&nom), &samples[2]), first);
}

#[test]
fn rectangular_and_empty_problems() {
    // two sample modes, four nominal modes: each gets a distinct best one
    let m = [1.0, 2.0];
    let nom = [1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, -1.0];
    let sample = [0.0, 1.0, 1.0, 0.1];
    let (got, score) = track(2, 2, 4, &sample, &nom, &m, &[0, 1, 2, 3]).unwrap();
    assert_eq!(got, vec![1, 0]);
    assert!((score[0] - 1.0).abs() < 1e-12 && score[1] > 0.9);
    // a group of two modes holds the single sample mode matched to it, on its better member
    let (got, score) = track(2, 1, 4, &sample[2..], &nom, &m, &[1, 1, 0, 0]).unwrap();
    assert_eq!(got, vec![0]);
    assert!((score[0] - 1.0).abs() < 1e-12, "span of e_0, e_1 holds every vector: {score:?}");
    assert_eq!(track(2, 0, 4, &[], &nom, &m, &[0, 1, 2, 3]).unwrap(), (vec![], vec![]));
    assert_eq!(track(0, 0, 0, &[], &[], &[], &[]).unwrap(), (vec![], vec![]));
    // zero DOFs: every MAC is 0
    assert_eq!(track(0, 2, 2, &[], &[], &[], &[0, 1]).unwrap(), (vec![0, 1], vec![0.0, 0.0]));
}

#[test]
fn bad_input_is_named() {
    let (m, eye) = ([1.0, 1.0], [1.0, 0.0, 0.0, 1.0]);
    let err = |r: Result<(Vec<usize>, Vec<f64>), SolveError>| r.unwrap_err().to_string();
    assert!(err(track(2, 2, 1, &eye, &eye[..2], &m, &[0])).contains("shapes_a: 2 modes"));
    assert!(err(track(2, 2, 2, &[1.0, f64::NAN, 0.0, 1.0], &eye, &m, &[0, 1])).contains("shapes_a[1, 0] (NaN)"));
    assert!(err(track(2, 2, 2, &eye, &eye, &[1.0, f64::INFINITY], &[0, 1])).contains("mass[1] (inf)"));
    assert!(err(track(2, 2, 2, &eye, &eye, &m, &[0, 2])).contains("group_of[1]: must be below 2, got 2"));
    assert!(err(track(2, 2, 2, &eye, &eye, &m, &[0])).contains("group_of: expected 2 entries, got 1"));
    let mut nom = nominal(2, &eye, &[0, 1]);
    assert!(nom.check(2).is_ok());
    nom.shapes[3] = f64::NAN;
    assert!(nom.check(2).unwrap_err().to_string().contains("nominal_shapes[1, 1]"));
    let nom = Nominal { n: 2, shapes: eye.to_vec(), group_of: vec![0, 5], groups: 2 };
    assert!(nom.check(2).unwrap_err().to_string().contains("group_of[1]: must be below 2, got 5"));
}

#[test]
fn nan_macs_give_a_permutation() {
    // NaN never comes from finite inputs (`track` rejects them), but the matcher must
    // still answer a permutation, a NaN counting as a score below every real one
    let mut next = lcg(17);
    let mut matcher = Matcher::default();
    for case in 0..60 {
        let n = 1 + case % 7;
        let mac: Vec<f64> = (0..n * n).map(|_| if next() < 0.3 { f64::NAN } else { next() }).collect();
        let group_of: Vec<usize> = (0..n).map(|_| (next() * n as f64 * 0.6) as usize).collect();
        let groups = group_of.iter().max().map_or(0, |g| g + 1);
        let mut nominal_of = vec![0; n];
        matcher.assign(n, n, &mac, &group_of, groups, &mut nominal_of);
        let mut seen = vec![false; n];
        assert!(nominal_of.iter().all(|&j| j < n && !std::mem::replace(&mut seen[j], true)), "case {case}: {nominal_of:?}");
    }
    // a NaN loses to a zero: sample mode 0 takes the zero of nominal mode 1
    let mut nominal_of = vec![0; 2];
    matcher.assign(2, 2, &[f64::NAN, 1.0, 0.0, 0.5], &[0, 1], 2, &mut nominal_of);
    assert_eq!(nominal_of, vec![1, 0]);
}

/// The example gear with p planets, two mesh stiffness slots and three samples of them
/// (row-major): two mistuned, the last one the nominal gear itself.
fn batch_case(p: usize) -> (crate::model::Layout, Vec<f64>, [usize; 2], Vec<f64>) {
    let (l, x) = sample_gear(p);
    let slots = [l.sun_mesh(0, MeshField::Stiffness), l.ring_mesh(3 % p, MeshField::Stiffness)];
    let values = vec![x[slots[0]] * 1.2, x[slots[1]] * 0.9, x[slots[0]] * 0.7, x[slots[1]] * 1.4, x[slots[0]], x[slots[1]]];
    (l, x, slots, values)
}

#[test]
fn batch_tracking_is_the_free_function_and_the_nominal_maps_to_itself() {
    use crate::batch::{solve_batch, BatchOptions};
    for p in [3, 5] {
        let (l, x, slots, values) = batch_case(p);
        let (n, q, _, group_of) = gear_modes(p, 1.0);
        assert!(group_of[n - 1] + 1 < n - 4, "p = {p}: degenerate groups");
        let nom = nominal(n, &q, &group_of);
        // pairs of samples (interleaved solves) and a single one, on two threads
        let opts = BatchOptions { shapes: true, purity: false, track: Some(&nom), threads: Some(2), ..Default::default() };
        let out = solve_batch(&l, &x, &slots, &values, &opts).unwrap();
        let mut s = FullSolver::new(&l, false);
        for r in 0..3 {
            let vecs = &out.shapes[r * n * n..(r + 1) * n * n];
            let mut xs = x.clone();
            (xs[slots[0]], xs[slots[1]]) = (values[2 * r], values[2 * r + 1]);
            s.solve(&xs, &mut vec![0.0; n], None).unwrap();
            let (nominal_of, score) = track(n, n, n, vecs, &q, s.masses(), &group_of).unwrap();
            for (i, &j) in nominal_of.iter().enumerate() {
                assert_eq!(out.order[r * n + j] as usize, i, "p = {p}, sample {r}, nominal mode {j}");
                assert!((out.mac[r * n + j] - score[i]).abs() <= 1e-12);
            }
        }
        // the unperturbed sample, in the same solver's basis as the nominal: every mode
        // to itself, degenerate members included
        assert!((0..n).all(|j| out.order[2 * n + j] as usize == j), "p = {p}: {:?}", &out.order[2 * n..]);
        assert!(out.mac[2 * n..].iter().all(|&v| v > 1.0 - 1e-9));
    }
}

#[test]
fn batch_checks_the_nominal() {
    use crate::batch::{solve_batch, BatchOptions};
    let (l, x, slots, values) = batch_case(3);
    let (n, q, _, group_of) = gear_modes(3, 1.0);
    let run = |nom: &Nominal| {
        let opts = BatchOptions { shapes: false, purity: false, track: Some(nom), threads: Some(1), ..Default::default() };
        solve_batch(&l, &x, &slots, &values, &opts).err().expect("rejected").to_string()
    };
    let mut nom = nominal(n, &q, &group_of);
    nom.shapes[5] = f64::NAN;
    let err = run(&nom);
    assert!(err.contains("nominal_shapes[5, 0]"), "{err}");
    nom.shapes[5] = 0.0;
    nom.group_of[2] = nom.groups;
    let err = run(&nom);
    assert!(err.contains(&format!("group_of[2]: must be below {}", nom.groups)), "{err}");
}

#[test]
fn a_non_finite_entry_is_named_wherever_it_is() {
    // in the eight-lane part and in the tail of a 3 x 7 column-major array
    let finite: Vec<f64> = (0..21).map(|i| i as f64 * 1e300).collect();
    assert!(check_finite("shapes_a", &finite, 3).is_ok());
    for (k, bad) in [(0, f64::NAN), (9, f64::INFINITY), (17, f64::NEG_INFINITY), (20, f64::NAN)] {
        let mut a = finite.clone();
        a[k] = bad;
        let e = check_finite("shapes_a", &a, 3).unwrap_err().to_string();
        assert!(e.contains(&format!("shapes_a[{}, {}]", k % 3, k / 3)), "{e}");
    }
}

#[test]
fn a_reused_pair_tracker_gives_the_fresh_result() {
    let (n, q, m, g) = gear_modes(4, 1.02);
    let (_, q0, _, g0) = gear_modes(4, 1.0);
    let mut pair = PairTracker::default();
    for (a, b, labels) in [(&q, &q0, &g0), (&q0, &q, &g), (&q, &q0, &g0)] {
        pair.track(n, n, n, a, b, &m, labels).unwrap();
        let (of, score) = track(n, n, n, a, b, &m, labels).unwrap();
        assert_eq!(pair.nominal_of, of);
        assert_eq!(pair.score, score);
    }
}
