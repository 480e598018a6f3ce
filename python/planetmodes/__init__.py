"""planetmodes: vibration modes of 3-D helical planetary gears (Eritenel & Parker 2009).

Quick start::

    import planetmodes as pm
    gear = pm.examples.eritenel_parker_2009(planets=4)
    modes = gear.modes()
    print(modes.frequencies_hz[:10])
"""

from . import examples
from ._core import SolveError
from .config import ConfigError
from .gear import PlanetaryGear
from .modes import Modes

__version__ = "0.1.0"

__all__ = ["ConfigError", "Modes", "PlanetaryGear", "SolveError", "examples", "__version__"]
