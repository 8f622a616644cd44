"""One replica of the ESMC simulation: its kernel state and its recorded samples.

A replica advances in *samples* of about ``sample_every`` collisions per
particle; each sample is one row of :data:`COLUMNS` (time averages over the
sample, reduced units of eq. 5.1.1).  The time step is re-chosen at every sample
from the current partial temperatures, so it follows ``T(t)`` in the transient
protocol.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from ..errors import SimulationError
from . import kernel as K

COLUMNS = ("cpp", "duration", "T", "astar", "pk_xx", "pk_yy", "pk_zz", "pk_xy",
           "pc_xx", "pc_yy", "pc_zz", "pc_xy", "t1", "t2", "zeta", "accepted", "candidates", "exceedances")
COL = {name: i for i, name in enumerate(COLUMNS)}

#: a majorant exceeded by more than this fraction of the run's candidates stops it ...
MAX_EXCEEDANCE_FRACTION = 1e-3
#: ... once more than this many exceedances have occurred in the run
MIN_EXCEEDANCES = 50


@attrs.frozen(eq=False)
class KernelParams:
    """The mixture as the kernel sees it (simulation units: ``T0 = 1``)."""

    dim: int
    masses: np.ndarray      # (2,)
    sigma: np.ndarray       # (2, 2) sigma_ij
    densities: np.ndarray   # (2,) n_j
    chi: np.ndarray         # (2, 2)
    alpha: np.ndarray       # (2, 2)
    nu_coef: float          # nu(T) = nu_coef sqrt(T), eq. (5.1.2)
    n0: int
    n1: int

    @classmethod
    def from_mixture(cls, mixture, chi, nu_coef, n0, n1):
        def c(x):
            return np.ascontiguousarray(np.asarray(x, dtype=np.float64))
        return cls(dim=mixture.dim, masses=c(mixture.masses), sigma=c(mixture.sigma_ij),
                   densities=c(mixture.densities), chi=c(chi), alpha=c(mixture.alpha_ij),
                   nu_coef=float(nu_coef), n0=int(n0), n1=int(n1))

    @property
    def particles(self) -> int:
        return self.n0 + self.n1

    def pair_rates(self, temperatures):
        """Enskog collision frequency of one particle of ``i`` with species ``j`` (Maxwellian estimate)."""
        d = self.dim
        m = self.masses
        u = np.sqrt(temperatures[:, None] / m[:, None] + temperatures[None, :] / m[None, :])
        mean_speed = u * math.sqrt(2) * math.gamma((d + 1) / 2) / math.gamma(d / 2)
        return (self.densities[None, :] * self.chi * self.sigma ** (d - 1)
                * K.hemisphere_flux(d) * mean_speed)


@attrs.define(eq=False)
class Replica:
    """The evolving state of one replica and the samples it recorded."""

    params: KernelParams
    state: K.ReplicaState
    shear_rate: float            # physical a
    weights: tuple               # (w_loss, w_heat)
    astar: float = 0.0           # the reduced shear rate this replica was started with
    index: int = 0
    accepted: float = 0.0        # accepted collisions so far
    steps: int = 0
    samples: list = attrs.Factory(list)
    candidates: float = 0.0      # candidates so far
    exceedances: float = 0.0     # majorant exceedances so far

    @property
    def collisions_per_particle(self) -> float:
        return 2.0 * self.accepted / self.params.particles

    def temperatures(self):
        """Partial temperatures ``T_s`` and the total ``T`` (simulation units)."""
        d = self.params.dim
        mom = K.physical_moments(self.state.moments, self.state.frame)
        tr = np.trace(mom, axis1=1, axis2=2)
        ts = tr / (d * np.array([self.params.n0, self.params.n1]))
        return ts, float(tr.sum() / (d * self.params.particles))

    def advance(self, target_cpp: float, time_step: float, sample_every: float, on_sample=None):
        """Run until ``target_cpp`` collisions per particle, recording a sample each ``sample_every``."""
        p, s = self.params, self.state
        x = np.array([p.n0, p.n1]) / p.particles
        while self.collisions_per_particle < target_cpp:
            ts, _ = self.temperatures()
            rates = p.pair_rates(ts)
            dt = time_step / float(rates.max())
            per_particle = float(np.sum(x[:, None] * rates))
            want = min(sample_every, target_cpp - self.collisions_per_particle)
            nsteps = max(1, int(math.ceil(want / (per_particle * dt))))
            acc = K.new_accumulators()
            status, step = K.run_steps(s.v, s.frame, s.moments, s.kappa, s.remainder, s.rng,
                                       p.masses, p.sigma, p.densities, p.chi, p.alpha,
                                       self.shear_rate, dt, nsteps, self.weights[0], self.weights[1],
                                       p.nu_coef, p.n0, p.n1, acc)
            if status != K.STATUS_OK:
                raise SimulationError(f"replica {self.index}: {K.STATUS_NAMES[status]} at step "
                                      f"{self.steps + step}")
            self.steps += nsteps
            self._record(acc)
            if on_sample is not None:
                on_sample(self)

    def _record(self, acc):
        time = acc[K.ACC_TIME]
        accepted = acc[K.ACC_ACCEPTED:K.ACC_ACCEPTED + 4].sum()
        candidates = acc[K.ACC_CANDIDATES:K.ACC_CANDIDATES + 4].sum()
        exceed = acc[K.ACC_EXCEEDANCES:K.ACC_EXCEEDANCES + 4].sum()
        self.accepted += accepted
        pk = acc[K.ACC_PK:K.ACC_PK + 9].reshape(3, 3) / time
        pc = acc[K.ACC_PC:K.ACC_PC + 9].reshape(3, 3) / time
        ts = acc[K.ACC_TS:K.ACC_TS + 2] / time
        _, T = self.temperatures()
        row = np.array([self.collisions_per_particle, time, T, acc[K.ACC_ASTAR] / time,
                        pk[0, 0], pk[1, 1], pk[2, 2], pk[0, 1], pc[0, 0], pc[1, 1], pc[2, 2], pc[0, 1],
                        ts[0], ts[1], acc[K.ACC_ZETA] / time, accepted, candidates, exceed])
        if not np.all(np.isfinite(row)):
            bad = [COLUMNS[i] for i in np.flatnonzero(~np.isfinite(row))]
            raise SimulationError(f"replica {self.index}: non-finite {', '.join(bad)} at step {self.steps}")
        self.samples.append(row)
        self.exceedances += exceed
        self.candidates += candidates
        total_exceed, total_candidates = self.exceedances, self.candidates
        if total_exceed > MIN_EXCEEDANCES and total_exceed > MAX_EXCEEDANCE_FRACTION * total_candidates:
            raise SimulationError(f"replica {self.index}: collision majorant exceeded by {int(total_exceed)} of "
                                  f"{int(total_candidates)} candidates (> {MAX_EXCEEDANCE_FRACTION:g}) "
                                  f"by step {self.steps}")

    def sample_table(self) -> np.ndarray:
        return np.array(self.samples).reshape(-1, len(COLUMNS))


@attrs.frozen(eq=False)
class ReplicaOutcome:
    """What :meth:`Simulator.estimate` needs of a finished replica (picklable, no kernel state)."""

    astar: float
    index: int
    accepted: float
    samples: np.ndarray

    def sample_table(self) -> np.ndarray:
        return self.samples

    def as_arrays(self) -> dict:
        return {"astar": np.array(self.astar), "index": np.array(self.index),
                "accepted": np.array(self.accepted), "samples": self.samples}

    @classmethod
    def from_arrays(cls, arrays) -> "ReplicaOutcome":
        return cls(astar=float(arrays["astar"]), index=int(arrays["index"]), accepted=float(arrays["accepted"]),
                   samples=np.asarray(arrays["samples"], dtype=float))


def outcome(replica: Replica) -> ReplicaOutcome:
    """The picklable result of a finished replica."""
    return ReplicaOutcome(astar=replica.astar, index=replica.index, accepted=replica.accepted,
                          samples=replica.sample_table())
