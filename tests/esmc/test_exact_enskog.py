"""The ESMC at alpha = 1 against the exact Enskog shear viscosity.

The reference values are the revised Enskog theory of a binary hard-sphere
mixture converged in the Sonine order (pykingas, with kinmix's Grundke-Henderson
contact values injected), shipped in ``tests/data/enskog_reference.json`` with the
script that made them (``benchmarks/exact_enskog/``). The default estimator
(steady, three shear rates designed from the Weissenberg number, a quadratic in
a*^2 extrapolated to 0; kinmix.esmc.design) agrees within 2.5 standard errors +
0.1 % for four mixtures: one with m1/m2 = 10, one with phi = 0.3, and the single-species
limit (two identical species), which replaced a 3 % test against the first Sonine
value.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator

pytestmark = pytest.mark.slow

REFERENCE = json.loads((Path(__file__).parents[1] / "data" / "enskog_reference.json").read_text())
MIXTURES = {m["name"]: m for m in REFERENCE["mixtures"]}


def test_the_reference_covers_the_required_mixtures():
    assert any(m["mass_ratio"] >= 10 for m in MIXTURES.values())
    assert any(m["phi"] >= 0.25 for m in MIXTURES.values())
    for m in MIXTURES.values():
        assert m["truncation_error"] < 1e-4 * m["eta"]  # converged in the Sonine order


@pytest.mark.parametrize("name", sorted(MIXTURES))
def test_elastic_esmc_matches_exact_enskog(name):
    ref = MIXTURES[name]
    mix = Mixture.from_ratios(
        x1=ref["x1"], mass_ratio=ref["mass_ratio"], diameter_ratio=ref["diameter_ratio"], phi=ref["phi"], alpha=1.0
    )
    sim = Simulator(mix)
    res = sim.run(RunConfig(particles=20000, replicas=4, collisions_per_particle=1000, workers=2, seed=11))
    assert res.converged, res.warnings
    for q in ("eta", "eta_k", "eta_c"):
        est = res.estimates[q]
        # 2.5 errors (0.15-0.3 % here) and 0.1 % for the time step and extrapolation: a 0.6 % bias fails
        assert abs(est.value - ref[q]) <= 2.5 * est.err + 0.001 * ref[q], (name, q, est, ref[q])


def test_a_split_ternary_matches_exact_enskog_of_its_binary():
    """A ternary at alpha = 1 whose species 2 and 3 are the halves of the binary's species 2: the
    exact Enskog value of the binary is the ternary's (no exact solution of a genuine ternary here)."""
    ref = max(MIXTURES.values(), key=lambda m: m["mass_ratio"])
    x2 = (1.0 - ref["x1"]) / 2
    species = [(ref["x1"], ref["mass_ratio"], ref["diameter_ratio"]), (x2, 1.0, 1.0), (x2, 1.0, 1.0)]
    mix = Mixture.from_species(species, phi=ref["phi"], alpha=1.0)
    res = Simulator(mix).run(RunConfig(particles=20000, replicas=4, collisions_per_particle=1000, workers=2, seed=13))
    assert res.converged, res.warnings
    for q in ("eta", "eta_k", "eta_c"):
        est = res.estimates[q]
        assert abs(est.value - ref[q]) <= 2.5 * est.err + 0.001 * ref[q], (ref["name"], q, est, ref[q])
