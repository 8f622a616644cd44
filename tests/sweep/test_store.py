"""Typed points, one run identity, the store's one format, and injected executors."""

import hashlib
import json
import pickle
import shutil
import socket
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import Interrupted, ParameterError
from kinmix.esmc import RunConfig, Simulator, checkpoint
from kinmix.esmc.identity import RunIdentity
from kinmix.sweep.executors import executor
from kinmix.sweep.run import Point, run_sweep
from kinmix.sweep.store import Store, StoredResult
from kinmix.sweep.tasks import ReplicaTask, WholeRunTask, tasks_of
from support import same_json

MIX = dict(x1=0.5, m1=2.0, m2=1.0, sigma1=1.2, sigma2=1.0, phi=0.1, alpha11=0.9, alpha22=0.9, alpha12=0.9, dim=3)
STEADY = dict(
    particles=400, replicas=2, seed=1, protocol="steady", shear_rates=(0.1, 0.2), collisions_per_particle=8, warmup=2.0
)
TARGET = dict(
    particles=400,
    replicas=2,
    seed=4,
    protocol="steady",
    shear_rates=(0.1,),
    collisions_per_particle=8,
    target_error=0.5,
)


def _points():
    return [
        Point(mixture=MIX, config=STEADY, theories=("gdh",)),
        Point(mixture=dict(MIX, phi=0.2), config=dict(STEADY, protocol="transient", shear_rates=(0.2,), seed=2)),
    ]


def _stored_files(store) -> dict:
    """Every task file's arrays but the wall time, and every result but its wall time, by path."""
    out = {}
    for path in sorted(store.rglob("*.npz")):
        with np.load(path) as data:
            out[str(path.relative_to(store))] = {k: data[k].tobytes() for k in data.files if k != "wall_time_s"}
    for path in sorted(store.rglob("result.json")):
        record = json.loads(path.read_text())
        record.pop("wall_time_s")
        out[str(path.relative_to(store))] = record
    return out


@pytest.fixture(scope="module")
def here(tmp_path_factory):
    """The sweep of ``_points()`` in this process: (store, results)."""
    store = tmp_path_factory.mktemp("here")
    return store, run_sweep(_points(), store)


# ------------------------------------------------------------------ points
def test_a_point_holds_a_mixture_and_a_run_config():
    p = Point(mixture=MIX, config=dict(STEADY, workers=4), theories="gdh")
    assert isinstance(p.mixture, Mixture) and isinstance(p.config, RunConfig)
    assert p.config.workers == 1 and p.theories == ("gdh",)
    assert p.config.shear_rates == (0.1, 0.2) and p.mixture.alpha12 == 0.9
    d = p.as_dict()
    assert json.loads(json.dumps(d)) == d  # plain JSON
    assert Point.from_dict(d) == p and Point.from_dict(d).key == p.key
    assert pickle.loads(pickle.dumps(p)) == p  # what a process pool or Dask sends
    assert Point(mixture=Mixture(**MIX), config=RunConfig(**STEADY), theories=("gdh",)) == p
    with pytest.raises(ParameterError, match="^config: 'colisions'"):
        Point(mixture=MIX, config=dict(STEADY, colisions=4))
    with pytest.raises(ParameterError, match="^mixture: "):
        Point(mixture=Mixture.from_ratios(x1=[0.3, 0.5], mass_ratio=2, diameter_ratio=1, phi=0.1, alpha=0.9))
    with pytest.raises(ParameterError, match="^point: "):
        Point.from_dict({"mixture": MIX, "colour": "red"})


def test_importing_the_sweep_layer_imports_no_numba():
    code = (
        "import sys\n"
        "import kinmix.sweep.run, kinmix.sweep.store, kinmix.sweep.tasks, kinmix.sweep.executors\n"
        "import kinmix.esmc.identity\n"
        "from kinmix.sweep.run import Point\n"
        f"p = Point(mixture={MIX!r}, config={STEADY!r})\n"
        "assert len(p.key) == 16\n"
        "assert 'numba' not in sys.modules, 'numba imported'\n"
        "print('ok')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr


# ---------------------------------------------------------------- identity
def test_the_store_record_is_pinned():
    """The store keys of existing stores depend on this record: it changes only with STORE_FORMAT."""
    from kinmix import __version__
    from kinmix import limits as L

    point = Point(mixture=MIX, config=STEADY, theories=("gdh",))
    record = point.identity.store_record()
    text = json.dumps(record, sort_keys=True, separators=(",", ":"))
    assert point.key == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert record == {
        "kinmix": ".".join(__version__.split(".")[:2]),
        "mixture": {k: float(v) for k, v in MIX.items() if k != "dim"} | {"dim": 3},
        "chi": "grundke-henderson",
        "thermostat": "gaussian",
        "config": {
            "particles": 400,
            "replicas": 2,
            "seed": 1,
            "protocol": "steady",
            "shear_rates": [0.1, 0.2],
            "lengths": None,
            "fit_degree": 1,
            "weissenberg": list(L.DEFAULT_WEISSENBERG),
            "collisions_per_particle": 8.0,
            "warmup": 2.0,
            "time_step": L.DEFAULT_TIME_STEP,
            "sample_every": L.DEFAULT_SAMPLE_EVERY,
            "target_error": None,
            "target_quantity": "eta",
            "max_time": None,
        },
        "theories": ["gdh"],
    }


def test_checkpoints_and_points_share_one_identity():
    p = Point(mixture=MIX, config=STEADY, theories=("gdh",))
    sim = Simulator(p.mixture, chi=p.chi, thermostat=p.thermostat, theories=p.theories)
    meta = sim.metadata(p.config)
    assert meta == RunIdentity(p.mixture, "grundke-henderson", "gaussian", sim.resolve(p.config)).checkpoint_record()
    assert meta["mixture"]["alpha11"] == 0.9 and "theories" not in meta and "max_time" not in meta["config"]


# ------------------------------------------------------------------- tasks
def test_tasks_are_typed_and_name_their_files():
    assert tasks_of(RunConfig(**STEADY)) == [ReplicaTask(a, r) for a in (0, 1) for r in (0, 1)]
    assert ReplicaTask(1, 0).file_name == "a1_r0.npz"
    assert tasks_of(RunConfig(**TARGET)) == [WholeRunTask()] and WholeRunTask().file_name == "run.npz"


def test_a_target_error_point_is_one_whole_run_task_equal_to_the_direct_run(tmp_path):
    p = Point(mixture=MIX, config=TARGET)
    result = run_sweep([p], tmp_path)[p.key]
    assert sorted(f.name for f in (tmp_path / p.key).iterdir()) == ["point.json", "result.json", "run.npz"]
    direct = Simulator(p.mixture).run(p.config).as_dict()
    got = result.as_dict()
    assert "target" in got and got.pop("wall_time_s") > 0
    direct.pop("wall_time_s")
    assert same_json(got, json.loads(json.dumps(direct)))


# ------------------------------------------------------------------- store
def test_a_stored_result_is_typed(here):
    store, results = here
    for p in _points():
        r = results[p.key]
        assert isinstance(r, StoredResult)
        assert r.estimate("eta") == (r["eta"], r["eta_err"])
        assert r.converged is r["converged"] and r.wall_time_s > 0
        again = Store(store).result(p.key)
        assert same_json(again.as_dict(), r.as_dict())
    assert Store(store).count() == (6, 2)
    assert Store(store / "missing").count() == (0, 0) and Store(store).result("0" * 16) is None


def test_a_damaged_task_file_is_run_again_with_a_warning(here, tmp_path):
    store = tmp_path / "store"
    shutil.copytree(here[0], store)
    p = _points()[0]
    (store / p.key / "result.json").unlink()
    (store / p.key / "a0_r1.npz").write_bytes(b"torn")
    with pytest.warns(UserWarning, match="a0_r1.npz: unreadable"):
        results = run_sweep(_points(), store)
    assert same_json(results[p.key].as_dict() | {"wall_time_s": 0}, here[1][p.key].as_dict() | {"wall_time_s": 0})


def test_a_store_of_another_format_is_one_clear_error(here, tmp_path):
    store = tmp_path / "store"
    shutil.copytree(here[0], store)
    p = _points()[1]
    path = store / p.key / "point.json"
    saved = json.loads(path.read_text())
    path.write_text(json.dumps(dict(saved, format=99)))
    with pytest.raises(ParameterError, match=r"^store: .*format 1 .*format 99.*new store folder") as info:
        run_sweep(_points(), store)
    assert "\n" not in str(info.value)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParameterError, match="a directory"):
        Store(tmp_path / "file")


def test_the_study_reads_sample_tables_through_the_store(here):
    from kinmix.scenes.plan import stored_tables
    from kinmix.scenes.rows import StudyFailed

    store, _ = here
    p = _points()[1]
    tables = stored_tables(store, p.key, replicas=2)
    with np.load(store / p.key / "a0_r1.npz") as data:
        assert np.array_equal(tables[1], data["samples"])
    with pytest.raises(StudyFailed, match="replica 2 is not in the store"):
        stored_tables(store, p.key, replicas=3)


# --------------------------------------------------------------- executors
def test_a_third_party_executor_stores_what_this_process_stores(here, tmp_path):
    seen = []
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = run_sweep(_points(), tmp_path, pool, progress=lambda done, total: seen.append((done, total)))
    assert seen[0] == (0, 6) and seen[-1] == (6, 6)
    assert _stored_files(tmp_path) == _stored_files(here[0])
    assert list(results) == list(here[1])


def test_a_stop_request_with_a_third_party_executor_keeps_what_finished(here, tmp_path):
    with ThreadPoolExecutor(max_workers=1) as pool:
        with pytest.raises(Interrupted, match="run the same sweep again"):
            run_sweep(_points(), tmp_path, pool, should_stop=lambda: Store(tmp_path).count()[0] >= 1)
    assert 1 <= Store(tmp_path).count()[0] < 6
    run_sweep(_points(), tmp_path)
    assert _stored_files(tmp_path) == _stored_files(here[0])


def test_a_failing_task_stops_the_sweep_and_names_itself(tmp_path, monkeypatch):
    from kinmix.sweep import run as sweep

    def failing(point, task):
        raise RuntimeError("task failed on purpose")

    monkeypatch.setattr(sweep, "run_task", failing)
    with pytest.raises(RuntimeError, match="task failed on purpose") as info:
        with ThreadPoolExecutor(max_workers=2) as pool:
            run_sweep(_points(), tmp_path, pool)
    assert any("a0_r0 (point 0)" in note for note in info.value.__notes__)
    assert Store(tmp_path).count() == (0, 0)


def _interrupted_run(tmp_path):
    """A small binary run, whole and interrupted after its first segment: ``(mix, cfg, whole, ckpt, arrays)``
    with the checkpoint's arrays."""
    mix = Mixture(**MIX)
    cfg = RunConfig(particles=400, replicas=2, seed=3, collisions_per_particle=20, sample_every=0.25)
    whole = Simulator(mix).run(cfg).as_dict()
    ckpt = tmp_path / "c.npz"
    calls = iter(range(100))
    with pytest.raises(Interrupted):
        Simulator(mix).run(cfg, checkpoint=ckpt, should_stop=lambda: next(calls) == 1)
    with np.load(ckpt) as data:
        arrays = {k: data[k] for k in data.files}
    return mix, cfg, whole, ckpt, arrays


# -------------------------------------------------------------- checkpoints
def test_a_checkpoint_keeps_replicas_as_outcomes_and_an_old_one_still_resumes(tmp_path):
    mix, cfg, whole, ckpt, arrays = _interrupted_run(tmp_path)
    assert {"r0_astar", "r0_index", "r0_accepted", "r0_samples", "r1_steps"} <= set(arrays)
    # the layout of format 1: counters [accepted, steps] instead of the outcome arrays
    meta = json.loads(bytes(arrays.pop("metadata")).decode())
    old = {"metadata": np.frombuffer(json.dumps(dict(meta, format=1)).encode(), dtype=np.uint8)}
    for k in range(meta["replicas_saved"]):
        p = f"r{k}_"
        old[p + "counters"] = np.array([float(arrays[p + "accepted"]), float(arrays[p + "steps"])])
        for name in ("samples", "v", "frame", "moments", "kappa", "remainder", "rng"):
            old[p + name] = arrays[p + name]
    np.savez(tmp_path / "old.npz", **old)
    for path in (ckpt, tmp_path / "old.npz"):
        resumed = Simulator(mix).run(cfg, resume=path).as_dict()
        if path == ckpt:
            assert same_json({**resumed, "wall_time_s": 0}, {**whole, "wall_time_s": 0}), path.name
        else:  # written before the thermostat's energy input was kept: resumed without it, the rest the same
            assert "injected" not in resumed
            assert same_json({**resumed, "wall_time_s": 0}, {**_without_injection(whole), "wall_time_s": 0})
    assert checkpoint.read_metadata(ckpt)["format"] == checkpoint.FORMAT


def _without_injection(record: dict) -> dict:
    """A result record less the thermostat's energy input (``injected``), which a checkpoint or store written
    before it was recorded does not hold."""
    new = {k for k in record if k.startswith("injected")}
    out = {k: v for k, v in record.items() if k not in new}
    out["per_shear_rate"] = [
        {k: v for k, v in r.items() if not k.startswith("injected")} for r in record["per_shear_rate"]
    ]
    return out


def _without_species_stresses(record: dict) -> dict:
    """A result record less the binary's ``eta_k_i``, which 18-column sample tables do not give."""
    new = {f"eta_k_{i}{e}" for i in (1, 2) for e in ("", "_err")} | {"eta_k_species", "eta_k_species_err"}
    out = {k: v for k, v in record.items() if k not in new | {"wall_time_s"}}
    out["per_shear_rate"] = [{k: v for k, v in r.items() if k not in new} for r in record["per_shear_rate"]]
    return out


def _cut_to_old_columns(path, width: int = 18) -> None:
    """Rewrite a task file as one written before binary tables had ``pk_xy_1, pk_xy_2`` (18 columns), or,
    with ``width = 20``, before they had ``pc_xy_rb``."""
    from kinmix.esmc.schema import LEGACY_BINARY_COLUMNS, columns_without_rb

    assert width in (len(LEGACY_BINARY_COLUMNS), len(columns_without_rb(2)))
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["samples"] = np.ascontiguousarray(arrays["samples"][:, :width])
    np.savez(path, **arrays)


def _sampled_estimates(here, tmp_path, monkeypatch) -> dict:
    """The first point of ``here`` estimated again from its task files with the sampled ``P^c_xy``: what
    the store gave before the Rao-Blackwellised one became the default."""
    import kinmix.esmc.estimate

    store = tmp_path / "sampled"
    shutil.copytree(here[0], store)
    p = _points()[0]
    (store / p.key / "result.json").unlink()
    with monkeypatch.context() as m:
        m.setattr(kinmix.esmc.estimate, "DEFAULT_COLLISIONAL", "sampled")
        out = run_sweep(_points(), store)[p.key].as_dict()
    assert out["eta_c_estimator"] == "sampled" and here[1][p.key].as_dict()["eta_c_estimator"] == "rao-blackwell"
    return out


def test_a_store_of_20_column_binary_tables_gives_its_estimates(here, tmp_path, monkeypatch):
    """Task files written before ``pc_xy_rb``: estimated with the sampled ``P^c_xy`` (the default where a
    table lacks ``pc_xy_rb``), bitwise as before, ``eta_k_i`` included, for an old store and one half old."""
    p = _points()[0]
    new = _sampled_estimates(here, tmp_path, monkeypatch)
    for cut in (("a0_r0", "a0_r1", "a1_r0", "a1_r1"), ("a1_r0",)):
        store = tmp_path / ("20-" + "-".join(cut))
        shutil.copytree(here[0], store)
        (store / p.key / "result.json").unlink()
        for name in cut:
            _cut_to_old_columns(store / p.key / f"{name}.npz", 20)
        got = run_sweep(_points(), store)[p.key].as_dict()
        assert same_json({**got, "wall_time_s": 0}, {**new, "wall_time_s": 0}), cut


def test_a_store_of_old_18_column_binary_tables_gives_their_estimates(here, tmp_path, monkeypatch):
    """The store format is unchanged: old task files load, and give bitwise the estimates they gave
    (none of eta_k_i; the sampled ``P^c_xy``); an old store finished by this version is estimated on the
    columns all share."""
    p = _points()[0]
    new = _sampled_estimates(here, tmp_path, monkeypatch)
    assert len(new["eta_k_species"]) == 2 and new["eta_k_1"] + new["eta_k_2"] == pytest.approx(new["eta_k"])
    for cut in (("a0_r0", "a0_r1", "a1_r0", "a1_r1"), ("a0_r1",)):  # an old store, and one half old
        store = tmp_path / "-".join(cut)
        shutil.copytree(here[0], store)
        (store / p.key / "result.json").unlink()
        for name in cut:
            _cut_to_old_columns(store / p.key / f"{name}.npz")
        got = run_sweep(_points(), store)[p.key].as_dict()
        assert "eta_k_1" not in got and "eta_k_species" not in got
        assert same_json(_without_species_stresses(got), _without_species_stresses(new)), cut


def _sampled_default(monkeypatch) -> None:
    """Estimate with the sampled ``P^c_xy`` by default, as when checkpoints without ``pc_xy_rb`` were
    written: the uninterrupted run is then estimated as the resumed one, which lacks the column and falls
    back to it (:func:`kinmix.esmc.estimate.resolve_collisional`)."""
    import kinmix.esmc.estimate

    monkeypatch.setattr(kinmix.esmc.estimate, "DEFAULT_COLLISIONAL", "sampled")


def test_an_old_checkpoint_of_18_column_tables_resumes_in_its_layout(tmp_path, monkeypatch):
    """Formats 1 and 2 hold a binary's 18 columns: resumed, the replicas go on recording those (no
    eta_k_i), every other estimate bitwise that of the uninterrupted run; saved again, format 3."""
    from kinmix.esmc.schema import LEGACY_BINARY_COLUMNS

    _sampled_default(monkeypatch)

    mix, cfg, whole, ckpt, arrays = _interrupted_run(tmp_path)
    meta = json.loads(bytes(arrays.pop("metadata")).decode())
    assert meta["format"] == 3 and len(meta["columns"]) == 21
    old_meta = dict(meta, columns=list(LEGACY_BINARY_COLUMNS))
    for k in range(meta["replicas_saved"]):
        arrays[f"r{k}_samples"] = np.ascontiguousarray(arrays[f"r{k}_samples"][:, :18])
    for fmt in (1, 2):
        old = {"metadata": np.frombuffer(json.dumps(dict(old_meta, format=fmt)).encode(), dtype=np.uint8)}
        for k in range(meta["replicas_saved"]):
            p = f"r{k}_"
            names = ("samples", "v", "frame", "moments", "kappa", "remainder", "rng")
            old.update({p + name: arrays[p + name] for name in names})
            if fmt == 1:
                old[p + "counters"] = np.array([float(arrays[p + "accepted"]), float(arrays[p + "steps"])])
            else:
                old.update({p + name: arrays[p + name] for name in ("astar", "index", "accepted", "steps")})
        path = tmp_path / f"format{fmt}.npz"
        np.savez(path, **old)
        again = tmp_path / f"again{fmt}.npz"
        result = Simulator(mix).run(cfg, resume=path, checkpoint=again)
        assert all(t.shape[1] == 18 for _, tables in result.samples for t in tables)
        resumed = result.as_dict()
        assert "eta_k_1" not in resumed and "eta_k_species" not in resumed
        assert "injected" not in resumed  # nor the thermostat's energy input
        assert same_json(_without_species_stresses(resumed), _without_species_stresses(_without_injection(whole))), fmt
        saved = checkpoint.read_metadata(again)
        assert saved["format"] == checkpoint.FORMAT == 3 and tuple(saved["columns"]) == LEGACY_BINARY_COLUMNS
        assert same_json(
            Simulator(mix).run(cfg, resume=again).as_dict() | {"wall_time_s": 0}, resumed | {"wall_time_s": 0}
        )
    # a checkpoint whose tables do not have its columns is refused
    bad = dict(old, r0_samples=arrays["r0_samples"][:, :17])
    np.savez(tmp_path / "bad.npz", **bad)
    with pytest.raises(ParameterError, match="^resume: .*columns of 2 species"):
        Simulator(mix).run(cfg, resume=tmp_path / "bad.npz")


def test_a_checkpoint_of_20_column_tables_resumes_in_its_layout(tmp_path, monkeypatch):
    """Tables written before ``pc_xy_rb`` (format 3, 20 columns for a binary): resumed, the replicas go on
    recording those 20 and the run gives the uninterrupted run's estimates bit for bit; the
    Rao-Blackwellised estimator, which needs the column, is refused for them."""
    from kinmix.esmc.kernel import columns_without_rb

    _sampled_default(monkeypatch)
    mix, cfg, whole, ckpt, arrays = _interrupted_run(tmp_path)
    meta = json.loads(bytes(arrays.pop("metadata")).decode())
    names = list(columns_without_rb(2))
    old = dict(arrays, metadata=np.frombuffer(json.dumps(dict(meta, columns=names)).encode(), dtype=np.uint8))
    for k in range(meta["replicas_saved"]):
        old[f"r{k}_samples"] = np.ascontiguousarray(arrays[f"r{k}_samples"][:, :20])
    np.savez(tmp_path / "before-rb.npz", **old)
    result = Simulator(mix).run(cfg, resume=tmp_path / "before-rb.npz")
    assert all(t.shape[1] == 20 for _, tables in result.samples for t in tables)
    assert same_json({**result.as_dict(), "wall_time_s": 0}, {**whole, "wall_time_s": 0})
    from kinmix.esmc.replica import ReplicaOutcome

    outcomes = [ReplicaOutcome(a, r, 0.0, t) for a, tables in result.samples for r, t in enumerate(tables)]
    with pytest.raises(ValueError, match="'rao-blackwell': this sample table allows one of \\('sampled',\\)"):
        Simulator(mix).estimate(cfg, outcomes, collisional="rao-blackwell")


def test_a_scheduler_is_asked_for_only_when_a_task_is_left(here, tmp_path):
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        nobody = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    with executor(scheduler=nobody, connect_timeout=1) as dask:
        results = run_sweep(_points(), here[0], dask)  # all stored: nothing to submit
    assert list(results) == list(here[1])
    bad = dict(mixture=dict(MIX, phi=0.7), config=STEADY)
    with pytest.raises(ParameterError, match=r"^points\[0\]\.phi"):  # the points are checked first
        with executor(scheduler=nobody, connect_timeout=1) as dask:
            run_sweep([bad], tmp_path, dask)
