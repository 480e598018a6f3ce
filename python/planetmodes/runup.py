"""Run-up (order tracking): the dynamic mesh forces of each mesh harmonic against speed.

At every input speed s of the range, harmonic l of the transmission error (amplitude e,
m, `phasing.MeshExcitation` phased at that operating point) excites the gear at l times
the mesh frequency of that speed; `frequency_response` at speed (G and C included)
gives the dynamic force of every mesh spring. Peaks appear where an order line crosses a
mode the harmonic reaches (the interference diagram's excited crossings).

With an input torque, the **dynamic mesh factor** of a speed is, over the sun-planet and
ring-planet meshes, the largest (|static force| + sum over the harmonics of |dynamic
force|) / |static force|: the peak of the mesh force when the harmonics add in phase (an
upper bound of the true peak), the static force from `PlanetaryGear.static_response`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RunUpResult", "run_up"]


@dataclass
class RunUpResult:
    """speeds_rpm: (S,); harmonics: (L,); mesh_names: the M mesh springs (no tilt springs);
    mesh_forces: (L, S, M) complex dynamic force amplitudes (N); excitation_hz: (L, S) the
    frequency of each harmonic at each speed; static_forces: (S, M) N, or None without a
    torque; dynamic_mesh_factor: (S,) or None."""

    speeds_rpm: np.ndarray
    harmonics: np.ndarray
    mesh_names: list
    mesh_forces: np.ndarray
    excitation_hz: np.ndarray
    static_forces: np.ndarray | None
    dynamic_mesh_factor: np.ndarray | None

    def plot(self, mesh: str | None = None, path=None, dpi: int = 150):
        """Dynamic force of one mesh (default: the first sun-planet mesh) against speed, one
        line per harmonic (log scale), and the dynamic mesh factor when known."""
        from .plotting.common import new_figure

        j = self.mesh_names.index(mesh) if mesh is not None else 0
        rows = 2 if self.dynamic_mesh_factor is not None else 1
        fig = new_figure((8.0, 3.5 * rows))
        axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
        for i, h in enumerate(self.harmonics):
            axes[0].semilogy(self.speeds_rpm, np.abs(self.mesh_forces[i, :, j]), label=f"{h}x mesh")
        axes[0].set_ylabel(f"|{self.mesh_names[j]}| (N)")
        axes[0].legend(fontsize=8)
        if rows == 2:
            axes[1].plot(self.speeds_rpm, self.dynamic_mesh_factor, color="black")
            axes[1].set_ylabel("dynamic mesh factor")
        axes[-1].set_xlabel("input speed (rev/min)")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=dpi)
        return fig


def run_up(gear, speeds_rpm, fixed: str | None = None, input: str | None = None, *, harmonics=(1, 2, 3),
           amplitude: float = 1e-6, damping_ratio=0.02, torque: float | None = None,
           sun_ring_phase: float = 0.0) -> RunUpResult:
    """The dynamic mesh forces of `gear` over the input speeds `speeds_rpm` (rev/min, each
    nonzero) for the mesh `harmonics`, a transmission error of `amplitude` (m) per harmonic,
    modal damping `damping_ratio`; with `torque` (N m on the input) also the static mesh
    forces and the dynamic mesh factor. Needs ``[teeth]`` (the mesh frequency)."""
    from .config import ConfigError, integer, number
    from .operating import OperatingPoint
    from .phasing import MeshExcitation, _teeth
    from .response import dynamic_mesh_factor, frequency_response

    _teeth(gear)
    s = np.array([number(v, f"speeds_rpm[{i}]") for i, v in enumerate(np.atleast_1d(speeds_rpm))])
    if s.size == 0 or np.any(s == 0):
        raise ConfigError("speeds_rpm", "must be a non-empty list of nonzero speeds (the mesh frequency "
                          "is 0 at rest)", list(speeds_rpm))
    hs = np.array([integer(h, f"harmonics[{i}]", 1) for i, h in enumerate(harmonics)], dtype=int)
    base = gear.operating_point()
    fixed = fixed or (base.fixed if base else "ring")
    input = input or (base.input if base else ("carrier" if fixed != "carrier" else "sun"))
    cols = gear.mesh_springs()
    all_names = gear.elements()[0]
    names = [all_names[e] for e in cols]
    forces = np.zeros((hs.size, s.size, len(names)), dtype=complex)
    excitation = np.zeros((hs.size, s.size))
    static = None if torque is None else np.zeros((s.size, len(names)))
    for j, speed in enumerate(s):
        op = OperatingPoint(fixed, input, float(speed))
        fm = gear.speeds(op).mesh_frequency_hz
        for i, h in enumerate(hs):
            excitation[i, j] = h * fm
            r = frequency_response(gear, MeshExcitation(int(h), amplitude, operating=op, sun_ring_phase=sun_ring_phase),
                                   [h * fm], damping_ratio=damping_ratio, operating=op)
            forces[i, j] = r.element_forces[0, cols]
        if torque is not None:
            static[j] = gear.static_response(op, number(torque, "torque")).element_forces[cols]
    dmf = None if static is None else dynamic_mesh_factor(static, np.abs(forces).sum(axis=0))
    return RunUpResult(s, hs, names, forces, excitation, static, dmf)
