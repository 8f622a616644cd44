"""Calibration of the reported errors: are they what they claim to be?

At two mixtures (one with m1/m2 = 10), 200 independent short steady runs are set
against a long, precise reference run with the same N, a* and time step (so that
only the statistics are tested, not the finite-N or dt bias). The reference has
the statistics of 320 short runs (8 replicas x 40 short runs' length), so that it
resolves the mean of the 200 (its error is 0.8 of that mean's standard error, and
its fluctuation moves the coverage by less than 0.01); with a reference of 80 short
runs' statistics the coverage of every kinetic-stress-like quantity moved with the
reference's own 1-2 sigma fluctuation (docs/simulation.md, "The Rao-Blackwellised
collisional stress"). A correctly calibrated estimator has

* the fraction of runs whose ``value +- err`` covers the reference at 68 % +- 8 %
  (+-2.4 binomial standard deviations at 200 runs), and
* the scatter of the run values over their mean reported error in [0.85, 1.2],

for eta*, eta_k*, eta_c* and T1/T2, and for eta* and eta_c* with the
Rao-Blackwellised collisional stress (the same runs estimated with
``collisional="rao-blackwell"``); and a long run of a steady state is not
flagged as unconverged (at most 5 % of the runs, which are long enough by design).
"""

from __future__ import annotations

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc.replica import ReplicaOutcome

pytestmark = pytest.mark.slow

RUNS = 200
QUANTITIES = ("eta", "eta_k", "eta_c", "temperature_ratio")
#: the quantities that depend on the estimator of P^c_xy
COLLISIONAL = ("eta", "eta_c")
#: (quantity, estimator of P^c_xy) pairs tested
ROWS = tuple((q, "sampled") for q in QUANTITIES) + tuple((q, "rao-blackwell") for q in COLLISIONAL)
#: the reference run: REFERENCE_LENGTH short runs' length, REFERENCE_REPLICAS replicas
REFERENCE_LENGTH = 40
REFERENCE_REPLICAS = 8

CASES = {
    # name: (mixture, collisions per particle of one short run)
    "fig1": (dict(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8), 400.0),
    "mass-ratio-10": (dict(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7), 1000.0),
}


def _config(cpp, replicas, seed):
    return RunConfig(
        particles=1000, replicas=replicas, collisions_per_particle=cpp, shear_rates=(0.1,), workers=2, seed=seed
    )


def estimated_with(sim, result, collisional):
    """``result`` estimated again with the estimator ``collisional`` of ``P^c_xy`` (same samples)."""
    outcomes = [
        ReplicaOutcome(astar=a, index=r, accepted=0.0, samples=table)
        for a, tables in result.samples
        for r, table in enumerate(tables)
    ]
    return sim.estimate(result.config, outcomes, theories=False, collisional=collisional)


def reference_and_runs(kwargs, cpp):
    """The reference run and the ``RUNS`` short runs of a case, each as ``{estimator: result}``."""
    sim = Simulator(Mixture.from_ratios(**kwargs))
    reference = sim.run(_config(REFERENCE_LENGTH * cpp, REFERENCE_REPLICAS, 10**6))
    runs = [sim.run(_config(cpp, 2, seed)) for seed in range(RUNS)]
    both = [{est: estimated_with(sim, r, est) for est in ("sampled", "rao-blackwell")} for r in [reference] + runs]
    return both[0], both[1:]


@pytest.fixture(scope="module", params=sorted(CASES))
def calibration(request):
    return (request.param, *reference_and_runs(*CASES[request.param]))


def test_reference_is_converged_and_precise(calibration):
    name, reference, runs = calibration
    assert reference["sampled"].converged, reference["sampled"].warnings
    for q, est in ROWS:
        short = np.mean([r[est].estimates[q].err for r in runs])
        assert reference[est].estimates[q].err < 0.2 * short, (name, q, est)


def test_long_enough_runs_are_not_flagged(calibration):
    name, _, runs = calibration
    flagged = [r[est].warnings for r in runs for est in r if not r[est].converged]
    assert len(flagged) <= 0.05 * RUNS, (name, flagged)


@pytest.mark.parametrize(("quantity", "estimator"), ROWS)
def test_errors_cover_the_reference_68_percent_of_the_time(calibration, quantity, estimator):
    name, reference, runs = calibration
    ref = reference[estimator].estimates[quantity].value
    covered = np.mean(
        [abs(r[estimator].estimates[quantity].value - ref) <= r[estimator].estimates[quantity].err for r in runs]
    )
    assert 0.60 <= covered <= 0.76, (name, quantity, estimator, covered)


@pytest.mark.parametrize(("quantity", "estimator"), ROWS)
def test_seed_scatter_matches_the_reported_error(calibration, quantity, estimator):
    name, _, runs = calibration
    values = np.array([r[estimator].estimates[quantity].value for r in runs])
    errors = np.array([r[estimator].estimates[quantity].err for r in runs])
    ratio = values.std(ddof=1) / errors.mean()
    assert 0.85 <= ratio <= 1.2, (name, quantity, estimator, ratio)
