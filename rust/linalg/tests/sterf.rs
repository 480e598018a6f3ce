//! The root-free QL/QR ([`sterf`]) on analytic spectra, split blocks, both
//! orientations and the ends of the safe range.

use crate::linalg::sterf::sterf;

#[test]
fn toeplitz_eigenvalues_and_splits() {
    // tridiag(-1, 2, -1): lambda_k = 2 - 2 cos(k pi / (n + 1)); then the same with
    // a zero in e (two blocks) and a graded diagonal (QR chosen for some blocks)
    for n in [1, 2, 3, 10, 42, 90] {
        let (mut d, mut e) = (vec![2.0; n], vec![-1.0; n]);
        sterf(n, &mut d, &mut e).unwrap();
        d.sort_by(f64::total_cmp);
        for (k, x) in d.iter().enumerate() {
            let want = 2.0 - 2.0 * ((k + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
            assert!((x - want).abs() < 1e-14 * 4.0 * n as f64, "n={n} k={k}: {x} vs {want}");
        }
    }
    let n = 12;
    let (mut d, mut e) = (vec![2.0; n], vec![-1.0; n]);
    e[4] = 0.0;
    sterf(n, &mut d, &mut e).unwrap();
    d.sort_by(f64::total_cmp);
    let mut want: Vec<f64> = [5usize, 7]
        .iter()
        .flat_map(|&m| (1..=m).map(move |k| 2.0 - 2.0 * (k as f64 * std::f64::consts::PI / (m + 1) as f64).cos()))
        .collect();
    want.sort_by(f64::total_cmp);
    for (x, w) in d.iter().zip(&want) {
        assert!((x - w).abs() < 1e-14 * 50.0, "{x} vs {w}");
    }
    // near the ends of the range the callers allow (entries up to 1e150, down to
    // 1e-150): u ~ entry^3 in Bulge::step only stays finite because each block is
    // normalized first
    for scale in [1e-150, 1e-140, 1e140, 1e150] {
        let n = 42;
        let (mut d, mut e) = (vec![2.0 * scale; n], vec![-scale; n]);
        sterf(n, &mut d, &mut e).unwrap();
        d.sort_by(f64::total_cmp);
        for (k, x) in d.iter().enumerate() {
            let want = scale * (2.0 - 2.0 * ((k + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos());
            assert!((x - want).abs() < 1e-14 * 4.0 * n as f64 * scale, "scale={scale:e} k={k}: {x:e} vs {want:e}");
        }
    }
    // graded, both orientations: trace and sum of squares are kept
    for rev in [false, true] {
        let mut d: Vec<f64> = (0..n).map(|i| 10f64.powi(i as i32 % 7)).collect();
        let mut e: Vec<f64> = (0..n).map(|i| 0.3 * 10f64.powf((i % 7) as f64 / 2.0)).collect();
        e[n - 1] = 0.0;
        if rev {
            d.reverse();
            e[..n - 1].reverse();
        }
        let trace: f64 = d.iter().sum();
        let frob: f64 = d.iter().map(|x| x * x).sum::<f64>() + 2.0 * e.iter().map(|x| x * x).sum::<f64>();
        sterf(n, &mut d, &mut e).unwrap();
        assert!((d.iter().sum::<f64>() - trace).abs() < 1e-13 * trace);
        assert!((d.iter().map(|x| x * x).sum::<f64>() - frob).abs() < 1e-13 * frob);
    }
}
