"""Sweeps of independent single-replica tasks: identical to whole runs, restartable, validated up front."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from kinmix import Mixture
from kinmix.errors import Interrupted, ParameterError, UnknownPluginError
from kinmix.esmc import RunConfig, Simulator
from kinmix.sweep import run as sweep
from kinmix.sweep.executors import executor
from kinmix.sweep.run import Point, count_stored, run_sweep
from support import same_json as _same

MIX = dict(x1=0.5, m1=2.0, m2=1.0, sigma1=1.2, sigma2=1.0, phi=0.1, alpha11=0.9, alpha22=0.9, alpha12=0.9, dim=3)


def _points():
    return [
        Point(
            mixture=MIX,
            chi=None,
            thermostat="gaussian",
            theories=("gdh",),
            config=dict(
                particles=400,
                replicas=2,
                seed=1,
                protocol="steady",
                shear_rates=(0.1, 0.2),
                collisions_per_particle=8,
                warmup=2.0,
            ),
        ),
        Point(
            mixture=dict(MIX, x1=0.3, m1=4.0, phi=0.2, alpha11=0.8),
            chi="grundke-henderson",
            thermostat="gaussian",
            config=dict(
                particles=600, replicas=2, seed=2, protocol="transient", shear_rates=(0.2,), collisions_per_particle=6
            ),
        ),
        Point(
            mixture=dict(MIX, dim=2, sigma1=1.5, alpha12=0.85),
            chi=None,
            thermostat="gaussian",
            config=dict(
                particles=500,
                replicas=2,
                seed=3,
                protocol="steady",
                shear_rates=(0.15,),
                collisions_per_particle=6,
                warmup=1.0,
            ),
        ),
    ]


N_TASKS = 8  # 2 x 2 + 2 + 2


def _without_wall_time(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "wall_time_s"}


def _direct(point: Point) -> dict:
    sim = Simulator(point.mixture, chi=point.chi, thermostat=point.thermostat, theories=point.theories)
    return sim.run(point.config).as_dict()


def _records(results: dict) -> dict:
    return {key: result.as_dict() for key, result in results.items()}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted in-process sweep of ``_points()``: (store, results)."""
    store = tmp_path_factory.mktemp("reference")
    return store, run_sweep(_points(), store)


@pytest.fixture
def count_tasks(monkeypatch):
    """Wrap the task function (in-process sweeps only) and list the tasks it runs."""
    calls = []
    original = sweep.run_task

    def counting(point, task):
        calls.append((point.key, task.rate_index, task.replica))
        return original(point, task)

    monkeypatch.setattr(sweep, "run_task", counting)
    return calls


def test_sweep_equals_whole_runs_point_by_point(reference):
    store, results = reference
    points = _points()
    assert list(results) == [p.key for p in points]
    for p in points:
        got, want = results[p.key], _direct(p)
        assert got.keys() == want.keys()
        assert _same(_without_wall_time(got), _without_wall_time(want)), p.key
        assert p.theories == () or set(got["theory"]) == set(p.theories)
    assert count_stored(store) == (N_TASKS, 3)
    # the store holds what was returned
    for p in points:
        saved = json.loads((store / p.key / "result.json").read_text())
        assert _same(saved, results[p.key].as_dict())
        assert json.loads((store / p.key / "point.json").read_text())["point"] == json.loads(json.dumps(p.as_dict()))
        assert results[p.key]["wall_time_s"] > 0


def test_worker_count_does_not_change_a_bit(reference, tmp_path):
    _, one = reference
    with executor(workers=2) as pool:
        two = run_sweep(_points(), tmp_path, pool)
    assert list(two) == list(one)
    for key in one:
        assert _same(_without_wall_time(two[key]), _without_wall_time(one[key])), key


def test_restart_recomputes_only_the_missing_task(reference, tmp_path, count_tasks):
    store = tmp_path / "store"
    shutil.copytree(reference[0], store)
    first = _points()[0]
    (store / first.key / "result.json").unlink()
    (store / first.key / "a1_r0.npz").unlink()
    seen = []
    results = run_sweep(_points(), store, progress=lambda done, total: seen.append((done, total)))
    assert count_tasks == [(first.key, 1, 0)]
    assert seen == [(N_TASKS - 1, N_TASKS), (N_TASKS, N_TASKS)]
    for key, want in reference[1].items():
        assert _same(_without_wall_time(results[key]), _without_wall_time(want)), key
    assert count_stored(store) == (N_TASKS, 3)
    count_tasks.clear()
    again = run_sweep(_points(), store)
    assert count_tasks == []
    assert _same(_records(again), _records(results))


def test_all_tasks_stored_but_no_result_is_estimated_without_running(reference, tmp_path, count_tasks):
    store = tmp_path / "store"
    shutil.copytree(reference[0], store)
    for p in _points():
        (store / p.key / "result.json").unlink()
    results = run_sweep(_points(), store)
    assert count_tasks == []
    for key, want in reference[1].items():
        assert _same(results[key].as_dict(), want.as_dict()), key  # the same tasks: even the wall time sums agree


def test_results_carry_the_convergence_flag_and_an_old_result_is_estimated_again(reference, tmp_path, count_tasks):
    for p in _points():
        got = reference[1][p.key]
        assert isinstance(got["converged"], bool) and got["converged"] == (got["warnings"] == [])
        assert got.converged is got["converged"] and got.warnings == tuple(got["warnings"])
        if p.config.protocol == "steady":  # a few collisions per particle: flagged, with its reasons
            assert got["converged"] is False and all(isinstance(w, str) and w for w in got["warnings"])
    store = tmp_path / "store"
    shutil.copytree(reference[0], store)
    first = _points()[0]
    path = store / first.key / "result.json"
    old = json.loads(path.read_text())
    for name in ("converged", "warnings", "warmup"):  # a result.json written before the flag existed
        old.pop(name)
    path.write_text(json.dumps(old))
    results = run_sweep(_points(), store)
    assert count_tasks == []  # estimated again from the stored tasks, nothing simulated
    for key, want in reference[1].items():
        assert _same(results[key].as_dict(), want.as_dict()), key
    assert _same(json.loads(path.read_text()), reference[1][first.key].as_dict())


_CHILD = """
import json, sys, time
from kinmix.sweep.run import Point, run_sweep
points = [Point(**d) for d in json.loads(sys.argv[1])]
# a pause after every stored task stands in for longer tasks: the kill lands mid-sweep
run_sweep(points, sys.argv[2], progress=lambda done, total: time.sleep(0.3))
print("finished")
"""


def test_killed_sweep_restarts_without_recomputing(reference, tmp_path, count_tasks):
    store = tmp_path / "store"
    points = _points()
    child = subprocess.Popen(
        [sys.executable, "-c", _CHILD, json.dumps([p.as_dict() for p in points]), str(store)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 25
        while count_stored(store)[0] < 1:
            assert child.poll() is None, child.communicate()
            assert time.monotonic() < deadline, "no task stored in 25 s"
            time.sleep(0.02)
    finally:
        child.send_signal(signal.SIGKILL)
        child.communicate()
    assert child.returncode == -signal.SIGKILL
    stored = {(d.name, f.name) for d in store.iterdir() if d.is_dir() for f in d.glob("a*_r*.npz")}
    assert 1 <= len(stored) < N_TASKS
    results = run_sweep(points, store)
    recomputed = {(key, f"a{a}_r{r}.npz") for key, a, r in count_tasks}
    assert len(count_tasks) == len(recomputed) == N_TASKS - len(stored)
    assert not recomputed & stored
    assert count_stored(store) == (N_TASKS, 3)
    for key, want in reference[1].items():
        assert _same(_without_wall_time(results[key]), _without_wall_time(want)), key


def test_mismatching_point_json_is_refused(reference, tmp_path, count_tasks):
    store = tmp_path / "store"
    shutil.copytree(reference[0], store)
    key = _points()[1].key
    path = store / key / "point.json"
    saved = json.loads(path.read_text())
    saved["canonical"]["config"]["seed"] = 99
    path.write_text(json.dumps(saved))
    with pytest.raises(ParameterError, match="point.json") as info:
        run_sweep(_points(), store)
    assert info.value.field == "store" and str(store) in str(info.value)
    assert "config" in str(info.value) and key in str(info.value)
    assert count_tasks == []


def test_bad_points_fail_before_any_simulation(tmp_path, count_tasks):
    good = _points()[1]
    config = good.as_dict()["config"]
    # as definitions (dicts), so that each is refused by run_sweep, which names the point
    cases = [
        (dict(mixture=dict(MIX, phi=0.7), config=config), "points[1].phi"),
        (dict(mixture=dict(MIX, x1=0.2), config=dict(config, particles=300)), "points[1].particles"),
        (dict(mixture=MIX, config=dict(config, colisions=4)), "points[1].config"),
        (dict(mixture={k: v for k, v in MIX.items() if k != "m2"}, config=config), "points[1].m2"),
        (dict(mixture=dict(MIX, phi="dense"), config=config), "points[1].phi"),
        (dict(mixture=MIX, config=config, chi="jenkins-mancini"), "points[1].dim"),
        (dict(mixture=dict(MIX, dim=2), config=config, theories=("sm",)), "points[1].dim"),
        (
            dict(mixture=MIX, config=dict(config, protocol="steady"), thermostat="free-cooling"),
            "points[1].thermostat",
        ),
        (dict(mixture=MIX, config=config, colour="red"), "points[1].point"),
    ]
    for bad, field in cases:
        with pytest.raises(ParameterError) as info:
            run_sweep([good, bad], tmp_path / "store")
        assert str(info.value).startswith(field), (field, str(info.value))
    with pytest.raises(ParameterError, match="^alpha11: "):  # a Point itself refuses a bad mixture at once
        Point(mixture=dict(MIX, alpha11=1.5), config=good.config)
    with pytest.raises(UnknownPluginError, match=r"^points\[0\]\.thermostat: 'no-such'"):
        run_sweep([Point(mixture=MIX, config=good.config, thermostat="no-such")], tmp_path / "store")
    with pytest.raises(ParameterError, match="workers"):
        with executor(workers=0) as pool:
            run_sweep([good], tmp_path / "store", pool)
    assert count_tasks == []
    assert not (tmp_path / "store").exists()


def test_key_identifies_the_run_not_its_spelling():
    p = _points()[1]
    given = dict(MIX, x1=0.3, m1=4.0, phi=0.2, alpha11=0.8)
    config = dict(
        particles=600, replicas=2, seed=2, protocol="transient", shear_rates=(0.2,), collisions_per_particle=6
    )
    assert len(p.key) == 16 and int(p.key, 16) >= 0
    spelled_out = Point(
        mixture={k: (int(v) if float(v).is_integer() else v) for k, v in given.items()},
        chi=p.chi,
        thermostat=p.thermostat,
        config=dict(config, workers=7, time_step=0.02, sample_every=0.5, warmup=0.0, shear_rates=[0.2]),
    )
    assert spelled_out.key == p.key
    assert Point(mixture=Mixture(**given), chi=p.chi, config=RunConfig(**config, workers=3)).key == p.key
    default_chi = Point(mixture=p.mixture, chi=None, config=p.config)
    assert default_chi.key == p.key  # grundke-henderson is the d=3 default
    assert Point(mixture=p.mixture, chi=p.chi, config=dict(config, seed=3)).key != p.key
    assert Point(mixture=p.mixture, chi=p.chi, config=p.config, theories="gdh").key != p.key
    assert Point(mixture=p.mixture, chi=p.chi, config=p.config, theories="gdh").theories == ("gdh",)
    assert len({p, Point(**p.as_dict())}) == 1
    assert Point(mixture=MIX, config={"workers": 3}).config.workers == 1
    assert "workers" not in Point(mixture=MIX, config={"workers": 3}).as_dict()["config"]


def test_a_point_given_twice_runs_once(tmp_path, count_tasks):
    p = _points()[2]
    results = run_sweep([p, Point(**p.as_dict())], tmp_path)
    assert list(results) == [p.key]
    assert len(count_tasks) == 2


def test_interrupt_cancels_pending_tasks_and_keeps_stored_ones(reference, tmp_path):
    store = tmp_path / "store"

    def interrupt_after_first(done, total):
        if done >= 1:
            raise KeyboardInterrupt

    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with executor(workers=2) as pool:
            run_sweep(_points(), store, pool, progress=interrupt_after_first)
    assert time.monotonic() - start < 20
    tasks, points = count_stored(store)
    assert 1 <= tasks < N_TASKS and points == 0
    stops = iter([False, True])
    with pytest.raises(Interrupted, match="run the same sweep again"):
        run_sweep(_points(), store, should_stop=lambda: next(stops))
    assert count_stored(store)[0] == tasks + 2
    with executor(workers=2) as pool:
        results = run_sweep(_points(), store, pool)
    for key, want in reference[1].items():
        assert _same(_without_wall_time(results[key]), _without_wall_time(want)), key


def test_missing_dask_is_a_parameter_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ParameterError, match=r"kinmix\[dask\]") as info:
        with executor(scheduler="tcp://127.0.0.1:8786") as dask:
            run_sweep(_points()[2:], tmp_path, dask)
    assert info.value.field == "scheduler"


_CHILD_POOL = """
import json, signal, sys, time
from kinmix.sweep.executors import executor
from kinmix.sweep.run import Point, run_sweep
if __name__ == "__main__":
    # a process started with SIGINT ignored (nohup, a background job of a script) keeps it ignored:
    # restore Python's KeyboardInterrupt handler, as an interactive terminal would have it
    signal.signal(signal.SIGINT, signal.default_int_handler)
    points = [Point(**d) for d in json.loads(sys.argv[1])]
    try:
        with executor(workers=2) as pool:
            run_sweep(points, sys.argv[2], pool, progress=lambda done, total: time.sleep(0.3))
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(130)
"""


def _ctrl_c_once(store):
    child = subprocess.Popen(
        [sys.executable, "-c", _CHILD_POOL, json.dumps([p.as_dict() for p in _points()]), str(store)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 25
        while count_stored(store)[0] < 1:
            assert child.poll() is None, child.communicate()
            assert time.monotonic() < deadline, "no task stored in 25 s"
            time.sleep(0.02)
        os.killpg(child.pid, signal.SIGINT)
        out, err = child.communicate(timeout=20)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.communicate()
    return child.returncode, out, err


def test_ctrl_c_stops_the_local_workers_quietly(tmp_path):
    """SIGINT to the whole process group (a terminal's Ctrl-C): the workers ignore it, the parent stops them."""
    store = tmp_path / "store"
    status, out, err = _ctrl_c_once(store)
    assert (status, out) == (130, b"interrupted\n"), err.decode()
    assert b"Traceback" not in err, err.decode()
    assert 1 <= count_stored(store)[0] < N_TASKS
