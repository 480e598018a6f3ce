"""Forced response at zero speed: the steady harmonic response to forces on any DOF.

The equation of motion with viscous damping, at angular frequency w,

    (K - w^2 M + i w C) x = f,

with f the complex force amplitudes (N on translations, N m on rotations) and x the
complex displacement amplitudes (m, rad) of every DOF; the physical motion is
Re(x e^{i w t}). The damping is classical, given per mode:

* ``damping_ratio``: one ratio zeta for every mode, or one per mode (N,), so the modal
  damping of mode r is c_r = 2 zeta_r w_r (rigid-body modes, w_r = 0, are undamped);
* ``rayleigh=(alpha, beta)``: C = alpha M + beta K, so c_r = alpha + beta lambda_r.

Two solvers give the same x (the tests hold them to 1e-10):

* ``method="modal"`` (the default at rest): modal superposition over all N
  mass-normalized modes of the gear, x = Phi diag(1 / (lambda_r - w^2 + i w c_r)) Phi^T f,
  in the Rust core (`_core.modal_response`) for all frequencies at once;
* ``method="direct"``: the dense complex solve of the free DOFs at every frequency, with
  C = M Phi diag(c_r) Phi^T M (the same classical damping).

**At speed** (``operating=``, an `OperatingPoint`): in the frame turning with the carrier,
(K - C - w^2 M + i w (G + C_d)) x = f, G and C the speed terms of the gear, C_d the
damping above (from the modes at rest), the held member's rotation held as in
`PlanetaryGear.modes(operating=...)`; solved directly (the default there). G is
skew-symmetric and C symmetric, so neither does work: the energy balance still holds.

Held DOFs (constraints) do not move: their rows of x are 0, and a force on them does no
work. A force is a `ForceExcitation` (a DOF label of `PlanetaryGear.dof_labels` and a
complex amplitude) or a `phasing.MeshExcitation` (a harmonic of the transmission error
of the meshes, phased by the tooth counts and planet angles). Results:
`FrequencyResponse`, with the dynamic force of every spring (named as in
`Modes.strain_energy_fractions`), the input and dissipated powers (equal at every
frequency: the energy balance) and `plot()`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core
from .config import ConfigError, number

__all__ = ["ForceExcitation", "FrequencyResponse", "frequency_response", "dynamic_mesh_factor", "METHODS"]

METHODS = ("auto", "modal", "direct")
"""The solvers of `frequency_response` ("auto": modal at rest, direct at speed)."""
REFINEMENTS = 2
"""Steps of iterative refinement of every direct solve (residuals in extended precision)."""


@dataclass(frozen=True)
class ForceExcitation:
    """A harmonic force or torque on one DOF.

    dof: a label of `PlanetaryGear.dof_labels` ("sun.beta", "planet2.x", ...);
    amplitude: complex amplitude, N on a translation (x, y, z), N m on a rotation (phi,
    theta, beta); the force is Re(amplitude e^{i w t}).
    """

    dof: str
    amplitude: complex = 1.0

    def __post_init__(self):
        if not isinstance(self.dof, str):
            raise ConfigError("dof", "must be a DOF label such as 'sun.beta'", self.dof)
        a = complex(self.amplitude) if isinstance(self.amplitude, (int, float, complex, np.number)) \
            and not isinstance(self.amplitude, bool) else None
        if a is None or not (math.isfinite(a.real) and math.isfinite(a.imag)):
            raise ConfigError("amplitude", "must be a finite (complex) number", self.amplitude)

    def vector(self, gear) -> np.ndarray:
        """The force vector f (n,) complex of this excitation on `gear`."""
        labels = gear.dof_labels()
        if self.dof not in labels:
            raise ConfigError("dof", f"not a DOF of this gear (one of {labels[0]}, ..., {labels[-1]}; "
                              "see gear.dof_labels())", self.dof)
        f = np.zeros(len(labels), dtype=complex)
        f[labels.index(self.dof)] = complex(self.amplitude)
        return f


@dataclass
class FrequencyResponse:
    """The steady harmonic response of a gear over a set of frequencies.

    frequencies_hz: (F,) excitation frequencies; displacements: (F, n) complex amplitudes
    of every DOF in the order of `dof_labels` (m, rad); force: (n,) complex, the force
    vector (N, N m); element_names: the springs (E of them); element_forces: (F, E)
    complex spring forces k * deflection (N, N m); natural_frequencies_hz: (N,) of the
    gear; modal_damping: (N,) the c_r of each mode (1/s); method: "modal" or "direct";
    operating: the `OperatingPoint` of a response at speed (carrier frame), else None;
    static_forces: (E,) the springs' steady forces under the `torque` of
    `frequency_response` (N, N m), else None; dynamic_mesh_factor: (F,) over the sun-planet
    and ring-planet mesh springs, the largest (|static| + |dynamic|) / |static|, else None.
    """

    frequencies_hz: np.ndarray
    displacements: np.ndarray
    force: np.ndarray
    dof_labels: list
    element_names: list
    element_forces: np.ndarray
    natural_frequencies_hz: np.ndarray
    modal_damping: np.ndarray
    method: str
    _modes: object = None
    operating: object = None
    static_forces: np.ndarray | None = None
    dynamic_mesh_factor: np.ndarray | None = None

    def dof(self, label: str) -> np.ndarray:
        """(F,) complex response of one DOF by its label."""
        if label not in self.dof_labels:
            raise ConfigError("dof", "not a DOF of this gear (see gear.dof_labels())", label)
        return self.displacements[:, self.dof_labels.index(label)]

    def element(self, name: str) -> np.ndarray:
        """(F,) complex force of one spring by its name ("sun_mesh.planet1", ...)."""
        if name not in self.element_names:
            raise ConfigError("element", "not a spring of this gear (see FrequencyResponse.element_names)", name)
        return self.element_forces[:, self.element_names.index(name)]

    @property
    def input_power(self) -> np.ndarray:
        """(F,) mean power put in by the force, 1/2 Re(f^H i w x) (W)."""
        w = 2.0 * math.pi * self.frequencies_hz
        return 0.5 * np.real(np.conj(self.force) @ (1j * w[:, None] * self.displacements).T)

    @property
    def dissipated_power(self) -> np.ndarray:
        """(F,) mean power taken out by the damping, 1/2 w^2 x^H C x (W), from the modal
        coordinates of x (C = M Phi diag(c_r) Phi^T M)."""
        modes = self._modes
        m = np.diag(modes.gear.mass_matrix())
        eta = (self.displacements * m[None, :]) @ modes.shapes      # (F, N) modal coordinates
        w = 2.0 * math.pi * self.frequencies_hz
        return 0.5 * w**2 * np.sum(self.modal_damping[None, :] * np.abs(eta) ** 2, axis=1)

    def plot(self, dofs=None, elements=None, **kwargs):
        """Magnitude and phase against frequency on log axes, natural frequencies marked;
        `dofs` / `elements`: labels to draw (default: the excited DOF). Returns the figure."""
        from .plotting.response import plot_response

        return plot_response(self, dofs=dofs, elements=elements, **kwargs)


def frequency_response(gear, excitation, frequencies_hz, damping_ratio=0.02, rayleigh=None,
                       method: str = "auto", operating=None, torque: float | None = None) -> FrequencyResponse:
    """The steady response of `gear` to harmonic forces (module documentation).

    excitation: a `ForceExcitation`, a `phasing.MeshExcitation` (a harmonic of the
        transmission error of every mesh, phased by the tooth counts) or a list of them
        (applied together, in phase as their amplitudes say); frequencies_hz: (F,) excitation frequencies > 0 (Hz);
    damping_ratio: zeta for every mode, or (N,) one per mode (N = gear.n_free), each in
        [0, 1); ignored when `rayleigh` = (alpha (1/s), beta (s)) is given;
    method: "modal" (superposition over all modes), "direct" (a dense solve per
        frequency) or "auto" (modal at rest, direct at speed);
    operating: an `OperatingPoint`: the response at speed, in the carrier frame, of
        (K - C - w^2 M + i w (G + C_d)) x = f with the speed terms G and C of the gear and
        the held member's rotation held (as `gear.modes(operating=...)`); C_d is the
        damping of the modes at rest. Only the direct solve (a gyroscopic system has no
        real modal superposition);
    torque: an input torque (N m) for the dynamic mesh factor: the static mesh forces
        come from `PlanetaryGear.static_response` at `operating` (or, at rest, at the
        config's ``[operating]`` members, else ring held and carrier driven, 0 rpm).
    Raises ConfigError naming the argument for bad input.
    """
    if method not in METHODS:
        raise ConfigError("method", f"must be one of {', '.join(METHODS)}", method)
    if operating is not None:
        from .operating import OperatingPoint

        if not isinstance(operating, OperatingPoint):
            raise ConfigError("operating", "must be a planetmodes.OperatingPoint", type(operating).__name__)
        if method == "modal":
            raise ConfigError("method", "the modal superposition is for the gear at rest; at an "
                              "operating point use 'direct' or 'auto'", method)
    method = ("modal" if operating is None else "direct") if method == "auto" else method
    from .phasing import MeshExcitation

    kinds = (ForceExcitation, MeshExcitation)
    excitations = [excitation] if isinstance(excitation, kinds) else excitation
    if not isinstance(excitations, (list, tuple)) or not excitations or \
            not all(isinstance(e, kinds) for e in excitations):
        raise ConfigError("excitation", "must be a ForceExcitation or MeshExcitation, or a non-empty "
                          "list of them", type(excitation).__name__)
    freqs = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    if freqs.ndim != 1 or freqs.size == 0:
        raise ConfigError("frequencies_hz", "must be a non-empty 1-D array", np.shape(frequencies_hz))
    bad = ~(np.isfinite(freqs) & (freqs > 0))
    if bad.any():
        raise ConfigError("frequencies_hz", "must be finite and > 0", float(freqs[bad][0]))
    f = sum(e.vector(gear) for e in excitations)
    modes = gear.modes()
    lam, phi = modes.eigenvalues, modes.shapes            # (N,), (n, N) mass-normalized
    c = _modal_damping(lam, damping_ratio, rayleigh)
    w = 2.0 * math.pi * freqs
    if method == "modal":
        re, im = _core.modal_response(lam, phi, c, f.real, f.imag, w)   # rust/modal/response.rs
        x = re + 1j * im
    else:
        x = _direct(gear, phi, c, f, w, operating)
    elements = gear.elements()
    names, k = elements[0], elements[1]
    forces = k * gear.spring_deflections(x, elements)      # (F, E): k times the deflection
    static = dmf = None
    if torque is not None:
        from .operating import OperatingPoint

        op = operating or (gear.operating_point() or OperatingPoint("ring", "carrier", 0.0)).at(0.0)
        static = gear.static_response(op, number(torque, "torque")).element_forces
        meshes = gear.mesh_springs()
        dmf = dynamic_mesh_factor(static[meshes], np.abs(forces[:, meshes]))
    return FrequencyResponse(freqs, x, f, gear.dof_labels(), list(names), forces,
                             modes.frequencies_hz, c, method, modes, operating, static, dmf)


def _modal_damping(lam, damping_ratio, rayleigh) -> np.ndarray:
    """c_r (N,) of every mode (1/s) from the damping arguments."""
    if rayleigh is not None:
        if not isinstance(rayleigh, (list, tuple)) or len(rayleigh) != 2:
            raise ConfigError("rayleigh", "must be (alpha, beta)", rayleigh)
        alpha = number(rayleigh[0], "rayleigh[0]", "nonneg")
        beta = number(rayleigh[1], "rayleigh[1]", "nonneg")
        return alpha + beta * lam
    z = np.asarray(damping_ratio, dtype=float) if not isinstance(damping_ratio, bool) else None
    if z is None or z.ndim > 1 or (z.ndim == 1 and z.size != lam.size):
        raise ConfigError("damping_ratio", f"must be one ratio or one per mode ({lam.size})", damping_ratio)
    bad = ~(np.isfinite(z) & (z >= 0) & (z < 1))
    if np.any(bad):
        raise ConfigError("damping_ratio", "must be in [0, 1)", float(np.broadcast_to(z, bad.shape)[bad][0]))
    return 2.0 * np.broadcast_to(z, lam.shape) * np.sqrt(lam)


def _direct(gear, phi, c, f, w, operating=None) -> np.ndarray:
    """x (F, n) by a dense complex solve of the free DOFs at every frequency, in the
    mass-scaled coordinates y = M^1/2 x (the matrix M^-1/2 (K - w^2 M + i w C) M^-1/2 is
    far better conditioned than the unscaled one when the masses spread widely); at an
    operating point K - C and i w G join (held: the gear's and the held member's rotation)."""
    k_eff = gear.stiffness_matrix()
    if operating is None:
        free, gyro = ~gear.held_dofs(), None
    else:
        from .operating import held_mask

        free = ~held_mask(gear, operating)
        k_eff = k_eff - gear.centripetal_stiffness_matrix(operating)
        gyro = gear.gyroscopic_matrix(operating)
    s = 1.0 / np.sqrt(np.diag(gear.mass_matrix())[free])
    a = s[:, None] * k_eff[np.ix_(free, free)] * s[None, :]
    u = phi[free] / s[:, None]                            # M^1/2 Phi on the free DOFs
    damp = (u * c[None, :]) @ u.T                         # M^-1/2 C_d M^-1/2
    g = np.zeros_like(a) if gyro is None else s[:, None] * gyro[np.ix_(free, free)] * s[None, :]
    eye = np.eye(a.shape[0])
    a_ext, b_ext = a.astype(np.longdouble), (damp + g).astype(np.longdouble)
    b = s * f[free]
    x = np.zeros((w.size, f.size), dtype=complex)
    for i, wi in enumerate(w):
        mat = a - wi**2 * eye + 1j * wi * (damp + g)
        y = np.linalg.solve(mat, b)
        # iterative refinement, residuals in extended precision: the forward error of the
        # solve falls from eps * cond to about eps
        w_ext = np.longdouble(wi)
        for _ in range(REFINEMENTS):
            y_ext = y.astype(np.clongdouble)
            r = b - (a_ext @ y_ext - w_ext**2 * y_ext + 1j * w_ext * (b_ext @ y_ext))
            y = y + np.linalg.solve(mat, r.astype(complex))
        x[i, free] = s * y
    return x


def dynamic_mesh_factor(static, dynamic) -> np.ndarray:
    """Over the mesh springs, the largest (|static| + dynamic) / |static| (1 where a mesh
    carries no static force): static (M,) forces, dynamic (..., M) amplitudes >= 0;
    shape (...)."""
    mag = np.abs(np.asarray(static))
    dynamic = np.asarray(dynamic)
    ratio = np.divide(mag + dynamic, mag, out=np.ones(np.broadcast(mag, dynamic).shape), where=mag > 0)
    return ratio.max(axis=-1)
