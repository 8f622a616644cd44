"""Quantities: what a scene plots or tabulates, one registered class each.

A :class:`Quantity` is a plugin of the entry-point group ``kinmix.quantities``
(``plot.quantity`` of a scene names it).  It says everything that is
particular to it, so that scenes, studies and figures carry no branch on a
quantity's name:

* :meth:`~Quantity.validate` -- the scene keys it needs or refuses;
* :meth:`~Quantity.plan` -- the ESMC runs it needs (:class:`PlannedRun`);
* :meth:`~Quantity.theory_rows`, :meth:`~Quantity.curve_rows` and
  :meth:`~Quantity.esmc_rows` -- its tidy rows (:mod:`kinmix.scenes.rows`);
* :meth:`~Quantity.draw` -- its figure on a matplotlib ``Axes``.

The base class implements a quantity plotted against a mixture parameter:
every grid point is one ESMC run, the theories are drawn as lines and the
ESMC values as symbols.  A quantity that is a field of
:class:`~kinmix.theory.interfaces.TheoryResult` (``eta``, ``zeta`` ...) needs
nothing but its name and label.  The built-ins live in
``plugins/kinmix_plugins/quantities.py`` and ``transient_series.py``.

Importing this module imports neither numba nor matplotlib.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import numpy as np

from kinmix.registry import Plugin
from kinmix.scenes.draft import Draft
from kinmix.scenes.labels import axis_label
from kinmix.scenes.plan import PlannedRun, SimulatedPoint
from kinmix.scenes.rows import BASIC, TheoryValues, check_finite, curve_parameters, parameters, row
from kinmix.scenes.scene import Scene


class Quantity(Plugin):
    """A plotted or tabulated quantity (the base: a quantity against a mixture parameter)."""

    #: the y-axis label (matplotlib mathtext)
    label: ClassVar[str] = ""
    #: columns its rows add to :data:`kinmix.scenes.rows.COLUMNS`
    columns: ClassVar[tuple[str, ...]] = ()
    #: the rows' quantity that the comparison of ESMC and theories reads (``None``: :attr:`name`)
    compared: ClassVar[str | None] = None
    #: whether the x axis is a mixture parameter (``plot.x``)
    uses_x: ClassVar[bool] = True
    #: whether a transient scene may simulate several initial shear rates
    several_shear_rates: ClassVar[bool] = False
    #: ``[plot]`` keys only this quantity (or others that declare them) accepts: ``{key: why}``
    plot_keys: ClassVar[dict[str, str]] = {}
    #: ``[simulation]`` keys only this quantity (or others that declare them) accepts: ``{key: why}``
    simulation_keys: ClassVar[dict[str, str]] = {}
    #: whether a scene of ``[[species]]`` or ``[size_distribution]`` may plot it
    takes_species: ClassVar[bool] = True
    #: whether :meth:`plan` simulates every grid point (so every one must have enough particles per species)
    every_point_simulated: ClassVar[bool] = True

    @property
    def compared_quantity(self) -> str:
        return self.compared or self.name

    # ------------------------------------------------------------ scene
    def validate(self, draft: Draft) -> None:
        """Refuse what the scene cannot give this quantity (:func:`refuse`); complete ``draft.plot``."""

    # ------------------------------------------------------------- plan
    def plan(self, scene: Scene) -> list[PlannedRun]:
        """The ESMC runs of the scene: by default one per grid point (its first shear rate, if transient)."""
        sim = scene.simulation_table
        a0 = float(sim.shear_rates[0]) if sim.protocol == "transient" else None
        return [PlannedRun(parameters(p), "grid", a0, sim.replicas) for p in scene.grid()]

    # ------------------------------------------------------------- rows
    def theory_values(self, values: TheoryValues) -> dict:
        """``{theory: array}``: this quantity from each theory at ``values.params``."""
        return {t: values.values[t][self.name] for t in values.theories}

    def theory_rows(self, values: TheoryValues) -> list[dict]:
        """The theories' rows at the grid points (``values``): the :data:`~kinmix.scenes.rows.BASIC` fields, and after
        them, for a quantity that is not one of them and defines :meth:`theory_values`, its own value."""
        derived = self.name not in BASIC and type(self).theory_values is not Quantity.theory_values
        own = self.theory_values(values) if derived else {}
        rows = []
        for i, p in enumerate(values.params):
            for t in values.theories:
                rows.extend(values.point_rows(t, i))
                if derived:
                    v = float(own[t][i])
                    check_finite(f"theory {t!r} {self.name}", v)
                    rows.append(row(values.scene, p, "point", t, self.name, v))
        return rows

    def curve_rows(self, scene: Scene) -> list[dict]:
        """The theories along the dense curve of ``[theory.curve]`` (a non-finite point is left out)."""
        values = TheoryValues.at(scene, curve_parameters(scene))
        rows = []
        for name, curve in self.theory_values(values).items():
            for i, p in enumerate(values.params):
                v = float(curve[i])
                if not np.isfinite(v):
                    continue  # a curve only loses that point; grid values are checked strictly
                rows.append(row(scene, p, "curve", name, self.name, v))
        return rows

    def point_columns(self, point: SimulatedPoint) -> dict:
        """The values of :attr:`columns` in the :data:`~kinmix.scenes.rows.BASIC` rows of a simulated point."""
        return {}

    def esmc_point_rows(self, scene: Scene, point: SimulatedPoint, points: list[SimulatedPoint]) -> list[dict]:
        """The rows of one simulated grid point (``points``: all of them): by default its BASIC estimates."""
        rows = []
        for q in BASIC:
            value, err = point.estimate(q)
            if value is None:
                continue
            check_finite(f"ESMC {q} at point {point.planned.point.key}", value)
            rows.append(
                row(
                    scene,
                    point.planned.params,
                    "point",
                    "esmc",
                    q,
                    value,
                    err,
                    converged=point.converged,
                    **self.point_columns(point),
                )
            )
        return rows

    def esmc_rows(self, scene: Scene, points: list[SimulatedPoint]) -> list[dict]:
        """The rows of the simulated points, grid point by grid point."""
        return [r for p in points if p.planned.role == "grid" for r in self.esmc_point_rows(scene, p, points)]

    # ----------------------------------------------------------- figure
    def shown(self, row: dict) -> bool:
        """Whether an ESMC row of this quantity is drawn (all, by default)."""
        return True

    def x_label(self, scene: Scene) -> str:
        return axis_label(scene.plot.x)

    def y_label(self, scene: Scene) -> str:
        return self.label or self.name

    #: ``draw(ax, result)``, a quantity's own drawing of a :class:`~kinmix.scenes.plan.StudyResult` on a matplotlib
    #: axis; ``None``: the figure's theory lines and ESMC symbols against ``plot.x``, one series per curve
    #: (:func:`kinmix.plot.figures.draw_grid`)
    draw: ClassVar[Callable[..., None] | None] = None


__all__ = ["Quantity"]
