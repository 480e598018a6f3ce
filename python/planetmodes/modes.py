"""`Modes`: the result of a modal analysis, with its classification, energies and tables."""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from . import _core
from .classify import CLASS_NAMES, DEFAULT_MIN_PURITY, DEFAULT_RTOL, canonical_modes, canonical_type, classify
from .export import DIGITS, TableExport, format_hz
from .schema import DOF_NAMES, short_label

__all__ = ["Modes", "TypedModes", "solve_modes", "NORM_TOL"]

NORM_TOL = 1e-6
"""Largest |q^T M q - 1| of a returned mode shape; beyond it the solve is an error."""
_CLASSES = (DEFAULT_MIN_PURITY, CLASS_NAMES)
"""`_core.gear_modes`' `classes` argument: the types at `Modes`' default threshold
(`classify.classify`'s rule, computed in the core)."""


class TypedModes:
    """The type properties of a set of modes, from its `_classes` (types, purity, best
    types; `classify.classify`'s triple): shared by `Modes` and `SpinningModes`."""

    @property
    def types(self) -> list[str]:
        """Type of every mode: a name of `schema.TYPES`, or "mixed" below `min_purity`."""
        return self._classes[0]

    @property
    def purity(self) -> np.ndarray:
        """(N,) purity of every mode for its best type."""
        return self._classes[1]

    @property
    def best_types(self) -> list[str]:
        """Best-fitting type of every mode, never "mixed"."""
        return self._classes[2]


class Modes(TypedModes, TableExport):
    """Natural modes of a gear, ascending in frequency.

    A gear with held DOFs (constraints, `PlanetaryGear.held_dofs`) has n_free < n modes:
    below, the N = n_free modes are the columns, their shapes have the n rows of
    `gear.dof_labels()` with exact zeros at the held DOFs.

    Numbering: arrays and the indices into them are 0-based (`shapes[:, i]`,
    `indices(...)`, `plot_shape(i)`); the printed table, its records (`rows`, `records`)
    and every label count modes from 1 (``mode``): mode k is index k - 1.

    Attributes
    ----------
    eigenvalues : (N,) float64, lambda = omega^2 in rad^2/s^2 (rigid-body modes exactly 0)
    frequencies_hz : (N,) float64, sqrt(lambda) / 2 pi
    shapes : (n, N) float64, columns are the modes, ``shapes.T @ M @ shapes = I``;
        inside each degenerate group a canonical basis (see `classify.canonical_shapes`)
    multiplicity : (N,) int, size of each mode's degenerate group
    types : list of N str, "rotational-axial", "translational-tilting", "planet" or "mixed"
    purity : (N,) float64, kinetic-energy fraction in the ideal subspace of the best type
    method : "full" (the accurate factored solve), "fast" (K formed, dense solve) or
        "structured", the solver that produced them
    error_bounds : (N,) float64, a bound on the relative error of each eigenvalue (0 for
        the rigid-body modes, which are exact zeros by structure); see the README's
        accuracy contract

    Tables (`records`, `to_csv`, `to_json`, `to_pandas`): "modes" (the mode table) and
    "shapes" (long form: mode, frequency_hz, dof, body, coordinate, value; the shapes are
    M-normalized, translations in m / sqrt(kg), rotations in rad / sqrt(kg m^2)).
    """

    TABLES = ("modes", "shapes")
    _INDEX = {"modes": "mode"}

    def __init__(self, gear, eigenvalues, shapes, method: str,
                 rtol: float = DEFAULT_RTOL, min_purity: float = DEFAULT_MIN_PURITY,
                 error_bounds=None, *, canonical=None):
        """`shapes` (n, N): any M-orthonormal modes of `eigenvalues` (N,), put into the
        canonical basis here; or, with `canonical` = (shapes, multiplicity, purities) of
        `classify.canonical_modes` for them (tolerance `rtol`), taken as they are."""
        self.gear = gear
        self.method = method
        self.rtol = rtol
        self.min_purity = min_purity
        self.eigenvalues = np.asarray(eigenvalues, dtype=float)
        self.error_bounds = (fast_path_bounds(self.eigenvalues) if error_bounds is None
                             else np.asarray(error_bounds, dtype=float))
        if canonical is None:
            canonical = canonical_modes(gear, self.eigenvalues, shapes, rtol)
        self.shapes, self.multiplicity, self._purities = canonical
        self._purities.setflags(write=False)

    @classmethod
    def _of_core(cls, gear, method: str, eigenvalues, shapes, multiplicity, purities, error_bounds, classes):
        """The modes of one `_core.gear_modes` call, taken as they are: float64 eigenvalues
        and error bounds (N,), the canonical shapes (n, N), their multiplicities and purities
        (N, 3, read-only), and `classes`, `classify`'s triple of those purities (types,
        purity, best types) by the same rule in the core (`_core.mode_classes`, at
        `DEFAULT_MIN_PURITY`). No conversion and no numpy call (a single gear's modes handed
        out in microseconds: cold, every numpy call costs a few)."""
        self = object.__new__(cls)
        self.gear, self.method, self.rtol, self.min_purity = gear, method, DEFAULT_RTOL, DEFAULT_MIN_PURITY
        self.eigenvalues, self.error_bounds = eigenvalues, error_bounds
        self.shapes, self.multiplicity, self._purities = shapes, multiplicity, purities
        self._classes = classes   # (the cached property's slot)
        return self

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(self.eigenvalues) / (2.0 * math.pi)

    @cached_property
    def _classes(self):
        return classify(self.gear, self.shapes, self.min_purity, self._purities)


    def type_purities(self) -> np.ndarray:
        """Purity of every mode for each of RA, TT, P: shape (N, 3)."""
        return self._purities.copy()

    def indices(self, mode_type: str) -> np.ndarray:
        """0-based indices (into the arrays) of the modes of one type ("RA", "TT", "P",
        full names or "mixed"); the mode numbers of the table are these + 1."""
        t = canonical_type(mode_type)
        return np.array([i for i, x in enumerate(self.types) if x == t], dtype=int)

    def __len__(self) -> int:
        return self.eigenvalues.size

    def __repr__(self) -> str:
        return f"<Modes: {len(self)} modes of {self.gear!r}, method={self.method!r}>"

    # ---- energies ------------------------------------------------------------------
    def kinetic_energy_fractions(self) -> np.ndarray:
        """Kinetic energy of each mode per body and DOF, shape (n_modes, p + 3, 6), rows sum to 1.

        Axis 1 follows `gear.body_names()`, axis 2 `schema.DOF_NAMES` (phi, theta, beta, x, y, z);
        exactly 0 at the held DOFs.
        """
        m = np.diag(self.gear.mass_matrix())
        e = (self.shapes**2 * m[:, None]).T
        e /= e.sum(axis=1, keepdims=True)
        return e.reshape(len(self), self.gear.planets + 3, 6)

    def strain_energy_fractions(self) -> tuple[list[str], np.ndarray]:
        """Strain energy of each mode per element: (names, fractions of shape (n_modes, E)).

        Element names as "sun_mesh.planet2", "ring_mesh.planet1.tilt",
        "planet3.bearings[0].x". Rows sum to 1; rigid-body modes (no strain) are all 0.
        """
        elements = self.gear.elements()
        names, k = elements[0], elements[1]
        energy = k * self.gear.spring_deflections(self.shapes.T, elements) ** 2
        total = energy.sum(axis=1, keepdims=True)
        # rigid-body modes (eigenvalue exactly 0) carry only round-off strain: report zeros
        strained = (total > 0) & (self.eigenvalues[:, None] > 0)
        return list(names), np.divide(energy, total, out=np.zeros_like(energy), where=strained)

    # ---- tables --------------------------------------------------------------------
    def table(self, count: int | None = None, digits: int = DIGITS) -> str:
        """The mode table in the layout of the paper's Table 2 (mode number from 1, Hz, type,
        multiplicity, purity); frequencies to `digits` significant digits but at most
        0.1 Hz (`export.format_hz`)."""
        rows = self.rows(count)
        lines = [f"{'mode':>4}  {'frequency (Hz)':>14}  {'type':<6}  {'mult':>4}  {'purity':>8}"]
        for r in rows:
            lines.append(f"{r['mode']:>4}  {format_hz(r['frequency_hz'], digits):>14}  "
                         f"{short_label(r['type']):<6}  {r['multiplicity']:>4}  {r['purity']:>8.6f}")
        return "\n".join(lines)

    def rows(self, count: int | None = None) -> list[dict]:
        """The table as records: mode (1-based), frequency_hz, type, multiplicity, purity."""
        n = len(self) if count is None else max(0, min(int(count), len(self)))
        f, t, mu, pu = self.frequencies_hz, self.types, self.multiplicity, self.purity
        return [{"mode": i + 1, "frequency_hz": float(f[i]), "type": t[i],
                 "multiplicity": int(mu[i]), "purity": float(pu[i])} for i in range(n)]

    def shape_rows(self, count: int | None = None) -> list[dict]:
        """The mode shapes in long form: one record per mode and DOF, with mode (1-based),
        frequency_hz, dof ("sun.phi", ...), body, coordinate and value (M-normalized)."""
        n = len(self) if count is None else max(0, min(int(count), len(self)))
        labels = self.gear.dof_labels()
        bodies = self.gear.body_names()
        f = self.frequencies_hz
        out = []
        for i in range(n):
            for d, label in enumerate(labels):
                out.append({"mode": i + 1, "frequency_hz": float(f[i]), "dof": label,
                            "body": bodies[d // len(DOF_NAMES)],
                            "coordinate": DOF_NAMES[d % len(DOF_NAMES)],
                            "value": float(self.shapes[d, i])})
        return out

    def _records(self, table: str) -> list[dict]:
        return self.rows() if table == "modes" else self.shape_rows()

    # ---- sensitivities (see planetmodes.sensitivity) ---------------------------------
    def sensitivity(self, paths=None):
        """d lambda / d theta of every mode for parameter paths (default: every config
        field); a `planetmodes.sensitivity.Sensitivity`."""
        from .sensitivity import sensitivity

        return sensitivity(self, paths)

    def sensitivity_table(self, mode: int, top: int = 10, paths=None) -> str:
        """The `top` parameters moving mode `mode` (1-based, as the table) most."""
        return self.sensitivity(paths).table(mode, top)

    # ---- pictures (see planetmodes.plotting) -----------------------------------------
    def plot_shape(self, index: int, **kwargs):
        """Figure of mode `index` (0-based: mode number index + 1) and its degenerate group;
        `plotting.plot_mode`."""
        from .plotting import plot_mode

        return plot_mode(self, index, **kwargs)

    def plot_spectrum(self, **kwargs):
        """Figure of the natural frequencies coloured by type; `plotting.plot_spectrum`."""
        from .plotting import plot_spectrum

        return plot_spectrum(self, **kwargs)

    def animate(self, index: int, path, **kwargs):
        """GIF of mode `index` (0-based) oscillating; `plotting.animate_mode`."""
        from .plotting import animate_mode

        return animate_mode(self, index, path, **kwargs)


def fast_path_bounds(eigenvalues) -> np.ndarray:
    """Relative error bound of eigenvalues computed from K formed in floating point:
    eps * max(lambda) / lambda for every non-zero lambda (0 for exact zeros), shape (n,),
    or (..., n) for stacked solves (the maximum per row)."""
    lam = np.asarray(eigenvalues, dtype=float)
    top = lam.max(axis=-1, keepdims=True, initial=0.0)
    nz = lam > 0
    return np.divide(np.finfo(float).eps * top, lam, out=np.zeros_like(lam), where=nz)


def solve_modes(gear, method: str = "auto") -> Modes:
    """Solve K q = lambda M q for `gear`.

    method: "full" (the accurate factored solve: every eigenvalue to high relative
    accuracy, rigid-body modes exact zeros by structure), "fast" (the batches' rule on
    one gear: K formed and solved densely, its result kept when its bound eps * max(lambda)
    / min(lambda > 0) is within `schema.BATCH_RTOL`, otherwise the accurate solve; the
    zero count from structure), "structured" (tuned, equally spaced gears, p >= 3: three
    small problems, Section 3.3, each factored: the accuracy of "full", the same numbers
    to about 1e-13) or "auto" (structured when the gear qualifies, `gear.is_tuned()`,
    since it is the faster of the two accurate solvers; else full). `Modes.method` names
    the solver that ran.

    Held DOFs (`gear.held_dofs()`): "full" and "fast" solve the free DOFs only (n_free
    modes, shapes zero at the held DOFs); "structured" refuses them (`ConfigError` naming
    ``method`` and the held DOFs), and "auto" takes "full" for them.
    """
    if method != "auto":   # (the default goes straight to the core)
        if method not in ("full", "fast", "structured"):
            raise ValueError(f"method: must be 'auto', 'full', 'fast' or 'structured', got {method!r}")
        if method == "structured" and gear._held is not None:
            from .config import ConfigError

            raise ConfigError("method", f"the structured solver {gear.structured_reason()}; use "
                              "method='full' or 'fast'", method)
        if method == "fast":
            lam, shapes, accurate = _fast(gear)
            if not accurate:
                _check_norm(method, *_worst_norm(shapes, gear._mass_diagonal))
                return Modes(gear, lam, shapes, method)   # bounds: the fast path's, `fast_path_bounds`
            method = "full"
    # the accurate solve, the M-norm check's numbers, the canonical basis and its types in
    # one call (`_core.gear_modes`); None, None from it: a group not of one type, split in numpy
    method, lam, shapes, mult, pur, bounds, (bad, norm), classes = _core.gear_modes(
        gear._config["planets"], gear._counts, gear._params, method, gear._held, DEFAULT_RTOL, NORM_TOL,
        _CLASSES)
    if not abs(norm - 1.0) <= NORM_TOL:   # (`_check_norm`'s test, inline: the common case)
        _check_norm(method, bad, norm)
    if mult is None:
        return Modes(gear, lam, shapes, method, error_bounds=bounds)
    return Modes._of_core(gear, method, lam, shapes, mult, pur, bounds, classes)



def _worst_norm(shapes, m) -> tuple[int, float]:
    """(j, q_j^T M q_j) of the column of `shapes` (n, N) whose squared M-norm (masses `m`
    (n,)) is farthest from 1, the first NaN if any (`_core.gear_modes` reports the same)."""
    norms = np.einsum("ij,i,ij->j", shapes, m, shapes)
    if not norms.size:
        return 0, 1.0
    bad = int(np.argmax(np.abs(norms - 1.0)))
    return bad, float(norms[bad])


def _check_norm(method: str, bad: int, norm: float) -> None:
    """Never hand out degenerate shapes as if valid (all-zero columns were once "mixed"
    modes): a SolveError unless the squared M-norm `norm` of mode `bad` (0-based), the one
    farthest from 1, is within `NORM_TOL` of 1."""
    if not abs(norm - 1.0) <= NORM_TOL:   # NaN fails it too
        raise _core.SolveError(f"the {method} solver returned mode {bad + 1} with M-norm^2 "
                               f"{norm:.6g} (expected 1): the shapes are not usable")


def _fast(gear):
    """The batch engine's solve of `gear` alone (the samples' rule, bit for bit): eigenvalues
    (n,), shapes (n, n) and whether the fast path's bound sent it to the accurate path."""
    params = np.asarray(gear._params, dtype=float)
    out = _core.solve_batch(gear.planets, gear._counts, params, [0], params[:1, None], shapes=True,
                            held=gear._held)
    if out["status"][0] != 0:
        raise _core.SolveError(out["failed_message"][0])
    return out["eigenvalues"][0], out["shapes"][0], bool(out["path"][0] == 1)
