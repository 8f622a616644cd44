"""The ESMC of more than two species through the Simulator, with real s-species mixtures.

* splitting species 2 of a binary into two identical halves changes no estimate
  beyond its errors (the split test of the theories, for the simulation), the
  binary's eta_k_2 being the sum of the halves' eta_k_2 + eta_k_3;
* a genuine ternary at alpha = 0.9, phi = 0.1 against GDH (the issue's 3 %), at a
  target error of 0.4 %, so a disagreement of 1 % is resolved.

The exact-Enskog check at alpha = 1 (``test_exact_enskog.py``) covers binaries only:
there is no independent exact solution of a ternary here yet.
"""

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator

pytestmark = pytest.mark.slow

SPLIT = ("eta", "eta_k", "eta_c", "zeta", "temperature_ratio", "temperature_1", "temperature_2")


def test_a_ternary_of_a_split_binary_matches_the_binary():
    binary = Mixture.from_ratios(x1=0.4, mass_ratio=3.0, diameter_ratio=1.5, phi=0.15, alpha=0.8)
    split = Mixture.from_species([(0.4, 3.0, 1.5), (0.3, 1.0, 1.0), (0.3, 1.0, 1.0)], phi=0.15, alpha=0.8)
    # eta*'s combined error ~0.27 %: three of them (0.8 %) resolve a 1 % difference
    settings = dict(particles=20000, replicas=4, collisions_per_particle=1000, workers=2)
    rb = Simulator(binary).run(RunConfig(seed=11, **settings))
    rt = Simulator(split).run(RunConfig(seed=12, **settings))
    assert rb.converged and rt.converged, (rb.warnings, rt.warnings)
    assert np.hypot(rb.estimates["eta"].err, rt.estimates["eta"].err) < 0.003 * rb.estimates["eta"].value
    for q in SPLIT:
        b, t = rb.estimates[q], rt.estimates[q]
        z = (t.value - b.value) / np.hypot(b.err, t.err)
        assert abs(z) < 3.0, (q, b, t, z)
    t2, t3 = rt.estimates["temperature_2"], rt.estimates["temperature_3"]
    assert abs(t2.value - t3.value) < 3.0 * np.hypot(t2.err, t3.err), (t2, t3)
    halves = rt.estimates["eta_k_2"].value + rt.estimates["eta_k_3"].value
    assert abs(halves + rt.estimates["eta_k_1"].value - rt.estimates["eta_k"].value) < 1e-9
    # the binary's kinetic parts: species 1 as the ternary's, species 2 as its two halves (whose
    # errors, from one run, add: their correlation is not known)
    b1, b2 = rb.estimates["eta_k_1"], rb.estimates["eta_k_2"]
    t1, t2, t3 = (rt.estimates[f"eta_k_{i}"] for i in (1, 2, 3))
    assert abs(t1.value - b1.value) < 3.0 * np.hypot(b1.err, t1.err), (b1, t1)
    assert abs(halves - b2.value) < 3.0 * np.hypot(b2.err, t2.err + t3.err), (b2, t2, t3)
    assert abs(b1.value + b2.value - rb.estimates["eta_k"].value) < 1e-9


def test_a_ternary_at_alpha_0_9_is_within_3_percent_of_gdh():
    mixture = Mixture.from_species([(0.5, 1.0, 1.0), (0.3, 2.0, 1.3), (0.2, 4.0, 1.6)], phi=0.1, alpha=0.9)
    sim = Simulator(mixture, theories=["gdh"])
    result = sim.run(RunConfig(particles=6000, replicas=4, seed=5, target_error=0.004))
    gdh = sim.theory_values()["gdh"]
    assert result.converged, result.warnings
    assert result.estimates["eta"].err < 0.004 * result.estimates["eta"].value
    for q in ("eta", "eta_k", "eta_c"):
        assert abs(result.estimates[q].value / float(gdh[q]) - 1) < 0.03, (q, result.estimates[q], gdh[q])
    # zeta* is GDH's zeroth order, exact up to the Sonine correction: well inside 1 %
    assert abs(result.estimates["zeta"].value / float(gdh["zeta"]) - 1) < 0.01


CALIBRATED = ("eta", "eta_k_1", "eta_k_3", "temperature_3", "zeta")


def test_the_errors_of_a_ternary_match_its_seed_to_seed_scatter():
    """16 seeds of a small ternary run: the scatter of each estimate over the seeds against the mean reported
    error.  With 16 seeds the ratio is known to about 18 %, so [0.6, 1.5] holds a calibrated error (ratio 1)
    at about 2.5 standard deviations either side and fails one off by a factor 2 (the binary's estimator is
    calibrated on 80 runs in test_design.py; this checks the per-species errors of s > 2)."""
    mixture = Mixture.from_species([(0.5, 1.0, 1.0), (0.3, 2.0, 1.3), (0.2, 4.0, 1.6)], phi=0.1, alpha=0.9)
    sim = Simulator(mixture)
    runs = [
        sim.run(RunConfig(particles=1500, replicas=2, collisions_per_particle=300, seed=100 + k)) for k in range(16)
    ]
    for q in CALIBRATED:
        values = np.array([r.estimates[q].value for r in runs])
        errors = np.array([r.estimates[q].err for r in runs])
        ratio = values.std(ddof=1) / np.sqrt(np.mean(errors**2))
        assert 0.6 < ratio < 1.5, (q, ratio)
