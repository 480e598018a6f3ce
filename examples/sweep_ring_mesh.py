"""Sweep of the ring-planet mesh stiffness of the paper's 4-planet gear (5e9 to 5e10 N/m):
tracked natural frequencies between 28 and 120 kHz, where modes of different types
cross and two modes veer.

Writes OUTDIR/sweep_ring_mesh.png (default OUTDIR: docs/img of the repository).

Usage: python examples/sweep_ring_mesh.py [OUTDIR]
"""

import sys
from pathlib import Path

import numpy as np

import planetmodes as pm
from planetmodes.plotting import plot_sweep

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "docs" / "img"
out.mkdir(parents=True, exist_ok=True)

gear = pm.examples.eritenel_parker_2009(planets=4)
res = pm.sweep(gear, "ring_mesh.stiffness", np.geomspace(5e9, 5e10, 60))
f = res.tracked_frequencies_hz
band = [j for j in range(f.shape[1]) if f[:, j].min() >= 28e3 and f[:, j].max() <= 120e3]
for event in res.veering:
    print(f"{event['kind']:>8} of tracked modes {event['modes']} at "
          f"{event['value']:.3g} N/m (gap {event['gap_hz']:.1f} Hz)")
plot_sweep(res, modes=band).savefig(out / "sweep_ring_mesh.png", dpi=110)
print(f"wrote {out / 'sweep_ring_mesh.png'}")
