"""Injected faults: a run that goes bad stops, says which quantity failed at which step,
and leaves its last good checkpoint untouched."""

import io
import subprocess
import sys

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import Interrupted, SimulationError
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc import replica as replica_module

MIX = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
CFG = RunConfig(
    particles=400, replicas=1, seed=3, collisions_per_particle=20, sample_every=0.25, shear_rates=(0.05, 0.1)
)


def _interrupted_checkpoint(path):
    calls = iter(range(1000))
    with pytest.raises(Interrupted):
        Simulator(MIX).run(CFG, checkpoint=path, should_stop=lambda: next(calls) == 1)
    return path.read_bytes()


def _rewrite(path, **changes):
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    for key, fn in changes.items():
        arrays[key] = fn(arrays[key])
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())


def test_nan_velocity_stops_naming_the_quantity_and_step(tmp_path):
    good = tmp_path / "good.npz"
    good_bytes = _interrupted_checkpoint(good)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(good_bytes)

    def poison(v):
        v = v.copy()
        v[7, 0] = np.nan
        return v

    _rewrite(bad, r0_v=poison)
    # the NaN shows first in the Rao-Blackwellised P^c_xy (every candidate of the particle adds to it,
    # none is accepted) at the end of a sample, or, without a candidate of it, in the energy at a fold
    with pytest.raises(SimulationError, match=r"replica 0: non-finite (.*energy.*|pc_xy_rb) at step \d+"):
        Simulator(MIX).run(CFG, resume=bad, checkpoint=good)
    assert good.read_bytes() == good_bytes  # the last good checkpoint is kept


def test_cli_reports_a_failed_run_in_one_line_with_exit_1(tmp_path):
    ckpt = tmp_path / "c.npz"
    _interrupted_checkpoint(ckpt)
    _rewrite(ckpt, r0_v=lambda v: v * np.inf)
    args = [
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
        "400",
        "--replicas",
        "1",
        "--seed",
        "3",
        "--collisions-per-particle",
        "20",
        "--sample-every",
        "0.25",
        "--shear-rate",
        "0.05",
        "--shear-rate",
        "0.1",
        "--json",
        "--quiet",
    ]
    res = subprocess.run(
        [sys.executable, "-m", "kinmix.cli", "simulate", *args, "--resume", str(ckpt)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 1
    assert res.stderr.count("\n") == 1 and "step" in res.stderr and "Traceback" not in res.stderr
    assert res.stdout == ""


def test_exceeded_majorant_stops_the_run(monkeypatch):
    # a majorant scale far too small: every candidate exceeds it
    monkeypatch.setattr(replica_module, "MIN_EXCEEDANCES", 5)
    sim = Simulator(MIX)
    reps = sim.prepare(CFG)
    reps[0].state.kappa[:] = 1e-6
    with pytest.raises(SimulationError, match="majorant exceeded"):
        reps[0].advance(5.0, CFG.time_step, CFG.sample_every)


def test_thermostat_target_energy_guard(monkeypatch):
    # a thermostat asked to remove more energy than there is
    reps = Simulator(MIX).prepare(CFG)
    rep = reps[0]
    rep.weights = (-1e9, 0.0)
    with pytest.raises(SimulationError, match=r"thermostat target energy at step \d+"):
        rep.advance(5.0, CFG.time_step, CFG.sample_every)


def test_truncated_checkpoint_is_refused(tmp_path):
    ckpt = tmp_path / "c.npz"
    data = _interrupted_checkpoint(ckpt)
    ckpt.write_bytes(data[: len(data) // 2])
    with pytest.raises(Exception) as info:
        Simulator(MIX).run(CFG, resume=ckpt)
    assert info.type.__name__ == "ParameterError" and str(info.value).startswith("resume:")
