"""Peak memory, time and store size of a Monte Carlo study written to a chunked store.

Study: the p-planet bench gear (benches/compare.py::bench_gear) with every planet's sun and
ring mesh stiffness drawn Uniform +-5 % (as benches/montecarlo_throughput.py), run with
``MonteCarlo.run(store=...)`` (default classification: purities and MAC tracking) in a
fresh subprocess, so that its peak RSS (``resource.getrusage``, max RSS of the child) is
the study's alone; then the lazy summary of the store (``MonteCarloResult.open(...).summary()``)
in another fresh subprocess.

Reported: samples, wall time of the run, samples/s, peak RSS of the run and of the lazy
summary, store size on disk per sample. The issue's target: a 10^7-sample p = 4 study under
1.5 GB peak RSS (``--samples 10000000``; takes minutes, not run by `make bench`).

Usage: .venv/bin/python benches/store_memory.py [--samples N] [--planets P] [--chunk C] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, {here!r})
from blas_env import single_threaded_blas
single_threaded_blas()
import planetmodes as pm
from montecarlo_throughput import study
what, path, samples, planets, chunk = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
t = time.perf_counter()
if what == "run":
    res = study(planets, samples, chunk_size=chunk).run(store=path, progress=False)
    out = {{"accepted": res.accepted}}
else:
    res = pm.MonteCarloResult.open(path)
    out = {{"modes": len(res.summary())}}
out["seconds"] = time.perf_counter() - t
out["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def _child(what: str, path: Path, args) -> dict:
    # a script file, not -c: blas_env re-executes the interpreter with its argv
    script = path.parent / "child.py"
    script.write_text(CHILD.format(here=str(HERE)))
    proc = subprocess.run([sys.executable, str(script), what, str(path), str(args.samples), str(args.planets),
                           str(args.chunk)], capture_output=True, text=True)
    if proc.returncode:
        sys.exit(f"store_memory: the {what} child failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _size(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--planets", type=int, default=4)
    ap.add_argument("--chunk", type=int, default=4096)
    ap.add_argument("--keep", help="write the store in this directory and keep it")
    args = ap.parse_args()
    tmp = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="planetmodes-store-"))
    path = tmp / "bench.zarr"
    shutil.rmtree(path, ignore_errors=True)
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        run = _child("run", path, args)
        summary = _child("summary", path, args)
        size = _size(path)
        (tmp / "child.py").unlink()
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    load = os.getloadavg()[0]
    print(f"store study: p = {args.planets}, {args.samples} samples, chunk {args.chunk}, load {load:.2f}")
    print(f"run: {run['seconds']:.1f} s ({args.samples / run['seconds']:.0f} samples/s), peak RSS "
          f"{run['max_rss_mb']:.0f} MB; lazy summary: {summary['seconds']:.1f} s, peak RSS "
          f"{summary['max_rss_mb']:.0f} MB; store {size / 2**20:.1f} MiB = {size / args.samples:.0f} B/sample")


if __name__ == "__main__":
    main()
