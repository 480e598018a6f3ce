"""Perturbations for Monte Carlo studies: Normal, Uniform, Lognormal.

Every perturbation addresses one parameter path (see `planetmodes.studies.paths`) and
draws values in config units (SI, angles in degrees) around the gear's own
nominal value of each target. ``per_planet=True`` draws independently for each
planet; otherwise one draw is shared by all planets (each keeps its own nominal).
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping

import numpy as np

from ..config import ConfigError, boolean, number, text

__all__ = ["Perturbation", "Normal", "Uniform", "Lognormal", "from_dict"]


class Perturbation:
    """Base class: `path`, `per_planet`; subclasses implement `draw`."""

    kind = ""

    def __init__(self, path: str, per_planet: bool | None = None):
        self.path = text(path, "perturbation.path", nonempty=True)
        # planet positions are errors of each planet, not of the whole set
        self.per_planet = (path.startswith("planet_angles_deg") if per_planet is None
                           else boolean(per_planet, f"{path}.per_planet"))

    def draw(self, rng: np.random.Generator, nominal: np.ndarray, rows: int) -> np.ndarray:
        """Values (rows, len(nominal)) for targets with these nominal values."""
        raise NotImplementedError

    def _shape(self, rows, cols):
        """Shape of the standard draws: one column shared by all targets unless per planet."""
        return (rows, cols if self.per_planet else 1)

    def to_dict(self) -> dict:
        d = {"path": self.path, "distribution": self.kind}
        d.update({k: v for k, v in self.__dict__.items() if k not in ("path",) and v is not None})
        return d

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.to_dict().items() if k not in ("distribution",))
        return f"{type(self).__name__}({args})"


def _spread(name, value, path):
    """A spread (std, rel_std, half_width, rel, sigma): a finite number >= 0, or None."""
    return None if value is None else number(value, f"{path}.{name}", "nonneg")


def _bound(name, value, path):
    """A truncation bound (low, high), config units: a finite number, or None."""
    return None if value is None else number(value, f"{path}.{name}")


def _one_of(path, **kw):
    given = {k: v for k, v in kw.items() if v is not None}
    if len(given) != 1:
        raise ConfigError(path, f"give exactly one of {', '.join(kw)}", given or None)


class Normal(Perturbation):
    """value = nominal + std * z (absolute) or nominal * (1 + rel_std * z), z ~ N(0, 1).

    low/high (config units, absolute): truncate the distribution to [low, high]
    (exact truncated normal by inverse CDF, no redraws: z = Phi^-1(Phi(a) + u (Phi(b) - Phi(a))),
    u ~ U(0, 1), with scipy's `ndtr` / `ndtri` for Phi and Phi^-1).
    """

    kind = "normal"

    def __init__(self, path, std=None, rel_std=None, per_planet=None, low=None, high=None):
        super().__init__(path, per_planet)
        _one_of(path, std=std, rel_std=rel_std)
        self.std, self.rel_std = _spread("std", std, path), _spread("rel_std", rel_std, path)
        self.low, self.high = _bound("low", low, path), _bound("high", high, path)
        if self.low is not None and self.high is not None and not self.low < self.high:
            raise ConfigError(f"{path}.low", f"must be < high ({self.high})", self.low)

    def draw(self, rng, nominal, rows):
        nominal = np.asarray(nominal, dtype=float)
        scale = self.std if self.std is not None else self.rel_std * np.abs(nominal)
        shape = self._shape(rows, nominal.size)
        if self.low is None and self.high is None:
            z = rng.standard_normal(shape)
            return nominal + np.broadcast_to(z, (rows, nominal.size)) * scale
        from scipy.special import ndtr, ndtri  # loaded only for truncated draws

        u = np.broadcast_to(rng.random(shape), (rows, nominal.size))
        safe = np.where(scale > 0, scale, 1.0)
        a = ndtr((self.low - nominal) / safe) if self.low is not None else np.zeros_like(nominal)
        b = ndtr((self.high - nominal) / safe) if self.high is not None else np.ones_like(nominal)
        if np.any((b - a) <= 0) and np.any(scale > 0):
            raise ConfigError(f"{self.path}.low", "truncation interval holds no probability", (self.low, self.high))
        z = ndtri(a + u * (b - a))
        return np.where(scale > 0, nominal + z * scale, nominal)


class Uniform(Perturbation):
    """value = nominal + half_width * u or nominal * (1 + rel * u), u ~ U(-1, 1)."""

    kind = "uniform"

    def __init__(self, path, half_width=None, rel=None, per_planet=None):
        super().__init__(path, per_planet)
        _one_of(path, half_width=half_width, rel=rel)
        self.half_width, self.rel = _spread("half_width", half_width, path), _spread("rel", rel, path)

    def draw(self, rng, nominal, rows):
        nominal = np.asarray(nominal, dtype=float)
        u = np.broadcast_to(2.0 * rng.random(self._shape(rows, nominal.size)) - 1.0, (rows, nominal.size))
        if self.half_width is not None:
            return nominal + u * self.half_width
        return nominal * (1.0 + u * self.rel)


class Lognormal(Perturbation):
    """value = nominal * exp(sigma * z), z ~ N(0, 1): median at the nominal, never changes sign."""

    kind = "lognormal"

    def __init__(self, path, sigma=None, per_planet=None):
        super().__init__(path, per_planet)
        _one_of(path, sigma=sigma)
        self.sigma = _spread("sigma", sigma, path)

    def draw(self, rng, nominal, rows):
        nominal = np.asarray(nominal, dtype=float)
        z = np.broadcast_to(rng.standard_normal(self._shape(rows, nominal.size)), (rows, nominal.size))
        return nominal * np.exp(self.sigma * z)


_KINDS = {"normal": Normal, "uniform": Uniform, "lognormal": Lognormal}
_FIELDS = {kind: tuple(inspect.signature(cls.__init__).parameters)[1:] for kind, cls in _KINDS.items()}
"""The fields of each kind's table (its constructor's arguments)."""


def from_dict(d: dict, where: str = "perturbation") -> Perturbation:
    """A perturbation from a config table: {path=..., distribution="normal", rel_std=0.05, ...}.

    The fields are checked with the config's rules and messages (`config.number`,
    `config.boolean`), named by their place: ``montecarlo.perturbations[0].rel_std``.
    """
    if not isinstance(d, Mapping):
        raise ConfigError(where, "must be a table", d)
    d = dict(d)
    kind = d.pop("distribution", None)
    if not isinstance(kind, str) or kind not in _KINDS:
        raise ConfigError(f"{where}.distribution", f"must be one of {', '.join(_KINDS)}", kind)
    if "path" not in d:
        raise ConfigError(f"{where}.path", "required field is missing")
    path = text(d["path"], f"{where}.path", nonempty=True)
    fields = _FIELDS[kind]
    for key, value in d.items():
        if key not in fields:
            raise ConfigError(f"{where}.{key}", f"unknown key for a {kind} perturbation "
                              f"(one of {', '.join(fields)})", value)
    try:
        return _KINDS[kind](**d)
    except ConfigError as exc:  # name the field by its place in the config
        name = exc.path
        if name == path or name.startswith(path + "."):
            name = where + name[len(path):]
        elif name == "perturbation.path":
            name = f"{where}.path"
        raise ConfigError(name + exc.message[len(exc.path):]) from None
