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
    # 100 series of 200 g each (at least 2000 samples): the mean estimate is at most 3 %
    # low and 10 % high (the first-order mean correction errs on the safe side)
    n = max(2000, int(200 * exact))
    est = [statistical_inefficiency(ar1(phi, n, rng)) for _ in range(100)]
    assert 0.97 * exact <= np.mean(est) <= 1.10 * exact


def test_short_series_are_corrected_for_the_mean():
    """At 100 g per series the plain windowed sum is 10 % low; the corrected one is not low."""
    rng = np.random.default_rng(2)
    phi = 0.9
    exact = (1 + phi) / (1 - phi)
    est = [statistical_inefficiency(ar1(phi, int(100 * exact), rng)) for _ in range(200)]
    assert 0.97 * exact <= np.mean(est) <= 1.12 * exact


def test_mean_error_is_calibrated_on_ar1():
    rng = np.random.default_rng(3)
    phi = 0.8
    g_exact = (1 + phi) / (1 - phi)
    means, errs = [], []
    for _ in range(400):
        x = ar1(phi, 60 * int(g_exact), rng)
        means.append(x.mean())
        errs.append(mean_error(x, statistical_inefficiency(x)))
    ratio = np.std(means, ddof=1) / np.mean(errs)
    assert 0.93 <= ratio <= 1.07


def test_pooled_replicas_and_constant_series():
    rng = np.random.default_rng(4)
    phi = 0.7
    exact = (1 + phi) / (1 - phi)
    series = [ar1(phi, 2000 + 300 * k, rng) for k in range(4)]  # unequal lengths
    assert statistical_inefficiency(series) == pytest.approx(exact, rel=0.1)
    assert statistical_inefficiency(np.ones(100)) == 1.0


def test_equilibration_detection_finds_an_initial_transient():
    rng = np.random.default_rng(5)
    x = ar1(0.8, 4000, rng)
    x[:400] += np.linspace(20.0, 0.0, 400)  # a relaxation over the first 10 %
    t0, at_edge = detect_equilibration(x)
    assert 300 <= t0 <= 800 and not at_edge
    stationary, at_edge = detect_equilibration(ar1(0.8, 4000, rng))
    assert stationary <= 400 and not at_edge


def test_a_series_still_relaxing_is_at_the_edge():
    rng = np.random.default_rng(6)
    x = ar1(0.5, 1000, rng) + np.linspace(30.0, 0.0, 1000)
    t0, at_edge = detect_equilibration(x)
    assert at_edge and t0 == 500
