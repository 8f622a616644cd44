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
mean. The windowed sum itself is left uncorrected for that mean: a first-order
correction (``g / (1 - (2M - g)/N)``) was measured and dropped -- it made the ESMC's
errors 4 % more conservative where they already were (Fig. 1 mixture) while
helping only runs near the shortest length the checks accept (docs/simulation.md,
"Errors").
"""

from __future__ import annotations

import numpy as np

#: Sokal's window constant: sum the autocorrelation up to lag M with M >= WINDOW_C g(M)
WINDOW_C = 5.0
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


def _windowed(rho: np.ndarray) -> tuple[float, int]:
    """``(g, M)``: ``g = 1 + 2 sum_{t=1}^{M} rho(t)`` with Sokal's window ``M``."""
    g = 2.0 * np.cumsum(rho) - 1.0
    inside = np.arange(len(rho)) < WINDOW_C * np.maximum(g, 1.0)
    m = int(np.argmin(inside)) if not inside.all() else len(rho) - 1
    return float(max(G_FLOOR, g[m])), m


def statistical_inefficiency(series, with_window: bool = False):
    """Pooled statistical inefficiency ``g`` of one or several series of one process.

    ``series`` is a 1-D array or a sequence of them (replicas, possibly of different
    lengths); each is taken about its own mean and the autocovariances are pooled
    lag by lag. A constant series has ``g = 1``; an anticorrelated one ``g < 1`` (not
    below :data:`G_FLOOR`). ``with_window`` returns ``(g, M)`` with Sokal's window ``M``.
    """
    if isinstance(series, np.ndarray) and series.ndim == 1:
        series = [series]
    series = [np.asarray(s, dtype=float) for s in series if len(s) > 1]
    if not series:
        return (1.0, 0) if with_window else 1.0
    n_max = max(len(s) for s in series)
    total = np.zeros(n_max)
    for s in series:
        total[: len(s)] += _autocovariance_sums(s)
    if not total[0] > 0.0:
        return (1.0, 0) if with_window else 1.0
    g, m = _windowed(total / total[0])
    return (g, m) if with_window else g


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
