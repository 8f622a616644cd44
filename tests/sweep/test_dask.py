"""The same sweep on a real Dask distributed cluster (loopback only) gives the local results."""

import logging
import socket
import time

import pytest

distributed = pytest.importorskip("distributed")

from kinmix.errors import ParameterError  # noqa: E402
from kinmix.sweep import run as sweep  # noqa: E402
from kinmix.sweep.executors import executor  # noqa: E402
from kinmix.sweep.run import Point, count_stored, run_sweep  # noqa: E402
from support import same_json as _same  # noqa: E402

MIX = dict(x1=0.4, m1=3.0, m2=1.0, sigma1=1.3, sigma2=1.0, phi=0.15, alpha11=0.85, alpha22=0.9, alpha12=0.8, dim=3)
POINTS = [
    Point(
        mixture=MIX,
        chi=None,
        thermostat="gaussian",
        theories=("gdh",),
        config=dict(
            particles=500,
            replicas=2,
            seed=7,
            protocol="steady",
            shear_rates=(0.1, 0.2),
            collisions_per_particle=6,
            warmup=1.0,
        ),
    ),
    Point(
        mixture=dict(MIX, phi=0.25),
        chi=None,
        thermostat="gaussian",
        config=dict(
            particles=400, replicas=2, seed=8, protocol="transient", shear_rates=(0.2,), collisions_per_particle=6
        ),
    ),
]
N_TASKS = 6


def _strip(results):
    return {k: {q: v for q, v in d.as_dict().items() if q != "wall_time_s"} for k, d in results.items()}


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    return run_sweep(POINTS, tmp_path_factory.mktemp("local"))


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=logging.ERROR,
    ) as c:
        yield c


def test_dask_sweep_equals_the_local_one(cluster, local, tmp_path):
    seen = []
    with executor(scheduler=cluster.scheduler_address) as dask:
        results = run_sweep(POINTS, tmp_path, dask, progress=lambda done, total: seen.append((done, total)))
    assert list(results) == list(local)
    assert _same(_strip(results), _strip(local))
    assert count_stored(tmp_path) == (N_TASKS, 2)
    assert seen[0] == (0, N_TASKS) and seen[-1] == (N_TASKS, N_TASKS)


def test_dask_continues_a_local_store(cluster, local, tmp_path):
    run_sweep(POINTS, tmp_path)
    key = POINTS[0].key
    (tmp_path / key / "result.json").unlink()
    (tmp_path / key / "a0_r1.npz").unlink()
    (tmp_path / key / "a1_r0.npz").unlink()
    with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        with executor(scheduler=client) as dask:  # an existing client is used as is
            results = run_sweep(POINTS, tmp_path, dask)
        assert client.status == "running"
    assert _same(_strip(results), _strip(local))
    assert count_stored(tmp_path) == (N_TASKS, 2)


def test_a_failing_task_stops_the_dask_sweep(cluster, tmp_path, monkeypatch):
    def failing_task(point, task):  # local: pickled by value, so the workers need not import this file
        raise RuntimeError("task failed on purpose")

    monkeypatch.setattr(sweep, "run_task", failing_task)
    with pytest.raises(RuntimeError, match="task failed on purpose"):
        with executor(scheduler=cluster.scheduler_address) as dask:
            run_sweep(POINTS[1:], tmp_path, dask)
    assert count_stored(tmp_path) == (0, 0)


def test_unreachable_scheduler_is_a_parameter_error(tmp_path):
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.monotonic()
    with pytest.raises(ParameterError, match="reachable") as info:
        with executor(scheduler=f"tcp://127.0.0.1:{port}", connect_timeout=1) as dask:
            run_sweep(POINTS, tmp_path, dask)
    assert info.value.field == "scheduler"
    assert time.monotonic() - start < 15
