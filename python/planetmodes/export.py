"""Tables of results as records, CSV, JSON and pandas DataFrames.

Every result (`Modes`, `MonteCarloResult`, `SweepResult`, `BatchResult`, `TrackResult`)
has ``records(table)``: a list of dicts, one per row, in long form (one row per mode
and sample / point, never one column per mode). ``to_csv``, ``to_json`` and
``to_pandas`` of a result write those records; CSV and JSON need only the standard
library, pandas is imported by `to_pandas` alone (``pip install planetmodes[pandas]``).

Numbers: frequencies in Hz, parameter values in config units (SI, angles in deg);
mode numbers (``mode``, ``modes``), sweep points (``point``) and planets are 1-based,
names ending in ``index`` are 0-based positions in the result's arrays. Floats are
written with ``repr`` (they read back exactly).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

__all__ = ["TableExport", "format_hz", "DIGITS", "records_to_csv", "records_to_json", "records_to_pandas", "write_text", "PANDAS_HINT"]

PANDAS_HINT = "pip install planetmodes[pandas]"
DIGITS = 6
"""Significant digits of a frequency in printed tables (`format_hz`)."""
DECIMALS = 1
"""Decimals of a frequency in printed tables at most: 0.1 Hz."""


def format_hz(f: float, digits: int = DIGITS, decimals: int = DECIMALS) -> str:
    """A frequency (Hz) for a printed table: `digits` significant digits, but no finer
    than `decimals` decimals (0.1 Hz): 952.766 -> "952.8", 80605.97 -> "80606.0",
    15012345.6 -> "15012300" (6 digits). The model's inputs carry three or four digits;
    more on the page only looks precise. NaN as "nan"."""
    f = float(f)
    if not math.isfinite(f):
        return str(f)
    if f == 0.0:
        return f"{0.0:.{max(0, decimals)}f}"
    digits = max(1, int(digits))
    magnitude = math.floor(math.log10(abs(f)))
    places = min(int(decimals), digits - 1 - magnitude)
    value = round(f, places)
    if abs(value) >= 10.0 ** (magnitude + 1):  # rounded up into the next decade
        places = min(int(decimals), digits - 2 - magnitude)
        value = round(f, places)
    return f"{value:.{max(0, places)}f}"


def _plain(value):
    """A JSON/CSV-friendly Python value (numpy scalars and arrays to float/int/list)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _cell(value) -> str:
    value = _plain(value)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return " ".join(_cell(v) for v in value)
    return str(value)


def _columns(records: list[dict]) -> list[str]:
    return list(dict.fromkeys(k for r in records for k in r))


def records_to_csv(records: list[dict]) -> str:
    """CSV text of records: a header of every key (in first-seen order), one line per
    record; lists are written space-separated, missing values and NaN empty."""
    buf = io.StringIO()
    keys = _columns(records)
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in records:
        w.writerow([_cell(r.get(k)) for k in keys])
    return buf.getvalue()


def records_to_json(records, **meta) -> str:
    """JSON text: ``{**meta, "rows": records}`` (or the records alone without meta);
    NaN becomes null."""
    rows = [{k: _plain(v) for k, v in r.items()} for r in records]
    doc = {**{k: _plain(v) for k, v in meta.items()}, "rows": rows} if meta else rows
    return json.dumps(doc, indent=2) + "\n"


def records_to_pandas(records: list[dict], index: str | list[str] | None = None, what: str = "to_pandas"):
    """A pandas DataFrame of records (pandas imported here; ImportError with the install
    hint when it is missing)."""
    try:
        import pandas as pd
    except ImportError as exc:
        raise ImportError(f"{what} needs pandas: {PANDAS_HINT}") from exc
    frame = pd.DataFrame(records)
    if index is not None and len(frame):
        frame = frame.set_index(index)
    return frame


def write_text(text: str, path=None) -> str:
    """Write `text` to `path` when given; return the text."""
    if path is not None:
        Path(path).write_text(text, encoding="utf-8")
    return text


class TableExport:
    """The table methods of a result: `records`, `to_csv`, `to_json`, `to_pandas`.

    A result class sets `TABLES` (its table names, the default first) and implements
    ``_records(table)``; `_INDEX` optionally names the DataFrame index of each table.
    """

    TABLES: tuple = ()
    _INDEX: dict = {}

    def _table(self, table: str | None) -> str:
        if table is None:
            return self.TABLES[0]
        if table not in self.TABLES:
            raise ValueError(f"table: must be one of {', '.join(self.TABLES)}, got {table!r}")
        return table

    def _records(self, table: str) -> list[dict]:  # pragma: no cover - implemented by results
        raise NotImplementedError

    def records(self, table: str | None = None) -> list[dict]:
        """The rows of one table (see `TABLES`; default the first) as a list of dicts."""
        return self._records(self._table(table))

    def to_csv(self, path=None, table: str | None = None) -> str:
        """The table as CSV text (no pandas needed); also written to `path` if given."""
        return write_text(records_to_csv(self.records(table)), path)

    def to_json(self, path=None, table: str | None = None) -> str:
        """The table as JSON, a list of row objects (no pandas needed); also written to `path`."""
        return write_text(records_to_json(self.records(table)), path)

    def to_pandas(self, table: str | None = None):
        """The table as a pandas DataFrame (needs pandas: ``pip install planetmodes[pandas]``)."""
        name = self._table(table)
        return records_to_pandas(self.records(name), self._INDEX.get(name),
                                 what=f"{type(self).__name__}.to_pandas")
