"""The natural frequencies of the paper's 4-planet gear, coloured by mode type.

Writes OUTDIR/spectrum.png (all 42 modes, log frequency axis) and
OUTDIR/spectrum_25khz.png (the modes up to 25 kHz, linear axis).
OUTDIR defaults to docs/img of the repository.

Usage: python examples/spectrum.py [OUTDIR]
"""

import sys
from pathlib import Path

import planetmodes as pm
from planetmodes.plotting import plot_spectrum

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "docs" / "img"
out.mkdir(parents=True, exist_ok=True)

modes = pm.examples.eritenel_parker_2009(planets=4).modes()
plot_spectrum(modes).savefig(out / "spectrum.png", dpi=110)
plot_spectrum(modes, max_hz=25e3).savefig(out / "spectrum_25khz.png", dpi=110)
print(f"wrote {out / 'spectrum.png'} and {out / 'spectrum_25khz.png'}")
