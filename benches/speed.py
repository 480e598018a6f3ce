"""The cost of the speed effects against the static solve, one core.

For p = 4 and 12 (the benchmark gears of compare.py, with tooth counts in the ratio of
their base radii for the order lines): `gear.modes()` (the static solve with types),
`gear.modes(operating=op)` (the spinning solve with complex shapes, types and whirl) and
`pm.campbell` over 200 speeds, best of 5, interleaved; and the cost per sample of a Monte
Carlo study at speed (`MonteCarlo(..., operating=op)`: the batch at speed with complex
purities and tracking) against the static study, one thread, `MC_SAMPLES` samples.

Writes its report section to benches/out/speed.md (unless --no-write); fold its table into
RESULTS.md. Usage: .venv/bin/python benches/speed.py [--quick] [--no-write]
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
from compare import bench_gear, interleaved  # noqa: E402
from timing import write_report  # noqa: E402

SPEEDS = 200
MC_SAMPLES = 256


def run(p: int, repeat: int) -> dict:
    gear = bench_gear(p)
    cfg = gear.to_dict()
    op = pm.OperatingPoint("ring", "carrier", 3000.0)
    fresh = [pm.PlanetaryGear.from_dict(cfg) for _ in range(2 * repeat)]

    def static():
        mo = fresh.pop().modes()
        return mo.types

    def spinning():
        mo = fresh.pop().modes(operating=op)
        return mo.types, mo.whirl

    speeds = np.linspace(0.0, 10000.0, SPEEDS)
    best, _ = interleaved({"static": static, "spinning": spinning}, repeat)
    camp, _ = interleaved({"campbell": lambda: pm.campbell(gear, speeds, fixed="ring", input="carrier")},
                          max(1, repeat // 5))
    pert = [pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True)]
    studies = {"mc_static": pm.MonteCarlo(gear, pert, MC_SAMPLES, seed=1),
               "mc_speed": pm.MonteCarlo(gear, pert, MC_SAMPLES, seed=1, operating=op)}
    mc, _ = interleaved({k: (lambda s=s: s.run(threads=1, progress=False)) for k, s in studies.items()},
                        max(1, repeat // 5))
    return {"p": p, "n": gear.n_dof, **best, **camp, **{k: v / MC_SAMPLES for k, v in mc.items()}}


def main(argv: list[str]) -> None:
    repeat = 3 if "--quick" in argv else 10
    rows = [run(p, repeat) for p in (4, 12)]
    lines = [f"| p (n) | static `modes()` (ms) | spinning `modes(operating=)` (ms) | spinning / static "
             f"| Campbell, {SPEEDS} speeds (s) | per speed / static |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['p']} ({r['n']}) | {r['static'] * 1e3:.2f} | {r['spinning'] * 1e3:.2f} | "
                     f"{r['spinning'] / r['static']:.1f} | {r['campbell']:.2f} | "
                     f"{r['campbell'] / SPEEDS / r['static']:.1f} |")
    lines += ["", "| p (n) | Monte Carlo per sample, static (us) | at speed (us) | at speed / static |",
              "|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['p']} ({r['n']}) | {r['mc_static'] * 1e6:.0f} | {r['mc_speed'] * 1e6:.0f} | "
                     f"{r['mc_speed'] / r['mc_static']:.1f} |")
    text = "\n".join(lines) + "\n"
    write_report("speed", text, argv)


if __name__ == "__main__":
    main(sys.argv[1:])
