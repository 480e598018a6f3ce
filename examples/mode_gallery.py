"""Mode shapes of the paper's 4-planet gear (Eritenel & Parker 2009, Figs. 3-6 style).

Writes into OUTDIR (default: docs/img of the repository):
  mode_ra.png           the first rotational-axial mode (953 Hz, Fig. 3a)
  mode_tt_pair.png      the first translational-tilting pair (3121 Hz)
  mode_tt_pair_fig4.png the T-T pair of the paper's Fig. 4 (10 591 Hz)
  mode_planet.png       the first planet mode (8177 Hz, Fig. 6a)

Usage: python examples/mode_gallery.py [OUTDIR]
"""

import sys
from pathlib import Path

import numpy as np

import planetmodes as pm
from planetmodes.plotting import mode_group, plot_mode

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "docs" / "img"
out.mkdir(parents=True, exist_ok=True)

modes = pm.examples.eritenel_parker_2009(planets=4).modes()
tt = modes.indices("TT")
pictures = {
    "mode_ra.png": modes.indices("RA")[0],
    "mode_tt_pair.png": tt[0],
    "mode_tt_pair_fig4.png": tt[np.argmin(np.abs(modes.frequencies_hz[tt] - 10591.0))],
    "mode_planet.png": modes.indices("P")[0],
}
for name, index in pictures.items():
    index = int(mode_group(modes, int(index))[0])  # the group's first mode
    fig = plot_mode(modes, index)
    fig.savefig(out / name, dpi=110)
    print(f"{out / name}: mode {index + 1}, {modes.frequencies_hz[index]:.1f} Hz, {modes.types[index]}")
