"""Accuracy and time of the first-order Monte Carlo (`MonteCarlo.run_first_order`) against
the exact batch (`MonteCarlo.run`), on the paper's 4-planet gear: mesh stiffness and planet
mass per planet and the planet angles perturbed. Prints one line per case; run with
``.venv/bin/python benches/first_order_mc.py`` (about half a minute)."""

import time

import numpy as np

import planetmodes as pm


def main(samples: int = 2000) -> None:
    gear = pm.examples.eritenel_parker_2009(planets=4)
    for rel in (0.01, 0.05):
        study = pm.MonteCarlo(gear, [pm.Normal("sun_mesh.stiffness", rel_std=rel, per_planet=True),
                                     pm.Normal("planet.mass", rel_std=rel, per_planet=True),
                                     pm.Normal("planet_angles_deg", std=20 * rel)], samples=samples, seed=2)
        t = time.perf_counter()
        ex = study.run(progress=False, threads=1)
        t_exact = time.perf_counter() - t
        for second in (False, True):
            t = time.perf_counter()
            fo = study.run_first_order(second_order=second)
            t_fo = time.perf_counter() - t
            exact = ex.tracked_frequencies_hz.copy()
            for g in fo.groups:   # the prediction is ascending inside a cluster
                exact[:, g] = np.sort(exact[:, g], axis=1)
            nz = fo.nominal_frequencies_hz > 0
            pred = fo.frequencies_hz[ex.sample_index][:, nz]
            err = np.abs(pred - exact[:, nz]) / exact[:, nz]
            est = fo.error_hz[ex.sample_index][:, nz] / exact[:, nz]
            print(f"rel_std {rel:.2f} second_order={second!s:5}  exact {t_exact:.2f} s  first-order "
                  f"{t_fo:.2f} s  rel. error median {np.median(err):.1e} p99 {np.quantile(err, 0.99):.1e} "
                  f"max {err.max():.1e}  error <= 2 x estimate for {np.mean(err <= 2 * est + 1e-12):.3f}")


if __name__ == "__main__":
    main()
