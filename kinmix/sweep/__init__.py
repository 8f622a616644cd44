"""The sweep layer: many simulated points on any executor, each finished task kept in a store.

:mod:`~kinmix.sweep.run` (:class:`Point`, :func:`run_sweep`), :mod:`~kinmix.sweep.tasks` (what one task runs),
:mod:`~kinmix.sweep.store` (the store folder's one format) and :mod:`~kinmix.sweep.executors` (local processes
or a Dask cluster).  Importing it imports no numba: the simulator loads when a task runs.
"""

from kinmix.sweep.executors import executor
from kinmix.sweep.run import Point, count_stored, run_sweep
from kinmix.sweep.store import Store, StoredResult

__all__ = ["Point", "Store", "StoredResult", "count_stored", "executor", "run_sweep"]
