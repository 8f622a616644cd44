"""What an ESMC run gives: its :class:`SimulationResult` and, with a target error, its :class:`TargetOutcome`."""

from __future__ import annotations

from typing import TYPE_CHECKING

import attrs

from kinmix.esmc.config import ResolvedRun
from kinmix.esmc.estimate import (
    DEFAULT_COLLISIONAL,
    Estimate,
)
from kinmix.esmc.replica import (
    COL,
)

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
    config: ResolvedRun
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
    #: the thermostat's energy input (:func:`~kinmix.esmc.estimate.injection_quantities`: ``injected`` and
    #: ``injected_i``, per unit time, reduced as ``zeta``), extrapolated as ``estimates`` are; empty unless
    #: every replica of a steady run recorded it
    injection: dict = attrs.Factory(dict)
    #: the same at each steady shear rate, ``[(a*, {quantity: Estimate})]``
    injection_per_shear_rate: list = attrs.Factory(list)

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
        for q, e in self.injection.items():
            out[q] = e.value
            out[q + "_err"] = e.err
        if self.injection:
            species = [q for q in self.injection if q.startswith("injected_")]
            out["injected_species"] = [self.injection[q].value for q in species]
            out["injected_species_err"] = [self.injection[q].err for q in species]
        out["collisions"] = self.collisions
        out["wall_time_s"] = self.wall_time_s
        out["protocol"] = self.config.protocol
        out["shear_rates"] = list(self.config.shear_rates)
        out["lengths"] = list(self.lengths)
        out["fit_degree"] = self.config.fit_degree
        out["eta_c_estimator"] = self.collisional_estimator
        injected = dict(self.injection_per_shear_rate)
        out["per_shear_rate"] = []
        for a, est in self.per_shear_rate:
            est = {**est, **injected.get(a, {})}
            out["per_shear_rate"].append(
                {"astar": a, **{q: e.value for q, e in est.items()}, **{q + "_err": e.err for q, e in est.items()}}
            )
        out["theory"] = self.theories
        out["warmup"] = [list(w) for w in self.warmup]
        if self.target is not None:
            out["target"] = self.target.as_dict()
        out["converged"] = self.converged
        out["warnings"] = list(self.warnings)
        return out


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
