"""The ESMC simulator, a facade: composes a mixture, a pair correlation and a thermostat, and hands a run to
its :class:`~kinmix.esmc.runner.Runner` and the replicas to its :class:`~kinmix.esmc.estimator.Estimator`.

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
from typing import TYPE_CHECKING

import attrs
import numpy as np

from kinmix import fields, registry
from kinmix import limits as L
from kinmix.errors import ParameterError, PluginError
from kinmix.esmc.config import ResolvedRun, RunConfig, RunSettings
from kinmix.esmc.design import design
from kinmix.esmc.estimator import Estimator
from kinmix.esmc.identity import RunIdentity
from kinmix.esmc.replica import (
    Replica,
    ReplicaOutcome,
)
from kinmix.esmc.result import SimulationResult
from kinmix.esmc.runner import Runner
from kinmix.limits import MIN_PER_SPECIES, counts_of
from kinmix.theory.evaluation import check_thermostat, checked_evaluate
from kinmix.theory.state import homogeneous_state

if TYPE_CHECKING:
    pass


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
        self.runner = Runner(self)
        self.estimator = Estimator(self)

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
        from kinmix.esmc.thermostat_step import compiled_step, rescaling  # numba: only a run builds a step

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

    def species_counts(self, config: RunSettings) -> tuple:
        """The particles of each species, ``N_i`` from the mole fractions ``x_i``.

        A binary: ``config.species_counts(x1)``. More species: ``N_i = round(x_i N)``
        with the rounding remainder given to the species of the largest ``x_i``; each
        must reach :data:`kinmix.limits.MIN_PER_SPECIES`.
        """
        x = np.asarray(self.mixture.x, dtype=float)
        if len(x) == 2:
            return config.species_counts(float(x[0]))

        return counts_of(config.particles, x)

    def initial_temperatures(self, config: RunSettings, counts) -> tuple:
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

    def resolve(self, config: RunSettings) -> ResolvedRun:
        """The :class:`~kinmix.esmc.config.ResolvedRun` of ``config``: its shear rates, their lengths and
        the fit's degree filled in.

        A steady config without shear rates gets :meth:`design`'s; anything already
        given is kept. Idempotent (a resolved run is returned as it is).
        """
        if isinstance(config, ResolvedRun):
            return config
        if not config.designed:
            return ResolvedRun.of(config)
        d = self.design(config)
        return ResolvedRun.of(
            attrs.evolve(
                config,
                shear_rates=d.shear_rates,
                lengths=d.lengths,
                fit_degree=config.fit_degree if config.fit_degree is not None else d.degree,
            )
        )

    def metadata(self, config: RunSettings) -> dict:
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

    def prepare(self, config: RunSettings, only=None) -> list[Replica]:
        """Fresh replicas for every (shear rate, replica) pair, in that order (:meth:`Runner.prepare
        <kinmix.esmc.runner.Runner.prepare>`)."""
        return self.runner.prepare(config, only)

    def run_replica(self, config: RunSettings, shear_rate_index: int, replica_index: int) -> ReplicaOutcome:
        """Run one replica to the end (a task of a sweep); the same stream as inside :meth:`run`.

        ``Simulator.estimate(config, outcomes)`` combines the outcomes of every
        ``(shear_rate_index, replica_index)`` into the result :meth:`run` gives.
        """
        return self.runner.run_replica(config, shear_rate_index, replica_index)

    def run(self, config: RunSettings, progress=None, keep_velocities: bool = False, checkpoint=None,
            checkpoint_interval: float = 30.0, resume=None, should_stop=None,
            on_segment=None) -> SimulationResult:  # fmt: skip
        """Run every replica (and, for ``steady``, every shear rate); estimate with errors
        (:meth:`Runner.run <kinmix.esmc.runner.Runner.run>`: its parameters)."""
        return self.runner.run(
            config, progress, keep_velocities, checkpoint, checkpoint_interval, resume, should_stop, on_segment
        )

    def estimate(self, config: RunSettings, replicas: list, wall_time_s: float = 0.0, keep_velocities: bool = False,
                 target=None, theories: bool = True, collisional: str | None = None) -> SimulationResult:  # fmt: skip
        """Navier-Stokes estimates from finished replicas or their :class:`ReplicaOutcome`
        (:meth:`Estimator.estimate <kinmix.esmc.estimator.Estimator.estimate>`: its parameters)."""
        return self.estimator.estimate(config, replicas, wall_time_s, keep_velocities, target, theories, collisional)
