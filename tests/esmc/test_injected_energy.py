"""The thermostat's energy input, recorded beside the sample table and estimated with an error.

Each sample carries ``injected_i``, the kinetic energy the thermostat put into species ``i`` per unit time,
reduced as ``zeta`` is (``(d/2) N T nu``; :func:`kinmix.esmc.schema.injection_columns`).  Checks:

* exact: the Gaussian thermostat of the transient protocol restores the inelastic loss and nothing else, so
  per sample ``sum_i injected_i = zeta`` to round-off; the kernel agrees with the eager reference
  (``tests/esmc/test_kernel.py`` compares every accumulator slot);
* the steady-state energy balance: ``injected = zeta - heating`` with the viscous heating
  ``-(2/d) a* P*_xy``, for the bath and the Gaussian thermostat, per sample and on average;
* at ``alpha = 1`` with the bath, the estimate at ``a* -> 0`` is zero within its error;
* the sample tables themselves are untouched (the fingerprint tests), and the input travels with a
  replica's outcome (its arrays, a checkpoint) and into the JSON of ``kinmix simulate``.
"""

import json

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import Interrupted
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc.replica import COL, ReplicaOutcome, outcome
from kinmix.esmc.schema import injection_columns
from support import invoke

MIX = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
SMALL = dict(particles=800, replicas=4, seed=17, workers=1)


def test_the_gaussian_thermostat_injects_exactly_the_inelastic_loss_in_the_transient_protocol():
    cfg = RunConfig(**SMALL, protocol="transient", shear_rates=(0.2,), collisions_per_particle=30)
    rep = Simulator(MIX).prepare(cfg)[0]
    rep.advance(30.0, 0.02, 0.5)
    table, injected = rep.sample_table(), rep.injection_table()
    assert injected.shape == (len(table), 2) and np.all(injected > 0)
    np.testing.assert_allclose(injected.sum(axis=1), table[:, COL["zeta"]], rtol=1e-11)
    # the rescaling V -> lambda V gives each species (lambda^2 - 1) E_i: its share is its share of the kinetic
    # energy, x_1 T_1/T (equal per step; per sample to the variation of T_1/T within it, below 0.5 %)
    share = injected[:, 0] / injected.sum(axis=1)
    np.testing.assert_allclose(share, 0.5 * table[:, COL["t1"]], rtol=5e-3)
    assert injection_columns(2) == ("injected_1", "injected_2")


@pytest.mark.parametrize("thermostat", ["bath(friction=0.5)", "gaussian"])
def test_the_injected_power_balances_cooling_and_viscous_heating(thermostat):
    sim = Simulator(MIX, thermostat=thermostat)
    cfg = RunConfig(**SMALL, shear_rates=(0.1, 0.25), collisions_per_particle=150)
    prepared = sim.prepare(cfg)
    for rep in prepared:
        rep.advance(150.0, 0.02, 0.5)
    res = sim.estimate(cfg, prepared, theories=False)
    d = 3
    for (a, est), (a2, inj) in zip(res.per_shear_rate, res.injection_per_shear_rate):
        assert a == a2
        # the estimates: injected = zeta - (2/d) a*^2 eta* within the errors (the errors of zeta and of eta
        # added in quadrature: they are not independent, so this is generous), and the species add up
        heating = (2 / d) * a**2 * est["eta"].value
        err = np.hypot(inj["injected"].err, np.hypot(est["zeta"].err, (2 / d) * a**2 * est["eta"].err))
        assert abs(inj["injected"].value - (est["zeta"].value - heating)) <= 3 * err
        assert inj["injected_1"].value + inj["injected_2"].value == pytest.approx(inj["injected"].value, rel=1e-12)
        # sample by sample the residual injected - zeta + heating is the energy's own change (per unit time,
        # reduced), so over a replica's production it telescopes: the Gaussian thermostat of the steady
        # protocol holds the energy fixed step by step (exact but for the reductions), the bath's noise lets it
        # fluctuate, and the replicas' mean is zero within their scatter, which resolves 0.3 % of zeta (a 1 %
        # bias in the injected power would be several of its errors)
        shares = []
        for r in (r for r in prepared if r.astar == a):
            t, q = r.sample_table()[50:], r.injection_table()[50:]
            w = t[:, COL["duration"]]
            heating = -(2 / d) * t[:, COL["astar"]] * (t[:, COL["pk_xy"]] + t[:, COL["pc_xy"]])
            residual = q.sum(axis=1) - t[:, COL["zeta"]] + heating
            shares.append(np.sum(w * residual) / np.sum(w * t[:, COL["zeta"]]))
        mean, se = np.mean(shares), np.std(shares, ddof=1) / np.sqrt(len(shares))
        if thermostat == "gaussian":
            assert np.max(np.abs(shares)) < 1e-5, shares
        else:
            assert abs(mean) <= 3 * se and se < 3e-3, (a, shares)
    assert res.injection["injected"].err > 0
    if thermostat == "bath(friction=0.5)":
        # the drag removes the viscous heating: at a* = 0.25 the bath injects visibly less than zeta
        (a, est), (_, inj) = res.per_shear_rate[1], res.injection_per_shear_rate[1]
        assert inj["injected"].value < est["zeta"].value - 3 * np.hypot(inj["injected"].err, est["zeta"].err)


def test_the_elastic_bath_injects_nothing_at_vanishing_shear():
    elastic = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=1.0)
    sim = Simulator(elastic, thermostat="bath(friction=0.5)")
    res = sim.run(RunConfig(**SMALL, shear_rates=(0.1, 0.2), collisions_per_particle=150))
    inj = res.injection["injected"]
    assert abs(inj.value) <= 3 * inj.err and inj.err < 2e-3
    assert abs(res.estimates["zeta"].value) < 1e-12  # nothing is lost in elastic collisions
    # at a finite shear rate the bath takes out the viscous heating, (2/d) a*^2 eta*
    for (a, est), (_, q) in zip(res.per_shear_rate, res.injection_per_shear_rate):
        heating = (2 / 3) * a**2 * est["eta"].value
        assert q["injected"].value == pytest.approx(-heating, abs=3 * q["injected"].err + 0.05 * heating)


def test_the_energy_input_travels_with_the_outcome_and_a_checkpoint(tmp_path):
    sim = Simulator(MIX, thermostat="bath(friction=0.5)")
    cfg = RunConfig(**SMALL, shear_rates=(0.1, 0.2), collisions_per_particle=40)
    whole = sim.run(cfg)
    ckpt = tmp_path / "run.npz"
    calls = iter(range(10**6))
    with pytest.raises(Interrupted):
        sim.run(cfg, checkpoint=ckpt, should_stop=lambda: next(calls) == 3)
    resumed = sim.run(cfg, resume=ckpt)
    assert whole.injection and resumed.injection == whole.injection
    assert resumed.injection_per_shear_rate == whole.injection_per_shear_rate
    rep = sim.prepare(cfg)[0]
    rep.advance(5.0, 0.02, 0.5)
    done = outcome(rep)
    again = ReplicaOutcome.from_arrays(done.as_arrays(prefix="r0_"), prefix="r0_")
    assert np.array_equal(again.injection, rep.injection_table()) and np.array_equal(again.samples, done.samples)
    older = {k: v for k, v in done.as_arrays().items() if k != "injection"}  # a store written before
    assert ReplicaOutcome.from_arrays(older).injection is None


def test_kinmix_simulate_reports_the_injected_power(tmp_path):
    status, out, err = invoke(
        "simulate", "--x1", "0.5", "--mass-ratio", "4", "--diameter-ratio", "2", "--phi", "0.1", "--alpha", "0.8",
        "--thermostat", "bath(friction=0.5)", "--particles", "600", "--replicas", "2", "--shear-rate", "0.1",
        "--shear-rate", "0.2", "--collisions-per-particle", "40", "--workers", "1", "--quiet", "--json",
    )  # fmt: skip
    assert status in (0, 3), err  # 3: too short to pass every convergence check
    payload = json.loads(out)
    assert np.isfinite(payload["injected"]) and payload["injected_err"] > 0
    assert len(payload["injected_species"]) == len(payload["injected_species_err"]) == 2
    assert all("injected" in r and "injected_err" in r for r in payload["per_shear_rate"])
