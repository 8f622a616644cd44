"""Correlated time series: statistical inefficiency and automatic equilibration detection.

The methods are the standard ones of molecular simulation, written here in a few
lines of numpy (see ``ARCHITECTURE.md`` for why no library is imported for them):

* the **statistical inefficiency** ``g = 1 + 2 sum_t rho(t)`` (``g/2`` is the
  integrated autocorrelation time in samples) from the FFT autocorrelation, summed
  over Sokal's automatic window: the smallest ``M`` with ``M >= WINDOW_C g(M)``
  (as ``emcee.autocorr.integrated_time``, ``c = 5``). Several replicas of the same
  process are pooled lag by lag, each about its own mean.
* **equilibration detection** as in ``pymbar.timeseries.detect_equilibration``
  (Chodera 2016): the start ``t0`` that maximises the number of effectively
  independent samples ``(N - t0)/g(t0)`` of what is left.

The variance of a mean of ``N`` correlated samples is ``C(0) g / (N - g)``: the
``N - g`` undoes, to first order, the bias of ``C(0)`` measured about the sample
mean. The error of a mean uses :func:`error_inefficiency`: the autocorrelation,
measured about the sample mean, is biased low by about ``g/N`` at every lag, so the
windowed sum lacks about ``(2M - g)/N`` of ``g``; it is summed over a wider window
(:data:`ERROR_WINDOW_C`) and corrected to first order, ``g / (1 - (2M - g)/N)``, never
below the plain ``g``. On 200 short ESMC runs of two mixtures this took the seed scatter
over the mean reported error of the slowly correlated observables (kinetic stress,
temperature ratio, the Rao-Blackwellised collisional stress) from 1.04-1.17 to 0.97-1.06
(docs/simulation.md, "Errors"). :func:`statistical_inefficiency` itself (the warm-up, the checks of the
run's length) is the plain windowed sum.
"""

from __future__ import annotations

import numpy as np

#: Sokal's window constant: sum the autocorrelation up to lag M with M >= WINDOW_C g(M)
WINDOW_C = 5.0
#: the window constant of :func:`error_inefficiency` (the error of a mean): wider, because the
#: first-order correction of the mean's bias removes most of the noise a wide window lets in
ERROR_WINDOW_C = 10.0
#: :func:`error_inefficiency` corrects ``g`` by at most this factor (a window of half the run)
MAX_BIAS_CORRECTION = 2.0
#: the smallest statistical inefficiency reported (anticorrelated series have g < 1)
G_FLOOR = 0.05
#: the earliest start whose effective sample count is within this fraction of the best
EQUILIBRATION_TOLERANCE = 0.25
#: candidate starts tried by :func:`detect_equilibration`
EQUILIBRATION_GRID = 24


def _autocovariance_sums(x: np.ndarray) -> np.ndarray:
    """``sum_i (x_i - m)(x_{i+t} - m)`` for every lag ``t`` (FFT, zero-padded)."""
    y = np.asarray(x, dtype=float) - np.mean(x)
    n = len(y)
    size = 1 << int(2 * n - 1).bit_length()
    f = np.fft.rfft(y, size)
    return np.fft.irfft(f * np.conj(f), size)[:n]


def _windowed(rho: np.ndarray, c: float = WINDOW_C) -> tuple[float, int]:
    """``(g, M)``: ``g = 1 + 2 sum_{t=1}^{M} rho(t)`` with Sokal's window ``M`` (constant ``c``)."""
    g = 2.0 * np.cumsum(rho) - 1.0
    inside = np.arange(len(rho)) < c * np.maximum(g, 1.0)
    m = int(np.argmin(inside)) if not inside.all() else len(rho) - 1
    return float(max(G_FLOOR, g[m])), m


def _pooled_rho(series) -> tuple[np.ndarray | None, list]:
    """The autocorrelation pooled lag by lag over the series (each about its own mean), and the series
    (``None`` where there is nothing to correlate: no series of two samples, or a constant one)."""
    if isinstance(series, np.ndarray) and series.ndim == 1:
        series = [series]
    series = [np.asarray(s, dtype=float) for s in series if len(s) > 1]
    if not series:
        return None, series
    n_max = max(len(s) for s in series)
    total = np.zeros(n_max)
    for s in series:
        total[: len(s)] += _autocovariance_sums(s)
    if not total[0] > 0.0:
        return None, series
    return total / total[0], series


def statistical_inefficiency(series, with_window: bool = False):
    """Pooled statistical inefficiency ``g`` of one or several series of one process.

    ``series`` is a 1-D array or a sequence of them (replicas, possibly of different
    lengths); each is taken about its own mean and the autocovariances are pooled
    lag by lag. A constant series has ``g = 1``; an anticorrelated one ``g < 1`` (not
    below :data:`G_FLOOR`). ``with_window`` returns ``(g, M)`` with Sokal's window ``M``.
    """
    rho, _ = _pooled_rho(series)
    if rho is None:
        return (1.0, 0) if with_window else 1.0
    g, m = _windowed(rho)
    return (g, m) if with_window else g


def error_inefficiency(series) -> tuple[float, int, float, int]:
    """``(g_err, M_err, g, M)``: the statistical inefficiency for the error of a mean, and the plain one.

    ``g, M``: :func:`statistical_inefficiency` with its window. ``g_err``: the windowed sum
    over the window ``M_err`` of :data:`ERROR_WINDOW_C`, corrected for the bias of an
    autocorrelation measured about the sample mean, ``g_err = g' / (1 - (2 M_err - g')/N)``
    with ``N`` the series' mean length (by at most :data:`MAX_BIAS_CORRECTION`; module
    docstring), and never below ``g``: the wide window lets in the noise of the
    autocorrelation's tail, which lowered the error of a default Fig. 1 run's replica by
    20 % and flagged its replicas as disagreeing. ``mean_error(s, g_err)`` is then the
    standard error of the mean of ``s``, with ``sum N / (2 M_err + 1)`` degrees of freedom.
    """
    rho, series = _pooled_rho(series)
    if rho is None:
        return 1.0, 0, 1.0, 0
    g, m = _windowed(rho)
    g_wide, m_wide = _windowed(rho, ERROR_WINDOW_C)
    n = float(np.mean([len(s) for s in series]))
    g_err = g_wide / max(1.0 - (2 * m_wide - g_wide) / n, 1.0 / MAX_BIAS_CORRECTION)
    # never below the plain g: the wide window lets in the noise of the tail, which can lower it
    return float(max(g_err, g)), m_wide, g, m


def mean_error(series, g: float) -> float:
    """Standard error of the mean of ``series`` with statistical inefficiency ``g``."""
    x = np.asarray(series, dtype=float)
    n = len(x)
    if n < 2:
        return float("nan")
    c0 = float(np.mean((x - x.mean()) ** 2))
    return float(np.sqrt(c0 * g / max(n - g, 1.0)))


def detect_equilibration(series, start: int = 0) -> int:
    """``t0``: where the relaxation ends, searched in ``[start, N/2]``.

    ``Neff(t) = (N - t)/g(t)`` is the number of effectively independent samples left
    after discarding ``t`` (Chodera 2016, as ``pymbar.timeseries``, maximises it). Once the relaxation is over
    ``Neff`` is flat but noisy, and its maximum lands wherever the noise puts it --
    late in the run, where the start then follows the series' own fluctuations (on
    ESMC runs this made the values scatter 11 % more than their errors). kinmix takes
    the earliest start whose ``Neff`` is within :data:`EQUILIBRATION_TOLERANCE` of
    the maximum: the end of the relaxation, not the noise's choice. (A series still
    relaxing at half its length is caught by the drift test of
    :func:`kinmix.esmc.estimate.steady`, not here.)
    """
    x = np.asarray(series, dtype=float)
    n = len(x)
    stop = max(start, n // 2)
    if n - start < 4:
        return start
    candidates = np.unique(np.linspace(start, stop, EQUILIBRATION_GRID).astype(int))
    neff = np.array([(n - t) / statistical_inefficiency(x[t:]) for t in candidates])
    first = int(np.argmax(neff >= (1.0 - EQUILIBRATION_TOLERANCE) * neff.max()))
    return int(candidates[first])
