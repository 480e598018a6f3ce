"""Monte Carlo mistuning of the paper's 4-planet gear: mesh stiffness scatter and
planet position errors, and what they do to the natural frequencies.

Writes into OUTDIR (default: docs/img of the repository):
  mc_distributions.png   frequency scatter of the lowest ten modes vs nominal
  mc_pair_splitting.png  splitting of the T-T pairs vs the size of the perturbation
  mc_correlation.png     parameter-to-frequency correlations

Usage: python examples/montecarlo_study.py [OUTDIR] [SAMPLES]
"""

import sys
from pathlib import Path

import planetmodes as pm
from planetmodes import plotting

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "docs" / "img"
samples = int(sys.argv[2]) if len(sys.argv) > 2 else 4000
out.mkdir(parents=True, exist_ok=True)

gear = pm.examples.eritenel_parker_2009(planets=4)
study = pm.MonteCarlo(
    gear,
    perturbations=[
        pm.Normal("sun_mesh.stiffness", rel_std=0.05, per_planet=True),
        pm.Normal("ring_mesh.stiffness", rel_std=0.05, per_planet=True),
        pm.Normal("planet_angles_deg", std=0.1),          # position errors, degrees
    ],
    samples=samples, seed=7)
res = study.run(progress=False)
print(res)
for row in res.pair_splitting()[:3]:
    print(f"modes {row['modes']}: {row['nominal_hz']:.0f} Hz, median splitting {row['q50']:.2e}")

plotting.plot_study_distributions(res).savefig(out / "mc_distributions.png", dpi=110)
plotting.plot_pair_splitting(res).savefig(out / "mc_pair_splitting.png", dpi=110)
plotting.plot_correlation(res).savefig(out / "mc_correlation.png", dpi=110)
print(f"wrote mc_distributions.png, mc_pair_splitting.png, mc_correlation.png into {out}")
