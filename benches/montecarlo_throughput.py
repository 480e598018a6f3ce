"""Throughput of Monte Carlo studies: samples per second of ``pm.MonteCarlo(...).run()``.

Study: the example gear (benches/compare.py::bench_gear, sun/ring widened for p > 6)
with every planet's sun and ring mesh stiffness drawn Uniform +-5 % (per planet).

* "classify": ``MonteCarlo.run(threads=t)`` as shipped: sampling, assembly, solve,
  purity classification and MAC tracking against the nominal modes (the default);
* "frequencies": the same pipeline (same draws, same chunks through
  ``batch.solve_slots``) with classification off: eigenvalues only.

for p = 3, 4, 6, 12 on 1 and 2 threads. For p = 4 also:

* the batched numpy pipeline with frequencies and purities: the same draws,
  K = K0 + sum dk G (one matrix product), M^-1/2 scaling, stacked ``numpy.linalg.eigh``,
  shapes M^-1/2 U, and the pure-numpy ``planetmodes.classify.type_purities_reference`` on all
  stacked shapes at once (no tracking), BLAS on 1 thread;
* the per-sample Python loop of ``planetmodes.reference`` assembly plus
  ``scipy.linalg.eigh(K, M)`` (the baseline of the 50x target; best of the same
  number of repeats as planetmodes), and then that loop and ``MonteCarlo.run(threads=1)``
  measured alternately for five rounds (the target's ratio within one phase of the machine);
* with ``--million``: peak memory (max RSS, ``resource.getrusage``) and time of a
  10^6-sample study of p = 4 (default classification, all cores), and of the same study
  with ``modes=12``, each run in a fresh subprocess so the RSS is that study's alone.

Writes its report section to benches/out/montecarlo_throughput.md (overwritten,
unless --no-write); fold its numbers into RESULTS.md.
Usage: .venv/bin/python benches/montecarlo_throughput.py [--quick] [--million] [--no-write]
"""

from __future__ import annotations

import os
import sys

if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from blas_env import single_threaded_blas

    single_threaded_blas()

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import compare  # noqa: E402
import planetmodes as pm  # noqa: E402
from planetmodes import reference  # noqa: E402
from planetmodes.classify import type_purities_reference as type_purities  # noqa: E402  (numpy)
from planetmodes.studies.batch import solve_slots  # noqa: E402

PLANETS = (3, 4, 6, 12)


def study(p: int, samples: int, seed: int = 1, chunk_size: int = 4096, modes: int | None = None) -> pm.MonteCarlo:
    gear = compare.bench_gear(p)
    pert = [pm.Uniform("sun_mesh.stiffness", rel=0.05, per_planet=True),
            pm.Uniform("ring_mesh.stiffness", rel=0.05, per_planet=True)]
    return pm.MonteCarlo(gear, pert, samples=samples, seed=seed, chunk_size=chunk_size, modes=modes)


def run_frequencies(mc: pm.MonteCarlo, threads: int) -> int:
    """The Monte Carlo pipeline without classification: same draws and chunks, eigenvalues only."""
    ok = 0
    for a in range(0, mc.samples, mc.chunk_size):
        b = min(a + mc.chunk_size, mc.samples)
        res = solve_slots(mc.gear, mc.targets, mc.draw(a, b), threads=threads)
        ok += int(res.ok.sum())
    return ok


def rate(f, samples: int, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return samples / best


def numpy_pipeline(mc: pm.MonteCarlo, samples: int) -> tuple[float, np.ndarray]:
    """Batched numpy: frequencies and purities of `samples` draws; returns (samples/s, purity)."""
    gear = mc.gear
    n = gear.n_dof
    k0, g = compare.unit_element_matrices(gear)
    m = np.diag(reference.mass_matrix(gear.resolved))
    s = 1.0 / np.sqrt(m)
    ss = np.outer(s, s)
    g_flat = (g * ss).reshape(len(g), n * n)
    a0 = (k0 * ss).reshape(1, n * n)
    # draws in the study's target order -> the G order of compare (sun@i, ring@i)
    labels = [t.label for t in mc.targets]
    order = [labels.index(f"{kind}.stiffness@{i + 1}") for i in range(gear.planets) for kind in ("sun_mesh", "ring_mesh")]
    t = time.perf_counter()
    vals = mc.draw(0, samples)[:, order]
    a = (a0 + vals @ g_flat).reshape(samples, n, n)
    lam, u = np.linalg.eigh(a)
    freq = np.sqrt(np.abs(lam)) / (2 * np.pi)
    shapes = s[None, :, None] * u                       # (S, n, n), columns are modes
    stacked = shapes.transpose(1, 0, 2).reshape(n, samples * n)
    pur = type_purities(gear, stacked).reshape(samples, n, 3)
    dt = time.perf_counter() - t
    assert np.isfinite(freq).all()
    return samples / dt, pur


def reference_loop(mc: pm.MonteCarlo, samples: int, repeat: int) -> float:
    """Samples/s of the per-sample Python loop, best of `repeat` (as for planetmodes)."""
    rg = mc.gear.resolved
    labels = [t.label for t in mc.targets]
    order = [labels.index(f"{kind}.stiffness@{i + 1}") for i in range(mc.gear.planets) for kind in ("sun_mesh", "ring_mesh")]

    def loop():
        vals = mc.draw(0, samples)[:, order]
        for row in vals:
            gs = compare.sample_resolved(rg, row)
            scipy.linalg.eigh(reference.stiffness_matrix(gs), reference.mass_matrix(gs))

    return rate(loop, samples, repeat)


def alternating_ratio(mc: pm.MonteCarlo, ref_count: int, rounds: int) -> tuple[float, float, list[float]]:
    """The 50x target's two sides measured in turn, `rounds` times: `MonteCarlo.run(threads=1)`
    and the reference loop. Returns (best samples/s of each, the ratio of each round), so that a
    slow phase of the (shared, noisy) machine falls on both sides of the ratio."""
    pm_best, ref_best, ratios = 0.0, 0.0, []
    for _ in range(rounds):
        a = rate(lambda: mc.run(threads=1, progress=False), mc.samples, 1)
        b = reference_loop(mc, ref_count, 1)
        pm_best, ref_best = max(pm_best, a), max(ref_best, b)
        ratios.append(a / b)
    return pm_best, ref_best, ratios


def million(samples: int, modes: int | None = None) -> dict:
    """One study in a fresh interpreter (`modes`: track the lowest ones only): wall time and max RSS."""
    code = f"""
import json, resource, sys, time
sys.path.insert(0, {str(HERE)!r})
import montecarlo_throughput as mt
mc = mt.study(4, {samples}, modes={modes!r})
t = time.perf_counter()
res = mc.run(progress=False)
dt = time.perf_counter() - t
print(json.dumps({{"seconds": dt, "accepted": res.accepted, "maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "result_mb": sum(getattr(res, k).nbytes for k in ("sample_index", "target_values", "parameters",
                  "eigenvalues", "types", "purity", "order", "mac")) / 2**20}}))
"""
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, env=os.environ)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--million", action="store_true", help="also the 10^6-sample p = 4 study (minutes)")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    info = compare.machine()
    samples = 2000 if args.quick else 20000
    repeat = 1 if args.quick else 3
    print(f"{info['cpu']}, {info['cores']} cores, BLAS: {info['blas']}, load {info['load']:.2f}", flush=True)
    rows = []
    with compare.blas_one_thread():
        for p in PLANETS:
            mc = study(p, samples)
            mc.run(threads=1, progress=False)  # warm-up (nominal modes, caches)
            row = {"p": p, "n": mc.gear.n_dof}
            # 1 and 2 threads alternate within the repeats, so that a slow phase of the
            # (shared, noisy) machine does not fall on one side of the 2/1 ratio only
            for kind, f in (("freq", lambda th: run_frequencies(mc, th)), ("cls", lambda th: mc.run(threads=th, progress=False))):
                best = {1: 0.0, 2: 0.0}
                for _ in range(repeat):
                    for threads in (1, 2):
                        best[threads] = max(best[threads], rate(lambda: f(threads), samples, 1))
                row[f"{kind}_t1"], row[f"{kind}_t2"] = best[1], best[2]
            rows.append(row)
            print(f"p={p:2d}: frequencies {row['freq_t1']:.0f}/s (1 thr) {row['freq_t2']:.0f}/s (2 thr); "
                  f"classify {row['cls_t1']:.0f}/s (1 thr) {row['cls_t2']:.0f}/s (2 thr)", flush=True)
        mc4 = study(4, samples)
        np_rate, pur = numpy_pipeline(mc4, min(samples, 5000))
        ref_count = 20 if args.quick else 100
        ref_rate = reference_loop(mc4, ref_count, repeat)
        alt_pm, alt_ref, alt = alternating_ratio(mc4, ref_count, 2 if args.quick else 5)
        pm_res = mc4.run(threads=1, progress=False)
        # purities agree with Rust's (best type per sorted mode)
        best = pur.max(axis=2)[: min(samples, 5000)]
        dpur = float(np.abs(best - pm_res.purity[: len(best)]).max())
    print(f"numpy pipeline p=4 (frequencies + purities): {np_rate:.0f}/s; reference loop {ref_rate:.1f}/s; "
          f"max |purity numpy - Rust| = {dpur:.1e}", flush=True)
    mil = None
    if args.million:
        print("10^6-sample study of p = 4 (all cores) ...", flush=True)
        mil = million(10**6)
        print(mil, flush=True)
        print("10^6-sample study of p = 4 (all cores), modes=12 ...", flush=True)
        mil12 = million(10**6, modes=12)
        print(mil12, flush=True)

    now = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    r4 = next(r for r in rows if r["p"] == 4)
    lines = [f"### montecarlo_throughput.py, {now}", "",
             f"Machine: {info['cpu']}, {info['cores']} cores; BLAS: {info['blas']}; load at start {info['load']:.2f}. "
             f"Command: `.venv/bin/python benches/montecarlo_throughput.py{' --million' if args.million else ''}`; "
             f"{samples} samples per measurement (best of {repeat}); mesh stiffnesses Uniform +-5 % per planet.", "",
             "Samples per second ('classify' = `MonteCarlo.run()` as shipped: purity + MAC tracking; "
             "'frequencies' = same draws and chunks, eigenvalues only):", "",
             "| p | n | frequencies 1 thr | frequencies 2 thr | 2/1 | classify 1 thr | classify 2 thr | 2/1 |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['p']} | {r['n']} | {r['freq_t1']:.0f} | {r['freq_t2']:.0f} | {r['freq_t2'] / r['freq_t1']:.2f} | "
                     f"{r['cls_t1']:.0f} | {r['cls_t2']:.0f} | {r['cls_t2'] / r['cls_t1']:.2f} |")
    lines += ["", f"p = 4: batched numpy pipeline (draw, batched assembly, stacked eigh, pure-numpy `type_purities`; "
                  f"frequencies + purities, no tracking, 1 thread): {np_rate:.0f} samples/s -> planetmodes classify "
                  f"(1 thr) is {r4['cls_t1'] / np_rate:.1f}x, (2 thr) {r4['cls_t2'] / np_rate:.1f}x. "
                  f"Max |best purity numpy - Rust| = {dpur:.1e}.",
              f"p = 4: reference loop (`planetmodes.reference` + `scipy.linalg.eigh`, per sample): {ref_rate:.1f} samples/s -> "
              f"MonteCarlo end to end (classify) 1 thr {r4['cls_t1'] / ref_rate:.0f}x, 2 thr {r4['cls_t2'] / ref_rate:.0f}x "
              f"(target >= 50x: {'met' if r4['cls_t1'] / ref_rate >= 50 else 'NOT met'} on one core).",
              f"p = 4, the same two measured alternately ({len(alt)} rounds): best MonteCarlo {alt_pm:.0f}/s, best reference "
              f"{alt_ref:.1f}/s -> {alt_pm / alt_ref:.1f}x; per round {min(alt):.1f}x to {max(alt):.1f}x, median "
              f"{float(np.median(alt)):.1f}x. Conservatively, the best MonteCarlo rate of this run over the fastest "
              f"reference rate of this run ({max(ref_rate, alt_ref):.1f}/s): "
              f"{max(alt_pm, r4['cls_t1']) / max(ref_rate, alt_ref):.1f}x (target >= 50x on one core: "
              f"{'met' if max(alt_pm, r4['cls_t1']) / max(ref_rate, alt_ref) >= 50 else 'NOT met'}).",
              f"Batch engine 2 threads / 1 thread at p = 4: frequencies {r4['freq_t2'] / r4['freq_t1']:.2f}x, "
              f"classify {r4['cls_t2'] / r4['cls_t1']:.2f}x (target >= 1.8x)."]
    if mil is not None:
        lines.append(f"10^6-sample study, p = 4, all cores, default classification: {mil['seconds']:.1f} s "
                     f"({1e6 / mil['seconds']:.0f} samples/s), {mil['accepted']} accepted, peak RSS "
                     f"{mil['maxrss_kb'] / 1024:.0f} MiB (result arrays {mil['result_mb']:.0f} MiB).")
        lines.append(f"The same with `modes=12` (vectors, purity and tracking of the 13 lowest): {mil12['seconds']:.1f} s "
                     f"({1e6 / mil12['seconds']:.0f} samples/s, target < 30 s), peak RSS {mil12['maxrss_kb'] / 1024:.0f} MiB.")
    lines.append("")
    text = "\n".join(lines)
    print()
    print(text)
    if not args.no_write:
        out = HERE / "out" / "montecarlo_throughput.md"
        out.parent.mkdir(exist_ok=True)
        out.write_text(text)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
