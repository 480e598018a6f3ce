"""Built-in example gears.

``eritenel_parker_2009_config`` is the gear of Table 1 of Eritenel & Parker,
"Modal properties of three-dimensional helical planetary gears", J. Sound Vib.
325 (2009) 397-420, with the ring mass corrected to 2.512 kg (the printed
100e-6 kg does not reproduce the paper's Table 2; see docs/model.md).
All values in SI units (m, kg, kg m^2, N/m, N m/rad), angles in deg.
"""

from __future__ import annotations

from functools import lru_cache

from .config import ConfigError, validate

__all__ = ["eritenel_parker_2009_config", "eritenel_parker_2009", "max_planets", "EXAMPLES",
           "STUDY_TEMPLATES", "held_ring_config", "held_sun_config"]


def _two_bearings(tilt: float, torsional: float) -> list[dict]:
    """Bearings at axial positions -20 mm and +20 mm (radial/axial 0.5e9 N/m).

    ``tilt`` and ``torsional`` are the rotational stiffnesses in N m/rad.
    """
    return [
        {"axial_position": z, "radial": 0.5e9, "axial": 0.5e9,
         "tilt": tilt, "torsional": torsional}
        for z in (-0.020, 0.020)
    ]


def _table1(planets) -> dict:
    """The raw (unvalidated) config of the Table 1 gear with `planets` planets."""
    return {
        "name": "eritenel-parker-2009",
        "planets": planets,
        "sun_pressure_angle_deg": 21.3,
        "ring_pressure_angle_deg": 21.3,
        "helix_angle_deg": 28.5,
        "sun": {"base_radius": 0.024, "mass": 0.3, "tilt_inertia": 5e-3,
                "polar_inertia": 10e-3, "mass_center": 0.0,
                "bearings": _two_bearings(tilt=50e6, torsional=0.0)},
        "ring": {"base_radius": 0.056, "mass": 2.512, "tilt_inertia": 10e-6,
                 "polar_inertia": 20e-6, "mass_center": 0.0,
                 "bearings": _two_bearings(tilt=50e6, torsional=90e9)},
        "carrier": {"mass": 0.5, "tilt_inertia": 4e-3, "polar_inertia": 8e-3,
                    "mass_center": 0.0,
                    "bearings": _two_bearings(tilt=50e6, torsional=90e9)},
        "planet": {"base_radius": 0.016, "mass": 0.2, "tilt_inertia": 50e-6,
                   "polar_inertia": 100e-6, "mass_center": 0.0,
                   "bearings": _two_bearings(tilt=5e6, torsional=0.0)},
        "sun_mesh": {"stiffness": 6.19e9, "tilt_stiffness": 643e3,
                     "stiffness_center": 0.0},
        "ring_mesh": {"stiffness": 22.3e9, "tilt_stiffness": 2.31e6,
                      "stiffness_center": 0.0},
    }


def eritenel_parker_2009_config(planets: int = 4) -> dict:
    """Normalized config dict of the Eritenel & Parker (2009) Table 1 gear.

    ``planets`` (integer >= 1) equally spaced planets, planet 1 at 0 deg; at most
    7 fit (`max_planets()`): more and the pitch circles of neighbouring planets intersect
    (the overlap rule of `planetmodes.overlap`).
    Raises ``ConfigError`` (path ``planets``) for an invalid planet count.
    """
    cfg = validate(_table1(planets))
    most = max_planets()
    if cfg["planets"] > most:
        raise ConfigError("planets", f"the Eritenel & Parker (2009) gear fits at most {most} "
                          "equally spaced planets (with more, the pitch circles of neighbouring "
                          "planets intersect)", cfg["planets"])
    return cfg


@lru_cache(maxsize=1)
def max_planets() -> int:
    """The most planets of the Table 1 gear that fit equally spaced (the overlap rule)."""
    from .overlap import max_equally_spaced_planets

    return max_equally_spaced_planets(validate(_table1(1)))


def eritenel_parker_2009(planets: int = 4):
    """The Eritenel & Parker (2009) gear as a ``PlanetaryGear``."""
    from .gear import PlanetaryGear

    return PlanetaryGear.from_dict(eritenel_parker_2009_config(planets))


def held_ring_config(shaft_torsional: float = 250.0, fixed: bool = False) -> dict:
    """A graded gear: the Table 1 gear (p = 4) with the ring held and a soft output shaft.

    The ring (polar inertia 7.9e-3, tilt inertia 4e-3 kg m^2) is held by 5e12 N m/rad
    torsional bearings, or by constraint with ``fixed=True``; the carrier's bearings have
    `shaft_torsional` (N m/rad) about the axis. With the default 250 N m/rad the first mode
    is 10.143 Hz, below what a solver that forms K resolves beside the stiff springs
    (`docs/model.md`, accuracy). A normalized config dict.
    """
    cfg = eritenel_parker_2009_config(planets=4)
    cfg["ring"]["polar_inertia"], cfg["ring"]["tilt_inertia"] = 7.9e-3, 4e-3
    for b in cfg["ring"]["bearings"]:
        b["torsional"] = 5e12
    if fixed:
        cfg["ring"]["fixed"] = True
    for b in cfg["carrier"]["bearings"]:
        b["torsional"] = shaft_torsional
    return validate(cfg)


def held_sun_config(shaft_torsional: float = 10.0) -> dict:
    """A graded gear: the Table 1 gear with 5 planets, the sun held by 1e13 N/m radial and
    axial bearings, the carrier on a `shaft_torsional` (N m/rad) shaft: with the default
    10 N m/rad the first mode is 2.021 Hz. A normalized config dict."""
    cfg = eritenel_parker_2009_config(planets=5)
    for b in cfg["sun"]["bearings"]:
        b["radial"] = b["axial"] = 1e13
    for b in cfg["carrier"]["bearings"]:
        b["torsional"] = shaft_torsional
    return validate(cfg)


#: Example name -> function(planets) returning a normalized config dict.
EXAMPLES = {"eritenel-parker-2009": eritenel_parker_2009_config}

#: The study tables that `planetmodes example` appends to a config: a working
#: [montecarlo] study and [sweep], commented, to edit (TOML text).
STUDY_TEMPLATES = '''\
# ---- studies --------------------------------------------------------------------------
# `planetmodes montecarlo THIS_FILE --out study.npz` runs [montecarlo];
# `planetmodes sweep THIS_FILE --out sweep.npz` runs [sweep] (--path/--values override it).
# Parameter paths: sun.mass, ring.bearings[1].tilt, planet.bearings[0].radial@2 (planet 2),
# sun.bearings[*].radial (every bearing), "sun_mesh.stiffness + ring_mesh.stiffness" (tied:
# moved together). Numbers in the path's unit (SI, angles in deg) or quantities ("0.1 mm").

[montecarlo]  # Monte Carlo mistuning study
samples = 2000  # number of samples (--samples overrides)
seed = 7  # random seed (--seed overrides); the same seed gives the same samples
# modes = 12  # track only the 12 lowest modes (their vectors, purity, MAC): faster (--modes)
# max_frequency_hz = 5000.0  # or: track the nominal modes up to 5 kHz (--max-frequency-hz)

[[montecarlo.perturbations]]  # one random parameter
path = "sun_mesh.stiffness"  # which parameter (every planet's sun mesh)
distribution = "normal"  # normal (std or rel_std; low, high), uniform (half_width or rel), lognormal (sigma)
rel_std = 0.05  # 5 % standard deviation, relative to the nominal value
per_planet = true  # an independent draw for every planet (false: one draw shared by all)

[[montecarlo.perturbations]]
path = "ring_mesh.stiffness"
distribution = "normal"
rel_std = 0.05
per_planet = true

[[montecarlo.perturbations]]
path = "planet_angles_deg"  # planet position errors, independent per planet
distribution = "normal"
std = 0.1  # deg

[sweep]  # parameter sweep with the modes tracked from point to point
path = "ring_mesh.stiffness"  # a path or tied paths "a + b"
start = 5e9  # first value, in the path's unit or a quantity ("5 kN/um")
stop = 5e10  # last value
count = 40  # number of values
spacing = "log"  # "log" or "linear"
relative = false  # true: start and stop are factors of each nominal value
'''
