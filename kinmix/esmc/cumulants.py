"""The fourth cumulants of the simulated velocity distributions, ``a_2,i = d/(d+2) <V^4>_i/<V^2>_i^2 - 1``.

Measured outside the Markov chain: at the end of every segment each replica's peculiar velocities are read
(:func:`kinmix.esmc.kernel.physical_velocities`, a copy) and each species' ``sum V^2``, ``sum V^4`` kept
(:class:`Snapshots`, the ``on_segment`` observer of :meth:`kinmix.esmc.simulator.Simulator.run`).  Nothing
the kernel draws or records changes, so the sample tables, checkpoints and store files stay bitwise
those of a run without it.  :func:`estimate` discards the snapshots of the warm-up (a fraction of each
replica's length), averages each replica's ``a_2,i`` over the rest and gives the mean over the
independent replicas with its standard error (their scatter over ``sqrt(R)``).  Under shear the
distribution is anisotropic and this isotropic ``a_2,i`` includes its ``O(a*^2)`` part.
"""

from __future__ import annotations

import threading

import attrs
import numpy as np


def species_sums(velocities: np.ndarray, starts, counts) -> np.ndarray:
    """``(N_i, sum V^2, sum V^4)`` of each species, shape ``(s, 3)``, from peculiar velocities ``(N, d)``."""
    v2 = np.sum(np.asarray(velocities, dtype=np.float64) ** 2, axis=1)
    out = np.empty((len(counts), 3))
    for i, (lo, n) in enumerate(zip(starts, counts)):
        part = v2[lo : lo + n]
        out[i] = (n, part.sum(), np.sum(part * part))
    return out


def fourth_cumulant(sums: np.ndarray, d: int) -> np.ndarray:
    """``a_2 = d/(d+2) <V^4>/<V^2>^2 - 1`` from :func:`species_sums` (any leading axes before ``(s, 3)``)."""
    n, s2, s4 = sums[..., 0], sums[..., 1], sums[..., 2]
    return d / (d + 2) * (s4 / n) / (s2 / n) ** 2 - 1


@attrs.define
class Snapshots:
    """The observer: each replica's ``(collisions per particle, species_sums)`` at every segment end."""

    dim: int
    records: dict = attrs.Factory(dict)  # (a*, replica index) -> list of (cpp, sums)
    _lock: threading.Lock = attrs.Factory(threading.Lock)

    def __call__(self, replica) -> None:
        from kinmix.esmc import kernel as K  # numba loads with the first run, not on import

        p = replica.params
        sums = species_sums(K.physical_velocities(replica.state.v, replica.state.frame), p.starts, p.counts)
        with self._lock:
            self.records.setdefault((replica.astar, replica.index), []).append((replica.collisions_per_particle, sums))


@attrs.frozen
class CumulantEstimate:
    """``a_2,i`` at one shear rate: ``value`` and ``error`` (one standard error) of shape ``(s,)``, from
    ``replicas`` replicas of ``snapshots`` segment ends each after the warm-up."""

    astar: float
    value: np.ndarray
    error: np.ndarray
    replicas: int
    snapshots: int


def estimate(snapshots: Snapshots, warmup_fraction: float = 0.25) -> list[CumulantEstimate]:
    """The ``a_2,i`` of each shear rate: per replica the mean over its snapshots after the first
    ``warmup_fraction`` of its length, then mean and standard error over the replicas (at least two)."""
    by_rate: dict = {}
    kept: dict = {}
    for (astar, _), rows in sorted(snapshots.records.items()):
        end = max(c for c, _ in rows)
        after = [sums for c, sums in rows if c > warmup_fraction * end]
        if not after:
            continue
        a2 = fourth_cumulant(np.array(after), snapshots.dim)  # (snapshots, s)
        by_rate.setdefault(astar, []).append(a2.mean(axis=0))
        kept[astar] = min(kept.get(astar, len(after)), len(after))
    out = []
    for astar, values in sorted(by_rate.items()):
        values = np.array(values)
        R = len(values)
        error = values.std(axis=0, ddof=1) / np.sqrt(R) if R > 1 else np.full(values.shape[1], np.nan)
        out.append(CumulantEstimate(astar, values.mean(axis=0), error, R, kept[astar]))
    return out


def measure(simulator, config, warmup_fraction: float = 0.25, **run_options):
    """``(result, estimates)``: :meth:`Simulator.run` with a :class:`Snapshots` observer, and :func:`estimate`."""
    snaps = Snapshots(dim=simulator.mixture.dim)
    result = simulator.run(config, on_segment=snaps, **run_options)
    return result, estimate(snaps, warmup_fraction)
