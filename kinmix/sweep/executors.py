"""Where a sweep's tasks run: the one factory of the executors kinmix makes itself.

:func:`kinmix.sweep.run.run_sweep` takes any :class:`concurrent.futures.Executor`
(or ``None``: this process).  :func:`executor` makes the ones behind
``kinmix run --workers/--scheduler`` and ``study.run(scheduler=, workers=)``:
local worker processes, or a Dask distributed scheduler's workers through
``distributed.Client.get_executor()``.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import warnings
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager

from kinmix.errors import ParameterError

#: seconds to wait for a Dask scheduler to answer
CONNECT_TIMEOUT = 10.0


def check_workers(workers) -> None:
    """Refuse a number of local worker processes that is not an integer >= 1 (``None``: every CPU)."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ParameterError("workers", workers, "an integer >= 1 (or None for every CPU)")


def check_scheduler(scheduler) -> None:
    """Refuse what is neither a Dask scheduler address, a ``distributed.Client``, nor ``None``."""
    if scheduler is None:
        return
    address = isinstance(scheduler, str) and ":" in scheduler
    client = not isinstance(scheduler, str) and hasattr(scheduler, "submit")
    if address or client:
        return
    raise ParameterError(
        "scheduler", scheduler, "a Dask scheduler address tcp://HOST:PORT, a distributed.Client, or None"
    )


@contextmanager
def executor(scheduler=None, workers=None, *, connect_timeout: float = CONNECT_TIMEOUT) -> Iterator[Executor | None]:
    """The executor for ``scheduler`` and ``workers``, shut down on leaving the block.

    Parameters
    ----------
    scheduler : str, distributed.Client or None
        ``None``: local processes.  ``"tcp://HOST:PORT"``: a Dask distributed
        scheduler (needs ``kinmix[dask]`` here and kinmix on every worker),
        connected to on the first task (:class:`~kinmix.errors.ParameterError`
        unless it answers within ``connect_timeout`` seconds) and closed at the
        end; an existing ``distributed.Client`` is used as is and left open.
    workers : int, optional
        Local processes (default ``os.cpu_count()``); ``1`` gives ``None``, which
        :func:`~kinmix.sweep.run.run_sweep` runs in this process.  Ignored with a scheduler.

    An exception leaving the block (a failed task, Ctrl-C, a stop request)
    abandons the running tasks: the local processes are terminated, the Dask
    futures cancelled.
    """
    check_workers(workers)
    check_scheduler(scheduler)
    if scheduler is not None:
        with _dask(scheduler, connect_timeout) as ex:
            yield ex
        return
    n = workers or os.cpu_count() or 1
    if n == 1:
        yield None
        return
    pool = ProcessPoolExecutor(max_workers=n, mp_context=_mp_context(), initializer=_ignore_sigint)
    try:
        yield pool
    except BaseException:
        _terminate(pool)
        raise
    pool.shutdown(wait=True)


# ---------------------------------------------------------- local processes
def _mp_context():
    # numba's threading layers and fork do not mix: start workers fresh
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group: the parent alone handles it (and stops the workers)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _terminate(pool: ProcessPoolExecutor) -> None:
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:  # running tasks are abandoned, not waited for
        try:
            proc.terminate()
        except Exception:  # noqa: BLE001 - already gone
            pass
    for proc in processes:
        proc.join(timeout=5)


# --------------------------------------------------------------------- Dask
def _client(scheduler, timeout):
    """``(client, whether this call opened it)``."""
    try:
        from distributed import Client  # dask: only for a cluster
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


class _Dask(Executor):
    """A Dask client's executor, connected on the first task: a sweep with nothing left to run needs no scheduler,
    and its points are validated before the scheduler is asked for."""

    def __init__(self, scheduler, timeout: float) -> None:
        self.scheduler, self.timeout = scheduler, timeout
        self._client = None
        self._own = False
        self._executor: Executor | None = None

    def _connect(self) -> Executor:
        client, self._own = _client(self.scheduler, self.timeout)
        self._client = client
        try:
            if not client.scheduler_info().get("workers"):
                warnings.warn(
                    f"the Dask scheduler {self.scheduler} has no workers yet; the sweep waits for one "
                    "(start them with `dask worker ADDRESS`)",
                    stacklevel=4,
                )
        except Exception:  # noqa: BLE001 - only a hint
            pass
        # pure=False: a task is a simulation, never a cached value
        return client.get_executor(pure=False)

    def submit(self, fn, /, *args, **kwargs):
        if self._executor is None:
            self._executor = self._connect()
        return self._executor.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop this executor's tasks on the cluster (unless ``wait``), and close a client it opened."""
        try:
            if self._executor is not None:
                self._executor.shutdown(wait=wait and not cancel_futures)  # wait=False cancels its futures
        except Exception:  # noqa: BLE001 - the client may be gone already
            pass
        finally:
            if self._own and self._client is not None:
                self._client.close()
            self._executor = self._client = None


@contextmanager
def _dask(scheduler, timeout) -> Iterator[Executor]:
    ex = _Dask(scheduler, timeout)
    try:
        yield ex
    except BaseException:
        ex.shutdown(wait=False)
        raise
    ex.shutdown(wait=True)


__all__ = ["executor", "check_workers", "check_scheduler", "CONNECT_TIMEOUT"]
