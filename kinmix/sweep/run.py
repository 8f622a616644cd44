"""Sweeps: many parameter points, each run as independent tasks, kept in a store as they finish.

A :class:`Point` is one simulation: a :class:`~kinmix.theory.mixture.Mixture`, its
plugins' names and a :class:`~kinmix.esmc.RunConfig`.  :func:`run_sweep` splits
every point into tasks (:mod:`kinmix.sweep.tasks`: one per shear rate and replica, or
the whole run for a point with a target error), runs them on an executor, keeps
each finished task at once in the :class:`~kinmix.sweep.store.Store` and combines a
point's tasks into its result as soon as the last one is in.

A sweep killed at any instant and started again recomputes none of its
finished tasks.  Replica ``r`` at shear rate number ``a`` draws from
``SeedSequence(seed, spawn_key=(r, a))`` and the outcomes are combined in
``(a, r)`` order, so a result is bitwise the same whatever the executor, the
number of workers, or how often the sweep was interrupted; it equals
``Simulator(...).run(RunConfig(...))`` for the same point (all but
``wall_time_s``, which here is the sum of the tasks' wall times).

Importing this module imports no numba; running a task does.
"""

from __future__ import annotations

import numbers
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from pathlib import Path
from typing import TYPE_CHECKING

import attrs

from kinmix import registry
from kinmix.errors import Interrupted, ParameterError, SimulationError, UnknownPluginError
from kinmix.esmc.config import ResolvedRun, RunConfig
from kinmix.esmc.identity import DEFINITION, RunIdentity
from kinmix.outputs import plain, record_text
from kinmix.sweep.store import STORE_FORMAT, Store, StoredResult
from kinmix.sweep.tasks import ReplicaDone, Task, TaskOutput, WholeRunDone, tasks_of
from kinmix.theory.mixture import Mixture

if TYPE_CHECKING:
    from kinmix.esmc import Simulator  # numba: only a task that runs needs the simulator

MIXTURE_FIELDS = (*Mixture.parameter_names(), "dim")
#: the keys of a mixture of more than two species in a point's definition (``Point.as_dict``)
SPECIES_FIELDS = ("species", "alpha", "phi", "dim")


# ----------------------------------------------------------------- the point
def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _to_mixture(value) -> Mixture:
    """A Mixture, or a dict of its keyword arguments (plain numbers), as a single Mixture."""
    if isinstance(value, Mixture):
        if value.shape != ():
            raise ParameterError("mixture", f"array of shape {value.shape}", "a single mixture (scalar parameters)")
        return value
    if not isinstance(value, dict):
        raise ParameterError("mixture", value, "a Mixture or a dict of its keyword arguments")
    value = plain(value)
    if "species" in value:
        return _species_mixture(value)
    unknown = sorted(k for k in value if k not in MIXTURE_FIELDS)
    if unknown:
        raise ParameterError("mixture", ", ".join(unknown), "Mixture parameters: " + ", ".join(MIXTURE_FIELDS))
    missing = [k for k in MIXTURE_FIELDS[:-1] if k not in value]
    if missing:
        raise ParameterError(
            missing[0],
            None,
            "given (a point's mixture needs " + ", ".join(MIXTURE_FIELDS[:-1]) + "; dim defaults to 3)",
        )
    for k, v in value.items():
        if not _is_number(v):
            raise ParameterError(k, v, "a single number")
    return Mixture(**{k: (v if k == "dim" else float(v)) for k, v in value.items()})


def _species_mixture(value: dict) -> Mixture:
    """The mixture of ``{"species": [{"x", "m", "sigma"}, ...], "alpha": [[...]], "phi", "dim"}``."""
    unknown = sorted(k for k in value if k not in SPECIES_FIELDS)
    if unknown:
        raise ParameterError("mixture", ", ".join(unknown), "with species: " + ", ".join(SPECIES_FIELDS))
    species = value["species"]
    if not isinstance(species, list) or not all(isinstance(s, dict) and set(s) == {"x", "m", "sigma"} for s in species):
        raise ParameterError("mixture.species", species, "a list of {x, m, sigma}")
    for k in ("alpha", "phi"):
        if k not in value:
            raise ParameterError(f"mixture.{k}", None, "given with species")
    mixture = Mixture.from_species(
        [(s["x"], s["m"], s["sigma"]) for s in species], phi=value["phi"], alpha=value["alpha"], dim=value.get("dim", 3)
    )
    if mixture.shape != ():
        raise ParameterError("mixture", f"array of shape {mixture.shape}", "a single mixture (scalar parameters)")
    return mixture


def _to_config(value) -> RunConfig:
    """A RunConfig, or a dict of its keyword arguments, with ``workers = 1`` (it never changes a result)."""
    if isinstance(value, RunConfig):
        return value if value.workers == 1 else attrs.evolve(value, workers=1)
    if not isinstance(value, dict):
        raise ParameterError("config", value, "a RunConfig or a dict of its keyword arguments")
    settings = {str(k): plain(v) for k, v in value.items() if k != "workers"}
    try:
        return RunConfig(**settings)
    except TypeError:
        fields = [f.name for f in attrs.fields(RunConfig) if f.name != "workers"]
        unknown = sorted(k for k in settings if k not in fields)
        raise ParameterError(
            "config", ", ".join(unknown) or repr(settings), "RunConfig settings: " + ", ".join(fields)
        ) from None


def _to_theories(value) -> tuple:
    return (value,) if isinstance(value, str) else tuple(value)


def _name_or_none(instance, attribute, value) -> None:
    if value is not None and not isinstance(value, str):
        raise ParameterError(attribute.name, value, "a registered pair correlation name or None")


def _name(instance, attribute, value) -> None:
    if not isinstance(value, str):
        raise ParameterError(attribute.name, value, "a registered thermostat name")


def _names(instance, attribute, value) -> None:
    for name in value:
        if not isinstance(name, str):
            raise ParameterError(attribute.name, name, "registered theory names")


@attrs.frozen(eq=False)
class Point:
    """One simulation of a sweep.

    Parameters
    ----------
    mixture : Mixture
        A single mixture of any number of species (a dict of ``Mixture`` keyword
        arguments ``x1, m1, m2, sigma1, sigma2, phi, alpha11, alpha22, alpha12, dim``
        is converted, and so is the ``{species, alpha, phi, dim}`` of :meth:`as_dict`
        for more than two species).
    chi : str or None
        Registered pair correlation (``None``: the dimension's default).
    thermostat : str
        Registered thermostat.
    config : RunConfig
        The run settings (a dict of ``RunConfig`` keyword arguments is converted);
        ``workers`` is set to 1: it never changes a result.
    theories : tuple of str
        Theories whose predictions are reported beside the measurement.

    A bad mixture or run setting raises :class:`~kinmix.errors.ParameterError`
    here; the plugins are checked when a sweep validates its points.
    """

    mixture: Mixture = attrs.field(converter=_to_mixture)
    chi: str | None = attrs.field(default=None, validator=_name_or_none)
    thermostat: str = attrs.field(default=registry.DEFAULT_THERMOSTAT, validator=_name)
    config: RunConfig = attrs.field(factory=RunConfig, converter=_to_config)
    theories: tuple[str, ...] = attrs.field(default=(), converter=_to_theories, validator=_names)

    @property
    def identity(self) -> RunIdentity:
        """What identifies the run (:class:`~kinmix.esmc.identity.RunIdentity`; the pair correlation resolved)."""
        chi = self.chi if self.chi is not None else registry.default_chi(self.mixture.dim)
        return RunIdentity(self.mixture, chi, self.thermostat, self.config, self.theories)

    @property
    def key(self) -> str:
        """Stable id, the point's folder in the store (:attr:`kinmix.esmc.identity.RunIdentity.key`)."""
        return self.identity.key

    def as_dict(self) -> dict:
        """The definition in plain JSON types; :meth:`from_dict` rebuilds it."""
        record = self.identity.record(DEFINITION)
        if "species" in record["mixture"]:
            record["mixture"] = {k: record["mixture"][k] for k in SPECIES_FIELDS}
        record["chi"] = self.chi  # as given (None: the dimension's default)
        return record

    @classmethod
    def from_dict(cls, definition: dict) -> Point:
        """The point :meth:`as_dict` describes (refused with :class:`ParameterError` if it is not one)."""
        try:
            return cls(**definition)
        except TypeError:
            raise ParameterError(
                "point", sorted(definition), "a dict of Point fields: mixture, chi, thermostat, config, theories"
            ) from None

    def __eq__(self, other) -> bool:
        return isinstance(other, Point) and self.as_dict() == other.as_dict()

    def __hash__(self) -> int:
        return hash(record_text(self.as_dict(), sort_keys=True))


def build(point: Point) -> tuple[Simulator, ResolvedRun]:
    """``(Simulator, ResolvedRun)`` of a point, validated."""
    from kinmix.esmc import Simulator  # numba: only a task that runs needs the simulator

    sim = Simulator(point.mixture, chi=point.chi, thermostat=point.thermostat, theories=point.theories)
    config = sim.resolve(point.config)
    sim.species_counts(config)
    sim.thermostat_step(config.protocol)
    return sim, config


def run_task(point: Point, task: Task) -> TaskOutput:
    """One task of a sweep (runs in a worker): its output, with the task's wall time."""
    started = time.perf_counter()
    sim, config = build(point)
    return task.run(sim, config, started)


# ------------------------------------------------------- a point in a sweep
@attrs.define(eq=False)
class _PointProgress:
    """A point's progress in this sweep: its tasks, the outputs in so far, its result once there."""

    index: int
    point: Point
    identity: RunIdentity
    key: str  # identity.key, computed once
    sim: Simulator
    config: ResolvedRun
    tasks: list
    outputs: dict = attrs.Factory(dict)  # task -> TaskOutput
    result: StoredResult | None = None

    def pending(self) -> list:
        if self.result is not None:
            return []
        return [t for t in self.tasks if t not in self.outputs]

    def done_count(self) -> int:
        return len(self.tasks) if self.result is not None else len(self.outputs)

    def load(self, store: Store) -> None:
        """Take the point's result, or else its finished tasks, from the store."""
        self.result = store.result(self.key)
        if self.result is not None:
            return
        for task, output in zip(self.tasks, store.outcomes(self.key, self.tasks)):
            if output is None:
                continue
            if not output.describes(self.config):
                raise ParameterError(
                    "store",
                    str(store.root),
                    f"a sweep store whose {self.key}/{task.file_name} is the task it is named for",
                )
            self.outputs[task] = output

    def combined(self) -> dict:
        """The point's result from its tasks' outputs (``SimulationResult.as_dict()``, JSON types)."""
        ordered = [self.outputs[t] for t in self.tasks]
        wall = float(sum(o.wall_time_s for o in ordered))
        if len(ordered) == 1 and isinstance(ordered[0], WholeRunDone):
            record = dict(ordered[0].record)
        else:
            outcomes = [o.outcome for o in ordered if isinstance(o, ReplicaDone)]
            record = plain(self.sim.estimate(self.config, outcomes, wall_time_s=wall).as_dict())
        record["wall_time_s"] = wall
        return record


def _validated(points) -> list[_PointProgress]:
    runs, seen = [], set()
    for i, p in enumerate(points):
        try:
            if isinstance(p, dict):
                p = Point.from_dict(p)
            elif not isinstance(p, Point):
                raise ParameterError("point", p, "a kinmix.sweep.run.Point")
            sim, config = build(p)
            identity = p.identity
        except UnknownPluginError as exc:
            raise UnknownPluginError(f"points[{i}].{exc.field.lstrip('-')}", exc.value, exc.allowed) from None
        except ParameterError as exc:
            raise ParameterError(f"points[{i}].{exc.field.lstrip('-')}", exc.value, exc.allowed) from None
        key = identity.key
        if key in seen:
            continue  # the same run asked for twice: run it once
        seen.add(key)
        runs.append(
            _PointProgress(index=i, point=p, identity=identity, key=key, sim=sim, config=config, tasks=tasks_of(config))
        )
    return runs


class _Recorder:
    """Keeps finished tasks in the store and finishes points as their last task arrives."""

    def __init__(self, runs: list[_PointProgress], store: Store, progress):
        self.runs = runs
        self.store = store
        self.progress = progress
        self.total = sum(len(r.tasks) for r in runs)
        self.done = sum(r.done_count() for r in runs)

    def report(self) -> None:
        if self.progress is not None:
            self.progress(self.done, self.total)

    def record(self, run: _PointProgress, output: TaskOutput) -> None:
        self.store.save_outcome(run.key, output)
        run.outputs[output.task] = output
        self.done += 1
        if not run.pending():
            self.finish(run)
        self.report()

    def finish(self, run: _PointProgress) -> None:
        run.result = self.store.save_result(run.key, run.combined())
        run.outputs = {}

    def stopped(self) -> Interrupted:
        return Interrupted(
            f"stopped on request; {self.done} of {self.total} tasks are stored in {self.store.root}, "
            "run the same sweep again to continue"
        )


# ----------------------------------------------------------------- running
def run_sweep(
    points, store, executor: Executor | None = None, progress=None, *, should_stop=None
) -> dict[str, StoredResult]:
    """Run every point's tasks, storing each as it completes; return every point's result.

    Parameters
    ----------
    points : iterable of Point
        Validated all up front: a bad point fails before any simulation runs.
        A point given twice (same key) runs once.  Dicts of :meth:`Point.as_dict`
        are accepted.
    store : path or Store
        Folder of finished tasks and results (created if missing).  Tasks and
        points already there are not recomputed; a stored ``point.json`` that does
        not describe its point is refused (:class:`~kinmix.errors.ParameterError`).
    executor : concurrent.futures.Executor or None
        Where the tasks run: any executor (a process pool, a thread pool,
        ``distributed.Client.get_executor()``, or :func:`kinmix.sweep.executors.executor`'s);
        ``None`` runs them one after the other in this process.  It is not shut down.
    progress : callable, optional
        ``progress(done_tasks, total_tasks)``, at the start and after every task.
    should_stop : callable, optional
        Polled after every task and twice a second; when true, pending tasks are
        cancelled and :class:`~kinmix.errors.Interrupted` raised.
        ``KeyboardInterrupt`` does the same and propagates as itself.  The first
        failed task cancels the others and propagates its exception.  Stored
        tasks stay; running the same sweep again continues it.

    Returns
    -------
    dict
        ``{point.key: StoredResult}`` for every point, in the order given: the
        point's ``SimulationResult.as_dict()`` read back from the store, whose
        ``wall_time_s`` is the sum of the point's task wall times.  ``converged``
        and ``warnings`` say whether each estimate can be trusted, exactly as for
        a whole run (:meth:`Simulator.estimate <kinmix.esmc.Simulator.estimate>` makes both).
    """
    runs = _validated(points)
    store = store if isinstance(store, Store) else Store(store)
    for run in runs:  # every point.json checked before any is written
        store.check_point(run.key, run.identity.store_record())
    for run in runs:
        store.save_point(run.key, run.point.as_dict(), run.identity.store_record())
    for run in runs:
        run.load(store)
    recorder = _Recorder(runs, store, progress)
    for run in runs:
        if run.result is None and not run.pending():
            recorder.finish(run)
    jobs = [(run, task) for run in runs for task in run.pending()]
    recorder.report()
    if jobs:
        _collect(jobs, executor, recorder, should_stop)
    results = {}
    for run in runs:
        if run.result is None:  # every task stored, yet no result: the store was changed under the sweep
            raise SimulationError(f"point {run.key} has all its tasks but no result in {store}")
        results[run.key] = run.result
    return results


class _InProcess(Executor):
    """Runs each task inside ``submit``, in this process (``KeyboardInterrupt`` propagates from there)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # the task's failure, delivered through its future like any executor's
            future.set_exception(exc)
        return future


def _note(exc: BaseException, run: _PointProgress, task: Task) -> None:
    exc.add_note(f"in sweep task {run.key} {task.label} (point {run.index})")


#: seconds between two polls of ``should_stop`` while no task finishes
_POLL_S = 0.5


def _collect(jobs: list, executor: Executor | None, recorder: _Recorder, should_stop) -> None:
    """Submit the tasks, record each as it completes, stop on request or on the first failure.

    In this process (``executor=None``) one task is in flight at a time, so each
    is stored before the next starts; any other executor gets them all at once.
    """
    here = executor is None
    submit_to: Executor = _InProcess() if executor is None else executor
    window = 1 if here else len(jobs)
    queue = deque(enumerate(jobs))
    running: dict = {}  # future -> (submission order, point, task)
    try:
        while queue or running:
            while queue and len(running) < window:
                order, (run, task) = queue.popleft()
                running[submit_to.submit(run_task, run.point, task)] = (order, run, task)
            done, _ = wait(
                list(running), timeout=_POLL_S if should_stop is not None else None, return_when=FIRST_COMPLETED
            )
            for future in sorted(done, key=lambda f: running[f][0]):
                _, run, task = running.pop(future)
                try:
                    output = future.result()
                except BrokenExecutor as exc:
                    raise SimulationError(
                        f"a sweep worker process died ({exc}); {recorder.done} of "
                        f"{recorder.total} tasks are stored in {recorder.store.root}"
                    ) from None
                except Exception as exc:
                    _note(exc, run, task)
                    raise
                recorder.record(run, output)
            if should_stop is not None and should_stop():
                raise recorder.stopped()
    except BaseException:
        for future in running:
            future.cancel()
        raise


def count_stored(store) -> tuple[int, int]:
    """``(tasks_done, points_done)`` found in a store folder (:meth:`Store.count <kinmix.sweep.store.Store.count>`)."""
    return (0, 0) if Path(store).is_file() else Store(store).count()


__all__ = ["Point", "run_sweep", "run_task", "count_stored", "build", "MIXTURE_FIELDS", "STORE_FORMAT"]
