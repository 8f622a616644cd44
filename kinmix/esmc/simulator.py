"""The ESMC simulator: composes a mixture, a pair correlation and a thermostat.

>>> from kinmix import Mixture
>>> from kinmix.esmc import Simulator, RunConfig
>>> sim = Simulator(Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8),
...                 theories=["gdh", "sm"])
>>> result = sim.run(RunConfig(particles=2000, replicas=2, collisions_per_particle=20,
...                            shear_rates=(0.1,)))  # doctest: +SKIP

The simulator builds the heavy state (velocities, kernels) only in :meth:`run`;
constructing it is cheap and validates everything first.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import attrs
import numpy as np

from .. import registry, units
from ..errors import ParameterError
from .config import RunConfig
from .estimate import QUANTITIES, Estimate, combine_replicas, extrapolate, run_means, transient_fit
from .replica import KernelParams, Replica


@attrs.frozen(eq=False)
class SimulationResult:
    """Measured Navier-Stokes quantities (reduced units, eq. 5.1.1) with standard errors.

    ``estimates`` maps each of ``eta, eta_k, eta_c, temperature_ratio, zeta,
    pressure_k, pressure_c`` to an :class:`~kinmix.esmc.estimate.Estimate`.
    ``per_shear_rate`` (steady) lists the estimates at each a*; ``samples`` holds
    every replica's sample table (see :data:`kinmix.esmc.replica.COLUMNS`).
    """

    mixture: object
    config: RunConfig
    estimates: dict
    per_shear_rate: list
    samples: list
    theories: dict
    collisions: int
    wall_time_s: float
    final_velocities: list | None = None

    def as_dict(self) -> dict:
        out = {}
        for q, e in self.estimates.items():
            out[q] = e.value
            out[q + "_err"] = e.err
        out["collisions"] = self.collisions
        out["wall_time_s"] = self.wall_time_s
        out["protocol"] = self.config.protocol
        out["shear_rates"] = list(self.config.shear_rates)
        out["per_shear_rate"] = [{"astar": a, **{q: e.value for q, e in est.items()},
                                  **{q + "_err": e.err for q, e in est.items()}}
                                 for a, est in self.per_shear_rate]
        out["theory"] = self.theories
        return out


class Simulator:
    """ESMC solution of the Enskog equation for the heated simple shear flow (Sec. V).

    Parameters
    ----------
    mixture : Mixture
        A single mixture (scalar parameters).
    chi : str or PairCorrelation, optional
        Contact values (default: the dimension's default plugin).
    thermostat : str or Thermostat
        The driving (``"gaussian"``: the paper's; ``"free-cooling"``: none).
    theories : sequence of str or KineticTheory
        Theories whose predictions are reported beside the measurement.
    """

    def __init__(self, mixture, chi=None, thermostat="gaussian", theories=()):
        if mixture.shape != ():
            raise ParameterError("mixture", f"array of shape {mixture.shape}", "a single mixture (scalar parameters)")
        self.mixture = mixture
        self.pair_correlation = registry.get("chi", chi if chi is not None else registry.default_chi(mixture.dim))
        self.thermostat = registry.get("thermostat", thermostat)
        self.theories = [registry.get("theory", t) for t in theories]
        for t in self.theories:
            t.check_dim(mixture.dim)
        self.chi = np.asarray(self.pair_correlation.chi(mixture), dtype=float)

    @property
    def elastic(self) -> bool:
        return bool(np.all(self.mixture.alpha_ij == 1.0))

    def thermostat_weights(self, protocol: str) -> tuple[float, float]:
        """``(w_loss, w_heat)`` for the kernel: which energy changes the thermostat undoes."""
        w_loss, w_heat = self.thermostat.energy_weights()
        if self.elastic:
            w_loss = 0.0  # nothing to restore: an elastic run attaches no thermostat
        if protocol == "steady":
            if w_loss != 1.0 and not self.elastic:
                raise ParameterError("thermostat", self.thermostat.name,
                                     "one that restores the inelastic loss for the steady protocol")
            w_heat = 1.0
        return float(w_loss), float(w_heat)

    def theory_values(self) -> dict:
        if not self.theories:
            return {}
        from ..cooling import homogeneous_state
        state = homogeneous_state(self.mixture, self.pair_correlation, self.thermostat)
        out = {}
        for t in self.theories:
            r = t.evaluate(state).as_dict()
            out[t.name] = {k: r[k] for k in ("eta", "eta_k", "eta_c", "temperature_ratio", "zeta")}
        return out

    # ------------------------------------------------------------------ run
    def _replicas(self, config: RunConfig, shear_rate_star: float):
        from . import kernel as K
        n1, n2 = config.species_counts(float(self.mixture.x1))
        nu_coef = float(units.collision_frequency(self.mixture, 1.0))
        params = KernelParams.from_mixture(self.mixture, self.chi, nu_coef, n1, n2)
        weights = self.thermostat_weights(config.protocol)
        seeds = np.random.SeedSequence(config.seed).spawn(config.replicas)
        return [Replica(params=params, state=K.init_state(n1, n2, self.mixture.dim, params.masses, 1.0, ss),
                        shear_rate=shear_rate_star * nu_coef, weights=weights, index=r)
                for r, ss in enumerate(seeds)]

    def run(self, config: RunConfig, progress=None, keep_velocities: bool = False) -> SimulationResult:
        """Run every replica (and, for ``steady``, every shear rate); estimate with errors.

        ``progress``, if given, is called as ``progress(done, total)`` in collisions
        per particle summed over all runs, from the calling thread.
        """
        start = time.perf_counter()
        rates = config.shear_rates
        runs = [(a, self._replicas(config, a)) for a in rates]
        total = config.collisions_per_particle * config.replicas * len(rates)
        done = {"value": 0.0}
        lock = threading.Lock()

        def on_sample(replica, last={}):
            with lock:
                key = (id(replica))
                prev = last.get(key, 0.0)
                done["value"] += replica.collisions_per_particle - prev
                last[key] = replica.collisions_per_particle

        jobs = [rep for _, reps in runs for rep in reps]

        def work(rep):
            rep.advance(config.collisions_per_particle, config.time_step, config.sample_every, on_sample)
            return rep

        with ThreadPoolExecutor(max_workers=config.workers) as pool:
            futures = [pool.submit(work, rep) for rep in jobs]
            while progress is not None and not all(f.done() for f in futures):
                progress(min(done["value"], total), total)
                time.sleep(0.2)
            for f in futures:
                f.result()
        if progress is not None:
            progress(total, total)

        dim = self.mixture.dim
        per_rate = []
        for a, reps in runs:
            if config.protocol == "steady":
                tables = [r.sample_table() for r in reps]
                post = [t[t[:, 0] > config.warmup] for t in tables]
                stats = [run_means(t, dim) for t in post]
                est = {q: combine_replicas([s[0][q] for s in stats], [s[1][q] for s in stats]) for q in QUANTITIES}
            else:
                tables = [r.sample_table() for r in reps]
                est = {}
                for q in QUANTITIES:
                    vals = [transient_fit(t, dim, q) for t in tables]
                    est[q] = combine_replicas(vals, [None] * len(vals))
                if a == 0:
                    for q in ("eta", "eta_k", "eta_c"):
                        est[q] = Estimate(None, None)
            per_rate.append((a, est))
        if config.protocol == "steady" and len(rates) > 1:
            estimates = {q: extrapolate(rates, [e[q] for _, e in per_rate]) for q in QUANTITIES}
        else:
            estimates = dict(per_rate[0][1])
        collisions = int(sum(r.accepted for _, reps in runs for r in reps))
        velocities = None
        if keep_velocities:
            from . import kernel as K
            velocities = [K.physical_velocities(r.state.v, r.state.frame) for r in runs[0][1]]
        return SimulationResult(mixture=self.mixture, config=config, estimates=estimates, per_shear_rate=per_rate,
                                samples=[(a, [r.sample_table() for r in reps]) for a, reps in runs],
                                theories=self.theory_values(), collisions=collisions,
                                wall_time_s=time.perf_counter() - start, final_velocities=velocities)
