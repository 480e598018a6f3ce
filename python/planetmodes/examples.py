"""Built-in example gears.

``eritenel_parker_2009_config`` is the gear of Table 1 of Eritenel & Parker,
"Modal properties of three-dimensional helical planetary gears", J. Sound Vib.
325 (2009) 397-420, with the ring mass corrected to 2.512 kg (the printed
100e-6 kg does not reproduce the paper's Table 2; see docs/model.md).
All values in SI units (m, kg, kg m^2, N/m, N m/rad), angles in deg.
"""

from __future__ import annotations

from .config import validate

__all__ = ["eritenel_parker_2009_config", "eritenel_parker_2009", "EXAMPLES"]


def _two_bearings(tilt: float, torsional: float) -> list[dict]:
    """Bearings at axial positions -20 mm and +20 mm (radial/axial 0.5e9 N/m).

    ``tilt`` and ``torsional`` are the rotational stiffnesses in N m/rad.
    """
    return [
        {"axial_position": z, "radial": 0.5e9, "axial": 0.5e9,
         "tilt": tilt, "torsional": torsional}
        for z in (-0.020, 0.020)
    ]


def eritenel_parker_2009_config(planets: int = 4) -> dict:
    """Normalized config dict of the Eritenel & Parker (2009) Table 1 gear.

    ``planets`` (integer >= 1) equally spaced planets, planet 1 at 0 deg.
    Raises ``ConfigError`` (path ``planets``) for an invalid planet count.
    """
    raw = {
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
    return validate(raw)


def eritenel_parker_2009(planets: int = 4):
    """The Eritenel & Parker (2009) gear as a ``PlanetaryGear``."""
    from .gear import PlanetaryGear

    return PlanetaryGear.from_dict(eritenel_parker_2009_config(planets))


#: Example name -> function(planets) returning a normalized config dict.
EXAMPLES = {"eritenel-parker-2009": eritenel_parker_2009_config}
