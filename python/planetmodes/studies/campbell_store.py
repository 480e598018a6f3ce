"""Campbell diagrams in the study stores' format: `CampbellResult.save(path)` (a zarr v3
store, `studies.zarrfile`; the path ends with ".zarr" or is an fsspec URL) and `CampbellResult.load` / `.open`, which rebuild the result
(crossings and instabilities are recomputed from the stored, tracked arrays, so they are
the saved result's).

Layout: attribute "planetmodes" = {"kind": "campbell", "format", "version", config (the
gear), operating (the `OperatingPoint` table, its speed the first of the range),
harmonics}; arrays speeds_rpm (S,) rev/min, frequencies_hz (S, N) Hz, growth_rates (S, N)
1/s, mac (S, N), types (S, N) int8 codes into `TYPE_CODES`, whirl (S, N) int8 codes into
`WHIRL_CODES`, and with tooth counts mesh_frequency_hz (S,) Hz. Reading checks every entry
(`check`): one ConfigError naming the file and the entry for any problem.
"""

from __future__ import annotations


import numpy as np

from ..config import ConfigError
from ..schema import MIXED, TYPES

__all__ = ["save", "load", "check", "TYPE_CODES", "WHIRL_CODES"]

TYPE_CODES = (*TYPES, MIXED)
"""The type names by code (`types` array)."""
WHIRL_CODES = (None, "forward", "backward")
"""The whirl names by code (`whirl` array; None: no in-plane whirl)."""
_META = ("config", "operating", "harmonics")
_ARRAYS = ("speeds_rpm", "frequencies_hz", "growth_rates", "mac", "types", "whirl")
_PURITY_TOL = 1e-9
_GEAR = "_gear"
"""The key under which `check` leaves the gear it built in the metadata it checked."""


def _codes(names: np.ndarray, vocabulary: tuple, what: str) -> np.ndarray:
    index = {v: i for i, v in enumerate(vocabulary)}
    try:
        return np.vectorize(lambda t: index[t], otypes=[np.int8])(names) if names.size else \
            np.zeros(names.shape, dtype=np.int8)
    except KeyError as exc:
        raise ConfigError(what, f"must be one of {list(vocabulary)}", exc.args[0]) from None


def save(result, path):
    """Write a `CampbellResult` (see the module docs); returns the path written."""
    from . import store, zarrfile

    if not store.is_store(path):
        raise ConfigError("path", "a Campbell diagram is saved to a zarr store: a path ending with .zarr", str(path))
    meta = {"config": result.gear.to_dict(), "operating": result.operating.to_dict(),
            "harmonics": int(result.harmonics)}
    arrays = {"speeds_rpm": np.asarray(result.speeds_rpm, dtype=float),
              "frequencies_hz": np.asarray(result.frequencies_hz, dtype=float),
              "growth_rates": np.asarray(result.growth_rates, dtype=float),
              "mac": np.asarray(result.mac, dtype=float),
              "types": _codes(np.asarray(result.types, dtype=object), TYPE_CODES, "types"),
              "whirl": _codes(np.asarray(result.whirl, dtype=object), WHIRL_CODES, "whirl")}
    if result.mesh_frequency_hz is not None:
        arrays["mesh_frequency_hz"] = np.asarray(result.mesh_frequency_hz, dtype=float)
    return zarrfile.save(path, "campbell", meta, arrays)


def load(path):
    """The `CampbellResult` saved at `path` (a .zarr store), checked."""
    from ..campbell import CampbellResult
    from ..operating import OperatingPoint
    from . import zarrfile

    meta, arrays = zarrfile.read(path, "campbell")
    gear = meta.pop(_GEAR)   # built from the config by `check` while reading
    op = OperatingPoint(**meta["operating"])
    types = np.array(TYPE_CODES, dtype=object)[arrays["types"]]
    whirl = np.array(WHIRL_CODES, dtype=object)[arrays["whirl"]]
    return CampbellResult(gear, op, arrays["speeds_rpm"].astype(float), arrays["frequencies_hz"].astype(float),
                          arrays["growth_rates"].astype(float), types, whirl, arrays["mac"].astype(float),
                          arrays["mesh_frequency_hz"].astype(float) if "mesh_frequency_hz" in arrays else None,
                          meta["harmonics"])


def check(c, meta: dict, arrays: dict | None) -> None:
    """The checks of a saved Campbell diagram (`filecheck.check`; `c` its `_Checker`).
    The gear built from the config to check it is left in `meta` (key `_GEAR`, the
    reader's own copy of the metadata) for `load`."""
    from ..campbell import MAX_SPEEDS
    from ..operating import OperatingPoint

    c.keys("metadata", meta, _META)
    meta[_GEAR] = c.gear(meta["config"])
    op = meta["operating"]
    if not isinstance(op, dict) or set(op) != {"fixed", "input", "speed_rpm"}:
        c.fail("operating", "must be a table {fixed, input, speed_rpm}", op)
    try:
        OperatingPoint(**op)
    except ConfigError as exc:
        c.fail("operating", str(exc))
    except (TypeError, ValueError) as exc:
        c.fail("operating", f"not an operating point ({exc})", op)
    c.integer("harmonics", meta["harmonics"], 1, 100)
    if arrays is None:
        return
    optional = ("mesh_frequency_hz",) if "mesh_frequency_hz" in arrays else ()
    c.keys("array", arrays, _ARRAYS + optional)
    s = c.real(arrays, "speeds_rpm", (None,)).shape[0]
    if not 1 <= s <= MAX_SPEEDS:
        c.fail("speeds_rpm", f"must hold 1 to {MAX_SPEEDS} speeds", s)
    f = c.real(arrays, "frequencies_hz", (s, None), low=0.0)
    n = f.shape[1]
    c.real(arrays, "growth_rates", (s, n))
    c.real(arrays, "mac", (s, n), 0.0, 1.0 + _PURITY_TOL)
    c.codes(arrays, "types", (s, n), len(TYPE_CODES) - 1)
    c.codes(arrays, "whirl", (s, n), len(WHIRL_CODES) - 1)
    if optional:
        c.real(arrays, "mesh_frequency_hz", (s,), low=0.0)
