"""Checkpoints survive SIGKILL at any moment; resumed runs are bitwise identical."""

import json
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import Interrupted, ParameterError
from kinmix.esmc import RunConfig, Simulator, checkpoint

ARGS = [
    "--x1",
    "0.5",
    "--mass-ratio",
    "4",
    "--diameter-ratio",
    "2",
    "--phi",
    "0.1",
    "--alpha",
    "0.8",
    "--particles",
    "2000",
    "--replicas",
    "2",
    "--seed",
    "13",
    "--collisions-per-particle",
    "60",
    "--shear-rate",
    "0.1",
    "--shear-rate",
    "0.2",
    "--sample-every",
    "0.25",
    "--json",
    "--quiet",
]


def _simulate(extra, **kw):
    return subprocess.run(
        [sys.executable, "-m", "kinmix.cli", "simulate", *ARGS, *extra],
        capture_output=True,
        text=True,
        timeout=300,
        **kw,
    )


def _strip(payload):
    payload = json.loads(payload)
    payload.pop("wall_time_s")
    return payload


def test_sigkill_at_a_random_moment_then_resume_gives_the_uninterrupted_result(tmp_path):
    long = ["--collisions-per-particle", "3000"]
    reference = _simulate(["--workers", "2", *long])
    assert reference.returncode == 0, reference.stderr
    ckpt = tmp_path / "run.ckpt"
    rng = random.Random(20261213)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "kinmix.cli",
            "simulate",
            *ARGS,
            *long,
            "--workers",
            "1",
            "--checkpoint",
            str(ckpt),
            "--checkpoint-interval",
            "0.05",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 120
    while not ckpt.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.01)
    time.sleep(rng.uniform(0.0, 0.5))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed; make it longer"
    assert ckpt.exists()
    leftovers = [p for p in tmp_path.iterdir() if p.name != ckpt.name]
    assert all(p.name.endswith(".tmp") for p in leftovers)  # at most a torn temp file, never a torn checkpoint
    checkpoint.read_metadata(ckpt)  # loads cleanly
    resumed = _simulate(["--workers", "2", *long, "--resume", str(ckpt)])
    assert resumed.returncode == 0, resumed.stderr
    assert _strip(resumed.stdout) == _strip(reference.stdout)


def test_sigterm_writes_the_checkpoint_and_exits_130(tmp_path):
    ckpt = tmp_path / "run.ckpt"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "kinmix.cli",
            "simulate",
            *ARGS,
            "--workers",
            "1",
            "--collisions-per-particle",
            "50000",
            "--checkpoint",
            str(ckpt),
            "--checkpoint-interval",
            "0.2",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not ckpt.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and "--resume" in err and "Traceback" not in err
    assert out == ""
    meta = checkpoint.read_metadata(ckpt)
    assert meta["config"]["collisions_per_particle"] == 50000


def test_one_and_two_workers_give_identical_json():
    # 10 collisions per particle: short on purpose (cheap), so not converged: exit 3, the JSON still written
    one = _simulate(["--workers", "1", "--collisions-per-particle", "10"])
    two = _simulate(["--workers", "2", "--collisions-per-particle", "10"])
    assert one.returncode == 3 and two.returncode == 3, (one.stderr, two.stderr)
    assert _strip(one.stdout) == _strip(two.stdout)
    assert _strip(one.stdout)["converged"] is False and one.stderr == two.stderr


def test_different_seeds_give_different_streams():
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    a = Simulator(mix).run(RunConfig(particles=400, replicas=1, seed=1, collisions_per_particle=4))
    b = Simulator(mix).run(RunConfig(particles=400, replicas=1, seed=2, collisions_per_particle=4))
    ta, tb = a.samples[0][1][0], b.samples[0][1][0]
    n = min(len(ta), len(tb))
    assert not np.allclose(ta[:n, 4:], tb[:n, 4:])
    # and the replicas of one run are independent streams too
    c = Simulator(mix).run(RunConfig(particles=400, replicas=2, seed=1, collisions_per_particle=4))
    t0, t1 = c.samples[0][1]
    n = min(len(t0), len(t1))
    assert not np.allclose(t0[:n, 4:], t1[:n, 4:])
    assert np.array_equal(c.samples[0][1][0], ta)  # replica 0 of seed 1 is the same stream in both runs


def test_checkpoint_of_other_parameters_or_version_is_refused(tmp_path):
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    cfg = RunConfig(particles=400, replicas=1, seed=1, collisions_per_particle=20, sample_every=0.25)
    ckpt = tmp_path / "c.npz"
    calls = iter(range(100))
    with pytest.raises(Interrupted):
        Simulator(mix).run(cfg, checkpoint=ckpt, should_stop=lambda: next(calls) == 1)
    other = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.11, alpha=0.8)
    with pytest.raises(ParameterError, match=r"^resume: .*mixture\.phi"):
        Simulator(other).run(cfg, resume=ckpt)
    with pytest.raises(ParameterError, match=r"^resume: .*config\.seed"):
        Simulator(mix).run(
            RunConfig(particles=400, replicas=1, seed=2, collisions_per_particle=20, sample_every=0.25), resume=ckpt
        )
    meta = checkpoint.read_metadata(ckpt)
    assert Simulator(mix).metadata(cfg)["kinmix_version"] == meta["kinmix_version"]
    # a checkpoint written by another version
    with np.load(ckpt) as data:
        arrays = {k: data[k] for k in data.files}
    meta["kinmix_version"] = "0.0.0-other"
    arrays["metadata"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(tmp_path / "old.npz", **arrays)
    with pytest.raises(ParameterError, match=r"^resume: .*kinmix_version"):
        Simulator(mix).run(cfg, resume=tmp_path / "old.npz")
    # a file that is not a checkpoint
    (tmp_path / "junk.npz").write_bytes(b"not a checkpoint")
    with pytest.raises(ParameterError, match=r"^resume:"):
        Simulator(mix).run(cfg, resume=tmp_path / "junk.npz")


def test_unwritable_checkpoint_fails_before_simulating(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    res = _simulate(["--checkpoint", str(blocker / "sub" / "c.npz")])
    assert res.returncode == 2
    assert res.stderr.startswith("kinmix: error: checkpoint:") and res.stderr.count("\n") == 1
    assert res.stdout == ""
