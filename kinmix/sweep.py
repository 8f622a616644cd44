"""Sweeps: many parameter points, each run as independent single-replica tasks.

A :class:`Point` is one simulation (a mixture, its plugins and its run
settings).  :func:`run_sweep` splits every point into tasks
``(point, shear_rate_index, replica_index)``, runs them on local processes or on
a Dask cluster, stores each finished task at once and combines a point's tasks
into its result as soon as the last one is in.

The store is a directory::

    STORE/<key>/point.json      the point's definition (written before any task runs)
    STORE/<key>/a<A>_r<R>.npz   one finished task (shear rate A, replica R)
    STORE/<key>/result.json     the point's SimulationResult.as_dict(), once all tasks are in
                                (with ``converged`` and ``warnings``; one written without them
                                is estimated again from the stored tasks)

Every file is written atomically (temporary file, fsync, rename), so a sweep
killed at any instant and started again recomputes none of its finished tasks.
Replica ``r`` draws from child ``r`` of ``SeedSequence(seed)`` and the outcomes
are combined in ``(a, r)`` order, so a result is bitwise the same whatever the
number of workers, the scheduler, or how often the sweep was interrupted; it
equals ``Simulator(...).run(RunConfig(...))`` for the same point (all but
``wall_time_s``, which here is the sum of the tasks' wall times).
"""

from __future__ import annotations

import hashlib
import io
import json
import multiprocessing
import numbers
import os
import signal
import time
import warnings
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING

import attrs
import numpy as np

from .errors import Interrupted, ParameterError, SimulationError, UnknownPluginError

if TYPE_CHECKING:
    from .esmc import RunConfig, Simulator

MIXTURE_FIELDS = ("x1", "m1", "m2", "sigma1", "sigma2", "phi", "alpha11", "alpha22", "alpha12", "dim")
_INT_CONFIG = ("particles", "replicas", "seed")
_FLOAT_CONFIG = ("collisions_per_particle", "warmup", "time_step", "sample_every")
STORE_FORMAT = 1
#: seconds to wait for a Dask scheduler to answer
CONNECT_TIMEOUT = 10.0


# ----------------------------------------------------------------- the point
def _plain(value):
    """numpy scalars and arrays as Python numbers and lists (bools and strings untouched)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _mixture_dict(value) -> dict:
    if hasattr(value, "parameter_names") and hasattr(value, "dim"):  # a Mixture
        value = {name: getattr(value, name) for name in (*value.parameter_names(), "dim")}
    if not isinstance(value, dict):
        return value  # refused by validate()
    out = {}
    for k, v in value.items():
        v = _plain(v)
        if _is_number(v) and k != "dim":
            v = float(v)
        elif _is_number(v) and float(v).is_integer():
            v = int(v)
        out[str(k)] = v
    return out


def _config_dict(value) -> dict:
    if attrs.has(type(value)):  # a RunConfig
        value = attrs.asdict(value)
    if not isinstance(value, dict):
        return value  # refused by validate()
    return {str(k): _plain(v) for k, v in value.items() if k != "workers"}


def _theories(value) -> tuple:
    if isinstance(value, str):
        return (value,)
    return tuple(value)


@attrs.frozen(hash=False)
class Point:
    """One simulation of a sweep.

    Parameters
    ----------
    mixture : dict
        ``Mixture(**mixture)`` keyword arguments: ``x1, m1, m2, sigma1, sigma2,
        phi, alpha11, alpha22, alpha12, dim`` (plain numbers; a ``Mixture`` is
        accepted and converted).
    chi : str or None
        Registered pair correlation (``None``: the dimension's default).
    thermostat : str
        Registered thermostat.
    config : dict
        ``RunConfig(**config)`` keyword arguments (``workers`` is dropped: it
        never changes a result).
    theories : tuple of str
        Theories whose predictions are reported beside the measurement.
    """

    mixture: dict = attrs.field(converter=_mixture_dict)
    chi: str | None = None
    thermostat: str = "gaussian"
    config: dict = attrs.field(factory=dict, converter=_config_dict)
    theories: tuple = attrs.field(default=(), converter=_theories)

    def canonical(self) -> dict:
        """What identifies the run: defaults filled in, numbers normalised, kinmix major.minor.

        Raises :class:`~kinmix.errors.ParameterError` for a point that cannot be run.
        """
        from . import __version__, registry

        _check_fields(self)
        from .esmc.config import RunConfig

        try:
            config = RunConfig(**self.config)
        except TypeError:
            raise _unknown_config(self.config) from None
        settings = attrs.asdict(config)
        settings.pop("workers")
        for key in ("shear_rates", "lengths", "weissenberg"):
            if settings[key] is not None:
                settings[key] = [float(a) for a in settings[key]]
        for name in _INT_CONFIG:
            settings[name] = int(settings[name])
        for name in _FLOAT_CONFIG:
            settings[name] = float(settings[name])
        mixture = {k: float(self.mixture[k]) for k in MIXTURE_FIELDS[:-1]}
        mixture["dim"] = dim = int(self.mixture.get("dim", 3))
        chi = self.chi if self.chi is not None else registry.default_chi(dim)
        return {
            "kinmix": ".".join(__version__.split(".")[:2]),
            "mixture": mixture,
            "chi": chi,
            "thermostat": self.thermostat,
            "config": settings,
            "theories": list(self.theories),
        }

    @property
    def key(self) -> str:
        """Stable id: the first 16 hex digits of the sha256 of :meth:`canonical` as sorted JSON."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def as_dict(self) -> dict:
        """The definition as given (plain JSON types); ``Point(**d)`` rebuilds it."""
        return {
            "mixture": dict(self.mixture),
            "chi": self.chi,
            "thermostat": self.thermostat,
            "config": dict(self.config),
            "theories": list(self.theories),
        }

    def __hash__(self):
        return hash(json.dumps(self.as_dict(), sort_keys=True, default=repr))


def _unknown_config(config: dict) -> ParameterError:
    fields = [f.name for f in attrs.fields(_run_config_class()) if f.name != "workers"]
    unknown = sorted(k for k in config if k not in fields)
    return ParameterError("config", ", ".join(unknown) or repr(config), "RunConfig settings: " + ", ".join(fields))


def _run_config_class():
    from .esmc.config import RunConfig

    return RunConfig


def _check_fields(point: Point) -> None:
    if not isinstance(point.mixture, dict):
        raise ParameterError("mixture", point.mixture, "a dict of Mixture keyword arguments")
    if not isinstance(point.config, dict):
        raise ParameterError("config", point.config, "a dict of RunConfig keyword arguments")
    unknown = sorted(k for k in point.mixture if k not in MIXTURE_FIELDS)
    if unknown:
        raise ParameterError("mixture", ", ".join(unknown), "Mixture parameters: " + ", ".join(MIXTURE_FIELDS))
    missing = [k for k in MIXTURE_FIELDS[:-1] if k not in point.mixture]
    if missing:
        raise ParameterError(
            missing[0],
            None,
            "given (a point's mixture needs " + ", ".join(MIXTURE_FIELDS[:-1]) + "; dim defaults to 3)",
        )
    for k, v in point.mixture.items():
        if not _is_number(v):
            raise ParameterError(k, v, "a single number")
    if point.chi is not None and not isinstance(point.chi, str):
        raise ParameterError("chi", point.chi, "a registered pair correlation name or None")
    if not isinstance(point.thermostat, str):
        raise ParameterError("thermostat", point.thermostat, "a registered thermostat name")
    for t in point.theories:
        if not isinstance(t, str):
            raise ParameterError("theories", t, "registered theory names")


def build(point: Point):
    """``(Simulator, RunConfig)`` of a point, validated (workers = 1)."""
    from .esmc import RunConfig, Simulator
    from .mixture import Mixture

    _check_fields(point)
    mixture = Mixture(**point.mixture)
    try:
        config = RunConfig(**point.config, workers=1)
    except TypeError:
        raise _unknown_config(point.config) from None
    sim = Simulator(mixture, chi=point.chi, thermostat=point.thermostat, theories=point.theories)
    config = sim.resolve(config)
    config.species_counts(float(mixture.x1))
    sim.thermostat_weights(config.protocol)
    return sim, config


#: the task of a point with a target error: the whole run, in one worker
WHOLE_RUN = (-1, -1)


def run_task(point: Point, shear_rate_index: int, replica_index: int) -> dict:
    """One task of a sweep (runs in a worker): the replica's outcome arrays and ``wall_time_s``.

    :data:`WHOLE_RUN` runs the whole point (a point with a target error, whose
    rounds need every replica): its arrays are the result as JSON bytes.
    """
    start = time.perf_counter()
    sim, config = build(point)
    if (shear_rate_index, replica_index) == WHOLE_RUN:
        result = _plain(sim.run(config).as_dict())
        arrays = {"result": np.frombuffer(json.dumps(result).encode(), dtype=np.uint8)}
    else:
        arrays = sim.run_replica(config, shear_rate_index, replica_index).as_arrays()
    arrays["wall_time_s"] = np.array(time.perf_counter() - start)
    return arrays


# ----------------------------------------------------------------- the store
def _task_name(a: int, r: int) -> str:
    return "run.npz" if (a, r) == WHOLE_RUN else f"a{a}_r{r}.npz"


def count_stored(store) -> tuple[int, int]:
    """``(tasks_done, points_done)`` found in a store directory."""
    store = Path(store)
    if not store.is_dir():
        return 0, 0
    tasks = points = 0
    for d in store.iterdir():
        if d.is_dir():
            tasks += sum(1 for _ in d.glob("a*_r*.npz"))
            points += (d / "result.json").is_file()
    return tasks, points


def _write_json(path: Path, obj) -> str:
    from .outputs import atomic_write_bytes

    text = json.dumps(obj, indent=1)
    atomic_write_bytes(path, (text + "\n").encode())
    return text


@attrs.define(eq=False)
class _Plan:
    """A point's progress in this sweep."""

    index: int
    point: Point
    key: str
    canonical: dict
    sim: Simulator
    config: RunConfig
    directory: Path
    arrays: dict = attrs.Factory(dict)  # (a, r) -> outcome arrays
    result: dict | None = None

    @property
    def tasks(self) -> list:
        if self.config.target_error is not None:
            return [WHOLE_RUN]  # the rounds to a target error need every replica's samples
        return [(a, r) for a in range(len(self.config.shear_rates)) for r in range(self.config.replicas)]

    def pending(self) -> list:
        if self.result is not None:
            return []
        return [t for t in self.tasks if t not in self.arrays]

    def done_count(self) -> int:
        return len(self.tasks) if self.result is not None else len(self.arrays)


def _validate(points) -> list[_Plan]:
    plans, seen = [], set()
    for i, p in enumerate(points):
        try:
            if isinstance(p, dict):
                try:
                    p = Point(**p)
                except TypeError:
                    raise ParameterError(
                        "point", sorted(p), "a dict of Point fields: mixture, chi, thermostat, config, theories"
                    ) from None
            elif not isinstance(p, Point):
                raise ParameterError("point", p, "a kinmix.sweep.Point")
            sim, config = build(p)
            canonical = p.canonical()
            key = p.key
        except UnknownPluginError as exc:
            raise UnknownPluginError(f"points[{i}].{exc.field.lstrip('-')}", exc.value, exc.available) from None
        except ParameterError as exc:
            raise ParameterError(f"points[{i}].{exc.field.lstrip('-')}", exc.value, exc.allowed) from None
        if key in seen:
            continue  # the same run asked for twice: run it once
        seen.add(key)
        plans.append(_Plan(index=i, point=p, key=key, canonical=canonical, sim=sim, config=config, directory=Path()))
    return plans


def _open_store(store, plans: list[_Plan]) -> None:
    """Check every stored point.json against its point, then write the missing ones."""
    store = Path(store)
    if store.exists() and not store.is_dir():
        raise ParameterError("store", str(store), "a directory (it is a file)")
    for plan in plans:
        plan.directory = store / plan.key
        path = plan.directory / "point.json"
        if not path.exists():
            continue
        try:
            saved = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ParameterError(
                "store",
                str(store),
                f"a sweep store whose {plan.key}/point.json is readable ({type(exc).__name__}: {exc})",
            ) from None
        if not isinstance(saved, dict) or saved.get("canonical") != plan.canonical or saved.get("key") != plan.key:
            theirs = saved.get("canonical", {}) if isinstance(saved, dict) else {}
            differ = sorted(k for k in set(plan.canonical) | set(theirs) if plan.canonical.get(k) != theirs.get(k))
            raise ParameterError(
                "store",
                str(store),
                f"a sweep store whose {plan.key}/point.json describes the "
                f"point asked for (differs: {', '.join(differ) or 'key'})",
            )
    for plan in plans:
        path = plan.directory / "point.json"
        if not path.exists():
            plan.directory.mkdir(parents=True, exist_ok=True)
            _write_json(
                path,
                {"format": STORE_FORMAT, "key": plan.key, "point": plan.point.as_dict(), "canonical": plan.canonical},
            )


def _load_stored(plan: _Plan) -> None:
    result_path = plan.directory / "result.json"
    if result_path.is_file():
        try:
            result = json.loads(result_path.read_text())
        except (OSError, ValueError) as exc:
            warnings.warn(f"{result_path}: unreadable ({exc}); estimating it again", stacklevel=3)
        else:
            if isinstance(result, dict) and "converged" in result:
                plan.result = result
                return
            # written before results carried their convergence flag: estimate it again
            # from the stored tasks (no task runs again)
    for a, r in plan.tasks:
        path = plan.directory / _task_name(a, r)
        if not path.is_file():
            continue
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
            if (a, r) == WHOLE_RUN:
                ok = "result" in arrays and "wall_time_s" in arrays
            else:
                ok = (
                    float(arrays["astar"]) == plan.config.shear_rates[a]
                    and int(arrays["index"]) == r
                    and "samples" in arrays
                    and "wall_time_s" in arrays
                )
        except Exception as exc:  # noqa: BLE001 - a damaged task file is recomputed, never trusted
            warnings.warn(f"{path}: unreadable ({exc}); running the task again", stacklevel=3)
            continue
        if not ok:
            raise ParameterError(
                "store",
                str(plan.directory.parent),
                f"a sweep store whose {plan.key}/{path.name} is the task it is named for",
            )
        plan.arrays[(a, r)] = arrays


class _Recorder:
    """Stores finished tasks and finishes points as their last task arrives."""

    def __init__(self, plans, progress):
        self.plans = plans
        self.progress = progress
        self.total = sum(len(p.tasks) for p in plans)
        self.done = sum(p.done_count() for p in plans)

    def report(self):
        if self.progress is not None:
            self.progress(self.done, self.total)

    def record(self, plan: _Plan, a: int, r: int, arrays: dict) -> None:
        from .outputs import atomic_write_bytes

        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        atomic_write_bytes(plan.directory / _task_name(a, r), buffer.getvalue())
        plan.arrays[(a, r)] = arrays
        self.done += 1
        if not plan.pending():
            self.finish(plan)
        self.report()

    @staticmethod
    def finish(plan: _Plan) -> None:
        from .esmc.replica import ReplicaOutcome

        ordered = [plan.arrays[t] for t in plan.tasks]
        wall = float(sum(float(x["wall_time_s"]) for x in ordered))
        if plan.tasks == [WHOLE_RUN]:
            out = json.loads(bytes(ordered[0]["result"]).decode())
        else:
            outcomes = [ReplicaOutcome.from_arrays(x) for x in ordered]
            out = _plain(plan.sim.estimate(plan.config, outcomes, wall_time_s=wall).as_dict())
        out["wall_time_s"] = wall
        plan.result = json.loads(_write_json(plan.directory / "result.json", out))
        plan.arrays = {}


# ----------------------------------------------------------------- running
def run_sweep(
    points,
    store,
    scheduler=None,
    workers=None,
    progress=None,
    *,
    should_stop=None,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> dict[str, dict]:
    """Run every point's tasks, storing each as it completes; return every point's result.

    Parameters
    ----------
    points : iterable of Point
        Validated all up front: a bad point fails before any simulation runs.
        A point given twice (same key) runs once.
    store : path
        Directory of finished tasks and results (created if missing).  Tasks and
        points already there are not recomputed; a stored ``point.json`` that does
        not describe its point is refused (:class:`~kinmix.errors.ParameterError`).
    scheduler : str, distributed.Client or None
        ``None``: local processes.  ``"tcp://HOST:PORT"``: a Dask distributed
        scheduler (needs ``kinmix[dask]`` here and kinmix on every worker); an
        existing ``distributed.Client`` is used as is and left open.
    workers : int, optional
        Local processes (default ``os.cpu_count()``); ``1`` runs in this process.
        Ignored with a scheduler.
    progress : callable, optional
        ``progress(done_tasks, total_tasks)``, at the start and after every task.
    should_stop : callable, optional
        Polled after every task (and twice a second with local processes); when
        true, pending tasks are cancelled and :class:`~kinmix.errors.Interrupted`
        raised.  ``KeyboardInterrupt`` does the same and propagates as itself.
        Stored tasks stay; running the same sweep again continues it.

    Returns
    -------
    dict
        ``{point.key: SimulationResult.as_dict()}`` (JSON types) for every point, in
        the order given; ``wall_time_s`` is the sum of the point's task wall times.
        ``converged`` and ``warnings`` say whether each point's estimate can be
        trusted, exactly as for a whole run (:meth:`Simulator.estimate` makes both).
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ParameterError("workers", workers, "an integer >= 1 (or None for every CPU)")
    if scheduler is not None and not (
        isinstance(scheduler, str)
        and ":" in scheduler
        or not isinstance(scheduler, str)
        and hasattr(scheduler, "submit")
    ):
        raise ParameterError(
            "scheduler", scheduler, "a Dask scheduler address tcp://HOST:PORT, a distributed.Client, or None"
        )
    plans = _validate(points)
    _open_store(store, plans)
    for plan in plans:
        _load_stored(plan)
    recorder = _Recorder(plans, progress)
    for plan in plans:
        if plan.result is None and not plan.pending():
            recorder.finish(plan)
    tasks = [(plan, a, r) for plan in plans for a, r in plan.pending()]
    recorder.report()
    if tasks:
        if scheduler is not None:
            _run_dask(tasks, recorder, scheduler, should_stop, connect_timeout, store)
        else:
            n = min(workers or os.cpu_count() or 1, len(tasks))
            if n == 1:
                _run_here(tasks, recorder, should_stop, store)
            else:
                _run_pool(tasks, recorder, n, should_stop, store)
    return {plan.key: plan.result for plan in plans}


def _stopped(recorder, store) -> Interrupted:
    return Interrupted(
        f"stopped on request; {recorder.done} of {recorder.total} tasks are stored in {store}, "
        "run the same sweep again to continue"
    )


def _note(exc: BaseException, plan: _Plan, a: int, r: int) -> None:
    if hasattr(exc, "add_note"):
        exc.add_note(f"in sweep task {plan.key} a{a}_r{r} (point {plan.index})")


def _run_here(tasks, recorder, should_stop, store) -> None:
    for plan, a, r in tasks:
        try:
            arrays = run_task(plan.point, a, r)
        except Exception as exc:
            _note(exc, plan, a, r)
            raise
        recorder.record(plan, a, r, arrays)
        if should_stop is not None and should_stop():
            raise _stopped(recorder, store)


def _mp_context():
    # numba's threading layers and fork do not mix: start workers fresh
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group: the parent alone handles it (and stops the workers)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _abort_pool(pool: ProcessPoolExecutor, futures) -> None:
    for fut in futures:
        fut.cancel()
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:  # running tasks are abandoned, not waited for
        try:
            proc.terminate()
        except Exception:  # noqa: BLE001 - already gone
            pass
    for proc in processes:
        proc.join(timeout=5)


def _run_pool(tasks, recorder, n, should_stop, store) -> None:
    pool = ProcessPoolExecutor(max_workers=n, mp_context=_mp_context(), initializer=_ignore_sigint)
    futures, order = {}, {}
    try:
        for i, (plan, a, r) in enumerate(tasks):
            fut = pool.submit(run_task, plan.point, a, r)
            futures[fut], order[fut] = (plan, a, r), i
        remaining = set(futures)
        while remaining:
            done, remaining = wait(
                remaining, timeout=0.5 if should_stop is not None else None, return_when=FIRST_COMPLETED
            )
            for fut in sorted(done, key=order.__getitem__):
                plan, a, r = futures[fut]
                try:
                    arrays = fut.result()
                except BrokenProcessPool as exc:
                    raise SimulationError(
                        f"a sweep worker process died ({exc}); {recorder.done} of "
                        f"{recorder.total} tasks are stored in {store}"
                    ) from None
                except Exception as exc:
                    _note(exc, plan, a, r)
                    raise
                recorder.record(plan, a, r, arrays)
            if should_stop is not None and should_stop():
                raise _stopped(recorder, store)
    except BaseException:
        _abort_pool(pool, futures)
        raise
    pool.shutdown(wait=True)


def _client(scheduler, timeout):
    try:
        from distributed import Client
    except ImportError:
        raise ParameterError(
            "scheduler", scheduler, "reachable with Dask installed (pip install 'kinmix[dask]')"
        ) from None
    if not isinstance(scheduler, str):
        return scheduler, False
    try:
        return Client(scheduler, timeout=timeout, set_as_default=False), True
    except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError for a bad address ...
        raise ParameterError(
            "scheduler",
            scheduler,
            f"a Dask scheduler tcp://HOST:PORT reachable within "
            f"{timeout:g} s ({type(exc).__name__}: {exc}); start one with `dask scheduler`, "
            "and install kinmix[dask]",
        ) from None


def _run_dask(tasks, recorder, scheduler, should_stop, connect_timeout, store) -> None:
    client, own = _client(scheduler, connect_timeout)
    from distributed import as_completed

    futures = {}  # the tasks not yet stored
    try:
        try:
            if not client.scheduler_info().get("workers"):
                warnings.warn(
                    f"the Dask scheduler {scheduler} has no workers yet; the sweep waits for one "
                    "(start them with `dask worker ADDRESS`)",
                    stacklevel=3,
                )
        except Exception:  # noqa: BLE001 - only a hint
            pass
        for plan, a, r in tasks:
            futures[client.submit(run_task, plan.point, a, r, pure=False)] = (plan, a, r)
        for fut in as_completed(list(futures), loop=client.loop):
            plan, a, r = futures.pop(fut)
            try:
                arrays = fut.result()
            except Exception as exc:
                _note(exc, plan, a, r)
                raise
            fut.release()
            recorder.record(plan, a, r, arrays)
            if should_stop is not None and should_stop():
                raise _stopped(recorder, store)
    except BaseException:
        try:
            client.cancel(list(futures))
        except Exception:  # noqa: BLE001 - the client may be gone already
            pass
        raise
    finally:
        if own:
            client.close()


__all__ = ["Point", "run_sweep", "run_task", "count_stored", "build", "MIXTURE_FIELDS"]
