"""Runs that ask for an error instead of a length (``RunConfig.target_error``)."""

from __future__ import annotations

import pytest

from kinmix import Mixture
from kinmix.errors import Interrupted
from kinmix.esmc import RunConfig, Simulator

FIG1 = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)


def _config(**kw):
    return RunConfig(**{"particles": 1000, "replicas": 4, "seed": 5, "target_error": 0.03, **kw})


def test_a_target_run_stops_once_the_calibrated_error_reaches_the_target():
    res = Simulator(FIG1).run(_config())
    t = res.target
    assert t.met and res.converged and t.stopped == "target reached"
    est = res.estimates["eta"]
    assert abs(est.err / est.value) == pytest.approx(t.relative_error) and t.relative_error <= 0.03
    # and not far beyond it: the last round was predicted from the one before
    assert t.relative_error > 0.03 / 4
    assert res.as_dict()["target"]["met"] is True


def test_the_target_quantity_is_the_one_followed():
    res = Simulator(FIG1).run(_config(target_quantity="eta_c", target_error=0.02))
    est = res.estimates["eta_c"]
    assert res.target.met and abs(est.err / est.value) <= 0.02


def test_running_out_of_time_is_flagged():
    res = Simulator(FIG1).run(_config(target_error=0.001, max_time=0.5))
    assert not res.target.met and res.target.stopped == "time limit"
    assert not res.converged and any(w.startswith("target error not met") for w in res.warnings)


def test_the_length_cap_is_flagged():
    res = Simulator(FIG1).run(_config(target_error=0.001, collisions_per_particle=120))
    assert not res.target.met and res.target.stopped == "collisions_per_particle limit" and not res.converged


def test_a_resumed_target_run_ends_as_an_uninterrupted_one(tmp_path):
    cfg = _config(target_error=0.02)
    whole = Simulator(FIG1).run(cfg)
    ckpt = tmp_path / "run.npz"
    calls = iter(range(10**6))
    with pytest.raises(Interrupted):
        Simulator(FIG1).run(cfg, checkpoint=ckpt, should_stop=lambda: next(calls) == 30)
    resumed = Simulator(FIG1).run(cfg, resume=ckpt)
    assert resumed.target == whole.target
    for q, e in whole.estimates.items():
        assert resumed.estimates[q] == e, q


@pytest.mark.slow
def test_errors_of_target_runs_are_calibrated_seed_to_seed():
    """Stopping when the error reaches the target must not make the errors optimistic.

    60 runs to 2 % at the Fig. 1 mixture (N = 1000): every target met, and the values
    scatter as their reported errors say (measured: scatter / error 0.93). The z-scores'
    SD from 60 runs is known to about 9 %, so [0.77, 1.25] is about 2.5 sigma wide; a
    1.3x optimism fails it.
    """
    import numpy as np

    sim = Simulator(FIG1)
    runs = [sim.run(_config(target_error=0.02, seed=5000 + s)) for s in range(60)]
    assert all(r.target.met for r in runs)
    v = np.array([r.estimates["eta"].value for r in runs])
    e = np.array([r.estimates["eta"].err for r in runs])
    z = (v - v.mean()) / e
    assert 0.77 <= z.std(ddof=1) <= 1.25, z.std(ddof=1)
