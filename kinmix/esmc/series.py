"""Estimators of a transient run's time series: ``eta*`` binned in collisions per particle, the tail average.

They read the sample tables of a run's replicas (``kinmix.esmc.replica.COLUMNS``),
as the store keeps them, and serve the ``eta_ratio_vs_astar2`` quantity.
"""

from __future__ import annotations

import math

import numpy as np

from kinmix.esmc.replica import COL


def binned_series(tables: list, dim: int, bin_collisions: float) -> list[dict]:
    """Replica-averaged ``eta*`` and ``a*^2`` in bins of ``bin_collisions`` collisions per particle.

    Returns one dict per bin with ``cpp`` (bin centre), ``astar2``, ``eta`` and
    ``eta_err`` (standard error over replicas; ``None`` for one replica).
    """
    per_replica = []
    for t in tables:
        cpp = t[:, COL["cpp"]]
        w = t[:, COL["duration"]]
        a = t[:, COL["astar"]]
        pxy = t[:, COL["pk_xy"]] + t[:, COL["pc_xy"]]
        start = np.concatenate([[0.0], cpp[:-1]])
        idx = np.floor((0.5 * (start + cpp)) / bin_collisions).astype(int)
        nbin = int(idx.max()) + 1 if len(idx) else 0
        W = np.bincount(idx, weights=w, minlength=nbin)
        A = np.bincount(idx, weights=w * a, minlength=nbin)
        S = np.bincount(idx, weights=w * pxy, minlength=nbin)
        with np.errstate(divide="ignore", invalid="ignore"):
            per_replica.append((W, A / W, -S / A))
    nbin = min(len(p[0]) for p in per_replica) if per_replica else 0
    out = []
    for b in range(nbin):
        astar = np.array([p[1][b] for p in per_replica])
        eta = np.array([p[2][b] for p in per_replica])
        if not (np.all(np.isfinite(eta)) and np.all(np.isfinite(astar))) or np.any([p[0][b] <= 0 for p in per_replica]):
            continue
        err = float(eta.std(ddof=1) / math.sqrt(len(eta))) if len(eta) > 1 else None
        out.append(
            {
                "cpp": (b + 0.5) * bin_collisions,
                "astar2": float(astar.mean() ** 2),
                "eta": float(eta.mean()),
                "eta_err": err,
            }
        )
    return out


def tail_ratio(tables: list, dim: int, reference: float, fraction: float = 0.25):
    """Plain replica average of ``eta*/eta_E*`` over the last ``fraction`` of each run, with ``<a*^2>``."""
    values, a2 = [], []
    for t in tables:
        cpp = t[:, COL["cpp"]]
        late = cpp >= (1 - fraction) * cpp[-1]
        w = t[late, COL["duration"]]
        a = t[late, COL["astar"]]
        pxy = t[late, COL["pk_xy"]] + t[late, COL["pc_xy"]]
        values.append(-np.sum(w * pxy) / np.sum(w * a) / reference)
        a2.append(np.sum(w * a * a) / np.sum(w))
    v = np.array(values)
    err = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else None
    return float(v.mean()), err, float(np.mean(a2))


__all__ = ["binned_series", "tail_ratio"]
