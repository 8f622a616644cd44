"""The mixture of s >= 2 species: control parameters and the quantities derived from them.

A :class:`Mixture` holds the paper's control parameters (Sec. II): dimension
``d``, mole fraction ``x1``, masses ``m1, m2``, diameters ``sigma1, sigma2``,
total solid volume fraction ``phi`` and the restitution coefficients
``alpha11, alpha22, alpha12``.  Every field may be a scalar or an array; arrays
broadcast against each other, so a whole curve or grid is one object and one
call of a theory.

A mixture of ``s`` species is built with :meth:`Mixture.from_species`; it keeps
its species in a :class:`Species` table (``Mixture.species``), and the binary
fields then name species 1 and 2 of the list (``x1 = x_1``, ...).  The binary
constructor is the spelling of the case ``s = 2`` (``species is None``).

Derived quantities are exposed as arrays whose *leading* axes index species:
``(s, ...)`` for species quantities and ``(s, s, ...)`` for pair quantities,
the trailing axes being the broadcast shape of the parameters.  Every formula
is written once over these arrays, for any ``s``.

Units: masses and lengths are in whatever units the user chose; only ratios
enter the reduced outputs.  The temperature is ``T = 1`` throughout the theory
(reduced outputs do not depend on it).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import attrs
import numpy as np

from kinmix.errors import ParameterError
from kinmix.parameters import MIXTURE

#: the relative rounding allowed at the ends of the mass- and diameter-ratio ranges
RATIO_ROUNDING = 1e-12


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


def _first(value):
    return float(np.ravel(value)[0])


#: how far the mole fractions of :meth:`Mixture.from_species` may sum from 1
X_SUM_TOLERANCE = 1e-12


@attrs.frozen(eq=False)
class Species:
    """The species table of a mixture of ``s >= 2`` species (built by :meth:`Mixture.from_species`).

    Attributes
    ----------
    x, m, sigma : array (s, ...)
        Mole fractions, masses and diameters.
    alpha : array (s, s, ...)
        Symmetric restitution matrix ``alpha_ij``.
    """

    x: np.ndarray
    m: np.ndarray
    sigma: np.ndarray
    alpha: np.ndarray

    @property
    def n_species(self) -> int:
        return int(self.x.shape[0])

    @property
    def shape(self) -> tuple:
        return tuple(self.x.shape[1:])

    def triples(self) -> list:
        """``[(x_i, m_i, sigma_i), ...]``, the spelling :meth:`Mixture.from_species` takes."""
        return [(_as_float(x), _as_float(m), _as_float(sg)) for x, m, sg in zip(self.x, self.m, self.sigma)]

    def relabelled(self, order) -> "Species":
        """The table with species ``order[k]`` in place ``k``."""
        order = list(order)
        return Species(x=self.x[order], m=self.m[order], sigma=self.sigma[order], alpha=self.alpha[order][:, order])

    @classmethod
    def build(cls, species, alpha) -> "Species":
        """Validate ``[(x, m, sigma), ...]`` and ``alpha`` (scalar or ``(s, s, ...)``) into a table."""
        try:
            rows = [tuple(row) for row in species]
        except TypeError:
            raise ParameterError("species", repr(species)[:60], "a list of (x, m, sigma) triples") from None
        if len(rows) < 2 or any(len(row) != 3 for row in rows):
            raise ParameterError("species", repr(species)[:60], "a list of at least 2 (x, m, sigma) triples")
        columns: dict[str, list[np.ndarray]] = {}
        for k, row in enumerate(rows):
            for name, value in zip(("x", "m", "sigma"), row):
                field = f"species[{k}].{name}"
                try:
                    arr = np.asarray(value, dtype=float)
                except (TypeError, ValueError):
                    raise ParameterError(field, repr(value)[:60], "a real number or an array of them") from None
                if name == "x":
                    _check(field, arr, MIXTURE["x1"].within, MIXTURE["x1"].allowed())
                else:
                    _check(field, arr, lambda v: np.isfinite(v) & (v > 0), "finite and > 0")
                columns.setdefault(name, []).append(arr)
        a = np.asarray(alpha, dtype=float) if alpha is not None else None
        if a is None:
            raise ParameterError("alpha", None, "a number, or an (s, s) symmetric matrix")
        s = len(rows)
        if a.ndim >= 2 and a.shape[:2] == (s, s):
            matrix = a
        elif a.ndim == 0:
            matrix = np.broadcast_to(a, (s, s))
        else:
            raise ParameterError("alpha", f"shape {a.shape}", f"a number, or an ({s}, {s}) symmetric matrix")
        for i in range(s):
            for j in range(s):
                _check(f"alpha[{i}][{j}]", matrix[i, j], MIXTURE["alpha"].within, MIXTURE["alpha"].allowed())
                if not np.array_equal(matrix[i, j], matrix[j, i]):
                    raise ParameterError(
                        f"alpha[{i}][{j}]", _first(matrix[i, j]), f"equal to alpha[{j}][{i}] (symmetric)"
                    )
        try:
            shape = np.broadcast_shapes(*(np.shape(v) for col in columns.values() for v in col), matrix.shape[2:])
        except ValueError:
            raise ParameterError(
                "species", "shapes that do not broadcast", "arrays that broadcast against each other"
            ) from None
        x, m, sigma = (np.stack([np.broadcast_to(v, shape) for v in columns[k]]) for k in ("x", "m", "sigma"))
        total = x.sum(axis=0)
        _check(
            "species.x",
            total,
            lambda v: np.abs(v - 1) <= X_SUM_TOLERANCE,
            f"mole fractions summing to 1 (within {X_SUM_TOLERANCE:g})",
        )
        for name, values, hi in (
            ("m", m, MIXTURE["mass_ratio"].high),
            ("sigma", sigma, MIXTURE["diameter_ratio"].high),
        ):
            ratio_hi = values / values.min(axis=0)
            for k in range(s):
                _check(
                    f"species[{k}].{name}",
                    ratio_hi[k],
                    lambda v, hi=hi: v <= hi,
                    f"within a factor {hi:g} of every other species' {name} (the range kinmix is tested over)",
                )
        matrix = matrix.reshape((s, s) + (1,) * (len(shape) - (matrix.ndim - 2)) + matrix.shape[2:])
        return cls(x=x, m=m, sigma=sigma, alpha=np.broadcast_to(matrix, (s, s) + shape).copy())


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
    #: the s species of a mixture made by :meth:`from_species`; ``None``: the binary of the fields above
    species: Any = attrs.field(
        default=None, kw_only=True, validator=attrs.validators.optional(attrs.validators.instance_of(Species))
    )

    def __attrs_post_init__(self):
        if self.species is not None:
            self._check_species_fields()
        for name, a, b in (("mass_ratio", self.m1, self.m2), ("diameter_ratio", self.sigma1, self.sigma2)):
            a, b = np.asarray(a), np.asarray(b)
            high = float(MIXTURE[name].high or math.inf)  # both ratios are declared with an upper bound
            # the larger over the smaller, one division whichever species is first: a mixture and its
            # relabelling are both accepted or both refused (the declared ranges are [1/high, high]); a ratio
            # at an end of its range is accepted up to the rounding of m1/m2 and of its inverse
            high = high * (1 + RATIO_ROUNDING)
            _check(
                name,
                a / b,
                lambda _, a=a, b=b, high=high: np.maximum(a, b) / np.minimum(a, b) <= high,
                MIXTURE[name].allowed(),
            )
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

    @classmethod
    def from_species(cls, species, *, phi, alpha, dim=3) -> "Mixture":
        """A mixture of ``s >= 2`` species from a list of ``(x, m, sigma)`` triples.

        Species 1 and 2 of the list are the pair of the reduced units (eq. 5.1.2);
        the fields ``x1, m1, m2, sigma1, sigma2, alpha11, alpha22, alpha12`` are theirs.
        A bad entry is a :class:`~kinmix.errors.ParameterError` naming it, e.g. ``species[2].x``.

        Parameters
        ----------
        species : sequence of (x, m, sigma)
            Mole fraction (in (0, 1), summing to 1), mass and diameter of each
            species; each may be a scalar or an array (they broadcast).
        phi : float or array
            Total solid volume fraction.
        alpha : float, array, or (s, s) nested sequence / array
            A restitution coefficient common to every pair, or the symmetric
            matrix ``alpha_ij`` (its trailing axes, if any, broadcast with the rest).
        dim : int
            2 (disks) or 3 (spheres).

        Examples
        --------
        >>> mix = Mixture.from_species([(0.5, 1.0, 1.0), (0.3, 2.0, 1.5), (0.2, 8.0, 2.0)], phi=0.2, alpha=0.9)
        >>> mix.n_species, mix.masses.tolist()
        (3, [1.0, 2.0, 8.0])
        """
        return cls._of_table(Species.build(species, alpha), phi, dim)

    @classmethod
    def _of_table(cls, table: Species, phi, dim) -> "Mixture":
        """The mixture of a checked species table: species 1 and 2 give the binary fields."""
        a = table.alpha
        return cls(
            x1=table.x[0],
            m1=table.m[0],
            m2=table.m[1],
            sigma1=table.sigma[0],
            sigma2=table.sigma[1],
            phi=phi,
            alpha11=a[0, 0],
            alpha22=a[1, 1],
            alpha12=a[0, 1],
            dim=dim,
            species=table,
        )

    def _check_species_fields(self):
        t = self.species
        pairs = (
            ("x1", t.x[0]),
            ("m1", t.m[0]),
            ("m2", t.m[1]),
            ("sigma1", t.sigma[0]),
            ("sigma2", t.sigma[1]),
            ("alpha11", t.alpha[0, 0]),
            ("alpha22", t.alpha[1, 1]),
            ("alpha12", t.alpha[0, 1]),
        )
        for name, value in pairs:
            if not np.array_equal(np.broadcast_to(getattr(self, name), np.shape(value)), value):
                raise ParameterError(name, _first(getattr(self, name)), "the value of species 1/2 in `species`")

    def block(self, start: int, stop: int) -> "Mixture":
        """The flat mixtures ``start .. stop`` (in C order) of a mixture of :meth:`from_species`, as a
        mixture of shape ``(stop - start,)``: slices of a table already checked, so nothing is
        checked again but the fields' agreement with it."""
        if self.species is None:
            raise TypeError("Mixture.block takes a mixture made by from_species")
        shape, s = self.shape, self.n_species
        t = self.species
        size = int(np.prod(shape))
        part = slice(start, stop)

        def flat(values, lead):
            return np.broadcast_to(values, lead + shape).reshape(lead + (size,))[..., part]

        table = Species(x=flat(t.x, (s,)), m=flat(t.m, (s,)), sigma=flat(t.sigma, (s,)), alpha=flat(t.alpha, (s, s)))
        return Mixture._of_table(table, flat(self.phi, ()), self.dim)

    @property
    def n_species(self) -> int:
        """The number of species ``s``."""
        return 2 if self.species is None else self.species.n_species

    @staticmethod
    def parameter_names():
        return ("x1", "m1", "m2", "sigma1", "sigma2", "phi", "alpha11", "alpha22", "alpha12")

    # ----------------------------------------------------------------- shape
    @functools.cached_property
    def shape(self) -> tuple:
        """Broadcast shape of the parameters (``()`` for a single mixture)."""
        shapes = [np.shape(getattr(self, f)) for f in self.parameter_names()]
        if self.species is not None:
            shapes.append(self.species.shape)
        return np.broadcast_shapes(*shapes)

    def _species(self, a, b):
        return np.stack(np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float), np.empty(self.shape)))[:2]

    def _table(self, values, species_axes=1):
        """A species (or pair: ``species_axes=2``) array of the table, broadcast to the mixture's shape."""
        lead, rest = values.shape[:species_axes], values.shape[species_axes:]
        padded = values.reshape(lead + (1,) * (len(self.shape) - len(rest)) + rest)
        return np.broadcast_to(padded, lead + self.shape)

    # ------------------------------------------------------------- species
    @functools.cached_property
    def x(self) -> np.ndarray:
        """Mole fractions ``x_i``, shape ``(s, ...)``."""
        if self.species is not None:
            return self._table(self.species.x)
        return self._species(self.x1, 1.0 - np.asarray(self.x1))

    @functools.cached_property
    def masses(self) -> np.ndarray:
        """Masses ``m_i``, shape ``(s, ...)``."""
        if self.species is not None:
            return self._table(self.species.m)
        return self._species(self.m1, self.m2)

    @functools.cached_property
    def diameters(self) -> np.ndarray:
        """Diameters ``sigma_i``, shape ``(s, ...)``."""
        if self.species is not None:
            return self._table(self.species.sigma)
        return self._species(self.sigma1, self.sigma2)

    @functools.cached_property
    def number_density(self) -> np.ndarray:
        """Total number density ``n`` from ``phi = n v_d sum_i x_i sigma_i^d``."""
        x, s = self.x, self.diameters
        return np.asarray(self.phi) / (ball_volume(self.dim) * np.sum(x * s**self.dim, axis=0))

    @functools.cached_property
    def densities(self) -> np.ndarray:
        """Partial number densities ``n_i = x_i n``, shape ``(s, ...)``."""
        return self.x * self.number_density

    # ---------------------------------------------------------------- pairs
    @functools.cached_property
    def sigma_ij(self) -> np.ndarray:
        """Contact distances ``sigma_ij = (sigma_i + sigma_j)/2``, shape ``(s, s, ...)``."""
        s = self.diameters
        out = s[:, None] + s[None, :]
        out *= 0.5  # in place: at s = 10 and 1e5 mixtures each temporary is 80 MB
        return out

    @functools.cached_property
    def mu_ij(self) -> np.ndarray:
        """Mass ratios ``mu_ij = m_i/(m_i + m_j)``, shape ``(s, s, ...)`` (``mu[i, j]``)."""
        m = self.masses
        total = m[:, None] + m[None, :]
        return np.divide(m[:, None], total, out=total)

    @functools.cached_property
    def reduced_mass_ij(self) -> np.ndarray:
        """Reduced masses ``m_ij = m_i m_j/(m_i + m_j)``, shape ``(s, s, ...)``."""
        m = self.masses
        product = m[:, None] * m[None, :]
        product /= m[:, None] + m[None, :]
        return product

    @functools.cached_property
    def alpha_ij(self) -> np.ndarray:
        """Restitution matrix, shape ``(s, s, ...)``; ``alpha_ij = alpha_ji``."""
        if self.species is not None:
            return self._table(self.species.alpha, species_axes=2)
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
        if self.species is not None:
            order = [1, 0] + list(range(2, self.n_species))
            return Mixture.from_species(
                self.species.relabelled(order).triples(),
                phi=self.phi,
                alpha=self.species.relabelled(order).alpha,
                dim=self.dim,
            )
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
        out: dict[str, Any] = {"dim": self.dim}
        for name in self.parameter_names():
            value = getattr(self, name)
            out[name] = value.tolist() if isinstance(value, np.ndarray) else value
        if self.species is not None:
            out["species"] = [
                {"x": _listify(x), "m": _listify(m), "sigma": _listify(sg)} for x, m, sg in self.species.triples()
            ]
            out["alpha"] = _listify(self.species.alpha)
        out["mass_ratio"] = _listify(self.mass_ratio)
        out["diameter_ratio"] = _listify(self.diameter_ratio)
        return out

    def __repr__(self):
        inner = ", ".join(f"{k}={v!r}" for k, v in self.as_dict().items() if k not in ("mass_ratio", "diameter_ratio"))
        return f"Mixture({inner})"


def _listify(value):
    return value.tolist() if isinstance(value, np.ndarray) else value
