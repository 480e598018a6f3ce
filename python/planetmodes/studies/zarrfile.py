"""Sweep results in a zarr v3 store: the arrays and metadata of `studyfile` (the .npz
format) as a zarr group, compressed with the chunked stores' codec (`store.codec`), so a
sweep is saved and read as fast as a Monte Carlo store.

Layout: attribute "planetmodes" = {"kind": "sweep", "format": `store.FORMAT`, "version",
(a store written as the study ran, `studies.sweep_store`: "run", complete),
and the metadata `SweepResult.save` writes}; one array per entry (`filecheck`'s sweep
arrays), in chunks of `ROWS` rows. Reading checks the kind, then the content against the
kind's schema (`filecheck.check`), so a damaged or foreign store is one ConfigError naming
the store and the entry, as for a .npz file.
"""

from __future__ import annotations

import numpy as np

from ..config import ConfigError
from ..schema import memory_budget
from .filecheck import _short

__all__ = ["save", "read", "ROWS"]


ROWS = 16384
"""Rows per storage chunk."""


def save(path, kind: str, meta: dict, arrays: dict, mode: str = "w"):
    """Write `arrays` and `meta` (JSON-serializable) of a study of `kind`, the metadata last;
    returns `path`. mode "w": a new store; "a": into an existing one (arrays replaced)."""
    from .. import __version__
    from .store import ATTR, FORMAT, codec, group, location

    g = group(location(path), mode=mode)
    for name, a in arrays.items():
        a = np.ascontiguousarray(a)
        chunks = (min(ROWS, max(1, a.shape[0])),) + a.shape[1:] if a.ndim else ()
        g.create_array(name, shape=a.shape, chunks=chunks, dtype=a.dtype, compressors=codec(),
                       fill_value=0, overwrite=True)[...] = a
    g.attrs[ATTR] = {"kind": kind, "format": FORMAT, "version": __version__, **meta}
    return path


def read(path, kind: str) -> tuple[dict, dict]:
    """(meta, arrays) of a study store of `kind`, its content checked (`filecheck`)."""
    from . import filecheck
    from .store import ATTR, FORMAT, _zarr, check_codecs, group, location

    _zarr()
    where = location(path)
    try:
        g = group(where)
        meta = dict(g.attrs).get(ATTR)
    except Exception as exc:   # a missing, foreign or damaged group
        raise ConfigError(where, f"not a planetmodes study store ({type(exc).__name__}: {exc})") from None
    if not isinstance(meta, dict) or meta.get("kind") != kind:
        found = meta.get("kind") if isinstance(meta, dict) else None
        raise ConfigError(where, f"not a {kind} result store", found)
    meta = dict(meta)
    if meta.pop("format", None) != FORMAT:
        raise ConfigError(where, f"store format: this version reads {FORMAT}")
    meta.pop("kind")
    meta.pop("version", None)
    run = meta.pop("run", None)   # a store written as its study ran (`studies.sweep_store`)
    if run is not None and not (isinstance(run, dict) and run.get("complete") is True):
        raise ConfigError(where, "run: the study in this store is not complete: run the same study with "
                          f"store={where!r} again to finish it", _short(run))
    check_codecs(g, where)
    arrays = {}
    budget, total = memory_budget(), 0
    for name in sorted(g.array_keys()):
        a = g[name]
        total += int(np.prod(a.shape, dtype=object)) * a.dtype.itemsize
        if total > budget or a.dtype.kind not in "biuf":
            raise ConfigError(where, f"{name}: {a.dtype} data of shape {a.shape} cannot be loaded")
        try:
            arrays[name] = a[...]
        except Exception as exc:
            raise ConfigError(where, f"{name}: does not decode ({type(exc).__name__}: {exc})") from None
    filecheck.check(where, kind, meta, arrays)
    return meta, arrays
