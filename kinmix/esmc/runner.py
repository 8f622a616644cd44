"""The ESMC runner: a simulator's replicas built, advanced in segments -- to a fixed length or in rounds to a
target error -- and check-pointed (:class:`Runner`).

The segment boundaries are fixed in collisions per particle, so checkpointing, resuming and the number of
workers never change a result.  :class:`~kinmix.esmc.simulator.Simulator` is the facade that composes it with
the :class:`~kinmix.esmc.estimator.Estimator`.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING

import numpy as np

from kinmix.errors import Interrupted, ParameterError
from kinmix.esmc.config import ResolvedRun, RunSettings
from kinmix.esmc.replica import (
    COL,
    KernelParams,
    Replica,
    ReplicaOutcome,
    column_index,
    outcome,
    table_species,
)
from kinmix.esmc.result import SimulationResult, TargetOutcome
from kinmix.limits import TARGET_PILOT_COLLISIONS
from kinmix.theory import units

if TYPE_CHECKING:
    from kinmix.esmc.simulator import Simulator


#: samples per segment: replicas synchronise (and may checkpoint) at segment boundaries
SEGMENT_SAMPLES = 16
#: a round at least this much longer than the last (and at most ROUND_GROWTH_MAX)
ROUND_GROWTH_MIN = 1.25
ROUND_GROWTH_MAX = 4.0
#: the predicted length is lengthened by this factor, so the target is usually met in one more round
ROUND_MARGIN = 1.1


class Runner:
    """Runs the replicas of a :class:`~kinmix.esmc.simulator.Simulator` (its mixture, plugins and kernel
    parameters), and hands the outcomes to its estimator."""

    def __init__(self, sim: Simulator):
        self.sim = sim

    def prepare(self, config: RunSettings, only=None) -> list[Replica]:
        """Fresh replicas for every (shear rate, replica) pair, in that order.

        ``only=(shear_rate_index, replica_index)`` builds that one alone.  Replica
        ``r`` at shear rate ``a`` draws from ``SeedSequence(seed, spawn_key=(r, a))``
        (child ``a`` of child ``r`` of the root): independent streams, built afresh
        each time so nothing depends on the order in which replicas are prepared.
        """
        # numba loads with the first run, not when kinmix.esmc is imported
        from kinmix.esmc import kernel as K
        from kinmix.esmc.thermostat_step import rescaling_step

        config = self.sim.resolve(config)
        counts = self.sim.species_counts(config)
        nu_coef = float(units.collision_frequency(self.sim.mixture, 1.0))
        params = KernelParams.from_mixture(self.sim.mixture, self.sim.chi, nu_coef, counts)
        step = self.sim.thermostat_step(config.protocol)
        gaussian = step[0] is rescaling_step  # a replica rescales by its weights, as it always has
        weights = (float(step[1][0]), float(step[1][1])) if gaussian else (0.0, 0.0)
        step = None if gaussian else step
        scale = 1.0 if self.sim.thermostat.scale_free else math.sqrt(self.sim.reference_temperature())
        jobs = [(a, r) for a in range(len(config.shear_rates)) for r in range(config.replicas)]
        if only is not None:
            jobs = [tuple(only)]
        temperatures = self.sim.initial_temperatures(config, counts)
        return [
            _start(
                Replica(
                    params=params,
                    state=K.init_state(
                        counts,
                        self.sim.mixture.dim,
                        params.masses,
                        1.0,
                        np.random.SeedSequence(config.seed, spawn_key=(r, a)),
                    ),
                    shear_rate=config.shear_rates[a] * nu_coef * scale,
                    weights=weights,
                    thermostat=step,
                    astar=config.shear_rates[a],
                    index=r,
                    majorant=config.majorant,
                ),
                temperatures,
            )
            for a, r in jobs
        ]

    def run_replica(self, config: RunSettings, shear_rate_index: int, replica_index: int) -> ReplicaOutcome:
        """Run one replica to the end (a task of a sweep); the same stream as inside :meth:`run`.

        ``Simulator.estimate(config, outcomes)`` combines the outcomes of every
        ``(shear_rate_index, replica_index)`` into the result :meth:`run` gives.
        """
        config = self.sim.resolve(config)
        if config.target_error is not None:
            raise ParameterError(
                "target_error", config.target_error, "None for a run split into tasks (each task has a fixed length)"
            )
        rep = self.prepare(config, only=(shear_rate_index, replica_index))[0]
        goal = config.run_lengths()[shear_rate_index]
        while rep.collisions_per_particle < goal:
            _advance_segment(rep, config, goal)
        return outcome(rep)

    def run(
        self,
        config: RunSettings,
        progress=None,
        keep_velocities: bool = False,
        checkpoint=None,
        checkpoint_interval: float = 30.0,
        resume=None,
        should_stop=None,
        on_segment=None,
    ) -> SimulationResult:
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
        on_segment : callable, optional
            ``on_segment(replica)`` after each segment of each replica (in its worker thread), with the
            replica between two segments: an observer outside the Markov chain, which must not change
            the replica (:mod:`kinmix.esmc.cumulants` reads its velocities there).
        """
        from kinmix.esmc import checkpoint as ckpt  # imports the kernel (numba): only a run needs it

        start = time.perf_counter()
        config = self.sim.resolve(config)
        config.check_fits_in_memory(self.sim.mixture.dim)
        replicas = self.prepare(config)
        meta = self.sim.metadata(config)
        if resume is not None:
            replicas = ckpt.load(resume, meta, replicas)
        rate_index = {a: k for k, a in enumerate(config.shear_rates)}
        state = {"last_save": time.monotonic()}

        def advance_to(goals, total):
            """Advance every replica to its shear rate's goal; False if the time ran out."""
            with ThreadPoolExecutor(max_workers=config.workers) as pool:
                while True:
                    pending = [r for r in replicas if r.collisions_per_particle < goals[rate_index[r.astar]]]
                    if progress is not None:
                        progress(
                            sum(min(r.collisions_per_particle, goals[rate_index[r.astar]]) for r in replicas), total
                        )
                    if not pending:
                        return True
                    list(
                        pool.map(
                            lambda rep: _advance_segment(rep, config, goals[rate_index[rep.astar]], on_segment), pending
                        )
                    )
                    if checkpoint is not None and time.monotonic() - state["last_save"] >= checkpoint_interval:
                        ckpt.save(checkpoint, meta, replicas)
                        state["last_save"] = time.monotonic()
                    if should_stop is not None and should_stop():
                        if checkpoint is not None:
                            ckpt.save(checkpoint, meta, replicas)
                        raise Interrupted(
                            "stopped on request"
                            + (f"; checkpoint {checkpoint} is up to date, continue with --resume" if checkpoint else "")
                        )
                    if config.max_time is not None and time.perf_counter() - start > config.max_time:
                        return False

        target = None
        if config.target_error is None:
            goals = config.run_lengths()
            advance_to(goals, sum(goals[rate_index[r.astar]] for r in replicas))
        else:
            target = self._run_to_target(config, replicas, advance_to)
        if checkpoint is not None:
            ckpt.save(checkpoint, meta, replicas)
        return self.sim.estimate(
            config, replicas, wall_time_s=time.perf_counter() - start, keep_velocities=keep_velocities, target=target
        )

    def _run_to_target(self, config: ResolvedRun, replicas: list, advance_to) -> "TargetOutcome":
        """Rounds of growing length until ``config.target_error`` is reached (see :func:`next_length`).

        In the pilot the shortest shear rate runs ``TARGET_PILOT_COLLISIONS``: about the
        least that passes the checks of a trustworthy error (100 samples after the
        warm-up per replica, 50 statistical inefficiencies pooled). Each next round's
        length is a function of the samples up to the previous round's end alone, so
        a run resumed from a checkpoint goes through the rounds it has passed again
        (advancing to them is then a no-op) and ends as an uninterrupted one would.
        """
        seg = _segment_length(config)
        pilot = TARGET_PILOT_COLLISIONS / min(config.lengths or (1.0,))
        lengths = [float(min(config.collisions_per_particle, math.ceil(pilot / seg) * seg))]
        while True:
            mean_length = lengths[-1]
            goals = config.run_lengths(mean_length)
            in_time = advance_to(goals, sum(_goals_per_replica(config, replicas, mean_length)))
            err, warm = self._relative_error(config, replicas, mean_length)
            met = err is not None and err <= config.target_error
            nxt = next_length(config, mean_length, err, warm)
            if met or not in_time or nxt is None:
                return TargetOutcome(
                    quantity=config.target_quantity,
                    target_error=config.target,
                    relative_error=err,
                    met=met,
                    rounds=len(lengths),
                    collisions_per_particle=mean_length,
                    stopped=(
                        "target reached" if met else "time limit" if not in_time else "collisions_per_particle limit"
                    ),
                )
            lengths.append(nxt)

    def _relative_error(self, config: ResolvedRun, replicas: list, mean_length: float) -> tuple:
        """``(relative error, warm-up fraction)`` of the target quantity from the samples up to ``mean_length``.

        The error is None without an estimate and inf for an unconverged one; the
        warm-up fraction is the largest share of a run the analysis discarded.
        """
        res = self.sim.estimate(config, _truncated(config, replicas, mean_length), theories=False)
        goals = config.run_lengths(mean_length)
        warm = max((max(w) / g for w, g in zip(res.warmup, goals) if w), default=0.0)
        e = res.estimates[config.target_quantity]
        if e.value is None or e.err is None or e.value == 0:
            return None, warm
        return (abs(e.err / e.value) if res.converged else math.inf), warm


def _start(rep: Replica, temperatures) -> Replica:
    """Rescale each species of a fresh Maxwellian replica to exactly its temperature.

    The draw's own temperature scatters by ``sqrt(2/(d N_s))`` (1.3 % at N = 4000); in
    the steady protocol, which holds the energy, that would leave each replica at a
    different ``a*`` (seen as replicas disagreeing on zeta* at a* = 0.49, phi = 0.4).
    """
    from kinmix.esmc import kernel as K  # numba loads with the first run

    now, _ = rep.temperatures()
    p, v = rep.params, rep.state.v
    for s, lo in enumerate(p.starts):
        v[lo : lo + p.counts[s]] *= math.sqrt(temperatures[s] / now[s])
    rep.state.moments[...] = K.exact_moments(v, p.masses, p.counts)
    return rep


def _segment_length(config: ResolvedRun) -> float:
    return SEGMENT_SAMPLES * config.sample_every


def _advance_segment(rep: Replica, config: ResolvedRun, goal: float, on_segment=None) -> None:
    seg = _segment_length(config)
    target = min(goal, (math.floor(rep.collisions_per_particle / seg) + 1) * seg)
    rep.advance(target, config.time_step, config.sample_every)
    if on_segment is not None:
        on_segment(rep)


def next_length(config: ResolvedRun, length: float, rel_err: float | None, warm_fraction: float) -> float | None:
    """The next round's mean length per shear rate, or None at the ``collisions_per_particle`` cap.

    The error of a time average falls like ``1/sqrt(production)``; the production is
    the length ``L`` less the warm-up ``w`` (conservatively the largest share of a
    run the analysis discarded, ``warm_fraction``). So the length that meets the
    target is ``w + (L - w) (err/target)^2``, lengthened by :data:`ROUND_MARGIN` and
    kept within [:data:`ROUND_GROWTH_MIN`, :data:`ROUND_GROWTH_MAX`] times ``L``;
    without a trustworthy error yet (too short, or flagged), it doubles.
    """
    cap = config.collisions_per_particle
    if length >= cap:
        return None
    if rel_err is None or not math.isfinite(rel_err):
        want = 2.0 * length
    else:
        warm = min(warm_fraction, 0.9) * length
        want = warm + (length - warm) * (rel_err / config.target) ** 2 * ROUND_MARGIN
        want = min(max(want, ROUND_GROWTH_MIN * length), ROUND_GROWTH_MAX * length)
    seg = _segment_length(config)
    return float(min(cap, math.ceil(want / seg) * seg))


def _truncated(config: ResolvedRun, replicas: list, mean_length: float) -> list:
    """Each replica's samples up to its shear rate's goal at ``mean_length`` (as outcomes)."""
    out = []
    for r, goal in zip(replicas, _goals_per_replica(config, replicas, mean_length)):
        table = r.sample_table()
        # up to the sample that reached the goal (a run ends a fraction of a step past it)
        end = int(np.searchsorted(table[:, COL["cpp"]], goal * (1 - 1e-12), side="left")) + 1
        accepted = float(table[:end, column_index(table_species(table))["accepted"]].sum())
        injection = r.injection_table()
        out.append(
            ReplicaOutcome(
                astar=r.astar,
                index=r.index,
                accepted=accepted,
                samples=table[:end],
                injection=None if injection is None else injection[:end],
            )
        )
    return out


def _goals_per_replica(config: ResolvedRun, replicas: list, mean_length: float) -> list:
    goals = dict(zip(config.shear_rates, config.run_lengths(mean_length)))
    return [goals[r.astar] for r in replicas]
