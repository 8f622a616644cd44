"""Statistical inefficiency and equilibration detection against exact facts.

An AR(1) process ``x_t = phi x_{t-1} + e_t`` has ``rho(t) = phi^t`` and the exact
statistical inefficiency ``g = (1 + phi)/(1 - phi)``.
"""

from __future__ import annotations

import numpy as np
import pytest

from kinmix.esmc.timeseries import (
    ERROR_WINDOW_C,
    detect_equilibration,
    error_inefficiency,
    mean_error,
    statistical_inefficiency,
)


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


def test_error_inefficiency_on_ar1_against_the_exact_variance_of_the_mean():
    """The error of a mean from :func:`error_inefficiency`, against the exact variance of the mean of N
    samples of AR(1), ``s^2/N^2 [N + 2 sum_k (N - k) phi^k]``, over 2000 series of 50 g (the shortest the
    ESMC's checks accept): the plain windowed sum is 3-6 % low in variance; the wide, corrected one
    over-corrects a process whose correlation is one exponential, 15-30 % high (7-14 % in the error), where
    on ESMC runs, whose errors the plain sum leaves 4-17 % optimistic, it is calibrated
    (docs/simulation.md, "Errors"). Both pinned here, with the exact route."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(5)
    phi = 0.9
    g = (1 + phi) / (1 - phi)
    n = int(50 * g)
    x = lfilter([1.0], [1.0, -phi], rng.standard_normal((2000, n + 2000)), axis=1)[:, 2000:]
    k = np.arange(1, n)
    exact = (n + 2 * np.sum((n - k) * phi**k)) / n**2 / (1 - phi**2)
    # the series themselves: their means scatter as the exact variance says (2000 series: +-3 %)
    assert np.var(x.mean(axis=1), ddof=1) / exact == pytest.approx(1.0, abs=0.07)
    plain = np.mean([mean_error(s, statistical_inefficiency(s)) ** 2 for s in x]) / exact
    wide = np.mean([mean_error(s, error_inefficiency(s)[0]) ** 2 for s in x]) / exact
    assert 0.9 <= plain <= 1.0
    assert 1.15 <= wide <= 1.3
    # the plain g and window are those of statistical_inefficiency; the wide window is ERROR_WINDOW_C g
    g_err, m_err, g_plain, m_plain = error_inefficiency(x[0])
    assert (g_plain, m_plain) == statistical_inefficiency(x[0], with_window=True)
    assert m_err > m_plain and m_err >= ERROR_WINDOW_C * 0.5 * g_plain
    assert error_inefficiency(np.ones(10)) == (1.0, 0, 1.0, 0)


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
