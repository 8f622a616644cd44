"""Time-step convergence of the default step, resolved well enough to catch a 1 % bias.

The step was first order up to kinmix 0.1 (eta_k* -0.8 % at the default dt = 0.02
and -1.9 % at 0.04 on the Fig. 1 mixture, docs/simulation.md "Time step"); the
symmetric step is second order. At the default dt and at a quarter of it, the
same runs (a* = 0.2, where the signal is twice that at 0.1 and the step splits a
larger shear) agree within 2 combined standard errors + 0.5 %, and the combined
error is below 0.25 %, so that a 1 % bias would fail the test.
"""

from __future__ import annotations

import math

import pytest

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator

pytestmark = pytest.mark.slow

QUANTITIES = ("eta", "eta_k", "eta_c", "temperature_ratio")


@pytest.mark.parametrize(
    "kwargs,cpp",
    [
        (dict(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8), 3000),  # Fig. 1
        (dict(x1=0.5, mass_ratio=10, diameter_ratio=2, phi=0.45, alpha=0.5), 5000),  # the stiffest point of Fig. 3
    ],
    ids=["fig1", "fig3-dense"],
)
def test_default_time_step_is_converged(kwargs, cpp):
    sim = Simulator(Mixture.from_ratios(**kwargs))
    runs = {
        dt: sim.run(
            RunConfig(
                particles=4000,
                replicas=8,
                collisions_per_particle=cpp,
                shear_rates=(0.2,),
                time_step=dt,
                workers=2,
                seed=int(dt * 1e4),
            )
        )
        for dt in (RunConfig().time_step, RunConfig().time_step / 4)
    }
    default, fine = runs.values()
    assert default.converged and fine.converged, (default.warnings, fine.warnings)
    for q in QUANTITIES:
        a, b = default.estimates[q], fine.estimates[q]
        sigma = math.hypot(a.err, b.err)
        assert sigma < 0.0025 * abs(b.value), (q, a, b)
        assert abs(a.value - b.value) <= 2 * sigma + 0.005 * abs(b.value), (q, a, b)
