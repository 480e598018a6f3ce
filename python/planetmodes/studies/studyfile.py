"""Saved study results: one .npz file of arrays plus a JSON "meta" entry whose "kind"
says what it holds ("montecarlo" or "sweep")."""

from __future__ import annotations

import json
import zipfile

import numpy as np

from ..config import ConfigError

__all__ = ["save", "read", "load", "KINDS"]

KINDS = ("montecarlo", "sweep")


def save(path, kind: str, meta: dict, arrays: dict) -> None:
    """Write `arrays` and `meta` (JSON-serializable) with its "kind" to a compressed .npz."""
    np.savez_compressed(path, meta=np.array(json.dumps({"kind": kind, **meta})), **arrays)


def read(path, arrays: bool = True) -> tuple[str, dict, dict]:
    """(kind, meta without "kind", arrays) of a saved study; ConfigError naming the file otherwise.
    With arrays=False only the metadata is read (arrays is then empty)."""
    if not zipfile.is_zipfile(path):
        raise ConfigError(f"{path}: not a saved planetmodes study (expected an .npz file)")
    try:
        with np.load(path, allow_pickle=False) as z:
            if "meta" not in z.files:
                raise ConfigError(f"{path}: not a saved planetmodes study (no metadata)")
            meta = json.loads(str(z["meta"]))
            data = {k: z[k] for k in z.files if k != "meta"} if arrays else {}
    except (ValueError, OSError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{path}: not a saved planetmodes study (.npz): {exc}") from None
    kind = meta.pop("kind", None) if isinstance(meta, dict) else None
    if kind not in KINDS:
        raise ConfigError(f"{path}: unknown study kind {kind!r}, expected 'montecarlo' or 'sweep'")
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
