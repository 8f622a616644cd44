"""A scene's grid point as a typed value: :class:`GridPoint`, its mixture parameters as fields.

A binary scene's point holds the mixture parameters of :data:`AXES` that the scene gives (the others are
``None``); a species scene's (``[[species]]``, ``[size_distribution]``) holds its species as a tuple of
:class:`SpeciesPoint` records, with ``phi`` and ``alpha``.  A scene that lists several thermostats has the
thermostat's spec string in ``thermostat``.

The same class is the parameter set of a row (:meth:`GridPoint.columns`): ``alpha`` expanded into
``alpha11, alpha22, alpha12``, the numbers as floats.  Seeds, store keys and rows are made of the plain dict
:meth:`GridPoint.as_dict`, with the keys in the order the point was made in (:attr:`GridPoint.order`), so
that they do not depend on the class.  The point is also a read-only :class:`~collections.abc.Mapping` of
that dict (``point["phi"]``, ``"alpha11" in point``, iteration over its keys), for the quantity plugins that
read it so.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import attrs

from kinmix.parameters import MIXTURE
from kinmix.scenes.species import COLUMN, ORDER_AXIS, PROPERTIES

#: mixture parameters that may be given as a number or a list (grid axes), in grid order; each is declared in
#: :data:`kinmix.parameters.MIXTURE` and is a field of :class:`GridPoint`
AXES = ("x1", "mass_ratio", "diameter_ratio", "phi", "alpha", "alpha11", "alpha22", "alpha12")
ALPHAS = ("alpha11", "alpha22", "alpha12")
#: the grid axis of a scene whose ``thermostat`` is a list: one series per thermostat (its spec string)
THERMOSTAT_AXIS = "thermostat"
#: the parameter columns of a binary row (:meth:`GridPoint.columns`)
PARAMETERS = ("x1", "mass_ratio", "diameter_ratio", "phi") + ALPHAS
#: the keys that are fields of their own
_FIELDS = frozenset(AXES + (THERMOSTAT_AXIS,))


@attrs.frozen
class SpeciesPoint:
    """One species of a grid point: its mole fraction ``x``, mass ``m`` and diameter ``sigma`` (the columns
    ``x_k``, ``m_k``, ``sigma_k`` of species ``k``)."""

    x: float
    m: float
    sigma: float

    def triple(self) -> tuple[float, float, float]:
        """``(x, m, sigma)``."""
        return (self.x, self.m, self.sigma)


@attrs.frozen(eq=False)
class GridPoint(Mapping):
    """A grid point of a scene, or a row's parameter set (:meth:`columns`).

    The mixture parameters (eq. (5.1.1)-(5.1.2) of the paper: ``x1``, the mass and diameter ratios
    ``m1/m2``, ``sigma1/sigma2``, the solid volume fraction ``phi``, the coefficients of normal restitution
    ``alpha`` or ``alpha_ij``) are ``None`` where the point does not hold them; ``species`` is ``None`` for
    a binary spelled by its ratios.  ``order`` is the keys of :meth:`as_dict`, in their order.

    Equality and hashing are those of :meth:`as_dict`, as for the dict the point stands for.
    """

    x1: float | None = None
    mass_ratio: float | None = None
    diameter_ratio: float | None = None
    phi: float | None = None
    alpha: float | None = None
    alpha11: float | None = None
    alpha22: float | None = None
    alpha12: float | None = None
    #: the thermostat's spec string where the scene lists several, else ``None``
    thermostat: str | None = None
    #: the species of a scene of ``[[species]]`` or ``[size_distribution]``, else ``None``
    species: tuple[SpeciesPoint, ...] | None = None
    #: the keys of :meth:`as_dict`, in order
    order: tuple[str, ...] = ()

    # ------------------------------------------------------------ making
    @classmethod
    def of(cls, values: Mapping[str, Any]) -> GridPoint:
        """The point of a dict ``{key: value}`` (a grid point's, or a row's parameter columns); a
        :class:`GridPoint` as it is.  The keys are those of :data:`AXES`, :data:`THERMOSTAT_AXIS`, and a
        species scene's columns ``n_species, x_1, m_1, sigma_1, ...``."""
        if isinstance(values, GridPoint):
            return values
        fields: dict[str, Any] = {}
        columns: dict[tuple[int, str], float] = {}
        for key, value in values.items():
            if key in _FIELDS:
                fields[key] = value
                continue
            match = COLUMN.fullmatch(key)
            if match is not None:
                columns[int(match.group(2)), match.group(1)] = value
            elif key != ORDER_AXIS:
                raise ValueError(f"a grid point has no key {key!r}")
        if ORDER_AXIS in values:
            n = int(values[ORDER_AXIS])
            if set(columns) != {(i, p) for i in range(1, n + 1) for p in PROPERTIES}:
                raise ValueError(f"a grid point of {n} species has the columns x_k, m_k, sigma_k for k = 1..{n}")
            fields["species"] = tuple(SpeciesPoint(*(columns[i, p] for p in PROPERTIES)) for i in range(1, n + 1))
        elif columns:
            raise ValueError(f"a grid point with species columns has {ORDER_AXIS!r}")
        return cls(order=tuple(values), **fields)

    # ------------------------------------------------------------ values
    @property
    def n_species(self) -> int:
        """The number of species (2 for a binary spelled by its ratios)."""
        return 2 if self.species is None else len(self.species)

    def triples(self) -> list[tuple[float, float, float]]:
        """The species as ``[(x, m, sigma), ...]`` (a species point)."""
        return [s.triple() for s in self._species()]

    def coefficient(self, name: str) -> float:
        """The coefficient of restitution ``name`` (``alpha11``, ``alpha22``, ``alpha12``): given, else
        ``alpha``."""
        value = getattr(self, name)
        return _number(name, self.alpha if value is None else value)

    def number(self, name: str) -> float:
        """The mixture parameter ``name`` (of :data:`AXES`), which the point must hold."""
        return _number(name, getattr(self, name))

    def value(self, key: str) -> Any:
        """The value of one key of :meth:`as_dict` (an axis, ``thermostat``, a species column); a
        :class:`KeyError` for a key the point does not hold."""
        if key not in self.order:
            raise KeyError(key)
        if key in _FIELDS:
            return getattr(self, key)
        if key == ORDER_AXIS:
            return len(self._species())
        match = COLUMN.fullmatch(key)
        if match is not None:
            return getattr(self._species()[int(match.group(2)) - 1], match.group(1))
        raise KeyError(key)

    def moved(self, axis: str, value: float) -> GridPoint:
        """The point with its value of the mixture parameter ``axis`` (of :data:`AXES`, one it holds) replaced."""
        if axis not in _FIELDS or axis not in self.order or axis == THERMOSTAT_AXIS:
            raise ValueError(f"the grid point holds no axis {axis!r}")
        values = {name: getattr(self, name) for name in _ALL}  # attrs.evolve, without its cost per curve point
        values[axis] = value
        return GridPoint(**values)

    def as_dict(self) -> dict:
        """The point as the plain dict it stands for (hashed into seeds and store keys, written to JSON)."""
        return {k: self.value(k) for k in self.order}

    # ------------------------------------------------------------ views
    def ratios(self) -> dict[str, float]:
        """``Mixture.from_ratios`` keyword arguments of a binary point (``alpha`` expanded)."""
        out = {k: self.number(k) for k in ("x1", "mass_ratio", "diameter_ratio", "phi")}
        out.update({name: self.coefficient(name) for name in ALPHAS})
        return out

    def columns(self) -> GridPoint:
        """The point as a row's parameter columns: a binary's :data:`PARAMETERS` (``alpha`` expanded), a species
        point's species columns, ``phi`` and ``alpha``; as floats (``n_species`` an integer); the thermostat's
        spec last, where the point has one (so a single thermostat's points, seeds and keys are as before)."""
        own = (THERMOSTAT_AXIS,) if self.thermostat is not None else ()
        if self.species is not None:
            numbers = tuple(k for k in self.order if k != THERMOSTAT_AXIS)
            species = tuple(SpeciesPoint(*(float(v) for v in s.triple())) for s in self.species)
            return GridPoint(
                phi=_float(self.phi),
                alpha=_float(self.alpha),
                thermostat=self.thermostat,
                species=species,
                order=numbers + own,
            )
        r = {k: float(v) for k, v in self.ratios().items()}
        return GridPoint(
            x1=r["x1"],
            mass_ratio=r["mass_ratio"],
            diameter_ratio=r["diameter_ratio"],
            phi=r["phi"],
            alpha11=r["alpha11"],
            alpha22=r["alpha22"],
            alpha12=r["alpha12"],
            thermostat=self.thermostat,
            order=PARAMETERS + own,
        )

    def elastic(self) -> GridPoint:
        """The same parameters with every coefficient of restitution ``alpha_ij`` 1 (set, if not held)."""
        return GridPoint.of({**self.as_dict(), **{a: 1.0 for a in ALPHAS}})

    def is_elastic(self) -> bool:
        """Whether every ``alpha_ij`` is 1."""
        return all(getattr(self, a) == 1.0 for a in ALPHAS)

    def _species(self) -> tuple[SpeciesPoint, ...]:
        if self.species is None:
            raise ValueError("a binary grid point has no species columns")
        return self.species

    # ------------------------------------------------------- the mapping
    def __getitem__(self, key: str) -> Any:
        return self.value(key)

    def __iter__(self) -> Iterator[str]:
        return iter(self.order)

    def __len__(self) -> int:
        return len(self.order)

    def __contains__(self, key: object) -> bool:
        return key in self.order

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Mapping):
            return NotImplemented
        return self.as_dict() == dict(other.items())

    def __hash__(self) -> int:
        return hash(frozenset(self.as_dict().items()))


def grid_point(values: Mapping[str, Any]) -> GridPoint:
    """:meth:`GridPoint.of` as a function (an attrs converter: a field given a dict holds its point)."""
    return GridPoint.of(values)


#: every field of a grid point, by name
_ALL = tuple(f.name for f in attrs.fields(GridPoint))


def _number(name: str, value) -> float:
    if value is None:
        raise ValueError(f"the grid point holds no {name}")
    return value


def _float(value) -> float | None:
    return None if value is None else float(value)


def _check_declared() -> None:
    """Every axis is a declared mixture parameter and a field of :class:`GridPoint`, in grid order."""
    names = tuple(f.name for f in attrs.fields(GridPoint))[: len(AXES)]
    if names != AXES or any(a not in MIXTURE for a in AXES):
        raise RuntimeError(f"GridPoint's fields {names} are not the declared axes {AXES}")


_check_declared()

__all__ = ["AXES", "ALPHAS", "PARAMETERS", "THERMOSTAT_AXIS", "GridPoint", "SpeciesPoint", "grid_point"]
