"""The ESMC simulator: composes a mixture, a pair correlation and a thermostat.

The simulator builds the heavy state (velocities, kernels) only in :meth:`run`;
constructing it is cheap and validates everything first.

Examples
--------
>>> from kinmix import Mixture
>>> from kinmix.esmc import Simulator, RunConfig
>>> sim = Simulator(Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8),
...                 theories=["gdh", "sm"])
>>> result = sim.run(RunConfig(particles=2000, replicas=2, collisions_per_particle=20,
...                            shear_rates=(0.1,)))  # doctest: +SKIP
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING

import attrs
import numpy as np

from kinmix import fields, registry
from kinmix import limits as L
from kinmix.errors import Interrupted, ParameterError, PluginError
from kinmix.esmc.config import RunConfig
from kinmix.esmc.design import design
from kinmix.esmc.estimate import (
    DEFAULT_COLLISIONAL,
    Estimate,
    combine_replicas,
    extrapolate,
    quantities,
    steady,
    table_quantities,
    transient_fit,
)
from kinmix.esmc.identity import RunIdentity
from kinmix.esmc.replica import (
    COL,
    KernelParams,
    Replica,
    ReplicaOutcome,
    column_index,
    common_columns,
    outcome,
    table_species,
)
from kinmix.limits import MIN_PER_SPECIES, TARGET_PILOT_COLLISIONS, counts_of
from kinmix.theory import units
from kinmix.theory.evaluation import check_thermostat, checked_evaluate
from kinmix.theory.state import homogeneous_state

if TYPE_CHECKING:
    from kinmix.theory.mixture import Mixture


@attrs.frozen(eq=False)
class SimulationResult:
    """Measured Navier-Stokes quantities (reduced units, eq. 5.1.1) with standard errors.

    ``estimates`` maps each of ``eta, eta_k, eta_c, temperature_ratio, zeta,
    pressure_k, pressure_c`` and the per-species quantities
    (:func:`~kinmix.esmc.estimate.species_quantities`) to an
    :class:`~kinmix.esmc.estimate.Estimate`.
    ``per_shear_rate`` (steady) lists the estimates at each a*; ``samples`` holds
    every replica's sample table (see :data:`kinmix.esmc.replica.COLUMNS`).
    """

    mixture: Mixture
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
    #: with a target error: how the run ended (:class:`TargetOutcome`)
    target: TargetOutcome | None = None
    #: the estimator of ``P^c_xy`` behind ``eta_c`` and ``eta``
    #: (:data:`~kinmix.esmc.estimate.COLLISIONAL_ESTIMATORS`)
    collisional_estimator: str = DEFAULT_COLLISIONAL

    @property
    def lengths(self) -> tuple:
        """Collisions per particle each shear rate's replicas ran (the longest of them)."""
        return tuple(
            max((float(t[-1, COL["cpp"]]) for t in tables if len(t)), default=0.0) for _, tables in self.samples
        )

    def _species_lists(self) -> dict:
        """The per-species estimates as lists over the species, each with its ``_err`` list:
        ``temperatures`` (``T_i/T``), and ``eta_k_species`` (``eta_k_i``) where the run measured
        them (every run but one resumed from, or stored with, old binary sample tables)."""
        out: dict = {}
        for name, prefix in (("temperatures", "temperature_"), ("eta_k_species", "eta_k_")):
            found: list[Estimate] = []
            while f"{prefix}{len(found) + 1}" in self.estimates:
                found.append(self.estimates[f"{prefix}{len(found) + 1}"])
            if found:
                out[name] = [e.value for e in found]
                out[name + "_err"] = [e.err for e in found]
        return out

    def as_dict(self) -> dict:
        out = {}
        for q, e in self.estimates.items():
            out[q] = e.value
            out[q + "_err"] = e.err
        out.update(self._species_lists())
        out["collisions"] = self.collisions
        out["wall_time_s"] = self.wall_time_s
        out["protocol"] = self.config.protocol
        out["shear_rates"] = list(self.config.rates)
        out["lengths"] = list(self.lengths)
        out["fit_degree"] = self.config.fit_degree
        out["eta_c_estimator"] = self.collisional_estimator
        out["per_shear_rate"] = [
            {"astar": a, **{q: e.value for q, e in est.items()}, **{q + "_err": e.err for q, e in est.items()}}
            for a, est in self.per_shear_rate
        ]
        out["theory"] = self.theories
        out["warmup"] = [list(w) for w in self.warmup]
        if self.target is not None:
            out["target"] = self.target.as_dict()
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

    def __init__(self, mixture, chi=None, thermostat=registry.DEFAULT_THERMOSTAT, theories=()):
        if mixture.shape != ():
            raise ParameterError("mixture", f"array of shape {mixture.shape}", "a single mixture (scalar parameters)")
        self.mixture = mixture
        self.pair_correlation = registry.get("chi", chi if chi is not None else registry.default_chi(mixture.dim))
        self.thermostat = registry.get("thermostat", thermostat)
        self.theories = [registry.get("theory", t) for t in theories]
        for t in self.theories:
            t.check_dim(mixture.dim)
        check_thermostat(self.theories, self.thermostat)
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
                raise ParameterError(
                    "thermostat", self.thermostat.name, "one that restores the inelastic loss for the steady protocol"
                )
            w_heat = 1.0
        return float(w_loss), float(w_heat)

    def thermostat_step(self, protocol: str):
        """``(step, params)`` the kernel calls (:mod:`kinmix.esmc.thermostat_step`): the thermostat's own
        :meth:`~kinmix.theory.interfaces.Thermostat.simulation_step`, or the Gaussian family's rescaling with
        :meth:`thermostat_weights`.  A step that does not build is a :class:`~kinmix.errors.PluginError`
        naming the thermostat."""
        from kinmix.esmc.thermostat_step import compiled_step, rescaling

        t = self.thermostat
        if not t.simulates:
            raise ParameterError("thermostat", t.name, "one that simulates (this one is for the theory only)")
        try:
            given = t.simulation_step(self.mixture, protocol)
        except (ParameterError, PluginError):
            raise
        except Exception as exc:  # noqa: BLE001 - a plugin's step that fails to build, whatever the reason
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            raise PluginError(
                f"thermostat {t.name!r}: its simulation step does not build ({type(exc).__name__}: {first:.200})"
            ) from None
        if given is None:
            try:
                return rescaling(*self.thermostat_weights(protocol))
            except NotImplementedError as exc:
                raise PluginError(f"{exc}: it cannot drive a simulation") from None
        return compiled_step(t, *given)

    def reference_temperature(self) -> float:
        """The homogeneous state's ``T`` in simulation units: 1 for a scale-free thermostat (the
        Gaussian family), the theory's steady ``T`` for one of its own scale (a bath's ``T/T_b``
        times ``T_b``), where the replicas start and the shear rates are reduced."""
        if self.thermostat.scale_free:
            return 1.0
        state = self.homogeneous_state()
        return float(state.thermostat_temperature) * float(self.thermostat.temperature_scale)

    def homogeneous_state(self):
        """The zeroth-order state (:func:`kinmix.theory.state.homogeneous_state`), computed once."""
        if getattr(self, "_homogeneous", None) is None:
            self._homogeneous = homogeneous_state(self.mixture, self.pair_correlation, self.thermostat)
        return self._homogeneous

    @property
    def n_species(self) -> int:
        return len(self.mixture.x)

    def species_counts(self, config: RunConfig) -> tuple:
        """The particles of each species, ``N_i`` from the mole fractions ``x_i``.

        A binary: ``config.species_counts(x1)``. More species: ``N_i = round(x_i N)``
        with the rounding remainder given to the species of the largest ``x_i``; each
        must reach :data:`kinmix.limits.MIN_PER_SPECIES`.
        """
        x = np.asarray(self.mixture.x, dtype=float)
        if len(x) == 2:
            return config.species_counts(float(x[0]))

        return counts_of(config.particles, x)

    def initial_temperatures(self, config: RunConfig, counts) -> tuple:
        """The species temperatures a replica starts from (simulation units, ``sum_i N_i T_i/N = 1``).

        Steady binary: the homogeneous state's ratio ``T1/T2`` (eq. 3.5.0), which the
        sheared steady state departs from only at order ``a*^2`` (at m1/m2 = 50, alpha =
        0.8: 7.96, against 8.04 measured at a* = 0.024; the detected warm-up fell from
        36 to 28 collisions per particle); more species: the homogeneous state's ``T_i/T``
        likewise. Transient: equal temperatures, the paper's initial state (the warm-up
        detection follows the relaxation of the partial temperatures). A thermostat of its own
        temperature scale (a bath): the theory's steady ``T_i`` in simulation units, either protocol.
        """
        equal = (1.0,) * len(counts)
        if not self.thermostat.scale_free:  # the theory's steady T_i, in simulation units
            t = np.asarray(self.homogeneous_state().temperatures, dtype=float) * self.reference_temperature()
            return tuple(float(v) for v in t)
        if config.protocol != "steady":
            return equal
        if len(counts) != 2:
            t = np.asarray(self.homogeneous_state().temperatures, dtype=float)
            if not (np.all(np.isfinite(t)) and np.all(t > 0)):
                return equal
            return tuple(float(v) for v in t * sum(counts) / float(np.dot(counts, t)))
        n1, n2 = counts
        ratio = float(self.homogeneous_state().temperature_ratio)
        if not (math.isfinite(ratio) and ratio > 0):
            return equal
        t2 = (n1 + n2) / (n1 * ratio + n2)
        return ratio * t2, t2

    def compile_kernels(self, protocols=("steady", "transient")) -> None:
        """Compile the numba kernels now: one tiny, short run per protocol, so that no timed run pays for it."""
        x = np.asarray(self.mixture.x, dtype=float)
        particles = int(math.ceil(MIN_PER_SPECIES / float(x.min()))) + len(x)
        for protocol in dict.fromkeys(protocols):
            rates = L.LEGACY_STEADY_SHEAR_RATES if protocol == "steady" else (L.DEFAULT_TRANSIENT_SHEAR_RATE,)
            config = RunConfig(
                particles=particles,
                replicas=1,
                seed=0,
                protocol=protocol,
                shear_rates=rates,
                collisions_per_particle=2.0,
                workers=1,
            )
            self.run(config)

    def theory_values(self) -> dict:
        if not self.theories:
            return {}
        state = self.homogeneous_state()
        out = {}
        for t in self.theories:
            r = checked_evaluate(t, state).as_dict()
            out[t.name] = {k: r[k] for k in fields.ALL}
        return out

    # ------------------------------------------------------------------ run
    def design(self, config: RunConfig):
        """The :class:`~kinmix.esmc.design.ShearRateDesign` for this mixture (GDH's eta_k* sets the scale)."""
        eta_k = float(
            checked_evaluate(registry.get("theory", registry.REFERENCE_THEORY), self.homogeneous_state()).eta_k
        )
        if not (math.isfinite(eta_k) and eta_k > 0):
            raise ParameterError(
                "shear_rates",
                None,
                f"given explicitly: GDH gives no finite eta_k* for this mixture ({eta_k}) to design them from",
            )
        return design(eta_k, config.weissenberg)

    def resolve(self, config: RunConfig) -> RunConfig:
        """``config`` with its shear rates, their lengths and the fit's degree filled in.

        A steady config without shear rates gets :meth:`design`'s; anything already
        given is kept. Idempotent.
        """
        if not config.designed:
            return config
        d = self.design(config)
        return attrs.evolve(
            config,
            shear_rates=d.shear_rates,
            lengths=d.lengths,
            fit_degree=config.fit_degree if config.fit_degree is not None else d.degree,
        )

    def metadata(self, config: RunConfig) -> dict:
        """What identifies a run's replicas, a checkpoint's metadata (everything but ``workers`` and ``max_time``).

        :meth:`RunIdentity.checkpoint_record <kinmix.esmc.identity.RunIdentity.checkpoint_record>`
        of the resolved ``config``.
        """
        return RunIdentity(
            mixture=self.mixture,
            chi=self.pair_correlation.name,
            thermostat=self.thermostat.spec(),
            config=self.resolve(config),
            theories=tuple(t.name for t in self.theories),
        ).checkpoint_record()

    def prepare(self, config: RunConfig, only=None) -> list[Replica]:
        """Fresh replicas for every (shear rate, replica) pair, in that order.

        ``only=(shear_rate_index, replica_index)`` builds that one alone.  Replica
        ``r`` at shear rate ``a`` draws from ``SeedSequence(seed, spawn_key=(r, a))``
        (child ``a`` of child ``r`` of the root): independent streams, built afresh
        each time so nothing depends on the order in which replicas are prepared.
        """
        from kinmix.esmc import kernel as K
        from kinmix.esmc.thermostat_step import rescaling_step

        config = self.resolve(config)
        counts = self.species_counts(config)
        nu_coef = float(units.collision_frequency(self.mixture, 1.0))
        params = KernelParams.from_mixture(self.mixture, self.chi, nu_coef, counts)
        step = self.thermostat_step(config.protocol)
        gaussian = step[0] is rescaling_step  # a replica rescales by its weights, as it always has
        weights = (float(step[1][0]), float(step[1][1])) if gaussian else (0.0, 0.0)
        step = None if gaussian else step
        scale = 1.0 if self.thermostat.scale_free else math.sqrt(self.reference_temperature())
        jobs = [(a, r) for a in range(len(config.rates)) for r in range(config.replicas)]
        if only is not None:
            jobs = [tuple(only)]
        temperatures = self.initial_temperatures(config, counts)
        return [
            _start(
                Replica(
                    params=params,
                    state=K.init_state(
                        counts,
                        self.mixture.dim,
                        params.masses,
                        1.0,
                        np.random.SeedSequence(config.seed, spawn_key=(r, a)),
                    ),
                    shear_rate=config.rates[a] * nu_coef * scale,
                    weights=weights,
                    thermostat=step,
                    astar=config.rates[a],
                    index=r,
                ),
                temperatures,
            )
            for a, r in jobs
        ]

    def run_replica(self, config: RunConfig, shear_rate_index: int, replica_index: int) -> ReplicaOutcome:
        """Run one replica to the end (a task of a sweep); the same stream as inside :meth:`run`.

        ``Simulator.estimate(config, outcomes)`` combines the outcomes of every
        ``(shear_rate_index, replica_index)`` into the result :meth:`run` gives.
        """
        config = self.resolve(config)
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
        config: RunConfig,
        progress=None,
        keep_velocities: bool = False,
        checkpoint=None,
        checkpoint_interval: float = 30.0,
        resume=None,
        should_stop=None,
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
        """
        from kinmix.esmc import checkpoint as ckpt

        start = time.perf_counter()
        config = self.resolve(config)
        config.check_fits_in_memory(self.mixture.dim)
        replicas = self.prepare(config)
        meta = self.metadata(config)
        if resume is not None:
            replicas = ckpt.load(resume, meta, replicas)
        rate_index = {a: k for k, a in enumerate(config.rates)}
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
                    list(pool.map(lambda rep: _advance_segment(rep, config, goals[rate_index[rep.astar]]), pending))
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
        return self.estimate(
            config, replicas, wall_time_s=time.perf_counter() - start, keep_velocities=keep_velocities, target=target
        )

    def _run_to_target(self, config: RunConfig, replicas: list, advance_to) -> "TargetOutcome":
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

    def _relative_error(self, config: RunConfig, replicas: list, mean_length: float) -> tuple:
        """``(relative error, warm-up fraction)`` of the target quantity from the samples up to ``mean_length``.

        The error is None without an estimate and inf for an unconverged one; the
        warm-up fraction is the largest share of a run the analysis discarded.
        """
        res = self.estimate(config, _truncated(config, replicas, mean_length), theories=False)
        goals = config.run_lengths(mean_length)
        warm = max((max(w) / g for w, g in zip(res.warmup, goals) if w), default=0.0)
        e = res.estimates[config.target_quantity]
        if e.value is None or e.err is None or e.value == 0:
            return None, warm
        return (abs(e.err / e.value) if res.converged else math.inf), warm

    def estimate(
        self,
        config: RunConfig,
        replicas: list,
        wall_time_s: float = 0.0,
        keep_velocities: bool = False,
        target=None,
        theories: bool = True,
        collisional: str | None = None,
    ) -> SimulationResult:
        """Navier-Stokes estimates from finished replicas or their :class:`ReplicaOutcome`
        (ordered as :meth:`prepare` makes them).

        ``collisional``: the estimator of ``P^c_xy``
        (:data:`~kinmix.esmc.estimate.COLLISIONAL_ESTIMATORS`; ``None``:
        :data:`~kinmix.esmc.estimate.DEFAULT_COLLISIONAL`); ``"rao-blackwell"`` needs sample
        tables that have ``pc_xy_rb`` (:func:`~kinmix.esmc.estimate.collisional_estimators`).
        """
        config = self.resolve(config)
        dim = self.mixture.dim
        per_rate: list = []
        warnings: list[str] = []
        warmups: list = []
        groups = [(a, [r for r in replicas if r.astar == a]) for a in config.rates]
        by_rate = _tables_by_rate(groups)
        names = table_quantities(by_rate[0][0]) if by_rate and by_rate[0] else quantities(self.n_species)
        collisional = DEFAULT_COLLISIONAL if collisional is None else collisional
        for (a, _), tables in zip(groups, by_rate):
            if config.protocol == "steady":
                analysis = steady(tables, dim, config.warmup or 0.0, a if len(groups) > 1 else None, collisional)
                est = analysis.estimates
                warnings.extend(analysis.warnings)
                warmups.append(analysis.warmup)
            else:
                est = {q: combine_replicas([transient_fit(t, dim, q, collisional) for t in tables]) for q in names}
                if a == 0:
                    est.update({q: Estimate(None, None) for q in est if q.startswith("eta")})
                if len(tables) < 2:
                    warnings.append("no error estimate: the transient protocol needs >= 2 replicas")
            per_rate.append((a, est))
        if config.protocol == "steady" and len(config.rates) > 1:
            estimates = {}
            for q in names:
                estimates[q], bad_fit = extrapolate(
                    config.shear_rates, [e[q] for _, e in per_rate], degree=config.fit_degree or 1
                )
                if bad_fit and q in fields.VISCOSITIES:
                    warnings.append(f"{q} {bad_fit}: use smaller shear rates")
        else:
            estimates = dict(per_rate[0][1])
        if target is not None and not target.met:
            warnings.append(
                f"target error not met: {target.quantity} to {100 * target.target_error:g} %, reached "
                + ("no error estimate" if target.relative_error is None else f"{100 * target.relative_error:.3g} %")
                + f" at {target.collisions_per_particle:g} collisions per particle ({target.stopped})"
            )
        velocities = None
        if keep_velocities:
            from kinmix.esmc import kernel as K

            velocities = [K.physical_velocities(r.state.v, r.state.frame) for r in groups[0][1]]
        return SimulationResult(
            mixture=self.mixture,
            config=config,
            estimates=estimates,
            per_shear_rate=per_rate,
            samples=[(a, tables) for (a, _), tables in zip(groups, by_rate)],
            theories=self.theory_values() if theories else {},
            collisions=int(sum(r.accepted for r in replicas)),
            wall_time_s=wall_time_s,
            final_velocities=velocities,
            converged=not warnings,
            warnings=tuple(warnings),
            warmup=tuple(warmups),
            target=target,
            collisional_estimator=collisional,
        )


def _tables_by_rate(groups: list) -> list:
    """Each shear rate's sample tables, cut to the columns all of them have.

    A run whose replicas mix old 18-column binary tables with new ones (an old sweep
    store finished by this version) is estimated as the old tables alone would be
    (:func:`~kinmix.esmc.replica.common_columns`).
    """
    tables = common_columns([r.sample_table() for _, reps in groups for r in reps])
    out, k = [], 0
    for _, reps in groups:
        out.append(tables[k : k + len(reps)])
        k += len(reps)
    return out


def _start(rep: Replica, temperatures) -> Replica:
    """Rescale each species of a fresh Maxwellian replica to exactly its temperature.

    The draw's own temperature scatters by ``sqrt(2/(d N_s))`` (1.3 % at N = 4000); in
    the steady protocol, which holds the energy, that would leave each replica at a
    different ``a*`` (seen as replicas disagreeing on zeta* at a* = 0.49, phi = 0.4).
    """
    from kinmix.esmc import kernel as K

    now, _ = rep.temperatures()
    p, v = rep.params, rep.state.v
    for s, lo in enumerate(p.starts):
        v[lo : lo + p.counts[s]] *= math.sqrt(temperatures[s] / now[s])
    rep.state.moments[...] = K.exact_moments(v, p.masses, p.counts)
    return rep


#: samples per segment: replicas synchronise (and may checkpoint) at segment boundaries
SEGMENT_SAMPLES = 16


def _segment_length(config: RunConfig) -> float:
    return SEGMENT_SAMPLES * config.sample_every


def _advance_segment(rep: Replica, config: RunConfig, goal: float) -> None:
    seg = _segment_length(config)
    target = min(goal, (math.floor(rep.collisions_per_particle / seg) + 1) * seg)
    rep.advance(target, config.time_step, config.sample_every)


@attrs.frozen
class TargetOutcome:
    """How a run with a target error ended."""

    quantity: str
    target_error: float
    relative_error: float | None  #: the calibrated relative error reached (None: no estimate)
    met: bool
    rounds: int
    collisions_per_particle: float  #: the mean run length per shear rate reached
    stopped: str  #: "target reached", "time limit" or "collisions_per_particle limit"

    def as_dict(self) -> dict:
        return attrs.asdict(self)


#: a round at least this much longer than the last (and at most ROUND_GROWTH_MAX)
ROUND_GROWTH_MIN = 1.25
ROUND_GROWTH_MAX = 4.0
#: the predicted length is lengthened by this factor, so the target is usually met in one more round
ROUND_MARGIN = 1.1


def next_length(config: RunConfig, length: float, rel_err: float | None, warm_fraction: float) -> float | None:
    """The next round's mean length per shear rate, or None at the ``collisions_per_particle`` cap.

    The error of a time average falls like ``1/sqrt(production)``; the production is
    the length ``L`` less the warm-up ``w`` (conservatively the largest share of a
    run the analysis discarded, ``warm_fraction``). So the length that meets the
    target is ``w + (L - w) (err/target)^2``, lengthened by :data:`ROUND_MARGIN` and
    kept within [:data:`ROUND_GROWTH_MIN`, :data:`ROUND_GROWTH_MAX`] times ``L``;
    without a trustworthy error yet (too short, or flagged), it doubles.
    """
    cap = config.length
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


def _truncated(config: RunConfig, replicas: list, mean_length: float) -> list:
    """Each replica's samples up to its shear rate's goal at ``mean_length`` (as outcomes)."""
    out = []
    for r, goal in zip(replicas, _goals_per_replica(config, replicas, mean_length)):
        table = r.sample_table()
        # up to the sample that reached the goal (a run ends a fraction of a step past it)
        end = int(np.searchsorted(table[:, COL["cpp"]], goal * (1 - 1e-12), side="left")) + 1
        accepted = float(table[:end, column_index(table_species(table))["accepted"]].sum())
        out.append(ReplicaOutcome(astar=r.astar, index=r.index, accepted=accepted, samples=table[:end]))
    return out


def _goals_per_replica(config: RunConfig, replicas: list, mean_length: float) -> list:
    goals = dict(zip(config.rates, config.run_lengths(mean_length)))
    return [goals[r.astar] for r in replicas]
