"""The tasks a sweep splits a point into, and what each gives back.

A point with a fixed run length is one :class:`ReplicaTask` per (shear rate,
replica): each runs :meth:`Simulator.run_replica <kinmix.esmc.Simulator.run_replica>`
alone and gives a :class:`ReplicaDone`.  A point with a target error is one
:class:`WholeRunTask`, since its rounds need every replica's samples: it runs
:meth:`Simulator.run <kinmix.esmc.Simulator.run>` and gives a :class:`WholeRunDone`.
Each task knows the store file it is kept in, and each output its arrays in
that file (one ``.npz``).

Importing this module imports no numba; running a task does.
"""

from __future__ import annotations

import json
import time
from typing import TYPE_CHECKING, Union

import attrs
import numpy as np

from kinmix.outputs import plain, record_text

if TYPE_CHECKING:
    from kinmix.esmc import Simulator
    from kinmix.esmc.config import ResolvedRun
    from kinmix.esmc.replica import ReplicaOutcome  # numba: read back only when a stored outcome is loaded


@attrs.frozen
class ReplicaTask:
    """Replica ``replica`` of a point at its shear rate number ``rate_index``."""

    rate_index: int
    replica: int

    @property
    def file_name(self) -> str:
        return f"a{self.rate_index}_r{self.replica}.npz"

    @property
    def label(self) -> str:
        return f"a{self.rate_index}_r{self.replica}"

    def run(self, sim: Simulator, config: ResolvedRun, started: float) -> ReplicaDone:
        """Run the replica; the wall time counts from ``started`` (``time.perf_counter()``)."""
        outcome = sim.run_replica(config, self.rate_index, self.replica)
        return ReplicaDone(task=self, outcome=outcome, wall_time_s=time.perf_counter() - started)

    def from_arrays(self, arrays) -> ReplicaDone:
        from kinmix.esmc.replica import ReplicaOutcome  # numba: read back only when a stored outcome is loaded

        return ReplicaDone(
            task=self, outcome=ReplicaOutcome.from_arrays(arrays), wall_time_s=float(arrays["wall_time_s"])
        )


@attrs.frozen
class WholeRunTask:
    """Every replica of a point, in one worker (a point with a target error)."""

    @property
    def file_name(self) -> str:
        return "run.npz"

    @property
    def label(self) -> str:
        return "run"

    def run(self, sim: Simulator, config: ResolvedRun, started: float) -> WholeRunDone:
        """Run the whole point; the wall time counts from ``started`` (``time.perf_counter()``)."""
        record = plain(sim.run(config).as_dict())
        return WholeRunDone(task=self, record=record, wall_time_s=time.perf_counter() - started)

    def from_arrays(self, arrays) -> WholeRunDone:
        record = json.loads(bytes(arrays["result"]).decode())
        return WholeRunDone(task=self, record=record, wall_time_s=float(arrays["wall_time_s"]))


Task = Union[ReplicaTask, WholeRunTask]


@attrs.frozen(eq=False)
class ReplicaDone:
    """A finished :class:`ReplicaTask`: the replica's outcome and the task's wall time."""

    task: ReplicaTask
    outcome: ReplicaOutcome
    wall_time_s: float

    def as_arrays(self) -> dict:
        return {**self.outcome.as_arrays(), "wall_time_s": np.array(self.wall_time_s)}

    def describes(self, config: ResolvedRun) -> bool:
        """Whether the outcome is the task's replica at the task's shear rate of ``config`` (resolved)."""
        return (
            self.outcome.index == self.task.replica and self.outcome.astar == config.shear_rates[self.task.rate_index]
        )


@attrs.frozen(eq=False)
class WholeRunDone:
    """A finished :class:`WholeRunTask`: the result (``SimulationResult.as_dict()``, JSON types), the wall time."""

    task: WholeRunTask
    record: dict
    wall_time_s: float

    def as_arrays(self) -> dict:
        return {
            "result": np.frombuffer(record_text(self.record).encode(), dtype=np.uint8),
            "wall_time_s": np.array(self.wall_time_s),
        }

    def describes(self, config: ResolvedRun) -> bool:
        return True


TaskOutput = Union[ReplicaDone, WholeRunDone]


def tasks_of(config: ResolvedRun) -> list[Task]:
    """The tasks of a point with the resolved ``config``, in the order their outputs are combined."""
    if config.target_error is not None:
        return [WholeRunTask()]
    return [ReplicaTask(rate_index, r) for rate_index in range(len(config.shear_rates)) for r in range(config.replicas)]


__all__ = ["ReplicaTask", "WholeRunTask", "Task", "ReplicaDone", "WholeRunDone", "TaskOutput", "tasks_of"]
