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

import math
import time
from concurrent.futures import ThreadPoolExecutor

import attrs
import numpy as np

from .. import registry, units
from ..errors import Interrupted, ParameterError
from .config import RunConfig
from .estimate import QUANTITIES, Estimate, combine_replicas, extrapolate, steady, transient_fit
from .replica import KernelParams, Replica, ReplicaOutcome, outcome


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
    #: False when an observable has not reached a steady state or the production part
    #: is too short for a trustworthy error; ``warnings`` then says why (one line each)
    converged: bool = True
    warnings: tuple = ()
    #: steady protocol: collisions per particle discarded, per shear rate and replica
    warmup: tuple = ()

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
        out["warmup"] = [list(w) for w in self.warmup]
        out["converged"] = self.converged
        out["warnings"] = list(self.warnings)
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
    def metadata(self, config: RunConfig) -> dict:
        """What identifies a run (everything but the number of workers)."""
        from .. import __version__
        settings = attrs.asdict(config)
        settings.pop("workers")
        settings["shear_rates"] = list(settings["shear_rates"])
        return {"kinmix_version": __version__, "mixture": self.mixture.as_dict(),
                "chi": self.pair_correlation.name, "thermostat": self.thermostat.name, "config": settings}

    def prepare(self, config: RunConfig, only=None) -> list[Replica]:
        """Fresh replicas for every (shear rate, replica) pair, in that order.

        ``only=(shear_rate_index, replica_index)`` builds that one alone.  Replica
        ``r`` at shear rate ``a`` draws from ``SeedSequence(seed, spawn_key=(r, a))``
        (child ``a`` of child ``r`` of the root): independent streams, built afresh
        each time so nothing depends on the order in which replicas are prepared.
        """
        from . import kernel as K
        n1, n2 = config.species_counts(float(self.mixture.x1))
        nu_coef = float(units.collision_frequency(self.mixture, 1.0))
        params = KernelParams.from_mixture(self.mixture, self.chi, nu_coef, n1, n2)
        weights = self.thermostat_weights(config.protocol)
        jobs = [(a, r) for a in range(len(config.shear_rates)) for r in range(config.replicas)]
        if only is not None:
            jobs = [tuple(only)]
        return [Replica(params=params, state=K.init_state(n1, n2, self.mixture.dim, params.masses, 1.0,
                                                          np.random.SeedSequence(config.seed, spawn_key=(r, a))),
                        shear_rate=config.shear_rates[a] * nu_coef, weights=weights, astar=config.shear_rates[a],
                        index=r)
                for a, r in jobs]

    def run_replica(self, config: RunConfig, shear_rate_index: int, replica_index: int) -> ReplicaOutcome:
        """Run one replica to the end (a task of a sweep); the same stream as inside :meth:`run`.

        ``Simulator.estimate(config, outcomes)`` combines the outcomes of every
        ``(shear_rate_index, replica_index)`` into the result :meth:`run` gives.
        """
        rep = self.prepare(config, only=(shear_rate_index, replica_index))[0]
        _advance_in_segments(rep, config)
        return outcome(rep)

    def run(self, config: RunConfig, progress=None, keep_velocities: bool = False, checkpoint=None,
            checkpoint_interval: float = 30.0, resume=None, should_stop=None) -> SimulationResult:
        """Run every replica (and, for ``steady``, every shear rate); estimate with errors.

        Replicas advance together in segments of ``SEGMENT_SAMPLES`` samples; the
        segment boundaries are fixed in collisions per particle, so checkpointing,
        resuming and the number of workers never change a result.

        Parameters
        ----------
        progress : callable, optional
            ``progress(done, total)`` in collisions per particle summed over all runs.
        checkpoint : path, optional
            Written atomically every ``checkpoint_interval`` seconds (at a segment
            boundary), on ``should_stop()`` and at the end.
        resume : path, optional
            A checkpoint of this very run to continue from.
        should_stop : callable, optional
            Polled after each segment; when true, the checkpoint is written and
            :class:`~kinmix.errors.Interrupted` raised.
        """
        from . import checkpoint as ckpt
        start = time.perf_counter()
        config.check_fits_in_memory(self.mixture.dim)
        replicas = self.prepare(config)
        meta = self.metadata(config)
        if resume is not None:
            replicas = ckpt.load(resume, meta, replicas)
        total = config.collisions_per_particle * len(replicas)
        last_save = time.monotonic()
        with ThreadPoolExecutor(max_workers=config.workers) as pool:
            while True:
                pending = [r for r in replicas if r.collisions_per_particle < config.collisions_per_particle]
                if progress is not None:
                    progress(sum(min(r.collisions_per_particle, config.collisions_per_particle) for r in replicas),
                             total)
                if not pending:
                    break
                list(pool.map(lambda rep: _advance_segment(rep, config), pending))
                if checkpoint is not None and time.monotonic() - last_save >= checkpoint_interval:
                    ckpt.save(checkpoint, meta, replicas)
                    last_save = time.monotonic()
                if should_stop is not None and should_stop():
                    if checkpoint is not None:
                        ckpt.save(checkpoint, meta, replicas)
                    raise Interrupted("stopped on request" + (f"; checkpoint {checkpoint} is up to date, "
                                                              "continue with --resume" if checkpoint else ""))
        if checkpoint is not None:
            ckpt.save(checkpoint, meta, replicas)
        return self.estimate(config, replicas, wall_time_s=time.perf_counter() - start,
                             keep_velocities=keep_velocities)

    def estimate(self, config: RunConfig, replicas: list, wall_time_s: float = 0.0,
                 keep_velocities: bool = False) -> SimulationResult:
        """Navier-Stokes estimates from finished replicas or their :class:`ReplicaOutcome`
        (ordered as :meth:`prepare` makes them)."""
        dim = self.mixture.dim
        per_rate, warnings, warmups = [], [], []
        groups = [(a, [r for r in replicas if r.astar == a]) for a in config.shear_rates]
        for a, reps in groups:
            tables = [r.sample_table() for r in reps]
            if config.protocol == "steady":
                analysis = steady(tables, dim, config.warmup or 0.0, a if len(groups) > 1 else None)
                est = analysis.estimates
                warnings.extend(analysis.warnings)
                warmups.append(analysis.warmup)
            else:
                est = {q: combine_replicas([transient_fit(t, dim, q) for t in tables]) for q in QUANTITIES}
                if a == 0:
                    est.update({q: Estimate(None, None) for q in ("eta", "eta_k", "eta_c")})
                if len(tables) < 2:
                    warnings.append("no error estimate: the transient protocol needs >= 2 replicas")
            per_rate.append((a, est))
        if config.protocol == "steady" and len(config.shear_rates) > 1:
            estimates = {}
            for q in QUANTITIES:
                estimates[q], bad_fit = extrapolate(config.shear_rates, [e[q] for _, e in per_rate])
                if bad_fit and q in ("eta", "eta_k", "eta_c"):
                    warnings.append(f"{q} {bad_fit}: use smaller shear rates")
        else:
            estimates = dict(per_rate[0][1])
        velocities = None
        if keep_velocities:
            from . import kernel as K
            velocities = [K.physical_velocities(r.state.v, r.state.frame) for r in groups[0][1]]
        return SimulationResult(mixture=self.mixture, config=config, estimates=estimates, per_shear_rate=per_rate,
                                samples=[(a, [r.sample_table() for r in reps]) for a, reps in groups],
                                theories=self.theory_values(), collisions=int(sum(r.accepted for r in replicas)),
                                wall_time_s=wall_time_s, final_velocities=velocities,
                                converged=not warnings, warnings=tuple(warnings), warmup=tuple(warmups))


#: samples per segment: replicas synchronise (and may checkpoint) at segment boundaries
SEGMENT_SAMPLES = 16


def _segment_length(config: RunConfig) -> float:
    return SEGMENT_SAMPLES * config.sample_every


def _advance_segment(rep: Replica, config: RunConfig) -> None:
    seg = _segment_length(config)
    target = min(config.collisions_per_particle, (math.floor(rep.collisions_per_particle / seg) + 1) * seg)
    rep.advance(target, config.time_step, config.sample_every)


def _advance_in_segments(rep: Replica, config: RunConfig) -> None:
    while rep.collisions_per_particle < config.collisions_per_particle:
        _advance_segment(rep, config)
