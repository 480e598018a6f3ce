"""`solve_batch`: many perturbed copies of one gear in one Rust call (all cores, GIL released)."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from collections.abc import Mapping

from .. import _core
from ..classify import degenerate_groups
from ..config import ConfigError, integer
from ..export import TableExport
from ..schema import BATCH_RTOL, TYPES, field_range, machine_threads, memory_budget
from .paths import Target, resolve_path, slot_name, to_internal
from .selection import select_modes

__all__ = ["BatchResult", "TrackNominal", "solve_batch", "STATUS", "PATHS", "solve_slots", "user_message", "as_gear",
           "threads_arg", "check_memory", "rtol_arg", "fast_bound"]

STATUS = {0: "ok", 1: "invalid parameter", 2: "planets overlap", 3: "not stable", 4: "solver failure"}
"""Status codes of a sample. Invalid: a drawn value breaks a physical bound (negative
stiffness, non-positive mass, inertia or radius, non-finite, outside the representable
range of `schema.QUANTITIES`); overlap: two planets'
pitch circles intersect; not stable: a clearly negative eigenvalue."""

PATHS = {0: "fast", 1: "accurate"}
"""Which solver a sample's result comes from: "fast" (K formed, dense solve: its bound
eps * lambda_max / lambda_min was within the study's rtol) or "accurate" (the factored
path, because the fast bound was not). See the README's accuracy contract."""


@dataclass(frozen=True)
class TrackNominal:
    """What a batch tracks its samples against (`solve_slots(track=...)`; a `Modes` has the
    same three attributes): eigenvalues (N,), shapes (n, N) on the full DOF list, and the
    relative tolerance of the degenerate groups."""

    eigenvalues: np.ndarray
    shapes: np.ndarray
    rtol: float


@dataclass
class BatchResult(TableExport):
    """Per-sample results, rows in sample order (failed rows are zeros: read `status`).

    N = `gear.n_free` modes per sample (n when no DOF is held, `PlanetaryGear.held_dofs`).
    eigenvalues (S, N) rad^2/s^2 ascending; shapes (S, n, N) or None (columns are modes,
    zero at the held DOFs); types (S, N) int8 codes into `classify.TYPES` (0 RA, 1 TT, 2 P)
    or None, `type_names` the same as names; purity (S, N) or None; order, mac (S, N) or None: sample mode
    matched to each nominal mode and its MAC; status (S,) int; failures {sample index:
    message}, the message in the user's parameter paths and config units; solver_path
    (S,) int8 codes into `PATHS` (0 fast, 1 accurate: which solver each sample's result
    comes from) and error_bound (S,) the largest relative error bound of the sample's
    eigenvalues (at most `rtol` for every accepted sample; 0 for a failed one).
    modes: None (every mode has shapes and labels) or K, the lowest modes that have them
    (then the width of shapes, types, purity, order and mac); max_frequency_hz: the F that
    chose K (`studies.selection`), or None.

    Table "samples" (`records`, `to_csv`, `to_json`, `to_pandas`), long form: sample_index
    (0-based row), status, mode (1-based, ascending within the sample), frequency_hz and,
    with purity, type and purity.
    """

    TABLES = ("samples",)

    eigenvalues: np.ndarray
    status: np.ndarray
    failures: dict = field(default_factory=dict)
    shapes: np.ndarray | None = None
    types: np.ndarray | None = None
    purity: np.ndarray | None = None
    order: np.ndarray | None = None
    mac: np.ndarray | None = None
    solver_path: np.ndarray | None = None
    error_bound: np.ndarray | None = None
    modes: int | None = None
    max_frequency_hz: float | None = None

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(self.eigenvalues) / (2.0 * math.pi)

    @property
    def ok(self) -> np.ndarray:
        return self.status == 0

    def counts(self) -> dict:
        """Samples per status name."""
        codes, n = np.unique(self.status, return_counts=True)
        return {STATUS[int(c)]: int(k) for c, k in zip(codes, n)}

    @property
    def type_names(self) -> np.ndarray | None:
        """(S, n) object array of the type names of `types` (None without purity)."""
        return None if self.types is None else np.array(TYPES, dtype=object)[self.types]

    def _records(self, table: str) -> list[dict]:
        f = self.frequencies_hz
        names = self.type_names
        out = []
        for s_, status in enumerate(self.status.tolist()):
            for j in range(f.shape[1]):
                row = {"sample_index": s_, "status": STATUS[int(status)], "mode": j + 1,
                       "frequency_hz": float(f[s_, j])}
                if names is not None:
                    row.update(type=names[s_, j], purity=float(self.purity[s_, j]))
                out.append(row)
        return out

    def path_counts(self) -> dict:
        """Accepted samples per solver path name (`PATHS`)."""
        if self.solver_path is None:
            return {}
        codes, n = np.unique(self.solver_path[self.ok], return_counts=True)
        return {PATHS[int(c)]: int(k) for c, k in zip(codes, n)}

    def __repr__(self) -> str:
        s_, n = self.eigenvalues.shape
        return f"<BatchResult: {s_} samples of {n} modes, {self.counts()}, solvers {self.path_counts()}>"


_CHECK_RE = re.compile(r"^(?:invalid input: )?(?P<slot>[^:]+): (?P<rule>.+?), got (?P<value>\S+)$")
_OVERLAP_RE = re.compile(r"^(?P<pair>planets \d+ and \d+ overlap): centres (?P<d>\S+) m apart, "
                         r"pitch circles need (?P<need>\S+) m$")


def user_message(message: str, targets: list[Target], row) -> str:
    """A core failure message in the user's terms: the slot named by its parameter path
    and its value in config units (`row`: the sample's values, one per target), lengths of
    the overlap rule in mm. Other messages are returned unchanged."""
    m = _CHECK_RE.match(message)
    if m:
        for c, t in enumerate(targets):
            if slot_name(t) == m.group("slot"):
                return f"{t.label}: {m.group('rule')}, got {float(row[c])!r}"
        return f"{m.group('slot')}: {m.group('rule')}, got {m.group('value')}"
    m = _OVERLAP_RE.match(message)
    if m:
        return (f"{m.group('pair')}: their centres are {float(m.group('d')) * 1e3:.2f} mm apart, "
                f"their pitch circles need {float(m.group('need')) * 1e3:.2f} mm")
    return message


def as_gear(gear, name: str = "gear"):
    """A `PlanetaryGear` from a gear or a config dict (validated); ConfigError naming
    `name` for anything else."""
    from ..gear import PlanetaryGear

    if isinstance(gear, PlanetaryGear):
        return gear
    if isinstance(gear, Mapping):
        return PlanetaryGear.from_dict({k: v for k, v in gear.items() if k not in ("montecarlo", "sweep")})
    raise ConfigError(name, "must be a PlanetaryGear or a config dict", type(gear).__name__)


def threads_arg(threads, name: str = "threads") -> int | None:
    """Worker threads: None (all cores) or an integer >= 1, capped at the cores this process
    may use (`schema.machine_threads`): more threads than cores only add overhead."""
    if threads is None:
        return None
    return min(integer(threads, name, 1), machine_threads())


def rtol_arg(rtol, name: str = "rtol") -> float:
    """The relative error bound a study asks of every eigenvalue: a number in
    (0, 1) (default `schema.BATCH_RTOL`); ConfigError naming `name` otherwise."""
    from ..config import number

    value = number(rtol, name)
    if not 0.0 < value < 1.0:
        raise ConfigError(name, "must be in (0, 1) (a relative error bound)", rtol)
    return value


def fast_bound(eigenvalues) -> np.ndarray:
    """Per row of ascending `eigenvalues` (S, n): the fast path's relative error bound of
    its smallest non-zero eigenvalue (the largest of `modes.fast_path_bounds`; 0 for a
    row of zeros)."""
    from ..modes import fast_path_bounds

    return fast_path_bounds(np.atleast_2d(eigenvalues)).max(axis=-1, initial=0.0)


def check_memory(what: str, nbytes: float, value) -> None:
    """ConfigError naming `what` when a result of `nbytes` would not fit `schema.memory_budget`."""
    budget = memory_budget()
    if nbytes > budget:
        raise ConfigError(what, f"the result would need about {nbytes / 2**30:.3g} GiB, more than the "
                          f"{budget / 2**30:.3g} GiB available to it (half the free memory): use fewer",
                          value)


def _out_of_range(targets: list[Target], values: np.ndarray) -> dict:
    """{row: message} of the samples with a value outside its field's representable range
    (`schema.QUANTITIES`) that the core's own checks (sign, finiteness) would let through."""
    bad: dict = {}
    for c, t in enumerate(targets):
        limits = field_range(t.path.rsplit(".", 1)[-1])
        if limits is None:
            continue
        low, high, unit = limits
        v = values[:, c]
        with np.errstate(invalid="ignore"):
            # leave non-finite values, non-positive lower-bounded ones and negative stiffnesses
            # to the core (its messages)
            core = ~np.isfinite(v) | ((v <= 0) if low > 0 else (v < 0) if low == 0 else False)
            rows = np.flatnonzero(~core & ((v < low) | (v > high)))
        for r in rows.tolist():
            bad.setdefault(r, f"{t.label}: must be in [{low:g}, {high:g}] {unit} "
                              f"(the representable range), got {float(v[r])!r}")
    return bad


def _slots(gear, targets: list[Target]) -> list[int]:
    index = gear._slot_index()   # cached per layout
    return [index[slot_name(t)] for t in targets]


def solve_slots(gear, targets: list[Target], values: np.ndarray, *, shapes=False, purity=False,
                track=None, threads=None, rtol: float = BATCH_RTOL, modes: int | None = None) -> BatchResult:
    """Core of the batch: `values` (S, len(targets)) in config units, one column per target.

    track: a nominal `Modes` or `TrackNominal` to track against (MAC), or None. rtol: the relative error
    bound asked of every eigenvalue (per sample the fast path within it, else the accurate).
    modes: None (all) or K, the lowest modes of the shapes, purity and tracking (see `solve_batch`).
    """
    values = np.asarray(values, dtype=float)
    threads = threads_arg(threads)
    bad = _out_of_range(targets, values)
    if bad:  # solve the nominal values in their place, flag them below
        values = values.copy()
        rows = np.array(sorted(bad))
        for c, t in enumerate(targets):
            values[rows, c] = _nominal_slot(gear, t)
    internal = np.column_stack([to_internal(t, values[:, c]) for c, t in enumerate(targets)]) \
        if targets else np.zeros((values.shape[0], 0))
    kwargs = {} if modes is None else {"modes": int(modes)}
    if track is not None:
        group_of = np.zeros(len(track.eigenvalues), dtype=np.int64)
        for g, idx in enumerate(degenerate_groups(track.eigenvalues, track.rtol)):
            group_of[idx] = g
        kwargs.update(nominal_shapes=track.shapes, group_of=group_of.tolist())
    out = _core.solve_batch(gear.planets, gear._counts, gear._params, _slots(gear, targets), internal,
                            shapes=shapes, purity=purity, threads=threads, rtol=rtol,
                            held=gear._held, **kwargs)
    failures = {i: user_message(msg, targets, values[i])
                for i, msg in zip(out["failed_index"].tolist(), out["failed_message"])}
    if bad:
        rows = np.array(sorted(bad))
        for key in ("eigenvalues", "shapes", "types", "purity", "order", "mac", "path", "bound"):
            if key in out:
                out[key][rows] = 0
        out["status"][rows] = 1
        failures = dict(sorted({**failures, **bad}.items()))
    return BatchResult(out["eigenvalues"], out["status"], failures, out.get("shapes"),
                       out["types"].astype(np.int8) if purity else None, out.get("purity"),
                       out.get("order"), out.get("mac"), out["path"].astype(np.int8), out["bound"],
                       None if modes is None else int(modes))


def _nominal_slot(gear, t: Target) -> float:
    """The gear's value of a target, config units (a stand-in for a flagged sample)."""
    from .paths import nominal_value

    return nominal_value(gear, t)


def solve_batch(gear, paths, values, shapes: bool = False, purity: bool = False,
                threads: int | None = None, rtol: float = BATCH_RTOL, modes: int | None = None, *,
                max_frequency_hz: float | None = None) -> BatchResult:
    """Solve `gear` once per row of `values`, in parallel in Rust.

    paths: k parameter paths (see `planetmodes.studies.paths`), e.g. ["sun_mesh.stiffness@2", "planet.mass"];
        a planet path without '@' sets every planet to the value.
    values: (samples, k) in config units (SI, angles in degrees).
    shapes: also return the mode shapes (S, n, N), N = gear.n_free modes (n unless DOFs are
        held); purity: best type and purity per mode.
    threads: worker threads (default: all cores).
    rtol: the relative error bound asked of every eigenvalue (default `schema.BATCH_RTOL`,
        1e-6): each sample is solved by the fast path and kept when its bound eps *
        lambda_max / lambda_min is within rtol, else solved again by the accurate path;
        `BatchResult.solver_path` and `.error_bound` record it per sample.
    modes: None (all N modes) or K in [1, N]: the shapes (S, n, K), types and purity (S, K)
        of the K lowest modes only (their eigenvectors by inverse iteration, cheaper when K
        is well below N, the same numbers to round-off); the eigenvalues stay (S, N).
    max_frequency_hz: instead of modes, F in Hz (finite, > 0): K = the nominal gear's modes
        up to F (a degenerate group closed, at least 1; `studies.selection`), recorded in
        the result with F. Not with modes (a ConfigError naming both).
    Returns a `BatchResult`; samples that are not physical are flagged in `status`, never dropped
    (a value outside its field's representable range, `schema.QUANTITIES`, too).
    Raises ConfigError for a bad argument, or when the result would not fit in memory.
    """
    gear = as_gear(gear)
    if isinstance(paths, str):
        paths = [paths]
    if not isinstance(paths, (list, tuple)):
        raise ConfigError("paths", "must be a parameter path or a list of them", paths)
    paths = list(paths)
    if not paths:
        # with no columns the core cannot tell how many samples there are (it would return none)
        raise ConfigError("paths", "needs at least one parameter path", paths)
    values = _float_array(values, "values")
    if values.ndim == 1 and len(paths) == 1:
        values = values[:, None]
    if values.ndim != 2 or values.shape[1] != len(paths):
        raise ConfigError("values", f"expected shape (samples, {len(paths)})", values.shape)
    if values.shape[0] == 0:
        raise ConfigError("values", "needs at least one sample", values.shape)
    shapes, purity = _flag(shapes, "shapes"), _flag(purity, "purity")
    rtol = rtol_arg(rtol)
    modes, fmax = select_modes(gear, modes, max_frequency_hz)
    n, k = gear.n_dof, gear.n_free if modes is None else modes
    check_memory("values", values.shape[0] * (8 * gear.n_free + k * ((8 * n if shapes else 0) + (9 if purity else 0))),
                 f"{values.shape[0]} samples")
    targets, columns = [], []
    for c, p in enumerate(paths):
        for t in resolve_path(gear, p):
            targets.append(t)
            columns.append(c)
    res = solve_slots(gear, targets, values[:, columns], shapes=shapes, purity=purity, threads=threads,
                      rtol=rtol, modes=modes)
    res.max_frequency_hz = fmax
    return res


def _float_array(values, name: str) -> np.ndarray:
    """`values` as a float array; ConfigError naming `name` when it holds anything else."""
    if isinstance(values, (str, bytes, Mapping)):
        raise ConfigError(name, "must be an array of numbers", values)
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ConfigError(name, f"must be an array of numbers ({exc})", type(values).__name__) from None
    return arr


def _flag(value, name: str) -> bool:
    from ..config import boolean

    return boolean(value, name)
