"""Calibration of the reported errors: are they what they claim to be?

At two mixtures (one with m1/m2 = 10), 200 independent short steady runs are set
against a long, precise reference run with the same N, a* and time step (so that
only the statistics are tested, not the finite-N or dt bias). A correctly
calibrated estimator has

* the fraction of runs whose ``value +- err`` covers the reference at 68 % +- 8 %
  (+-2.4 binomial standard deviations at 200 runs), and
* the scatter of the run values over their mean reported error in [0.85, 1.2],

for eta*, eta_k*, eta_c* and T1/T2; and a long run of a steady state is not
flagged as unconverged (at most 5 % of the runs, which are long enough by design).
"""

from __future__ import annotations

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator

pytestmark = pytest.mark.slow

RUNS = 200
QUANTITIES = ("eta", "eta_k", "eta_c", "temperature_ratio")

CASES = {
    # name: (mixture, collisions per particle of one short run)
    "fig1": (dict(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8), 400.0),
    "mass-ratio-10": (dict(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7), 1000.0),
}


def _config(cpp, replicas, seed):
    return RunConfig(
        particles=1000, replicas=replicas, collisions_per_particle=cpp, shear_rates=(0.1,), workers=2, seed=seed
    )


@pytest.fixture(scope="module", params=sorted(CASES))
def calibration(request):
    kwargs, cpp = CASES[request.param]
    sim = Simulator(Mixture.from_ratios(**kwargs))
    # the reference: 8 replicas x 10 short runs' length = 40 short runs' statistics
    reference = sim.run(_config(10 * cpp, 8, 10**6))
    runs = [sim.run(_config(cpp, 2, seed)) for seed in range(RUNS)]
    return request.param, reference, runs


def test_reference_is_converged_and_precise(calibration):
    name, reference, runs = calibration
    assert reference.converged, reference.warnings
    for q in QUANTITIES:
        short = np.mean([r.estimates[q].err for r in runs])
        assert reference.estimates[q].err < 0.2 * short, (name, q)


def test_long_enough_runs_are_not_flagged(calibration):
    name, _, runs = calibration
    flagged = [r.warnings for r in runs if not r.converged]
    assert len(flagged) <= 0.05 * RUNS, (name, flagged)


@pytest.mark.parametrize("quantity", QUANTITIES)
def test_errors_cover_the_reference_68_percent_of_the_time(calibration, quantity):
    name, reference, runs = calibration
    ref = reference.estimates[quantity].value
    covered = np.mean([abs(r.estimates[quantity].value - ref) <= r.estimates[quantity].err for r in runs])
    assert 0.60 <= covered <= 0.76, (name, quantity, covered)


@pytest.mark.parametrize("quantity", QUANTITIES)
def test_seed_scatter_matches_the_reported_error(calibration, quantity):
    name, _, runs = calibration
    values = np.array([r.estimates[quantity].value for r in runs])
    errors = np.array([r.estimates[quantity].err for r in runs])
    ratio = values.std(ddof=1) / errors.mean()
    assert 0.85 <= ratio <= 1.2, (name, quantity, ratio)
