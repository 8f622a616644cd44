"""``eta_vs_species``: the shear viscosity of a size distribution against the number of species of its
discretisation (``[size_distribution]`` with a list of orders)."""

from __future__ import annotations

import math

from kinmix.plugin import ParameterError
from kinmix.plugin.quantity import (
    MISSING,
    ORDER_AXIS,
    Draft,
    GridPoint,
    PlannedRun,
    Quantity,
    Scene,
    SimulatedPoint,
    SizeDistribution,
    TheoryValues,
    counts_of,
    refuse,
    row,
)


def distribution_unit(params: GridPoint, distribution: SizeDistribution, dim: int) -> float:
    """``nu_dist / nu``: eta* in the units of the distribution over eta* in those of species 1 and 2.

    eta* = nu eta / (n T) with nu = sqrt(pi) n sigma_12^(d-1) sqrt(2 T / m_12) (eq. 5.1.2) names the pair
    (1, 2) of the list, which a quadrature moves with its order; the distribution's unit takes the
    pair of two particles of the mean diameter <sigma> and its mass density <sigma>^d instead.
    """
    (_, m1, sigma1), (_, m2, sigma2) = GridPoint.of(params).triples()[:2]
    sigma12 = (sigma1 + sigma2) / 2
    m12 = m1 * m2 / (m1 + m2)
    mean_mass = distribution.density * distribution.mean**dim
    return (distribution.mean / sigma12) ** (dim - 1) * math.sqrt(m12 / (mean_mass / 2))


def _distribution(scene: Scene) -> SizeDistribution:
    source = scene.species.source  # type: ignore[union-attr]
    assert isinstance(source, SizeDistribution)
    return source


class EtaVsSpecies(Quantity):
    """eta* of a size distribution in its own units, against the number of species of the quadrature.

    The rows of this quantity hold ``eta* nu_dist / nu`` (:func:`distribution_unit`), which does not
    depend on the discretisation, so that the points converge as the order grows; the
    :data:`~kinmix.scenes.rows.BASIC` rows stay in the units of eq. (5.1.2). ESMC runs the orders whose
    smallest species reaches 100 particles (the others are drawn as theory only).
    """

    name = "eta_vs_species"
    description = "eta* of a [size_distribution] in units of its mean diameter, against the number of species"
    label = r"$\eta^*$ (units of $\langle\sigma\rangle$)"
    compared = "eta_vs_species"
    every_point_simulated = False

    def validate(self, draft: Draft) -> None:
        if draft.species is None or not isinstance(draft.species.source, SizeDistribution):
            refuse("size_distribution", MISSING, "given for eta_vs_species")
        if draft.plot.setdefault("x", ORDER_AXIS) != ORDER_AXIS:
            refuse("plot.x", draft.plot["x"], f"{ORDER_AXIS} for eta_vs_species")
        if draft.simulation is not None:
            fits = []
            for order in draft.species.source.orders:
                try:
                    counts_of(draft.simulation["particles"], draft.species.source.nodes(order)[1])
                    fits.append(order)
                except ParameterError:
                    continue
            if not fits:
                refuse(
                    "simulation.particles",
                    draft.simulation["particles"],
                    "enough for >= 100 particles of each species at one order at least",
                )

    def plan(self, scene: Scene) -> list[PlannedRun]:

        runs = []
        for run in super().plan(scene):
            try:
                counts_of(scene.simulation_table.particles, [t[0] for t in run.params.triples()])
            except ParameterError:
                continue
            runs.append(run)
        return runs

    def theory_values(self, values: TheoryValues) -> dict:
        scene = values.scene
        unit = [distribution_unit(p, _distribution(scene), scene.dim) for p in values.params]
        return {t: values.values[t]["eta"] * unit for t in values.theories}

    def esmc_point_rows(self, scene: Scene, point: SimulatedPoint, points: list[SimulatedPoint]) -> list[dict]:
        rows = super().esmc_point_rows(scene, point, points)
        value, err = point.estimate("eta")
        if value is not None:
            unit = distribution_unit(point.planned.params, _distribution(scene), scene.dim)
            scaled_err = None if err is None else err * unit
            params = point.planned.params
            rows.append(
                row(scene, params, "point", "esmc", self.name, value * unit, scaled_err, converged=point.converged)
            )
        return rows

    def x_label(self, scene: Scene) -> str:
        return "number of species $s$ (quadrature order)"
