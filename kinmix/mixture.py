"""The binary mixture: control parameters and the quantities derived from them.

A :class:`Mixture` holds the paper's control parameters (Sec. II): dimension
``d``, mole fraction ``x1``, masses ``m1, m2``, diameters ``sigma1, sigma2``,
total solid volume fraction ``phi`` and the restitution coefficients
``alpha11, alpha22, alpha12``.  Every field may be a scalar or an array; arrays
broadcast against each other, so a whole curve or grid is one object and one
call of a theory.

Derived quantities are exposed as arrays whose *leading* axes index species:
``(2, ...)`` for species quantities and ``(2, 2, ...)`` for pair quantities,
the trailing axes being the broadcast shape of the parameters.

Units: masses and lengths are in whatever units the user chose; only ratios
enter the reduced outputs.  The temperature is ``T = 1`` throughout the theory
(reduced outputs do not depend on it).
"""

from __future__ import annotations

import functools
import math

import attrs
import numpy as np

from .errors import ParameterError
from .parameters import MIXTURE


def _as_float(value):
    arr = np.asarray(value, dtype=float)
    return float(arr) if arr.ndim == 0 else arr


def _first_bad(arr, ok):
    bad = ~ok
    value = np.asarray(arr)[bad] if np.ndim(arr) else arr
    return float(np.ravel(value)[0]) if np.ndim(value) else float(value)


def _check(field, arr, ok, allowed):
    with np.errstate(invalid="ignore"):
        okay = np.asarray(ok(np.asarray(arr)))
    if not np.all(okay):
        raise ParameterError(field, _first_bad(arr, okay), allowed)


def _positive(instance, attribute, value):
    _check(attribute.name, value, lambda v: np.isfinite(v) & (v > 0), "finite and > 0")


def _declared(name):
    """A validator of the declared parameter ``name`` (:mod:`kinmix.parameters`), elementwise."""
    param = MIXTURE[name]

    def check(instance, attribute, value):
        _check(attribute.name, value, param.within, param.allowed())

    return check


def _dimension(instance, attribute, value):
    MIXTURE["dim"].check(value)


def _dim_converter(value):
    dim = MIXTURE["dim"]
    try:
        as_float = float(value)
    except (TypeError, ValueError):
        raise ParameterError("dim", value, dim.allowed()) from None
    if not as_float.is_integer():
        raise ParameterError("dim", value, dim.allowed())
    return int(as_float)


def _float_field(validator):
    return attrs.field(converter=_as_float, validator=validator)


def ball_volume(dim: int) -> float:
    """Volume of a d-ball of unit *diameter*: pi^{d/2} / (2^d Gamma(d/2 + 1))."""
    return math.pi ** (dim / 2) / (2**dim * math.gamma(dim / 2 + 1))


@attrs.frozen(eq=False)
class Mixture:
    """A binary granular mixture of smooth inelastic hard disks or spheres.

    Parameters
    ----------
    x1 : float or array
        Mole fraction of species 1, ``n1/n``, in (0, 1).
    m1, m2 : float or array
        Masses (any unit; only ``m1/m2`` enters reduced results).
    sigma1, sigma2 : float or array
        Diameters (any unit of length).
    phi : float or array
        Total solid volume fraction, ``sum_i n_i v_d sigma_i^d``.
    alpha11, alpha22, alpha12 : float or array
        Coefficients of normal restitution, in (0, 1].
    dim : int
        Dimension, 2 (disks) or 3 (spheres).
    """

    x1: float | np.ndarray = _float_field(_declared("x1"))
    m1: float | np.ndarray = _float_field(_positive)
    m2: float | np.ndarray = _float_field(_positive)
    sigma1: float | np.ndarray = _float_field(_positive)
    sigma2: float | np.ndarray = _float_field(_positive)
    phi: float | np.ndarray = _float_field(_declared("phi"))
    alpha11: float | np.ndarray = _float_field(_declared("alpha11"))
    alpha22: float | np.ndarray = _float_field(_declared("alpha22"))
    alpha12: float | np.ndarray = _float_field(_declared("alpha12"))
    dim: int = attrs.field(default=3, converter=_dim_converter, validator=_dimension)

    def __attrs_post_init__(self):
        ratio_checks = (
            ("mass_ratio", np.asarray(self.m1) / np.asarray(self.m2)),
            ("diameter_ratio", np.asarray(self.sigma1) / np.asarray(self.sigma2)),
        )
        for name, ratio in ratio_checks:
            _check(name, ratio, MIXTURE[name].within, MIXTURE[name].allowed())
        try:
            np.broadcast_shapes(*(np.shape(getattr(self, f)) for f in self.parameter_names()))
        except ValueError:
            shapes = [np.shape(getattr(self, f)) for f in self.parameter_names()]
            raise ParameterError(
                "parameters", "shapes " + str(shapes), "arrays that broadcast against each other"
            ) from None

    @classmethod
    def from_ratios(
        cls, *, x1, mass_ratio, diameter_ratio, phi, alpha=None, alpha11=None, alpha22=None, alpha12=None, dim=3
    ):
        """Build a mixture from ratios, with ``m2 = 1`` and ``sigma2 = 1``.

        ``alpha`` sets all three restitution coefficients; ``alpha11``,
        ``alpha22``, ``alpha12`` override it one by one.
        """
        _check("mass_ratio", _as_float(mass_ratio), lambda v: np.isfinite(v) & (v > 0), "finite and > 0")
        _check("diameter_ratio", _as_float(diameter_ratio), lambda v: np.isfinite(v) & (v > 0), "finite and > 0")
        coefficients = {}
        for name, value in (("alpha11", alpha11), ("alpha22", alpha22), ("alpha12", alpha12)):
            chosen = value if value is not None else alpha
            if chosen is None:
                raise ParameterError(name, None, "given, directly or through alpha")
            coefficients[name] = chosen
        return cls(x1=x1, m1=mass_ratio, m2=1.0, sigma1=diameter_ratio, sigma2=1.0, phi=phi, dim=dim, **coefficients)

    @staticmethod
    def parameter_names():
        return ("x1", "m1", "m2", "sigma1", "sigma2", "phi", "alpha11", "alpha22", "alpha12")

    # ----------------------------------------------------------------- shape
    @functools.cached_property
    def shape(self) -> tuple:
        """Broadcast shape of the parameters (``()`` for a single mixture)."""
        return np.broadcast_shapes(*(np.shape(getattr(self, f)) for f in self.parameter_names()))

    def _species(self, a, b):
        return np.stack(np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float), np.empty(self.shape)))[:2]

    # ------------------------------------------------------------- species
    @functools.cached_property
    def x(self) -> np.ndarray:
        """Mole fractions ``(x1, x2)``, shape ``(2, ...)``."""
        return self._species(self.x1, 1.0 - np.asarray(self.x1))

    @functools.cached_property
    def masses(self) -> np.ndarray:
        """Masses ``(m1, m2)``, shape ``(2, ...)``."""
        return self._species(self.m1, self.m2)

    @functools.cached_property
    def diameters(self) -> np.ndarray:
        """Diameters ``(sigma1, sigma2)``, shape ``(2, ...)``."""
        return self._species(self.sigma1, self.sigma2)

    @functools.cached_property
    def number_density(self) -> np.ndarray:
        """Total number density ``n`` from ``phi = n v_d sum_i x_i sigma_i^d``."""
        x, s = self.x, self.diameters
        return np.asarray(self.phi) / (ball_volume(self.dim) * np.sum(x * s**self.dim, axis=0))

    @functools.cached_property
    def densities(self) -> np.ndarray:
        """Partial number densities ``n_i = x_i n``, shape ``(2, ...)``."""
        return self.x * self.number_density

    # ---------------------------------------------------------------- pairs
    @functools.cached_property
    def sigma_ij(self) -> np.ndarray:
        """Contact distances ``sigma_ij = (sigma_i + sigma_j)/2``, shape ``(2, 2, ...)``."""
        s = self.diameters
        return 0.5 * (s[:, None] + s[None, :])

    @functools.cached_property
    def mu_ij(self) -> np.ndarray:
        """Mass ratios ``mu_ij = m_i/(m_i + m_j)``, shape ``(2, 2, ...)`` (``mu[i, j]``)."""
        m = self.masses
        return m[:, None] / (m[:, None] + m[None, :])

    @functools.cached_property
    def reduced_mass_ij(self) -> np.ndarray:
        """Reduced masses ``m_ij = m_i m_j/(m_i + m_j)``, shape ``(2, 2, ...)``."""
        m = self.masses
        return m[:, None] * m[None, :] / (m[:, None] + m[None, :])

    @functools.cached_property
    def alpha_ij(self) -> np.ndarray:
        """Restitution matrix, shape ``(2, 2, ...)``; ``alpha_12 = alpha_21``."""
        a11, a22, a12 = np.broadcast_arrays(
            np.asarray(self.alpha11, float),
            np.asarray(self.alpha22, float),
            np.asarray(self.alpha12, float),
            np.empty(self.shape),
        )[:3]
        return np.stack([np.stack([a11, a12]), np.stack([a12, a22])])

    @property
    def mass_ratio(self):
        return _as_float(np.asarray(self.m1) / np.asarray(self.m2))

    @property
    def diameter_ratio(self):
        return _as_float(np.asarray(self.sigma1) / np.asarray(self.sigma2))

    def swapped(self) -> "Mixture":
        """The same mixture with the species labels 1 and 2 exchanged."""
        return attrs.evolve(
            self,
            x1=1.0 - np.asarray(self.x1),
            m1=self.m2,
            m2=self.m1,
            sigma1=self.sigma2,
            sigma2=self.sigma1,
            alpha11=self.alpha22,
            alpha22=self.alpha11,
        )

    def as_dict(self) -> dict:
        """Parameters as plain Python values (lists for arrays), for JSON."""
        out = {"dim": self.dim}
        for name in self.parameter_names():
            value = getattr(self, name)
            out[name] = value.tolist() if isinstance(value, np.ndarray) else value
        out["mass_ratio"] = _listify(self.mass_ratio)
        out["diameter_ratio"] = _listify(self.diameter_ratio)
        return out

    def __repr__(self):
        inner = ", ".join(f"{k}={v!r}" for k, v in self.as_dict().items() if k not in ("mass_ratio", "diameter_ratio"))
        return f"Mixture({inner})"


def _listify(value):
    return value.tolist() if isinstance(value, np.ndarray) else value
