"""planetmodes: vibration modes of 3-D helical planetary gears (Eritenel & Parker 2009).

Quick start::

    import planetmodes as pm
    gear = pm.examples.eritenel_parker_2009(planets=4)
    modes = gear.modes()
    print(modes.frequencies_hz[:10])
"""

from . import examples
from ._core import SolveError
from .batch import BatchResult, solve_batch
from .config import ConfigError
from .distributions import Lognormal, Normal, Uniform
from .gear import PlanetaryGear
from .modes import Modes
from .montecarlo import MonteCarlo, MonteCarloResult
from .sweep import SweepResult, sweep
from .tracking import TrackResult, track_modes

__version__ = "0.1.0"

__all__ = [
    "BatchResult", "ConfigError", "Lognormal", "Modes", "MonteCarlo", "MonteCarloResult", "Normal",
    "PlanetaryGear", "SolveError", "SweepResult", "TrackResult", "Uniform", "__version__", "examples",
    "solve_batch", "sweep", "track_modes",
]
