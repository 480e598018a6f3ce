"""The ``[montecarlo]`` table of a study file: parsed and validated into a `MonteCarlo`
(`MonteCarlo.from_config`). Every key is checked (an unknown one, a wrong type, a bool for
a number, a non-finite value) and a problem is a ConfigError naming ``montecarlo.<key>``
(or the command-line argument that overrode it)."""

from __future__ import annotations

from ..config import ConfigError, integer, validate
from ..schema import BATCH_RTOL, MAX_SAMPLES, UNIT_QUANTITIES, field_unit
from . import distributions as dist
from .batch import rtol_arg
from .paths import tie_members

__all__ = ["KEYS", "from_config"]

KEYS = ("samples", "seed", "chunk_size", "rtol", "modes", "max_frequency_hz", "perturbations", "operating",
        "torque", "outputs")
"""The keys of a ``[montecarlo]`` table."""


def from_config(cls, cfg: dict, samples: int | None = None, seed: int | None = None,
                rtol: float | None = None, modes: int | None = None, max_frequency_hz: float | None = None):
    """A `cls` (`MonteCarlo`) study from a config dict with a ``[montecarlo]`` table (see
    `MonteCarlo.from_config`); the arguments override the table's values (modes or
    max_frequency_hz given here replaces both of the table's)."""
    from ..gear import PlanetaryGear

    cfg = validate(cfg)
    mc = cfg.get("montecarlo")
    if mc is None:
        raise ConfigError("montecarlo", "required table is missing: add a [montecarlo] table "
                          "(samples, seed) with [[montecarlo.perturbations]] (path, distribution, "
                          "rel_std, ...), as in the config `planetmodes example eritenel-parker-2009` "
                          "writes")
    if not isinstance(mc, dict):
        raise ConfigError("montecarlo", "must be a table", type(mc).__name__)
    unknown = set(mc) - set(KEYS)
    if unknown:
        key = sorted(unknown)[0]
        raise ConfigError(f"montecarlo.{key}", "unknown key", mc[key])
    tables = mc.get("perturbations", [])
    if not isinstance(tables, list):
        raise ConfigError("montecarlo.perturbations", "must be a list of tables", tables)
    pert = [dist.from_dict(_quantities(d, f"montecarlo.perturbations[{i}]"), f"montecarlo.perturbations[{i}]")
            for i, d in enumerate(tables)]
    if not pert:
        raise ConfigError("montecarlo.perturbations", "needs at least one perturbation", [])
    samples = integer(samples if samples is not None else mc.get("samples", 1000),
                      "samples" if samples is not None else "montecarlo.samples", 1, MAX_SAMPLES)
    seed = integer(seed if seed is not None else mc.get("seed", 0),
                   "seed" if seed is not None else "montecarlo.seed", 0)
    chunk_size = integer(mc.get("chunk_size", 4096), "montecarlo.chunk_size", 1)
    rtol = rtol_arg(rtol, "rtol") if rtol is not None else \
        rtol_arg(mc.get("rtol", BATCH_RTOL), "montecarlo.rtol")
    gear_cfg = {k: v for k, v in cfg.items() if k not in ("montecarlo", "sweep")}
    gear = PlanetaryGear.from_dict(gear_cfg)
    from .selection import check_choice
    from .speed import speed_spec

    spec = speed_spec(gear, mc.get("operating"), mc.get("torque"), mc.get("outputs"), "montecarlo.")
    where = "montecarlo."
    k, f = check_choice(gear, mc.get("modes"), mc.get("max_frequency_hz"), where)  # checked even when overridden
    if modes is not None or max_frequency_hz is not None:   # the command line's choice
        where = ""
        k, f = check_choice(gear, modes, max_frequency_hz)
    if spec is not None:
        if k is not None or f is not None:
            name = "modes" if k is not None else "max_frequency_hz"
            raise ConfigError(where + name, "is not available at speed (operating): a study at speed tracks "
                              "every mode", k if k is not None else f)
        return cls(gear, pert, samples, seed, chunk_size, rtol, operating=spec.operating, torque=spec.torque,
                   outputs=spec.outputs)
    return cls(gear, pert, samples, seed, chunk_size, rtol, k, max_frequency_hz=f)


def _quantities(d, where: str):
    """A perturbation table with quantity strings ("0.1 mm") in its absolute spreads and
    bounds (std, half_width, low, high) converted to the path's config unit."""
    if not isinstance(d, dict) or not isinstance(d.get("path"), str):
        return d
    units = {field_unit(m) for m in tie_members(d["path"])}
    if len(units) != 1 or not units <= set(UNIT_QUANTITIES):
        return d
    from ..units import to_si

    unit = units.pop()
    return {k: to_si(v, unit, f"{where}.{k}") if k in ("std", "half_width", "low", "high") else v
            for k, v in d.items()}
