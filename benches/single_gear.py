"""The single-gear path against `numpy.linalg.eigh` on the same scaled matrix, one core.

For p = 4 (tuned and mistuned) and p = 12 (tuned and mistuned), side by side and
interleaved (`compare.interleaved`: the functions take turns in every round, so a slow
phase of the machine hits both):

* ``modes``: `gear.modes()` on a fresh gear (nothing cached on it) followed by `.types`,
  `.purity` and `.shapes`, on the default (accurate) path;
* ``eigh``: `numpy.linalg.eigh` alone on A = M^-1/2 K M^-1/2 of the same gear;
* ``from_dict``: `PlanetaryGear.from_dict` of the gear's config;
* ``replace``: `gear.replace` of one value (``ring_mesh.stiffness@1``);
* ``sweep`` / ``montecarlo``: `pm.sweep` per point (200 points of one mesh stiffness) and
  `MonteCarlo.run` per sample (2000 samples of the same stiffness), both with
  frequencies, types, purity and tracking, one thread.

Writes its report section to benches/out/single_gear.md (unless --no-write); fold its
table into RESULTS.md. Usage: .venv/bin/python benches/single_gear.py [--quick] [--no-write]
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

TARGETS = {"modes": 1.5, "modes_tuned_p12": 0.2, "from_dict": 0.7, "replace": 0.1, "sweep": 1.5}


def scaled(gear) -> np.ndarray:
    m = np.diag(gear.mass_matrix())
    s = 1.0 / np.sqrt(m)
    return s[:, None] * gear.stiffness_matrix() * s[None, :]


def run_case(p: int, mistuned: bool, repeat: int) -> dict:
    gear = bench_gear(p)
    if mistuned:
        gear = gear.replace({"sun_mesh.stiffness@1": 1.05 * gear.to_dict()["sun_mesh"]["stiffness"]})
    cfg = gear.to_dict()
    a = scaled(gear)
    fresh = [pm.PlanetaryGear.from_dict(cfg) for _ in range(repeat)]

    def modes():
        g = fresh.pop()
        mo = g.modes()
        return mo.types, mo.purity, mo.shapes, mo.method

    best, out = interleaved({
        "modes": modes,
        "eigh": lambda: np.linalg.eigh(a),
        "from_dict": lambda: pm.PlanetaryGear.from_dict(cfg),
        "replace": lambda: gear.replace({"ring_mesh.stiffness@1": 2.0e10}),
    }, repeat)
    return {"p": p, "mistuned": mistuned, "method": out["modes"][3], **best}


def run_studies(repeat: int) -> dict:
    gear = pm.examples.eritenel_parker_2009(4)
    values = np.linspace(4e9, 8e9, 200)
    mc = pm.MonteCarlo(gear, [{"path": "sun_mesh.stiffness@1", "distribution": "normal", "rel_std": 0.05}],
                       samples=2000, seed=1)
    best, _ = interleaved({
        "sweep": lambda: pm.sweep(gear, "sun_mesh.stiffness@1", values, threads=1),
        "montecarlo": lambda: mc.run(threads=1, progress=False),
    }, repeat)
    return {"sweep": best["sweep"] / values.size, "montecarlo": best["montecarlo"] / mc.samples}


def report(rows: list[dict], studies: dict) -> str:
    us = lambda t: f"{t * 1e6:.0f}"  # noqa: E731
    lines = ["| p | gear | solver | modes + types, purity, shapes (us) | numpy eigh (us) | modes / eigh "
             "| from_dict (us) | / eigh | replace (us) | / eigh |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        e = r["eigh"]
        lines.append(f"| {r['p']} | {'mistuned' if r['mistuned'] else 'tuned'} | {r['method']} | {us(r['modes'])} "
                     f"| {us(e)} | {r['modes'] / e:.2f} | {us(r['from_dict'])} | {r['from_dict'] / e:.2f} "
                     f"| {us(r['replace'])} | {r['replace'] / e:.2f} |")
    s, m = studies["sweep"], studies["montecarlo"]
    lines += ["", f"`pm.sweep` per point {us(s)} us, `MonteCarlo.run` per sample {us(m)} us: {s / m:.2f}x "
              f"(target <= {TARGETS['sweep']}x).", "",
              f"Targets: modes <= {TARGETS['modes']}x eigh (p = 4, p = 12 mistuned), "
              f"<= {TARGETS['modes_tuned_p12']}x at p = 12 tuned; from_dict <= {TARGETS['from_dict']}x; "
              f"replace <= {TARGETS['replace']}x."]
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> None:
    quick = "--quick" in argv
    repeat = 5 if quick else 30
    rows = [run_case(p, mis, repeat) for p in (4, 12) for mis in (False, True)]
    text = report(rows, run_studies(2 if quick else 5))
    write_report("single_gear", text, argv)


if __name__ == "__main__":
    main(sys.argv[1:])
