"""The ESMC at alpha = 1 in the stochastic bath against the exact Enskog viscosity with the drag.

``tests/data/enskog_bath_reference.json`` (``benchmarks/exact_enskog/bath_reference.py``) holds the revised
Enskog values converged in the Sonine order; at gamma* = 0.1 GDH's first Sonine is 1.3 % below them for
mixture A, so the comparison tells the two apart (measured: eta* 0.7761 +- 0.0025 against 0.7784 exact and
0.7683 first Sonine; about 10 minutes on one loaded core).  Tolerance as in ``test_exact_enskog.py``:
2.5 standard errors and 0.1 % for the time step and the extrapolation.
"""

import json
from pathlib import Path

import pytest

from kinmix import Mixture, registry
from kinmix.esmc import RunConfig, Simulator

pytestmark = pytest.mark.slow

REFERENCE = json.loads((Path(__file__).parents[1] / "data" / "enskog_bath_reference.json").read_text())


def test_elastic_esmc_in_the_bath_matches_exact_enskog():
    (ref,) = [m for m in REFERENCE["mixtures"] if m["name"] == "A" and m["friction"] == [0.1, 0.1]]
    mix = Mixture.from_ratios(
        x1=ref["x1"], mass_ratio=ref["mass_ratio"], diameter_ratio=ref["diameter_ratio"], phi=ref["phi"], alpha=1.0
    )
    bath = registry.get("thermostat", "bath").configured(friction=0.1)
    sim = Simulator(mix, chi="grundke-henderson", thermostat=bath)
    res = sim.run(RunConfig(particles=4000, replicas=8, collisions_per_particle=1000, workers=2, seed=21))
    assert res.converged, res.warnings
    exact = ref["orders"][str(ref["sonine_order"])]
    first = ref["orders"]["1"]
    for q in ("eta", "eta_k", "eta_c"):
        est = res.estimates[q]
        assert abs(est.value - exact[q]) <= 2.5 * est.err + 0.001 * exact[q], (q, est, exact[q])
    # and it resolves the first Sonine's error
    est = res.estimates["eta"]
    assert abs(est.value - first["eta"]) > 2.5 * est.err
