"""From recorded samples to Navier-Stokes estimates with standard errors.

* Within one run the samples are time-weighted; the error of a single replica
  comes from batch means (``BATCHES`` batches).
* Across replicas the estimate is the mean and the error the standard error of
  the replica values (independent streams).
* Several steady shear rates are extrapolated linearly in ``a*^2 -> 0`` by
  weighted least squares.
* A transient run is fitted, per replica, by ``y(a*) = y0 + c a*^2`` over the
  samples after ``TRANSIENT_SKIP`` of its length.
"""

from __future__ import annotations

import attrs
import numpy as np

from .replica import COL

BATCHES = 10
TRANSIENT_SKIP = 0.25
QUANTITIES = ("eta", "eta_k", "eta_c", "temperature_ratio", "zeta", "pressure_k", "pressure_c")


@attrs.frozen
class Estimate:
    """A value with its standard error (``err`` is ``None`` where it cannot be estimated)."""

    value: float | None
    err: float | None


def sample_observables(table: np.ndarray, dim: int) -> dict:
    """Per-sample reduced observables (arrays), from a replica's sample table."""
    a = table[:, COL["astar"]]
    with np.errstate(divide="ignore", invalid="ignore"):
        eta_k = np.where(a > 0, -table[:, COL["pk_xy"]] / a, np.nan)
        eta_c = np.where(a > 0, -table[:, COL["pc_xy"]] / a, np.nan)
    trace = ["xx", "yy", "zz"][:dim]
    return {
        "astar": a,
        "eta_k": eta_k,
        "eta_c": eta_c,
        "eta": eta_k + eta_c,
        "temperature_ratio": table[:, COL["t1"]] / table[:, COL["t2"]],
        "zeta": table[:, COL["zeta"]],
        "pressure_k": sum(table[:, COL["pk_" + c]] for c in trace) / dim,
        "pressure_c": sum(table[:, COL["pc_" + c]] for c in trace) / dim,
    }


def _weighted_mean(values, weights):
    return float(np.sum(values * weights) / np.sum(weights))


def run_means(table: np.ndarray, dim: int) -> tuple[dict, dict]:
    """Time-weighted means and batch-means errors of each observable over a steady run."""
    obs = sample_observables(table, dim)
    w = table[:, COL["duration"]]
    # eta from the ratio of mean stress to mean shear rate (not the mean of ratios)
    mean_a = _weighted_mean(obs["astar"], w)
    means, errs = {}, {}
    for q in QUANTITIES:
        if q.startswith("eta"):
            if mean_a <= 0:
                means[q], errs[q] = None, None
                continue
            stress = obs[q] * obs["astar"]
            means[q] = _weighted_mean(stress, w) / mean_a
            errs[q] = _batch_error(stress / mean_a, w)
        else:
            means[q] = _weighted_mean(obs[q], w)
            errs[q] = _batch_error(obs[q], w)
    means["astar"] = mean_a
    return means, errs


def _batch_error(values, weights):
    n = len(values)
    if n < 2 * BATCHES:
        return None
    edges = np.linspace(0, n, BATCHES + 1).astype(int)
    batch = np.array([_weighted_mean(values[a:b], weights[a:b]) for a, b in zip(edges[:-1], edges[1:])])
    return float(batch.std(ddof=1) / np.sqrt(BATCHES))


def combine_replicas(values: list, batch_errors: list) -> Estimate:
    """Mean over replicas; the error from their scatter (or batch means for one replica)."""
    if any(v is None for v in values):
        return Estimate(None, None)
    vals = np.asarray(values, dtype=float)
    if len(vals) >= 2:
        return Estimate(float(vals.mean()), float(vals.std(ddof=1) / np.sqrt(len(vals))))
    err = batch_errors[0]
    return Estimate(float(vals[0]), None if err is None else float(err))


def extrapolate(shear_rates, estimates: list) -> Estimate:
    """Weighted least-squares line in ``a*^2`` through the estimates, read at ``a* = 0``."""
    pts = [(a, e) for a, e in zip(shear_rates, estimates) if e.value is not None]
    if not pts:
        return Estimate(None, None)
    if len(pts) == 1:
        return pts[0][1]
    x = np.array([a * a for a, _ in pts])
    y = np.array([e.value for _, e in pts])
    errs = np.array([np.nan if e.err is None else e.err for _, e in pts])
    errs = np.maximum(errs, 1e-9 * np.max(np.abs(y)))  # exactly held quantities (p_k in steady runs)
    w = 1.0 / errs**2 if np.all(np.isfinite(errs)) and np.all(errs > 0) else np.ones_like(x)
    A = np.stack([np.ones_like(x), x], axis=1)
    cov = np.linalg.inv(A.T @ (w[:, None] * A))
    beta = cov @ (A.T @ (w * y))
    err = float(np.sqrt(cov[0, 0])) if np.all(np.isfinite(errs)) else None
    return Estimate(float(beta[0]), err)


def transient_fit(table: np.ndarray, dim: int, quantity: str) -> float | None:
    """``y0`` of ``y(a*) = y0 + c a*^2`` over the late part of one transient run."""
    obs = sample_observables(table, dim)
    cpp = table[:, COL["cpp"]]
    late = cpp >= TRANSIENT_SKIP * cpp[-1]
    y = obs[quantity][late]
    a = obs["astar"][late]
    w = table[late, COL["duration"]]
    ok = np.isfinite(y)
    if ok.sum() < 3:
        return None
    y, a, w = y[ok], a[ok], w[ok]
    if np.ptp(a) <= 0:
        return _weighted_mean(y, w)
    A = np.stack([np.ones_like(a), a * a], axis=1)
    beta, *_ = np.linalg.lstsq(A * np.sqrt(w)[:, None], y * np.sqrt(w), rcond=None)
    return float(beta[0])
