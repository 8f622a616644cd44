"""The ESMC estimator: Navier-Stokes estimates with calibrated errors from a run's replicas or their stored
outcomes (:class:`Estimator`): per shear rate the steady or transient analysis of :mod:`kinmix.esmc.estimate`,
then the a*^2 extrapolation, the warnings and the theories beside.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from kinmix import fields
from kinmix.esmc.config import RunSettings
from kinmix.esmc.estimate import (
    Estimate,
    combine_replicas,
    extrapolate,
    injection_quantities,
    quantities,
    resolve_collisional,
    steady,
    table_quantities,
    transient_fit,
)
from kinmix.esmc.replica import (
    common_columns,
)
from kinmix.esmc.result import SimulationResult

if TYPE_CHECKING:
    from kinmix.esmc.simulator import Simulator


class Estimator:
    """Turns the sample tables of a :class:`~kinmix.esmc.simulator.Simulator`'s replicas into a
    :class:`~kinmix.esmc.result.SimulationResult`."""

    def __init__(self, sim: Simulator):
        self.sim = sim

    def estimate(
        self,
        config: RunSettings,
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
        :data:`~kinmix.esmc.estimate.DEFAULT_COLLISIONAL` where every table has ``pc_xy_rb``, else
        the sampled one: :func:`~kinmix.esmc.estimate.resolve_collisional`); ``"rao-blackwell"`` needs
        sample tables that have ``pc_xy_rb`` (:func:`~kinmix.esmc.estimate.collisional_estimators`).
        """
        config = self.sim.resolve(config)
        dim = self.sim.mixture.dim
        per_rate: list = []
        warnings: list[str] = []
        warmups: list = []
        groups = [(a, [r for r in replicas if r.astar == a]) for a in config.shear_rates]
        by_rate = _tables_by_rate(groups)
        names = table_quantities(by_rate[0][0]) if by_rate and by_rate[0] else quantities(self.sim.n_species)
        injection = _injection_by_rate(groups, by_rate) if config.protocol == "steady" else None
        injected_names = injection_quantities(self.sim.n_species) if injection is not None else ()
        injected_per_rate: list = []
        collisional = resolve_collisional(collisional, [t for tables in by_rate for t in tables])
        for k, ((a, _), tables) in enumerate(zip(groups, by_rate)):
            if config.protocol == "steady":
                analysis = steady(
                    tables,
                    dim,
                    config.warmup or 0.0,
                    a if len(groups) > 1 else None,
                    collisional,
                    injection=None if injection is None else injection[k],
                )
                est = dict(analysis.estimates)
                injected_per_rate.append((a, {q: est.pop(q) for q in injected_names}))
                warnings.extend(analysis.warnings)
                warmups.append(analysis.warmup)
            else:
                est = {q: combine_replicas([transient_fit(t, dim, q, collisional) for t in tables]) for q in names}
                if a == 0:
                    est.update({q: Estimate(None, None) for q in est if q.startswith("eta")})
                if len(tables) < 2:
                    warnings.append("no error estimate: the transient protocol needs >= 2 replicas")
            per_rate.append((a, est))
        if config.protocol == "steady" and len(config.shear_rates) > 1:
            estimates = {}
            for q in names:
                estimates[q], bad_fit = extrapolate(
                    config.shear_rates, [e[q] for _, e in per_rate], degree=config.fit_degree
                )
                if bad_fit and q in fields.VISCOSITIES:
                    warnings.append(f"{q} {bad_fit}: use smaller shear rates")
        else:
            estimates = dict(per_rate[0][1])
        injected: dict = {}
        if injected_per_rate and len(config.shear_rates) > 1:
            for q in injected_names:
                injected[q], _ = extrapolate(
                    config.shear_rates, [e[q] for _, e in injected_per_rate], degree=config.fit_degree
                )
        elif injected_per_rate:
            injected = dict(injected_per_rate[0][1])
        if target is not None and not target.met:
            warnings.append(
                f"target error not met: {target.quantity} to {100 * target.target_error:g} %, reached "
                + ("no error estimate" if target.relative_error is None else f"{100 * target.relative_error:.3g} %")
                + f" at {target.collisions_per_particle:g} collisions per particle ({target.stopped})"
            )
        velocities = None
        if keep_velocities:
            from kinmix.esmc import kernel as K  # numba: only when the velocities are kept

            velocities = [K.physical_velocities(r.state.v, r.state.frame) for r in groups[0][1]]
        return SimulationResult(
            mixture=self.sim.mixture,
            config=config,
            estimates=estimates,
            per_shear_rate=per_rate,
            samples=[(a, tables) for (a, _), tables in zip(groups, by_rate)],
            theories=self.sim.theory_values() if theories else {},
            collisions=int(sum(r.accepted for r in replicas)),
            wall_time_s=wall_time_s,
            final_velocities=velocities,
            converged=not warnings,
            warnings=tuple(warnings),
            warmup=tuple(warmups),
            target=target,
            collisional_estimator=collisional,
            injection=injected,
            injection_per_shear_rate=injected_per_rate,
        )


def _injection_by_rate(groups: list, by_rate: list) -> list | None:
    """Each shear rate's thermostat energy input tables (aligned with its sample tables), or ``None`` unless
    every replica recorded it for every sample (:meth:`~kinmix.esmc.replica.Replica.injection_table`)."""
    out = []
    for (_, reps), tables in zip(groups, by_rate):
        found = [r.injection_table() if hasattr(r, "injection_table") else None for r in reps]
        if any(f is None or len(f) != len(t) for f, t in zip(found, tables)):
            return None
        out.append(found)
    return out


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
