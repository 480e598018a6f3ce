"""The accuracy contract measured: the accurate (factored) and the fast (K formed) paths
against a 40-digit reference, and what the accurate path costs, single gear and batch.

Gears: the paper's example (p = 4 and 12, the benchmark gear of compare.py), and the
three graded gears of the accuracy issue (ring held by 5e12 N m/rad beside a 250 N m/rad
carrier shaft, p = 4; sun held by 1e13 N/m bearings beside a 10 N m/rad shaft, p = 5;
the ring held by constraint, `fixed = true`, beside the 250 N m/rad shaft). For each:
the largest relative eigenvalue error of both paths against the reference (mpmath, 40
digits, the eigenvalues of F^T F from the same spring rows), the lowest frequency each
reports, and one core's time of one solve with vectors (`_core.solve_factored` against
`_core.solve`) and of a batch of mistuned samples (`pm.solve_batch` at the default rtol
against rtol = 1e-14, which sends every sample to the accurate path).

Writes its report section to benches/out/accuracy.md (overwritten, unless --no-write).
Usage: .venv/bin/python benches/accuracy.py [--quick] [--no-write]
"""

from __future__ import annotations

import math
import os
import sys

import mpmath as mp
import numpy as np

import planetmodes as pm
from planetmodes import _core

if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# the 40-digit reference of the test suite (the eigenvalues of F^T F from the same springs)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))
from compare import bench_gear  # noqa: E402
from test_accuracy import reference  # noqa: E402
from timing import best  # noqa: E402


def ring_held(fixed=False):
    return pm.PlanetaryGear.from_dict(pm.examples.held_ring_config(fixed=fixed))


def sun_held():
    return pm.PlanetaryGear.from_dict(pm.examples.held_sun_config())


def rel_error(lam, ref):
    top = ref[-1]
    worst = 0.0
    for x, r in zip(lam, ref):
        if r < 1e-27 * top:       # a structural zero: both paths must give exactly 0
            worst = max(worst, 0.0 if x == 0.0 else math.inf)
        else:
            worst = max(worst, float(abs((mp.mpf(float(x)) - r) / r)))
    return worst


def hz(lam):
    return math.sqrt(max(lam, 0.0)) / (2 * math.pi)


def main(quick=False, write=True):
    gears = [("paper gear, p = 4", bench_gear(4)), ("paper gear, p = 12", bench_gear(12)),
             ("ring held by 5e12 springs, 250 N m/rad shaft", ring_held()),
             ("sun held by 1e13 springs, 10 N m/rad shaft", sun_held()),
             ("ring held by `fixed = true`, 250 N m/rad shaft", ring_held(fixed=True))]
    samples = 64 if quick else 512
    rng = np.random.default_rng(1)
    rows = []
    for name, g in gears:
        args = (g.planets, g._counts, g._params)
        acc, _, _, _ = _core.solve_factored(*args, False, g._held)
        fast, _ = _core.solve(*args, False, g._held)
        ref = reference(g)
        t_acc = best(lambda: _core.solve_factored(*args, True, g._held))
        t_fast = best(lambda: _core.solve(*args, True, g._held))
        values = rng.uniform(0.95, 1.05, (samples, 1)) * g.resolved.sun_meshes[0]["stiffness"]
        t_batch = best(lambda: pm.solve_batch(g, "sun_mesh.stiffness", values, threads=1), 3)
        res = pm.solve_batch(g, "sun_mesh.stiffness", values, threads=1)
        t_batch_acc = best(lambda: pm.solve_batch(g, "sun_mesh.stiffness", values, threads=1, rtol=1e-14), 3)
        lowest = next((hz(x) for x, r in zip(acc, ref) if r >= 1e-27 * ref[-1]), 0.0)
        rows.append((name, g.n_free, rel_error(acc, ref), rel_error(fast, ref), lowest,
                     hz(fast[0]), t_fast * 1e6, t_acc * 1e6, t_batch / samples * 1e6,
                     t_batch_acc / samples * 1e6, res.path_counts()))
        print(rows[-1])
    lines = ["| gear | n | accurate: max rel. error | fast: max rel. error | lowest mode, accurate (Hz) "
             "| lowest, fast (Hz) | one solve with vectors, fast (us) | accurate (us) | batch per sample, "
             "default rtol (us) | batch, all accurate (us) | batch paths (default rtol) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        paths = ", ".join(f"{k} {v}" for k, v in r[10].items())
        lines.append(f"| {r[0]} | {r[1]} | {r[2]:.1e} | {r[3]:.1e} | {r[4]:.6g} | {r[5]:.6g} | {r[6]:.0f} "
                     f"| {r[7]:.0f} | {r[8]:.0f} | {r[9]:.0f} | {paths} |")
    print("\n".join(lines))
    if write:
        out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "out")
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "accuracy.md"), "w") as f:
            f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv, write="--no-write" not in sys.argv)
