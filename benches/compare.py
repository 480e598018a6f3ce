"""planetmodes against numpy / scipy on the same gears and the same samples, in one run.

For p = 3, 4, 6, 8, 12 planets (n = 6 (p + 3) DOFs) the example gear of Eritenel &
Parker (2009) is mistuned: the 2p mesh stiffnesses (sun and ring, per planet) are
drawn uniformly within +-5 % of nominal (fixed seed). Every sample is solved by

* planetmodes, batch engine: ``pm.solve_batch(..., threads=1)``, frequencies only
  and with shapes (assembly + scaling + eigen-solve in Rust, results to numpy);
* planetmodes, single-gear path: one ``_core.solve`` call per sample from Python;
* the pure-numpy reference: ``planetmodes.reference`` assembly (one element at a
  time) plus ``scipy.linalg.eigh(K, M)`` per sample, in a Python loop;
* the best batched numpy pipeline: K assembled for all samples at once (K is linear
  in the element stiffnesses: K = K0 + sum_e dk_e G_e, one matrix product), scaled
  by M^-1/2, then one stacked ``numpy.linalg.eigvalsh`` / ``numpy.linalg.eigh``.
  Reported twice: eigen-solve only (assembly excluded) and assembly included.

Also the structured solver against the full solve for the (tuned) nominal gear.
Everything runs on one core (threads=1, BLAS limited to 1 thread). Prints time
per sample, ratios and GFLOP/s (dense symmetric EVD: 4/3 n^3 flops for eigenvalues
only, 9 n^3 with vectors), checks that all frequencies agree, writes the report
section to benches/out/compare.md (overwritten; fold its tables into RESULTS.md)
and draws benches/cost_vs_p.png.

OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE, when set, pin OpenBLAS to another kernel:
for a fair comparison the script re-executes itself once without both (and with
OPENBLAS_NUM_THREADS=1) before numpy is imported, and reports the kernel in use.

Usage: .venv/bin/python benches/compare.py [--quick] [--no-write]
"""

from __future__ import annotations

import os
import sys

if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from blas_env import single_threaded_blas

    single_threaded_blas()

import argparse  # noqa: E402
import copy  # noqa: E402
import datetime  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

import planetmodes as pm  # noqa: E402
from planetmodes import _core, reference  # noqa: E402

HERE = Path(__file__).resolve().parent
PLANETS = (3, 4, 6, 8, 12)
REL = 0.05  # +-5 % uniform on every mesh stiffness


# ---- machine ----------------------------------------------------------------------------
def machine() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    blas = "unknown"
    try:
        from threadpoolctl import threadpool_info

        libs = [f"{i['internal_api']} {i['version']} {i.get('architecture', '?')} ({i['num_threads']} thr)"
                for i in threadpool_info() if i.get("user_api") == "blas"]
        blas = "; ".join(dict.fromkeys(libs)) or blas
    except ImportError:
        cfg = np.show_config(mode="dicts") if "mode" in np.show_config.__code__.co_varnames else {}
        b = cfg.get("Build Dependencies", {}).get("blas", {}) if isinstance(cfg, dict) else {}
        blas = f"{b.get('name', '?')} {b.get('version', '')} (threadpoolctl not installed: kernel unknown)"
    return {"cpu": cpu, "cores": os.cpu_count(), "blas": blas, "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "planetmodes": pm.__version__,
            "unset": os.environ.get("PM_COMPARE_UNSET", "") or "none were set",
            "load": os.getloadavg()[0]}


def blas_one_thread():
    try:
        from threadpoolctl import threadpool_limits

        return threadpool_limits(1)
    except ImportError:
        import contextlib

        return contextlib.nullcontext()


# ---- timing -----------------------------------------------------------------------------
def best_of(f, repeat: int) -> tuple[float, object]:
    """Min wall time of `repeat` calls (s) and the last result."""
    best, out = interleaved({"f": f}, repeat)
    return best["f"], out["f"]


def interleaved(fns: dict, repeat: int) -> tuple[dict, dict]:
    """Min wall time (s) of each function over `repeat` rounds, and its last result.
    The functions take turns within every round, so a slow phase of the machine (this
    VM's speed swings by tens of percent over seconds) hits planetmodes and numpy alike
    and cannot decide a ratio by itself."""
    best = {k: math.inf for k in fns}
    out: dict = {}
    for _ in range(repeat):
        for k, f in fns.items():
            t = time.perf_counter()
            out[k] = f()
            best[k] = min(best[k], time.perf_counter() - t)
    return best, out


# ---- the gears and samples ----------------------------------------------------------------
def sun_radius(p: int) -> float:
    """Sun base radius with room for p planets (benches/common/mod.rs::sun_radius): Table 1's
    0.024 m up to p = 6, above 15 % over the touching limit r_p (1 / sin(pi / p) - 1)."""
    need = 1.15 * 0.016 * (1.0 / math.sin(math.pi / p) - 1.0)
    return 0.024 if p <= 6 else max(0.024, need)


def bench_gear(p: int):
    """The example gear with p planets; sun and ring radii widened for p > 6 (ring = sun + 2 r_p)."""
    cfg = pm.examples.eritenel_parker_2009_config(planets=min(p, pm.examples.max_planets()))
    cfg["planets"] = p                  # equally spaced (the default angles)
    cfg.pop("planet_angles_deg", None)
    rs = sun_radius(p)
    cfg["sun"]["base_radius"] = rs
    cfg["ring"]["base_radius"] = rs + 0.032
    return pm.PlanetaryGear.from_dict(cfg)


def mesh_paths(p: int) -> list[str]:
    return [f"{m}.stiffness@{i + 1}" for i in range(p) for m in ("sun_mesh", "ring_mesh")]


def samples(gear, count: int, seed: int) -> np.ndarray:
    nominal = []
    for i in range(gear.planets):
        nominal += [gear.resolved.sun_meshes[i]["stiffness"], gear.resolved.ring_meshes[i]["stiffness"]]
    rng = np.random.default_rng(seed)
    return np.asarray(nominal) * (1.0 + REL * rng.uniform(-1.0, 1.0, size=(count, len(nominal))))


def sample_resolved(rg, row):
    """The ResolvedGear of one sample (mesh stiffnesses replaced)."""
    out = copy.copy(rg)
    sun = [dict(m) for m in rg.sun_meshes]
    ring = [dict(m) for m in rg.ring_meshes]
    for i in range(rg.planets):
        sun[i]["stiffness"], ring[i]["stiffness"] = row[2 * i], row[2 * i + 1]
    object.__setattr__(out, "sun_meshes", tuple(sun))
    object.__setattr__(out, "ring_meshes", tuple(ring))
    return out


def unit_element_matrices(gear) -> tuple[np.ndarray, np.ndarray]:
    """K0 without the mesh springs, and G (2p, n, n): the unit-stiffness matrix a a^T of
    every mesh spring in sample-column order (sun_mesh@1, ring_mesh@1, ...)."""
    n = gear.n_dof
    els = reference.elements(gear.resolved)
    k0 = np.zeros((n, n))
    g = np.zeros((2 * gear.planets, n, n))
    for _, param, k, rows in els:
        a = np.zeros(n)
        for body, row in rows:
            a[6 * body:6 * body + 6] += row
        base, _, planet = param.partition("@")
        if base in ("sun_mesh.stiffness", "ring_mesh.stiffness"):
            i = int(planet) - 1
            g[2 * i + (0 if base.startswith("sun") else 1)] = np.outer(a, a)
        else:
            k0 += k * np.outer(a, a)
    return k0, g


# ---- one planet count -----------------------------------------------------------------------
def run_p(p: int, count: int, ref_count: int, repeat: int, seed: int) -> dict:
    gear = bench_gear(p)
    n = gear.n_dof
    vals = samples(gear, count, seed)
    paths = mesh_paths(p)
    r: dict = {"p": p, "n": n, "samples": count, "ref_samples": ref_count}

    # planetmodes single-gear path: one Rust call per sample from Python
    names = _core.param_names(p, gear._counts)
    slots = [names.index(f"{m}.stiffness@{i + 1}") for i in range(p) for m in ("sun_mesh", "ring_mesh")]
    params = np.repeat(gear._params[None, :], count, axis=0)
    params[:, slots] = vals

    def single(vectors):
        out = None
        for row in params:
            out = _core.solve(p, gear._counts, row, vectors)
        return out

    # structured vs full, nominal (tuned) gear, one call each
    reps = max(200, 20000 // n)

    def loop(f):
        for _ in range(reps):
            f()

    # pure-numpy reference assembly + scipy.linalg.eigh per sample (Python loop)
    rg = gear.resolved

    def reference_loop():
        out = []
        for row in vals[:ref_count]:
            g = sample_resolved(rg, row)
            k, m = reference.stiffness_matrix(g), reference.mass_matrix(g)
            out.append(scipy.linalg.eigh(k, m, eigvals_only=False)[0])
        return np.array(out)

    t, lam_ref = best_of(reference_loop, 1)
    r["reference_loop"] = t / ref_count

    # batched numpy: assembly for all samples at once, scaling, stacked eigvalsh / eigh
    k0, g = unit_element_matrices(gear)
    s = 1.0 / np.sqrt(np.diag(reference.mass_matrix(rg)))
    ss = np.outer(s, s)
    g_flat = (g * ss).reshape(len(g), n * n)
    a0 = k0 * ss

    def assemble_all():
        return (a0.reshape(1, n * n) + vals @ g_flat).reshape(count, n, n)

    a = assemble_all()

    # planetmodes eigen-solve alone on the same pre-scaled matrices: one _core.eigh_scaled
    # call per sample (M = I), Python call overhead included (numpy's stacked call has none)
    ones = np.ones(n)

    def eig_loop(vectors):
        out = None
        for ai in a:
            out = _core.eigh_scaled(ai, ones, vectors=vectors)
        return out

    # every timed function takes its turn in each round (see `interleaved`)
    fns = {
        "pm_values": lambda: pm.solve_batch(gear, paths, vals, threads=1),
        "np_eigvalsh": lambda: np.linalg.eigvalsh(a),
        "pm_vectors": lambda: pm.solve_batch(gear, paths, vals, shapes=True, threads=1),
        "np_eigh": lambda: np.linalg.eigh(a),
        "pm_vectors_purity": lambda: pm.solve_batch(gear, paths, vals, purity=True, threads=1),
        "pm_eig_values": lambda: eig_loop(False),
        "pm_eig_vectors": lambda: eig_loop(True),
        "np_assembly": assemble_all,
        "pm_single_values": lambda: single(False),
        "pm_single_vectors": lambda: single(True),
    }
    best, out = interleaved(fns, repeat)
    for k, t in best.items():
        r[k] = t / count
    res_v, res_q, res_c = out["pm_values"], out["pm_vectors"], out["pm_vectors_purity"]
    assert res_v.ok.all() and res_q.ok.all() and res_c.ok.all()
    lam_pm, lam_np, (lam_np2, _) = res_v.eigenvalues, out["np_eigvalsh"], out["np_eigh"]

    loops = {}
    for vec in (False, True):
        key = "vectors" if vec else "values"
        loops[f"structured_{key}"] = lambda vec=vec: loop(lambda: _core.solve_structured(p, gear._counts, gear._params, vec))
        loops[f"full_{key}"] = lambda vec=vec: loop(lambda: _core.solve(p, gear._counts, gear._params, vec))
    # five times the rounds: these loops are short (2 ms structured at p = 12), so more
    # turns give both sides the same better chance of a quiet phase of the VM
    best, _ = interleaved(loops, 5 * repeat)
    for k, t in best.items():
        r[k] = t / reps

    # agreement: eigenvalues relative to the largest, and frequencies of the lowest modes
    top = np.abs(lam_np).max()
    r["max_dlam_np"] = float(np.abs(lam_pm - lam_np).max() / top)
    r["max_dlam_np_vec"] = float(np.abs(res_q.eigenvalues - lam_np2).max() / top)
    r["max_dlam_ref"] = float(np.abs(lam_pm[:ref_count] - lam_ref).max() / top)
    f_pm, f_np = np.sqrt(lam_pm) / (2 * np.pi), np.sqrt(np.abs(lam_np)) / (2 * np.pi)
    r["max_df_rel"] = float((np.abs(f_pm - f_np) / f_np).max())
    assert r["max_dlam_np"] < 1e-12 and r["max_dlam_ref"] < 1e-12 and r["max_dlam_np_vec"] < 1e-12, r
    assert r["max_df_rel"] < 1e-8, r
    return r


def fmt_us(t: float) -> str:
    return f"{t * 1e6:.1f}"


def gflops(n: int, t: float, vectors: bool) -> float:
    return (9.0 if vectors else 4.0 / 3.0) * n**3 / t / 1e9


TARGETS = (
    ("vectors, solver alone: _core.eigh_scaled per sample (incl. Python call) vs stacked np.linalg.eigh, "
     "same pre-scaled matrices", "np_eigh", "pm_eig_vectors", 1.5),
    ("values, solver alone: _core.eigh_scaled per sample (incl. Python call) vs stacked np.linalg.eigvalsh, "
     "same pre-scaled matrices", "np_eigvalsh", "pm_eig_values", 2.0),
    ("vectors: batch purity=True (assembly + solve with vectors + classification, shapes stay in Rust) "
     "vs stacked np.linalg.eigh (solve only)", "np_eigh", "pm_vectors_purity", 1.5),
    ("vectors: batch shapes=True (as above, no classification, shapes (S, n, n) copied to numpy) "
     "vs stacked np.linalg.eigh (solve only)", "np_eigh", "pm_vectors", 1.5),
    ("values: batch (assembly+solve) vs stacked np.linalg.eigvalsh (solve only)", "np_eigvalsh", "pm_values", 2.0),
)


def report(rows: list[dict], info: dict, command: str) -> str:
    now = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    lines = [f"### compare.py, {now}", "",
             f"Machine: {info['cpu']}, {info['cores']} cores; BLAS: {info['blas']}; "
             f"numpy {info['numpy']}, scipy {info['scipy']}, Python {info['python']}; "
             f"OPENBLAS_CORETYPE/L2_SIZE unset for this run: {info['unset']}; load at start {info['load']:.2f}.",
             f"Command: `{command}` (one core: threads=1, BLAS 1 thread).", "",
             "Time per sample in microseconds (min of repeats). pm = planetmodes; 'eigen' = one `_core.eigh_scaled` "
             "call per sample on the same pre-scaled matrices as np (the solver alone, Python call included); "
             "'batch' = `pm.solve_batch(threads=1)` "
             "including assembly and results to numpy; 'single' = one `_core.solve` call per sample from Python; "
             "np = stacked numpy on pre-scaled matrices, assembly excluded (np asm = the batched numpy assembly "
             "and scaling, add it for 'assembly included'); ref = `planetmodes.reference` assembly + "
             "`scipy.linalg.eigh(K, M)` per sample in a Python loop.", "",
             "| p | n | pm eigen values | pm eigen vectors | pm batch values | pm batch vectors (shapes=True) | pm batch vectors+purity (purity=True) | pm single values | pm single vectors | np eigvalsh | np eigh "
             "| np asm | ref loop | values: np/pm | vectors: np/pm (shapes) | values: (np+asm)/pm | ref/pm vectors "
             "| GFLOP/s pm values | GFLOP/s pm vectors | GFLOP/s np eigvalsh | GFLOP/s np eigh | max dlam/lam_max |",
             "|" + "---|" * 22]
    for r in rows:
        n = r["n"]
        lines.append("| " + " | ".join([
            str(r["p"]), str(n), fmt_us(r["pm_eig_values"]), fmt_us(r["pm_eig_vectors"]),
            fmt_us(r["pm_values"]), fmt_us(r["pm_vectors"]), fmt_us(r["pm_vectors_purity"]),
            fmt_us(r["pm_single_values"]),
            fmt_us(r["pm_single_vectors"]), fmt_us(r["np_eigvalsh"]), fmt_us(r["np_eigh"]), fmt_us(r["np_assembly"]),
            fmt_us(r["reference_loop"]),
            f"{r['np_eigvalsh'] / r['pm_values']:.2f}", f"{r['np_eigh'] / r['pm_vectors']:.2f}",
            f"{(r['np_eigvalsh'] + r['np_assembly']) / r['pm_values']:.2f}",
            f"{r['reference_loop'] / r['pm_vectors']:.0f}",
            f"{gflops(n, r['pm_values'], False):.2f}", f"{gflops(n, r['pm_vectors'], True):.2f}",
            f"{gflops(n, r['np_eigvalsh'], False):.2f}", f"{gflops(n, r['np_eigh'], True):.2f}",
            f"{max(r['max_dlam_np'], r['max_dlam_ref'], r['max_dlam_np_vec']):.1e}",
        ]) + " |")
    lines += ["", "Structured solver (tuned nominal gear, one `_core` call, microseconds):", "",
              "| p | n | structured values | full values | full/structured | structured vectors | full vectors | full/structured |",
              "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['p']} | {r['n']} | {fmt_us(r['structured_values'])} | {fmt_us(r['full_values'])} | "
                     f"{r['full_values'] / r['structured_values']:.1f} | {fmt_us(r['structured_vectors'])} | "
                     f"{fmt_us(r['full_vectors'])} | {r['full_vectors'] / r['structured_vectors']:.1f} |")
    p4 = next((r for r in rows if r["p"] == 4), None)
    if p4 is not None:
        lines += ["", "Targets at p = 4 (n = 42), this run:", ""]
        for label, num, den, want in TARGETS:
            ratio = p4[num] / p4[den]
            lines.append(f"* {label}: {ratio:.2f}x (target >= {want}x: {'met' if ratio >= want else 'NOT met'})")
    p12 = next((r for r in rows if r["p"] == 12), None)
    if p12 is not None:
        ratio = p12["full_values"] / p12["structured_values"]
        lines.append(f"* structured vs full at p = 12, eigenvalues: {ratio:.1f}x (target >= 10x: {'met' if ratio >= 10 else 'NOT met'}); "
                     f"structured values p = 3 -> 12: {fmt_us(rows[0]['structured_values'])} -> {fmt_us(p12['structured_values'])} us")
    lines.append("")
    return "\n".join(lines)


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = [r["p"] for r in rows]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for key, label, style in (("pm_values", "planetmodes batch, values", "o-"),
                              ("pm_vectors", "planetmodes batch, vectors (shapes to numpy)", "s-"),
                              ("pm_vectors_purity", "planetmodes batch, vectors + purity", "D-"),
                              ("np_eigvalsh", "numpy eigvalsh (stacked)", "o--"),
                              ("np_eigh", "numpy eigh (stacked)", "s--"),
                              ("structured_values", "structured solver, values", "^-"),
                              ("reference_loop", "reference + scipy eigh loop", "x:")):
        ax.semilogy(p, [r[key] * 1e6 for r in rows], style, label=label)
    ax.semilogy(p, [r["pm_eig_values"] * 1e6 for r in rows], "o:", label="planetmodes eigen-solve alone, values")
    ax.semilogy(p, [r["pm_eig_vectors"] * 1e6 for r in rows], "s:", label="planetmodes eigen-solve alone, vectors")
    ax.set_xlabel("planets p (n = 6 (p + 3))")
    ax.set_ylabel("time per sample (us), one core")
    ax.set_xticks(p)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="center right")
    for key, vec, label, style in (("pm_values", False, "planetmodes batch values", "o-"),
                                   ("pm_vectors", True, "planetmodes batch vectors (shapes)", "s-"),
                                   ("pm_vectors_purity", True, "planetmodes batch vectors + purity", "D-"),
                                   ("np_eigvalsh", False, "numpy eigvalsh", "o--"),
                                   ("np_eigh", True, "numpy eigh", "s--")):
        bx.plot(p, [gflops(r["n"], r[key], vec) for r in rows], style, label=label)
    bx.set_xlabel("planets p")
    bx.set_ylabel("GFLOP/s (4/3 n^3 values, 9 n^3 vectors)")
    bx.set_xticks(p)
    bx.grid(True, alpha=0.3)
    bx.legend(fontsize=8)
    fig.suptitle("Cost per sample vs planet count (mistuned mesh stiffnesses)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer samples and repeats (smoke test)")
    ap.add_argument("--no-write", action="store_true", help="do not write benches/out/compare.md / cost_vs_p.png")
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=20090101)
    args = ap.parse_args()
    info = machine()
    count = 100 if args.quick else args.samples
    repeat = 1 if args.quick else 7
    ref_count = 5 if args.quick else 40
    print(f"{info['cpu']}, {info['cores']} cores, BLAS: {info['blas']}, unset: {info['unset']}, load {info['load']:.2f}")
    rows = []
    with blas_one_thread():
        for p in PLANETS:
            r = run_p(p, count, ref_count, repeat, args.seed + p)
            rows.append(r)
            print(f"p={p:2d} n={r['n']:2d}  pm eigen {fmt_us(r['pm_eig_values'])}/{fmt_us(r['pm_eig_vectors'])} us, "
                  f"batch values {fmt_us(r['pm_values'])} us, vectors {fmt_us(r['pm_vectors'])} us | "
                  f"np eigvalsh {fmt_us(r['np_eigvalsh'])} us, eigh {fmt_us(r['np_eigh'])} us, asm {fmt_us(r['np_assembly'])} us | "
                  f"ratios values {r['np_eigvalsh'] / r['pm_values']:.2f}x vectors {r['np_eigh'] / r['pm_vectors']:.2f}x | "
                  f"ref loop {fmt_us(r['reference_loop'])} us | structured {fmt_us(r['structured_values'])} vs full "
                  f"{fmt_us(r['full_values'])} us | max dlam {max(r['max_dlam_np'], r['max_dlam_ref']):.1e}", flush=True)
    command = "make bench  (or: .venv/bin/python benches/compare.py" + (" --quick" if args.quick else "") + ")"
    text = report(rows, info, command)
    print()
    print(text)
    if not args.no_write:
        results = HERE / "out" / "compare.md"
        results.parent.mkdir(exist_ok=True)
        results.write_text(text)
        plot(rows, HERE / "cost_vs_p.png")
        print(f"wrote {results}, plot {HERE / 'cost_vs_p.png'}")


if __name__ == "__main__":
    main()
