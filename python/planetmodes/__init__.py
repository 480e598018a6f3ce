"""planetmodes: vibration modes of 3-D helical planetary gears (Eritenel & Parker 2009).

Quick start::

    import planetmodes as pm
    gear = pm.examples.eritenel_parker_2009(planets=4)
    modes = gear.modes()
    print(modes.frequencies_hz[:10])

Layers: `schema` (shared names, codes, tolerances), `config` and `toml` (configs),
`gear`, `modes` and `classify` (the model and its modes, on the Rust core `_core`),
`tracking`, `studies` (batch solves, Monte Carlo, sweeps), `plotting`, `report`, `cli`;
`linalg`: the core's stacked symmetric eigen-solvers (`pm.linalg.eigh`) as a backend.

``import planetmodes`` loads the model layer only; the study names (`MonteCarlo`,
`sweep`, `solve_batch`, `track_modes`, ...) load their modules on first use, and
matplotlib, scipy and dask are imported by the functions that need them.
"""

from importlib import import_module
from typing import TYPE_CHECKING

from . import examples, linalg
from ._core import SolveError
from .config import ConfigError
from .gear import PlanetaryGear
from .modes import Modes
from .operating import OperatingPoint
from .campbell import CampbellResult, campbell  # eager: the module has the function's name
from .interference import InterferenceResult, interference  # eager, for the same reason
from .spinning import SpinningModes

if TYPE_CHECKING:  # what `__getattr__` returns, for type checkers and IDEs
    from .sensitivity import Sensitivity
    from .studies.batch import BatchResult, solve_batch
    from .studies.distributions import Lognormal, Normal, Uniform
    from .studies.montecarlo import MonteCarlo, MonteCarloResult
    from .studies.sweep import SweepResult, sweep
    from .phasing import MeshExcitation
    from .response import ForceExcitation, FrequencyResponse, frequency_response
    from .runup import RunUpResult, run_up
    from .tracking import TrackResult, track_modes

__version__ = "0.1.0"

_LAZY = {
    "BatchResult": ".studies.batch", "solve_batch": ".studies.batch",
    "Lognormal": ".studies.distributions", "Normal": ".studies.distributions",
    "Uniform": ".studies.distributions",
    "Sensitivity": ".sensitivity",
    "MonteCarlo": ".studies.montecarlo", "MonteCarloResult": ".studies.montecarlo",
    "SweepResult": ".studies.sweep", "sweep": ".studies.sweep",
    "TrackResult": ".tracking", "track_modes": ".tracking",
    "ForceExcitation": ".response", "FrequencyResponse": ".response", "frequency_response": ".response",
    "MeshExcitation": ".phasing",
    "run_up": ".runup", "RunUpResult": ".runup",
}

__all__ = [
    "BatchResult", "CampbellResult", "ConfigError", "ForceExcitation", "FrequencyResponse",
    "InterferenceResult", "Lognormal", "MeshExcitation", "Modes",
    "MonteCarlo", "MonteCarloResult", "Normal", "OperatingPoint", "PlanetaryGear", "RunUpResult", "Sensitivity", "SolveError", "SpinningModes",
    "SweepResult", "TrackResult", "Uniform", "__version__", "campbell", "examples", "frequency_response",
    "interference", "linalg",
    "run_up", "solve_batch", "sweep", "track_modes",
]


def __getattr__(name: str):
    """The study names of `_LAZY`, imported on first use (PEP 562)."""
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
