"""The runs a scene plans and what they give: a quantity's :class:`PlannedRun`, the sweep's
:class:`PlannedPoint`, a :class:`SimulatedPoint` with its estimates, and the :class:`StudyResult` of a scene run.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import attrs

from kinmix.scenes.point import GridPoint, grid_point
from kinmix.scenes.rows import StudyFailed, columns
from kinmix.scenes.scene import Scene

if TYPE_CHECKING:
    from kinmix.sweep.run import Point


@attrs.frozen
class PlannedRun:
    """An ESMC run a quantity needs: at which parameters, what for, from which shear rate, how many replicas.

    ``params`` is the row's parameter set (:func:`kinmix.scenes.rows.parameters` of a grid point); a dict of
    the same keys is made a :class:`~kinmix.scenes.point.GridPoint`.
    """

    params: GridPoint = attrs.field(converter=grid_point)  # the row's parameter columns
    role: str  # "grid" (a grid point of the scene) or what else the run is for, e.g. "reference"
    a0: float | None  # the initial shear rate of a transient run; None: the scene's shear rates
    replicas: int


@attrs.frozen(eq=False)
class SimulatedPoint:
    """A planned point and what its run gave: the estimates of :data:`~kinmix.scenes.rows.BASIC`, its flag."""

    planned: PlannedPoint
    estimates: dict  # {field: (value, err)}, None where the run gave none
    converged: bool
    store: Path

    def estimate(self, field: str) -> tuple:
        """``(value, err)`` of ``field`` (each ``None`` if the run gave none)."""
        return self.estimates.get(field, (None, None))

    def tables(self) -> list:
        """The sample tables (``kinmix.esmc.replica.COLUMNS``) of the point's replicas, from the store."""
        return stored_tables(self.store, self.planned.point.key, self.planned.replicas)


@attrs.frozen
class PlannedPoint:
    """A simulated point of the scene: the sweep's point and what it stands for."""

    point: Point
    params: GridPoint = attrs.field(converter=grid_point)  # the row's parameter columns
    role: str  # "grid", or what the quantity needs it for (e.g. "reference": the elastic run of eta_c_ratio)
    a0: float | None  # the initial shear rate (transient series)
    seed: int
    replicas: int


@attrs.define(eq=False)
class StudyResult:
    """What a scene run produced: rows, each simulated point's provenance, timings."""

    scene: Scene
    rows: list
    points: list
    timings: dict
    simulated: bool
    store: str | None = None

    @property
    def columns(self) -> tuple:
        """The CSV's columns: :func:`kinmix.scenes.rows.columns` and the quantity's own."""
        return columns(self.scene) + self.scene.quantity.columns

    @property
    def unconverged(self) -> list:
        """The provenance of every simulated point whose result is not converged."""
        return [p for p in self.points if not p.get("converged", True)]

    def select(self, **where) -> list:
        """Rows whose fields equal every ``where`` item."""
        return [r for r in self.rows if all(r.get(k) == v for k, v in where.items())]


def stored_tables(store, key: str, replicas: int, shear_rate_index: int = 0) -> list:
    """The sample tables (``kinmix.esmc.replica.COLUMNS``) of a finished point's replicas, from the store."""
    # the sweep layer loads only when a scene simulates (a theory-only scene run never imports it)
    from kinmix.sweep.store import Store
    from kinmix.sweep.tasks import ReplicaTask

    tasks = [ReplicaTask(shear_rate_index, r) for r in range(replicas)]
    tables = []
    for task, done in zip(tasks, Store(store).outcomes(key, tasks)):
        if done is None:
            raise StudyFailed(
                f"the sample series of point {key} replica {task.replica} is not in the store {store}; "
                f"delete {Path(store) / key} and run again"
            )
        tables.append(done.outcome.samples)
    return tables
