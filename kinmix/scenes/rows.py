"""The tidy rows of a scene run, and the theory values they are made from.

A row is one (point, source, quantity) value::

    dim x1 mass_ratio diameter_ratio phi alpha alpha11 alpha22 alpha12 kind source quantity value err converged

``kind`` is what the row stands for: ``point`` (a value at a grid point of
the scene), ``curve`` (a theory along the dense curve of ``[theory.curve]``)
or ``series`` (a bin of a transient time series); a quantity may add columns
(:attr:`kinmix.scenes.quantity.Quantity.columns`).  Rows stay plain dicts: they are
the CSV's lines, and the figures and the JSON read them as such.

:class:`TheoryValues` holds the theories' results at a list of parameter
sets, evaluated in one vectorised call; no simulator (nor numba) is imported
here.

A scene of ``[[species]]`` or ``[size_distribution]`` names its species by
columns instead of the binary's ratios (:func:`columns`)::

    dim n_species x_1 m_1 sigma_1 ... x_S m_S sigma_S phi alpha kind source quantity value err converged

up to the most species ``S`` of its grid (a point of fewer species leaves the
others empty).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import attrs
import numpy as np

from kinmix import fields
from kinmix.errors import KinmixError, ParameterError
from kinmix.scenes.point import ALPHAS, PARAMETERS, THERMOSTAT_AXIS, GridPoint
from kinmix.scenes.scene import Scene
from kinmix.scenes.species import alpha_matrix
from kinmix.theory.evaluation import evaluate
from kinmix.theory.mixture import Mixture

#: the columns of every row, in the CSV's order
COLUMNS = (
    "dim",
    "x1",
    "mass_ratio",
    "diameter_ratio",
    "phi",
    "alpha",
    "alpha11",
    "alpha22",
    "alpha12",
    "kind",
    "source",
    "quantity",
    "value",
    "err",
    "converged",
)
#: the fields of a theory's result (and of an ESMC result) reported at every grid point
BASIC = fields.SCALARS
#: the columns after a row's parameters
VALUE_COLUMNS = ("kind", "source", "quantity", "value", "err", "converged")


def columns(scene: Scene) -> tuple:
    """The CSV's columns of the scene's rows (:data:`COLUMNS` for a binary of ratios; with a ``thermostat``
    column before ``kind`` where the scene lists several thermostats)."""
    if scene.species is None:
        if not scene.thermostats:
            return COLUMNS
        return COLUMNS[: -len(VALUE_COLUMNS)] + (THERMOSTAT_AXIS,) + VALUE_COLUMNS
    return ("dim",) + parameter_names(scene) + VALUE_COLUMNS


def parameter_names(scene: Scene) -> tuple:
    """The parameter columns that tell the scene's grid points apart (the thermostat's last, where listed)."""
    own = (THERMOSTAT_AXIS,) if scene.thermostats else ()
    if scene.species is None:
        return PARAMETERS + own
    return scene.species.columns() + ("phi", "alpha") + own


class StudyFailed(KinmixError):
    """The scene was valid but it gave no valid result (exit status 1)."""


def parameters(point: Mapping) -> GridPoint:
    """A grid point as the row's parameter columns (:meth:`~kinmix.scenes.point.GridPoint.columns`: ``alpha``
    expanded; the thermostat's spec kept where the scene lists several, so a single thermostat's points, seeds
    and keys are as before)."""
    return GridPoint.of(point).columns()


def elastic(params: Mapping) -> GridPoint:
    """The same parameters with every coefficient of restitution 1."""
    return GridPoint.of(params).elastic()


def is_elastic(params: Mapping) -> bool:
    """Whether every coefficient of restitution ``alpha_ij`` of the parameters is 1."""
    return GridPoint.of(params).is_elastic()


def row(scene: Scene, params: Mapping, kind: str, source: str, quantity: str, value, err=None, **extra) -> dict:
    """One row: the parameter columns of ``params`` (a :class:`~kinmix.scenes.point.GridPoint` of
    :func:`parameters`, or its dict), then ``kind, source, quantity, value, err``.

    ``extra`` adds or replaces columns (``converged``, a quantity's own columns).
    """
    point = GridPoint.of(params)
    if scene.species is not None:
        out = {"dim": scene.dim, **{k: point.value(k) if k in point.order else None for k in parameter_names(scene)}}
        out.update(kind=kind, source=source, quantity=quantity, value=None if value is None else float(value))
        out.update(err=None if err is None else float(err), converged=None)
        out.update(extra)
        return out
    alphas = [point.number(a) for a in ALPHAS]
    out = {
        "dim": scene.dim,
        **{k: point.number(k) for k in ("x1", "mass_ratio", "diameter_ratio", "phi")},
        "alpha": alphas[0] if alphas.count(alphas[0]) == 3 else None,
        **dict(zip(ALPHAS, alphas)),
        "kind": kind,
        "source": source,
        "quantity": quantity,
        "value": None if value is None else float(value),
        "err": None if err is None else float(err),
        "converged": None,
    }
    if point.thermostat is not None:
        out[THERMOSTAT_AXIS] = point.thermostat
    out.update(extra)
    return out


def check_finite(label: str, value) -> None:
    """A :class:`StudyFailed` unless ``value`` is ``None`` or finite."""
    if value is not None and not math.isfinite(value):
        raise StudyFailed(f"{label} is not finite ({value!r}); no result for this scene")


def ratio(num, den, num_err=None, den_err=None):
    """``num/den`` and its standard error for independent ``num``, ``den``."""
    if num is None or den is None or den == 0:
        return None, None
    r = num / den
    if num_err is None or den_err is None:
        return r, None
    rel = math.hypot(num_err / num if num else 0.0, den_err / den)
    return r, abs(r) * rel


def curve_values(scene: Scene) -> np.ndarray:
    """The x values of the dense theory curve."""
    c = scene.curve_table
    if c.scale == "log":
        return np.geomspace(c.start, c.stop, c.points)
    return np.linspace(c.start, c.stop, c.points)


def series_key(scene: Scene, point: GridPoint) -> tuple:
    """The values of the series axes at a grid point: one curve per distinct key."""
    return tuple(point.value(a) for a in scene.series_axes)


def curve_parameters(scene: Scene) -> list[GridPoint]:
    """The parameter sets of the dense curves: one curve per series key, along the curve's parameter."""
    axis = scene.curve_table.parameter
    seen, params = set(), []
    for point in scene.grid():
        key = series_key(scene, point)
        if key in seen:
            continue
        seen.add(key)
        for x in curve_values(scene):
            params.append(parameters(scene.along(point, axis, float(x))))
    return params


def species_mixture(scene: Scene, params_list: list):
    """The :class:`~kinmix.Mixture` (an array over ``params_list``, all of one number of species) of a species
    scene's parameter sets."""
    assert scene.species is not None, "a scene of [[species]] or [size_distribution]"
    points = [GridPoint.of(p) for p in params_list]
    table = np.array([p.triples() for p in points], dtype=float)  # (n, s, 3)
    s = table.shape[1]
    pairs = scene.species.pairs
    alpha = np.array([alpha_matrix(s, p.number("alpha"), pairs) for p in points])
    return Mixture.from_species(
        [tuple(table[:, i, k] for k in range(3)) for i in range(s)],
        phi=np.array([p.number("phi") for p in points], dtype=float),
        alpha=np.moveaxis(alpha, 0, -1),
        dim=scene.dim,
    )


def _mixture(scene: Scene, params_list: list[GridPoint]):

    # PARAMETERS are exactly Mixture.from_ratios' keyword arguments
    cols = {k: np.array([p.number(k) for p in params_list], dtype=float) for k in PARAMETERS}
    return Mixture.from_ratios(dim=scene.dim, **cols)


@attrs.frozen(eq=False)
class TheoryValues:
    """The scene's theories evaluated at ``params`` (one vectorised call per set of parameter sets).

    ``values[theory][field]`` is an array over ``params`` (:class:`~kinmix.scenes.point.GridPoint`) for every
    field of :data:`BASIC`.
    """

    scene: Scene
    params: list[GridPoint]
    values: dict

    @classmethod
    def at(cls, scene: Scene, params: list) -> TheoryValues:
        """Evaluate every theory of ``scene`` at the parameter sets ``params`` (points of :func:`parameters`, or
        their dicts)."""
        params = [GridPoint.of(p) for p in params]
        if not params or not scene.theories:
            return cls(scene, list(params), {})
        # one vectorised call per thermostat and number of species
        groups: dict[tuple, list[int]] = {}
        for i, p in enumerate(params):
            groups.setdefault((scene.thermostat_of(p), p.n_species), []).append(i)
        values = {name: {q: np.full(len(params), np.nan) for q in BASIC} for name in scene.theories}
        for (thermostat, _), indices in groups.items():
            chosen = [params[i] for i in indices]
            mixture = _mixture(scene, chosen) if scene.species is None else species_mixture(scene, chosen)
            try:
                results = evaluate(mixture, theories=scene.theory_plugins(), chi=scene.chi, thermostat=thermostat)
            except ParameterError:
                raise
            except (ArithmeticError, FloatingPointError, np.linalg.LinAlgError) as exc:
                raise StudyFailed(f"theory evaluation failed: {exc}") from None
            for name, result in zip(scene.theories, results):
                for q in BASIC:
                    values[name][q][indices] = np.broadcast_to(
                        np.asarray(getattr(result, q), dtype=float), (len(indices),)
                    )
        return cls(scene, list(params), values)

    @property
    def theories(self) -> list:
        """The theories evaluated (the scene's, in its order; none if the scene names none)."""
        return list(self.values)

    def value(self, theory: str, field: str, i: int) -> float:
        """``field`` of ``theory`` at the ``i``-th parameter set."""
        return float(self.values[theory][field][i])

    def elastic(self) -> TheoryValues:
        """The same theories at the same parameter sets with every coefficient of restitution 1."""
        return TheoryValues.at(self.scene, [elastic(p) for p in self.params])

    def point_rows(self, theory: str, i: int) -> list[dict]:
        """The :data:`BASIC` rows of ``theory`` at the ``i``-th parameter set (each checked finite)."""
        rows = []
        for q in BASIC:
            v = self.value(theory, q, i)
            check_finite(f"theory {theory!r} {q}", v)
            rows.append(row(self.scene, self.params[i], "point", theory, q, v))
        return rows


__all__ = [
    "COLUMNS",
    "BASIC",
    "PARAMETERS",
    "columns",
    "parameter_names",
    "species_mixture",
    "StudyFailed",
    "TheoryValues",
    "row",
    "parameters",
    "elastic",
    "is_elastic",
    "check_finite",
    "ratio",
    "curve_values",
    "curve_parameters",
    "series_key",
]
