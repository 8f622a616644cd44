"""Statistical inefficiency and equilibration detection against exact facts.

An AR(1) process ``x_t = phi x_{t-1} + e_t`` has ``rho(t) = phi^t`` and the exact
statistical inefficiency ``g = (1 + phi)/(1 - phi)``.
"""

from __future__ import annotations

import numpy as np
import pytest

from kinmix.esmc.timeseries import detect_equilibration, mean_error, statistical_inefficiency


def ar1(phi, n, rng, burn=1000):
    e = rng.standard_normal(n + burn)
    x = np.empty(n + burn)
    x[0] = e[0] / np.sqrt(1 - phi * phi)
    for t in range(1, n + burn):
        x[t] = phi * x[t - 1] + e[t]
    return x[burn:]


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.8, 0.95])
def test_statistical_inefficiency_of_ar1_is_exact_on_average(phi):
    rng = np.random.default_rng(1)
    exact = (1 + phi) / (1 - phi)
    # 100 series of 200 g each (at least 2000 samples): the mean estimate within 3 %
    n = max(2000, int(200 * exact))
    est = [statistical_inefficiency(ar1(phi, n, rng)) for _ in range(100)]
    assert np.mean(est) == pytest.approx(exact, rel=0.03)


def test_short_series_are_a_little_low():
    """At 100 g per series the windowed sum is ~4 % low (the mean was subtracted); the
    ESMC's checks ask for >= 50 g pooled, and its calibration test measures the rest."""
    rng = np.random.default_rng(2)
    phi = 0.9
    exact = (1 + phi) / (1 - phi)
    est = [statistical_inefficiency(ar1(phi, int(100 * exact), rng)) for _ in range(200)]
    assert 0.92 * exact <= np.mean(est) <= exact


def test_mean_error_is_calibrated_on_ar1():
    rng = np.random.default_rng(3)
    phi = 0.8
    g_exact = (1 + phi) / (1 - phi)
    means, errs = [], []
    for _ in range(400):
        x = ar1(phi, 150 * int(g_exact), rng)
        means.append(x.mean())
        errs.append(mean_error(x, statistical_inefficiency(x)))
    ratio = np.std(means, ddof=1) / np.mean(errs)
    assert 0.93 <= ratio <= 1.07


def test_pooled_replicas_and_constant_series():
    rng = np.random.default_rng(4)
    phi = 0.7
    exact = (1 + phi) / (1 - phi)
    # 8 series of unequal lengths, 3.4e5 samples in all: the pooled estimate's own
    # scatter is about 2 %, so 5 % is 2.5 of its standard deviations
    series = [ar1(phi, 40000 + 1000 * k, rng) for k in range(8)]
    assert statistical_inefficiency(series) == pytest.approx(exact, rel=0.05)
    assert statistical_inefficiency(np.ones(100)) == 1.0


def test_equilibration_detection_finds_an_initial_transient():
    rng = np.random.default_rng(5)
    x = ar1(0.8, 4000, rng)
    x[:400] += np.linspace(20.0, 0.0, 400)  # a relaxation over the first 10 %
    assert 300 <= detect_equilibration(x) <= 800
    # a stationary series: the earliest start within 25 % of the best, not the noise's pick
    assert detect_equilibration(ar1(0.8, 4000, rng)) <= 400
