"""Sweeps at an operating point (`pm.sweep(..., operating=op)`, see `studies.speed`).

Every point is solved by the batch at speed (one Rust call per `sweep.CALL_BYTES` of complex
shapes); an axis may be the input speed itself (`speed.SPEED_PATH`, "operating.speed_rpm",
rev/min, by value), alone (a Campbell diagram as a sweep) or with a parameter axis. Modes
are tracked point to point as `pm.campbell` tracks them across speed (`campbell.match`: the
complex MAC, the nominal gear's masses, of the previous point's tracked shapes against the
point's, a degenerate group scoring by its subspace, assigned optimally); in a grid along the last
axis, each row's first point linked to the first point of the row before (as
`sweep_tracking.Tracker`). ``eigenvalues`` hold omega^2 of the carrier-frame frequencies,
``growth_rates`` and ``stable`` per point (`SpeedSweepResult`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import ConfigError
from .batch import check_memory, threads_arg
from .speed import SPEED_ARRAYS, SPEED_PATH, SpeedSpec, mode_count, operating_arg, solve_slots_at_speed
from .sweep import CALL_BYTES, SweepResult, _veering
from .sweep_tracking import kept_points, previous_point

__all__ = ["plan_at_speed", "SpeedSweepResult"]


@dataclass(repr=False)
class SpeedSweepResult(SweepResult):
    """A `SweepResult` at an operating point: ``eigenvalues`` (points, n) hold omega^2 of
    the carrier-frame frequencies (ascending); growth_rates (points, n) 1/s in the same
    order, stable (points,) bool, spin_path (points,) int8 (`speed.SPIN_PATHS`); operating:
    the operating point as a dict (its speed the nominal one when an axis is the speed)."""

    growth_rates: np.ndarray | None = None
    stable: np.ndarray | None = None
    spin_path: np.ndarray | None = None
    operating: dict | None = None

    @property
    def tracked_growth_rates(self) -> np.ndarray:
        return np.take_along_axis(self.growth_rates, self.order, axis=1)

    def _saved(self) -> tuple[dict, dict]:
        """As `SweepResult._saved`, with the speed entries (`save` writes them)."""
        meta, arrays = super()._saved()
        meta["operating"] = self.operating
        arrays.update({k: getattr(self, k) for k in SPEED_ARRAYS})
        return meta, arrays


def plan_at_speed(gear, paths, values, operating, threads=None, relative=False):
    """The `sweep._Plan` of `pm.sweep` at `operating` (an `OperatingPoint`, a table or True;
    see the module docs): solved call by call with the tracked shapes carried."""
    from ..campbell import match
    from .sweep import _Plan, _axes, _targets, raise_failure

    op = operating_arg(operating, gear)
    spec = SpeedSpec(op)
    threads = threads_arg(threads)
    paths, rel, axes, grid, shape = _axes(paths, values, relative)
    speed_axes = [a for a, p in enumerate(paths) if p == SPEED_PATH]
    if len(speed_axes) > 1:
        raise ConfigError("paths", f"{SPEED_PATH} can be one axis only", paths)
    for a in speed_axes:
        if rel[a]:
            raise ConfigError("relative", f"the speed axis ({SPEED_PATH}) is swept by value (rev/min)", relative)
        from ..operating import MAX_RPM

        big = np.abs(axes[a]) > MAX_RPM
        if big.any():
            raise ConfigError(f"values[{SPEED_PATH}]", f"must be within +-{MAX_RPM:g} rev/min", float(axes[a][big][0]))
    points = grid.shape[0]
    n = mode_count(gear, op)
    check_memory("values", points * (8 * len(paths) + n * (8 + 8 + 8 + 1 + 8 + 1 + 8) + 10), f"{points} points")
    targets, target_values = _targets(gear, paths, rel, grid, skip=SPEED_PATH)
    speeds = grid[:, speed_axes[0]] if speed_axes else None
    m = np.diag(gear.mass_matrix())

    def solve(start, stop, kept):
        res = solve_slots_at_speed(gear, spec, targets, target_values[start:stop], shapes=True, purity=True,
                                   threads=threads, speeds_rpm=None if speeds is None else speeds[start:stop])
        raise_failure(res, start, shape)
        kept = dict(kept)
        order = np.zeros((stop - start, n), dtype=np.intp)
        for k in range(start, stop):
            q = res.shapes[k - start]
            if k == 0:
                order[0] = np.arange(n)
            else:
                prev = previous_point(k, shape)
                # the state of a point: its tracked shapes, order and frequencies
                order[k - start] = match(kept[prev][0], kept[prev][2], q, m)[0]
            w = res.angular_frequencies[k - start][order[k - start]]
            kept[k] = (q[:, order[k - start]], order[k - start], w)
            need = kept_points(k, shape)
            kept = {p: s for p, s in kept.items() if p in need}
        return {"omega": res.angular_frequencies, "growth_rates": res.growth_rates, "stable": res.stable,
                "spin_path": res.spin_path, "raw_types": res.types, "raw_purity": res.purity, "order": order}, kept

    def finish(a):
        from .speed import frequency_bound

        order = a["order"].astype(np.intp)
        types = np.take_along_axis(a["raw_types"], order, axis=1)
        purity = np.take_along_axis(a["raw_purity"], order, axis=1)
        omega = a["omega"]
        out = SpeedSweepResult(paths, shape, grid, omega ** 2, order, types, purity, gear.to_dict(), relative=rel,
                               solver_path=np.zeros(points, dtype=np.int8), error_bound=frequency_bound(omega),
                               growth_rates=a["growth_rates"], stable=a["stable"].astype(bool),
                               spin_path=a["spin_path"], operating=op.to_dict())
        if len(shape) == 1:
            out.veering = _veering(out.tracked_frequencies_hz, grid[:, 0], types, purity)
        return out

    arrays = {"omega": ("f8", True), "growth_rates": ("f8", True), "stable": ("u1", False),
              "spin_path": ("i1", False), "raw_types": ("i1", True), "raw_purity": ("f8", True),
              "order": ("i2", True)}
    identity = {"config": gear.to_dict(), "paths": paths, "axes": [a.tolist() for a in axes], "relative": rel,
                "operating": op.to_dict()}
    return _Plan(shape, grid, n, max(1, CALL_BYTES // (16 * gear.n_dof * n)), arrays, solve,
                 finish, identity, complex_shapes=True, dofs=gear.n_dof)
