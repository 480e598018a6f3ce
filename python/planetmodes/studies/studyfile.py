"""Saved study results: one .npz file of arrays plus a JSON "meta" entry whose "kind"
says what it holds ("montecarlo" or "sweep").

Reading trusts nothing in the file: it must be a regular file and a zip archive whose
members are .npy arrays of plain numbers (pickled objects are refused, never loaded);
every member's declared size is checked against `schema.memory_budget` and its header
(dtype, shape) before its data is read; the metadata is JSON of at most
`schema.MAX_STUDY_META_BYTES`, nested at most `schema.MAX_NESTING` deep. The content is
then checked against the kind's schema (`filecheck`: keys, shapes, dtypes, ranges).
Every problem is one `ConfigError` naming the file and the bad entry.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from .._files import open_regular
from ..config import ConfigError
from ..schema import MAX_NESTING, MAX_STUDY_META_BYTES, memory_budget

__all__ = ["save", "read", "load", "KINDS"]

KINDS = ("montecarlo", "sweep")
_WHAT = "saved planetmodes study (.npz)"
_MAX_MEMBERS = 64


def save(path, kind: str, meta: dict, arrays: dict) -> Path:
    """Write `arrays` and `meta` (JSON-serializable) with its "kind" to a compressed .npz;
    returns the path written (numpy adds ".npz" to a name without it)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    np.savez_compressed(path, meta=np.array(json.dumps({"kind": kind, **meta})), **arrays)
    return path


def _bad(path, problem: str) -> ConfigError:
    return ConfigError(os.fspath(path), f"not a {_WHAT}: {problem}")


def _depth(value, limit: int) -> int:
    """Nesting depth of JSON data (stops counting past `limit`), without recursion."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if deepest > limit:
            break
        if isinstance(v, dict):
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, list):
            stack.extend((x, d + 1) for x in v)
    return deepest


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, path, max_bytes: int) -> np.ndarray:
    """One .npy member: header checked (plain numbers or text, declared size within the
    member and `max_bytes`) before the data is read."""
    name = info.filename[:-4]
    if info.file_size > max_bytes:
        raise _bad(path, f"entry {name!r} declares {info.file_size} bytes, more than can be loaded")
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise _bad(path, f"entry {name!r} has an unknown .npy version {version}")
        if dtype.hasobject or dtype.kind not in "biufU":
            raise _bad(path, f"entry {name!r} holds {dtype} data (Python objects are never "
                       "unpickled)")
        if int(np.prod(shape, dtype=object)) * dtype.itemsize > info.file_size:
            raise _bad(path, f"entry {name!r} declares shape {shape}, larger than its data")
    with zf.open(info) as fh:
        return np.lib.format.read_array(fh, allow_pickle=False)


def read(path, arrays: bool = True) -> tuple[str, dict, dict]:
    """(kind, meta without "kind", arrays) of a saved study, its content checked against the
    kind's schema; ConfigError naming the file (and the entry) otherwise.
    With arrays=False only the metadata is read and checked (arrays is then empty)."""
    from . import filecheck

    name = os.fspath(path)
    with open_regular(path, _WHAT) as fh:
        try:
            if not zipfile.is_zipfile(fh):
                raise _bad(path, "not a zip archive")
            fh.seek(0)
            with zipfile.ZipFile(fh) as zf:
                infos = zf.infolist()
                if len(infos) > _MAX_MEMBERS:
                    raise _bad(path, f"{len(infos)} entries")
                members = {}
                for info in infos:
                    if not info.filename.endswith(".npy") or info.filename[:-4] in members:
                        raise _bad(path, f"unexpected entry {info.filename!r}")
                    members[info.filename[:-4]] = info
                if "meta" not in members:
                    raise _bad(path, "no metadata")
                total = sum(i.file_size for i in infos)
                budget = memory_budget()
                if arrays and total > budget:
                    raise _bad(path, f"its arrays need {total / 2**30:.3g} GiB, more than the "
                               f"{budget / 2**30:.3g} GiB available")
                raw = _read_member(zf, members.pop("meta"), path, MAX_STUDY_META_BYTES)
                if raw.ndim != 0 or raw.dtype.kind != "U":
                    raise _bad(path, "the metadata is not a JSON text")
                meta = json.loads(str(raw))
                data = {k: _read_member(zf, info, path, budget) for k, info in members.items()} \
                    if arrays else {}
        except ConfigError:
            raise
        except RecursionError:
            raise _bad(path, "the metadata is nested too deeply") from None
        except MemoryError:
            raise _bad(path, "too large to load") from None
        except Exception as exc:  # anything a corrupted or foreign file makes the decoders raise
            raise _bad(path, f"corrupted ({type(exc).__name__}: {exc})") from None
    if not isinstance(meta, dict):
        raise _bad(path, "the metadata is not a JSON object")
    if _depth(meta, MAX_NESTING) > MAX_NESTING:
        raise _bad(path, f"the metadata is nested more than {MAX_NESTING} levels deep")
    kind = meta.pop("kind", None)
    if kind not in KINDS:
        raise ConfigError(f"{name}: unknown study kind {kind!r}, expected 'montecarlo' or 'sweep'")
    filecheck.check(name, kind, meta, data if arrays else None)
    return kind, meta, data


def load(path, kind: str, what: str) -> tuple[dict, dict]:
    """(meta, arrays) of a saved study that must be of `kind` (`what` names it in the error)."""
    try:
        found, meta, arrays = read(path)
    except ConfigError as exc:
        if "unknown study kind" not in str(exc):
            raise
        found = None
    if found != kind:
        raise ConfigError(str(path), f"not a {what} result file", found)
    return meta, arrays
