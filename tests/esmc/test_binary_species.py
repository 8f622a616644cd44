"""A binary's per-species kinetic viscosities eta_k_i = -P^k_xy,i/(n T a*) (eq. 5.1.1, as for eta_k).

Both runs use the default estimator (steady, three designed shear rates, a quadratic
in a*^2 read at 0: an interpolation, so the kinetic parts, one stress split in two,
add up to eta_k to rounding) and take about ten seconds each on two cores.

* At alpha = 1 the revised Enskog theory converged in the Sonine order
  (``tests/data/enskog_reference.json``, mixture A: m1/m2 = 4, sigma1/sigma2 = 2,
  phi = 0.1) gives eta_k_1, eta_k_2 exactly; the ESMC must agree within 2.5 errors +
  0.1 %, the rule of ``test_exact_enskog.py``. With errors of 0.3-0.4 % a bias of
  1.2 % fails.
* At alpha = 0.9 (x1 = 0.3, same ratios) the reference is GDH, a first Sonine
  approximation, which the exact values show to underestimate the kinetic parts:
  by 0.6 % (heavy species 1) and 3.6 % (light species 2) at mixture A. The ESMC
  must lie within 3 errors of GDH plus that truncation error of the same species.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import kinmix
from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator

pytestmark = pytest.mark.slow

REFERENCE = {
    m["name"]: m
    for m in json.loads((Path(__file__).parents[1] / "data" / "enskog_reference.json").read_text())["mixtures"]
}
EXACT = REFERENCE["A"]
SETTINGS = dict(particles=8000, replicas=4, collisions_per_particle=1500, workers=2)


def _kinetic_parts(mixture: Mixture, seed: int) -> tuple:
    """``(eta_k, [eta_k_1, eta_k_2])`` estimates of a converged default run."""
    res = Simulator(mixture).run(RunConfig(seed=seed, **SETTINGS))
    assert res.converged, res.warnings
    parts = [res.estimates[f"eta_k_{i}"] for i in (1, 2)]
    eta_k = res.estimates["eta_k"]
    assert math.isclose(parts[0].value + parts[1].value, eta_k.value, rel_tol=1e-12)  # the same stress, split
    assert res.as_dict()["eta_k_species"] == [p.value for p in parts]
    assert res.as_dict()["eta_k_species_err"] == [p.err for p in parts]
    return eta_k, parts


def _mixture(x1: float, alpha: float) -> Mixture:
    return Mixture.from_ratios(
        x1=x1, mass_ratio=EXACT["mass_ratio"], diameter_ratio=EXACT["diameter_ratio"], phi=EXACT["phi"], alpha=alpha
    )


def test_elastic_kinetic_parts_match_exact_enskog():
    _, parts = _kinetic_parts(_mixture(EXACT["x1"], 1.0), seed=21)
    for est, exact in zip(parts, EXACT["eta_k_species"]):
        assert est.err < 0.005 * exact  # so that 2.5 errors + 0.1 % resolve a 1.5 % bias
        assert abs(est.value - exact) <= 2.5 * est.err + 0.001 * exact, (est, exact)


def test_inelastic_kinetic_parts_match_gdh_within_its_sonine_truncation():
    mix = _mixture(0.3, 0.9)
    _, parts = _kinetic_parts(mix, seed=22)
    gdh = kinmix.evaluate(mix, ["gdh"])[0].eta_k_species
    elastic = kinmix.evaluate(_mixture(EXACT["x1"], 1.0), ["gdh"])[0].eta_k_species
    for i, est in enumerate(parts):
        truncation = abs(EXACT["eta_k_species"][i] / float(elastic[i]) - 1)  # 0.6 % and 3.7 %
        theory = float(gdh[i])
        assert est.err < 0.005 * theory
        assert abs(est.value / theory - 1) <= 3.0 * est.err / theory + truncation, (i + 1, est, theory)
