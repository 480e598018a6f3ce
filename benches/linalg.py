"""`pm.linalg.eigh` against `numpy.linalg.eigh` / `eigvalsh` on stacks of random
symmetric matrices, one core (threads=1, BLAS limited to 1 thread), in one run.

For n = 12, 24, 42, 90, 192 a stack of S random symmetric matrices (S = 2000 for
n = 42; fewer for larger n, so that each timing is about a second) is solved by both,
with vectors and values only, best of 3 repeats. Also the accuracy of both against a
high-precision solve (mpmath, 40 digits) on 5 of the n = 42 matrices: the largest
eigenvalue error relative to the largest |eigenvalue|.

Writes its report section to benches/out/linalg.md (overwritten, unless --no-write);
fold its table into RESULTS.md.
Usage: .venv/bin/python benches/linalg.py [--quick] [--no-write]
"""

from __future__ import annotations

import os
import sys

if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from blas_env import single_threaded_blas

    single_threaded_blas()

import numpy as np  # noqa: E402

import planetmodes as pm  # noqa: E402
from timing import best  # noqa: E402

SIZES = {12: 8000, 24: 4000, 42: 2000, 90: 300, 192: 40}


def stack(count, n, seed=0):
    a = np.random.default_rng(seed).standard_normal((count, n, n))
    return (a + a.transpose(0, 2, 1)) / 2


def accuracy(n=42, count=5):
    import mpmath as mp

    mp.mp.dps = 40
    a = stack(count, n, seed=7)
    ours = pm.linalg.eigh(a, vectors=False, threads=1)
    theirs = np.linalg.eigvalsh(a)
    e_ours = e_theirs = 0.0
    for s in range(count):
        exact = np.array([float(x) for x in sorted(mp.eigsy(mp.matrix(a[s].tolist()))[0])])
        scale = np.abs(exact).max()
        e_ours = max(e_ours, np.abs(ours[s] - exact).max() / scale)
        e_theirs = max(e_theirs, np.abs(theirs[s] - exact).max() / scale)
    return e_ours, e_theirs


def main(quick=False, write=True):
    rows = []
    for n, count in SIZES.items():
        if quick:
            count = max(4, count // 10)
        a = stack(count, n, seed=n)
        t_vec = best(lambda: pm.linalg.eigh(a, threads=1), 3)
        t_np_vec = best(lambda: np.linalg.eigh(a))
        t_val = best(lambda: pm.linalg.eigh(a, vectors=False, threads=1))
        t_np_val = best(lambda: np.linalg.eigvalsh(a))
        rows.append((n, count, t_vec / count * 1e6, t_np_vec / count * 1e6, t_np_vec / t_vec,
                     t_val / count * 1e6, t_np_val / count * 1e6, t_np_val / t_val))
        print(f"n={n:4d} S={count:5d}  vectors {rows[-1][2]:9.1f} us vs numpy {rows[-1][3]:9.1f} us "
              f"({rows[-1][4]:.2f}x)  values {rows[-1][5]:9.1f} us vs {rows[-1][6]:9.1f} us ({rows[-1][7]:.2f}x)")
    e_ours, e_theirs = accuracy()
    print(f"accuracy (n = 42, relative to max |lambda|): planetmodes {e_ours:.2e}, numpy {e_theirs:.2e}")
    lines = ["| n | stack | eigh, vectors (us/matrix) | numpy.linalg.eigh | speed-up | values only (us) "
             "| numpy.linalg.eigvalsh | speed-up |", "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]} | {r[2]:.1f} | {r[3]:.1f} | {r[4]:.2f}x | {r[5]:.1f} | {r[6]:.1f} | {r[7]:.2f}x |")
    lines.append("")
    lines.append(f"Accuracy on 5 random 42 x 42 matrices against a 40-digit solve (largest error / max |lambda|): "
                 f"planetmodes {e_ours:.2e}, numpy {e_theirs:.2e}.")
    if write:
        out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "out")
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "linalg.md"), "w") as f:
            f.write("\n".join(lines) + "\n")
    return rows


if __name__ == "__main__":
    main(quick="--quick" in sys.argv, write="--no-write" not in sys.argv)
