"""A scene's mixture of ``s`` species: ``[[species]]`` tables or a ``[size_distribution]``.

A scene either spells a binary by its ratios (``x1``, ``mass_ratio``,
``diameter_ratio`` in ``[mixture]``) or lists its species, each ``x``, ``m``
and ``sigma`` (:class:`SpeciesList`), or gives a continuous distribution of
diameters discretised by a Gauss--Hermite quadrature (:class:`SizeDistribution`).
Either way a grid point's row names the species by the columns of
:func:`columns`: ``n_species, x_1, m_1, sigma_1, x_2, ...``.

One species property may be a list, a grid axis named by its column (``m_3``,
``sigma_1``, ``x_2``).  Along ``x_k`` the other species keep their relative
proportions: their given ``x`` are rescaled by a common factor so that the
mole fractions sum to 1, ``x_j(x_k) = x_j (1 - x_k) / sum_{i != k} x_i``.

Species are numbered from 1 in messages (``species[2].m``), in the columns and
in ``alpha_pairs``, as on the command line.  Importing this module imports no
numpy: the quadrature imports it when it is computed.
"""

from __future__ import annotations

import math
import re

import attrs
import numpy as np

from kinmix.errors import ParameterError
from kinmix.parameters import MAX_SPECIES, MIXTURE, SIZE_DISTRIBUTION, SPECIES
from kinmix.scenes import keys
from kinmix.theory.mixture import Species

#: the species properties, in the columns' order
PROPERTIES = ("x", "m", "sigma")
#: the grid axis of a size distribution: its order, the number of species
ORDER_AXIS = "n_species"
#: a species property's axis and column: ``m_3`` is the mass of species 3
COLUMN = re.compile(r"(x|m|sigma)_([1-9][0-9]?)")


def is_species_axis(name: str) -> bool:
    """Whether ``name`` is an axis a species scene may vary (``m_3``, ``sigma_1``, ``n_species``)."""
    return name == ORDER_AXIS or COLUMN.fullmatch(name) is not None


def columns(n_species: int) -> tuple[str, ...]:
    """The species columns of a row for up to ``n_species`` species."""
    return (ORDER_AXIS,) + tuple(f"{p}_{i}" for i in range(1, n_species + 1) for p in PROPERTIES)


def _fail(path: str, value, allowed: str):

    raise ParameterError(path, keys.shown(value), allowed)


def alpha_matrix(n_species: int, alpha: float, pairs) -> list[list[float]]:
    """The symmetric ``alpha_ij``: ``alpha`` everywhere, then each 1-based ``(i, j, a)`` of ``pairs``."""
    matrix = [[float(alpha)] * n_species for _ in range(n_species)]
    for i, j, a in pairs:
        matrix[i - 1][j - 1] = matrix[j - 1][i - 1] = float(a)
    return matrix


def parse_pairs(path: str, value) -> tuple[tuple[int, int, float], ...]:
    """``alpha_pairs = [[i, j, a], ...]`` checked in form (the species numbers against ``s`` later)."""
    declared = MIXTURE["alpha_pair"]
    if not isinstance(value, list) or not value:
        _fail(path, value, "a non-empty list of [i, j, a]: species numbers from 1 and a coefficient")
    out, seen = [], set()
    for k, entry in enumerate(value):
        where = f"{path}[{k}]"
        if not isinstance(entry, list) or len(entry) != 3:
            _fail(where, entry, "[i, j, a]: species numbers from 1 and a coefficient in (0, 1]")
        i, j = (_index(f"{where}[{n}]", entry[n]) for n in (0, 1))
        a = declared.check(entry[2], f"{where}[2]")
        pair = (min(i, j), max(i, j))
        if pair in seen:
            _fail(where, entry, f"each pair once (species {pair[0]} and {pair[1]} are given twice)")
        seen.add(pair)
        out.append((pair[0], pair[1], float(a)))
    return tuple(out)


def _index(path: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_SPECIES:
        _fail(path, value, f"a species number, an integer in [1, {MAX_SPECIES}]")
    return int(value)


def _check_pairs(pairs, n_species: int) -> None:
    for k, (i, j, _) in enumerate(pairs):
        if max(i, j) > n_species:
            _fail(f"mixture.alpha_pairs[{k}]", [i, j], f"species numbers in [1, {n_species}]")


@attrs.frozen
class SpeciesList:
    """The ``[[species]]`` tables: each species' ``x``, ``m``, ``sigma`` (one of them may be a grid axis)."""

    #: per species, ``{property: values}`` (a one-value tuple unless it is the axis)
    entries: tuple[dict, ...]
    #: the varied property as its column name (``m_3``), or ``None``
    axis: str | None
    pairs: tuple[tuple[int, int, float], ...]

    @property
    def max_species(self) -> int:
        return len(self.entries)

    def axis_values(self) -> tuple:
        if self.axis is None:
            return ()
        prop, number = COLUMN.fullmatch(self.axis).groups()  # type: ignore[union-attr]
        return self.entries[int(number) - 1][prop]

    def species(self, axis_value) -> list[tuple[float, float, float]]:
        """``[(x, m, sigma), ...]`` at one value of the axis (along ``x_k`` the others rescaled)."""
        table = [{p: float(entry[p][0]) for p in PROPERTIES} for entry in self.entries]
        if self.axis is not None:
            prop, number = COLUMN.fullmatch(self.axis).groups()  # type: ignore[union-attr]
            table[int(number) - 1][prop] = float(axis_value)
            if prop == "x":
                _rescale_others(table, int(number) - 1)
        return [(t["x"], t["m"], t["sigma"]) for t in table]

    def as_dict(self) -> dict:
        return {"species": [{p: list(e[p]) for p in PROPERTIES} for e in self.entries]}


def _rescale_others(table: list[dict], k: int) -> None:
    """Rescale the mole fractions of every species but ``k`` in place, keeping their proportions, to sum
    to ``1 - x_k``."""
    others = math.fsum(t["x"] for i, t in enumerate(table) if i != k)
    scale = (1 - table[k]["x"]) / others
    for i, t in enumerate(table):
        if i != k:
            t["x"] *= scale


@attrs.frozen
class SizeDistribution:
    """A distribution of diameters, discretised into ``order`` species by Gauss--Hermite quadrature.

    ``lognormal``: ``ln sigma`` is Gaussian with mean ``mu`` and standard deviation
    ``s``, from the number mean ``<sigma>`` and either the standard deviation of
    sigma (``s^2 = ln(1 + (sd/mean)^2)``) or the geometric one (``s = ln sigma_g``),
    with ``mu = ln <sigma> - s^2/2``; the nodes are ``sigma_k = exp(mu + s z_k)``.
    ``gaussian``: ``sigma_k = mean + sd z_k`` (refused if any is <= 0).  ``z_k``
    and the weights are the probabilists' Hermite rule; the mole fractions are the
    weights, the masses ``density * sigma_k^d``.
    """

    kind: str
    mean: float
    sd: float | None
    sigma_g: float | None
    density: float
    orders: tuple[int, ...]
    pairs: tuple[tuple[int, int, float], ...] = ()

    @property
    def max_species(self) -> int:
        return max(self.orders)

    def log_parameters(self) -> tuple[float, float]:
        """``(mu, s)`` of ``ln sigma`` (lognormal)."""
        if self.sigma_g is not None:
            s = math.log(self.sigma_g)
        else:
            s = math.sqrt(math.log1p((self.sd / self.mean) ** 2))  # type: ignore[operator]
        return math.log(self.mean) - s * s / 2, s

    def moment(self, k: int) -> float:
        """The exact number moment ``<sigma^k>`` of the distribution."""
        if self.kind == "lognormal":
            mu, s = self.log_parameters()
            return math.exp(k * mu + k * k * s * s / 2)
        # the Gaussian's raw moments: sum over even j of C(k, j) mean^(k-j) sd^j (j-1)!!
        sd = float(self.sd)  # type: ignore[arg-type]
        return sum(
            math.comb(k, j) * self.mean ** (k - j) * sd**j * math.prod(range(j - 1, 0, -2)) for j in range(0, k + 1, 2)
        )

    def nodes(self, order: int) -> tuple[list[float], list[float]]:
        """``(sigma_k, x_k)``: the quadrature's diameters and number weights (summing to 1)."""
        z, w = np.polynomial.hermite_e.hermegauss(order)
        w = w / w.sum()
        if self.kind == "lognormal":
            mu, s = self.log_parameters()
            sigma = np.exp(mu + s * z)
        else:
            sigma = self.mean + float(self.sd) * z  # type: ignore[arg-type]
        return [float(v) for v in sigma], [float(v) for v in w]

    def species(self, order: int, dim: int) -> list[tuple[float, float, float]]:
        """``[(x, m, sigma), ...]`` of ``order`` species."""
        sigma, x = self.nodes(order)
        return [(xk, self.density * sk**dim, sk) for sk, xk in zip(sigma, x)]

    def as_dict(self) -> dict:
        out = {"kind": self.kind, "mean": self.mean, "density": self.density, "order": list(self.orders)}
        out.update({k: v for k, v in (("sd", self.sd), ("sigma_g", self.sigma_g)) if v is not None})
        return {"size_distribution": out}


@attrs.frozen
class SceneSpecies:
    """A scene's species (a list or a distribution) and its dimension: what makes a grid point's species."""

    source: SpeciesList | SizeDistribution
    dim: int

    @property
    def axis(self) -> str | None:
        """The species grid axis (``m_3``, ``n_species``), or ``None``."""
        if isinstance(self.source, SizeDistribution):
            return ORDER_AXIS
        return self.source.axis

    def axis_values(self) -> tuple:
        if isinstance(self.source, SizeDistribution):
            return tuple(self.source.orders)
        return self.source.axis_values()

    @property
    def pairs(self) -> tuple:
        return self.source.pairs

    def columns(self) -> tuple[str, ...]:
        return columns(self.source.max_species)

    def species(self, point: dict) -> list[tuple[float, float, float]]:
        """``[(x, m, sigma), ...]`` at a grid point of the scene (its axis value, if any)."""
        if isinstance(self.source, SizeDistribution):
            return self.source.species(int(point[ORDER_AXIS]), self.dim)
        return self.source.species(point.get(self.axis) if self.axis else None)

    def expand(self, point: dict) -> dict:
        """A grid point as its row's parameter columns: the species columns, ``phi``, ``alpha``."""
        triples = self.species(point)
        out: dict = {ORDER_AXIS: len(triples)}
        for number, triple in enumerate(triples, start=1):
            out.update({f"{p}_{number}": v for p, v in zip(PROPERTIES, triple)})
        out["phi"] = float(point["phi"])
        out["alpha"] = float(point["alpha"])
        return out

    def as_dict(self) -> dict:
        return {**self.source.as_dict(), "alpha_pairs": [list(p) for p in self.pairs]}


def triples(params: dict) -> list[tuple[float, float, float]]:
    """The species of a row's parameter columns (:meth:`SceneSpecies.expand`)."""
    return [tuple(params[f"{p}_{i}"] for p in PROPERTIES) for i in range(1, int(params[ORDER_AXIS]) + 1)]


# -------------------------------------------------------------- validation
def _species_list(value, pairs, path: str = "species") -> SpeciesList:
    if not isinstance(value, list) or not all(isinstance(e, dict) for e in value):
        _fail(path, value, f"[[{path}]] tables, each with x, m and sigma")
    if not 2 <= len(value) <= MAX_SPECIES:
        _fail(path, len(value), f"2 to {MAX_SPECIES} [[{path}]] tables")

    entries, axis = [], None
    for number, table in enumerate(value, start=1):
        where = f"{path}[{number}]"
        keys.table(where, table, PROPERTIES)
        entry = {prop: _property(keys.join(where, prop), table, prop, number) for prop in PROPERTIES}
        for prop, values in entry.items():
            if len(values) > 1:
                if axis is not None:
                    _fail(
                        keys.join(where, prop),
                        table[prop],
                        f"a number: only one species property may be a list ({axis} is)",
                    )
                axis = f"{prop}_{number}"
        entries.append(entry)
    if axis is None or not axis.startswith("x_"):  # along x_k the others' x are proportions (rescaled)
        total = math.fsum(e["x"][0] for e in entries)
        if abs(total - 1) > 1e-12:
            _fail(path, [e["x"][0] for e in entries], f"x summing to 1 within 1e-12 (they sum to {total:.15g})")
    _check_pairs(pairs, len(entries))
    return SpeciesList(entries=tuple(entries), axis=axis, pairs=pairs)


def _property(where: str, table: dict, prop: str, number: int) -> tuple:
    """One species' ``x``, ``m`` or ``sigma``: a number, or a list (the grid axis ``x_2``, ``m_3`` ...)."""
    if prop not in table:
        _fail(where, "(missing)", "given (a number; one species' x, m or sigma may be a list)")
    declared = SPECIES[prop]
    axis = f"{prop}_{number}"

    def check(path, v):
        try:
            return float(declared.check(v, path))
        except ParameterError as exc:
            if isinstance(table[prop], list) and len(table[prop]) > 1:
                raise ParameterError(exc.field, exc.value, f"{exc.allowed} (a value of the grid axis {axis})") from None
            raise

    return tuple(keys.values(where, table[prop], check))


def _distribution_keys(path: str, value) -> dict:
    """The keys given in a ``[size_distribution]`` table, each checked as declared (``order`` a list)."""
    keys.table(path, value, tuple(p.key for p in SIZE_DISTRIBUTION.values()))
    got = {k: SIZE_DISTRIBUTION[k].check(value[k], keys.join(path, k)) for k in ("kind", "mean") if k in value}
    for key in ("sd", "sigma_g", "density"):
        if key in value:
            got[key] = float(SIZE_DISTRIBUTION[key].check(value[key], keys.join(path, key)))
    if "order" in value:
        order = SIZE_DISTRIBUTION["order"]
        got["order"] = keys.values(keys.join(path, "order"), value["order"], lambda p, v: int(order.check(v, p)))
    return got


def _distribution(value, pairs, dim: int) -> SizeDistribution:

    path = "size_distribution"
    keys.table(path, value, tuple(p.key for p in SIZE_DISTRIBUTION.values()))
    for key in ("kind", "mean", "order"):
        if key not in value:
            _fail(keys.join(path, key), "(missing)", "given")
    got = _distribution_keys(path, value)
    kind = got["kind"]
    if kind == "gaussian" and "sigma_g" in got:
        _fail(keys.join(path, "sigma_g"), got["sigma_g"], "left out for a gaussian (give sd)")
    if ("sd" in got) == ("sigma_g" in got):
        _fail(keys.join(path, "sd"), got.get("sd", "(missing)"), "given, or sigma_g instead (exactly one of them)")
    orders = got["order"]
    dist = SizeDistribution(
        kind=kind,
        mean=float(got["mean"]),
        sd=got.get("sd"),
        sigma_g=got.get("sigma_g"),
        density=got.get("density", SIZE_DISTRIBUTION["density"].default),
        orders=tuple(orders),
        pairs=pairs,
    )
    for k, order in enumerate(orders):
        where = keys.join(keys.join(path, "order"), k) if len(orders) > 1 else keys.join(path, "order")
        sigma, _ = dist.nodes(order)
        if min(sigma) <= 0:
            _fail(where, order, f"an order whose nodes are all > 0 (sigma = {min(sigma):.3g} at order {order})")
        _check_pairs(pairs, order)
    return dist


def validate(doc: dict, pairs, dim: int) -> SceneSpecies:
    """The species of a scene document that has ``[[species]]`` or ``[size_distribution]``."""
    if "species" in doc and "size_distribution" in doc:
        _fail("size_distribution", doc["size_distribution"], "left out with [[species]] (one or the other)")
    if "species" in doc:
        return SceneSpecies(_species_list(doc["species"], pairs), dim)
    return SceneSpecies(_distribution(doc["size_distribution"], pairs, dim), dim)


def validate_quick(quick: dict, doc: dict) -> None:
    """Check the species overrides of ``[quick]``: ``[[quick.species]]`` (a whole list, replacing the
    scene's) and ``[quick.size_distribution]`` (the keys it changes), each on its own key path."""
    if "species" in quick:
        if "species" not in doc:
            _fail("quick.species", quick["species"], "left out unless the scene has [[species]] (it replaces them)")
        _check_quick_species(_species_list(quick["species"], (), "quick.species"))
    if "size_distribution" in quick:
        value = quick["size_distribution"]
        if "size_distribution" not in doc:
            _fail("quick.size_distribution", value, "left out unless the scene has [size_distribution]")
        got = _distribution_keys("quick.size_distribution", value)
        if "sd" in got and "sigma_g" in got:
            _fail("quick.size_distribution.sd", got["sd"], "given, or sigma_g instead (exactly one of them)")


def _check_quick_species(listed: SpeciesList) -> None:
    """A whole ``[[quick.species]]`` list is checked as the scene's are: each value of its axis (the ratios of
    masses and diameters), on the ``quick.species`` path."""
    species = SceneSpecies(listed, 3)  # the dimension does not enter the species' ranges
    values = listed.axis_values()
    for k, v in enumerate(values or (None,)):
        try:
            check_point(species, {listed.axis: v, "alpha": 1.0}, k if len(values) > 1 else None)
        except ParameterError as exc:
            raise ParameterError(f"quick.{exc.field}", exc.value, exc.allowed) from None


#: the [size_distribution] keys of which exactly one is given: a [quick] override of one drops the other
ALTERNATIVES = {"sd": "sigma_g", "sigma_g": "sd"}


def drop_alternatives(effective: dict, quick: dict) -> None:
    """In the scene merged with ``[quick]`` (in place), drop the ``sd`` or ``sigma_g`` the override replaces."""
    for key in quick.get("size_distribution", {}):
        if key in ALTERNATIVES:
            effective["size_distribution"].pop(ALTERNATIVES[key], None)


def check_point(species: SceneSpecies, point: dict, index: int | None) -> None:
    """Refuse a grid point whose species the library refuses (a mass or diameter ratio beyond its range)."""
    triples = species.species(point)
    try:
        Species.build(triples, alpha_matrix(len(triples), point["alpha"], species.pairs))
    except ParameterError as exc:
        match = re.fullmatch(r"species\[(\d+)\]\.(\w+)", exc.field)
        if match is None:
            raise
        number, prop = int(match.group(1)) + 1, match.group(2)
        if isinstance(species.source, SizeDistribution):
            _fail("size_distribution.order", point[ORDER_AXIS], f"an order whose species {number} has {exc.allowed}")
        axis = species.axis or ""
        if prop == "x" and axis.startswith("x_"):  # another species' x, rescaled along the axis
            field = f"species[{axis[2:]}].x" + ("" if index is None else f"[{index}]")
            _fail(field, point[axis], f"a value leaving species {number} a mole fraction {exc.allowed}")
        field = f"species[{number}].{prop}"
        if species.axis == f"{prop}_{number}" and index is not None:
            field += f"[{index}]"
        raise ParameterError(field, exc.value, exc.allowed) from None


def check_curve_end(species: SceneSpecies, point: dict, key: str) -> None:
    """Refuse an end (``start``, ``stop``) of a dense curve along the species axis at which the library
    refuses the species; the values between are then allowed too (the ratios of masses and diameters and the
    rescaled mole fractions are most extreme at the ends)."""
    try:
        check_point(species, point, None)
    except ParameterError as exc:
        _fail(f"theory.curve.{key}", point[species.axis], f"a value at which {exc.field} is {exc.allowed}")


__all__ = [
    "SceneSpecies",
    "SpeciesList",
    "SizeDistribution",
    "columns",
    "alpha_matrix",
    "triples",
    "validate",
    "validate_quick",
    "drop_alternatives",
    "check_curve_end",
    "is_species_axis",
    "ORDER_AXIS",
]
