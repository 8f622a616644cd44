"""The quantities of a theory's result (``eta``, ``eta_k``, ``eta_c``, ``temperature_ratio``, ``zeta``), and
``eta_c_ratio``."""

from __future__ import annotations

import json

from kinmix.plugin.quantity import (
    ALPHAS,
    MISSING,
    Draft,
    GridPoint,
    PlannedRun,
    Quantity,
    Scene,
    SimulatedPoint,
    StudyFailed,
    TheoryValues,
    check_finite,
    ratio,
    refuse,
    row,
)


class Eta(Quantity):
    """The total shear viscosity."""

    name = "eta"
    description = "total shear viscosity eta* = eta_k* + eta_c*"
    label = r"$\eta^*$"


class EtaK(Quantity):
    """The kinetic part of the shear viscosity."""

    name = "eta_k"
    description = "kinetic part eta_k* of the shear viscosity"
    label = r"$\eta_k^*$"


class EtaC(Quantity):
    """The collisional part of the shear viscosity."""

    name = "eta_c"
    description = "collisional part eta_c* of the shear viscosity"
    label = r"$\eta_c^*$"


class TemperatureRatio(Quantity):
    """The ratio of the partial temperatures."""

    name = "temperature_ratio"
    description = "temperature ratio T1/T2"
    label = r"$T_1/T_2$"


class Zeta(Quantity):
    """The reduced cooling rate."""

    name = "zeta"
    description = "reduced cooling rate zeta*"
    label = r"$\zeta^*$"


def _key(params: GridPoint, a0) -> tuple:
    return json.dumps(params.as_dict(), sort_keys=True), a0


class EtaCRatio(Quantity):
    """``eta_c*(alpha)/eta_c*(1)`` at the same other parameters.

    For ESMC the denominator is an elastic run (``alpha11 = alpha22 = alpha12 = 1``)
    added for every distinct combination of the other parameters, with
    ``simulation.reference_replicas`` replicas; the two runs are independent, so
    the relative errors add in quadrature.
    """

    name = "eta_c_ratio"
    description = "eta_c*(alpha)/eta_c*(1): the collisional viscosity over its elastic value"
    label = r"$\eta_c^*(\alpha)/\eta_c^*(1)$"
    simulation_keys = {"reference_replicas": "it sizes the elastic reference runs"}
    takes_species = False

    def validate(self, draft: Draft) -> None:
        if not any(a in draft.mixture for a in ("alpha",) + ALPHAS):
            refuse("mixture.alpha", MISSING, "given for eta_c_ratio")

    def plan(self, scene: Scene) -> list[PlannedRun]:
        sim = scene.simulation_table
        a0 = float(sim.shear_rates[0]) if sim.protocol == "transient" else None
        reference = sim.replicas if sim.reference_replicas is None else sim.reference_replicas
        grid = [r.params for r in super().plan(scene)]
        runs = [PlannedRun(p, "grid", a0, reference if p.is_elastic() else sim.replicas) for p in grid]
        return runs + [PlannedRun(p.elastic(), "reference", a0, reference) for p in grid]

    def theory_values(self, values: TheoryValues) -> dict:
        ref = values.elastic()
        return {t: values.values[t]["eta_c"] / ref.values[t]["eta_c"] for t in values.theories}

    def esmc_point_rows(self, scene: Scene, point: SimulatedPoint, points: list[SimulatedPoint]) -> list[dict]:
        rows = super().esmc_point_rows(scene, point, points)
        planned = point.planned
        wanted = _key(planned.params.elastic(), planned.a0)
        ref = next((p for p in points if _key(p.planned.params, p.planned.a0) == wanted), None)
        if ref is None:
            raise StudyFailed(f"no elastic reference run for point {planned.point.key}")
        if ref is point:
            value, err = 1.0, 0.0
        else:
            (num, num_err), (den, den_err) = point.estimate("eta_c"), ref.estimate("eta_c")
            value, err = ratio(num, den, num_err, den_err)
        if value is not None:
            check_finite(f"ESMC eta_c_ratio at point {planned.point.key}", value)
            converged = point.converged and ref.converged
            rows.append(row(scene, planned.params, "point", "esmc", self.name, value, err, converged=converged))
        return rows

    def shown(self, row: dict) -> bool:
        # the elastic points are 1 by construction
        return not (row["alpha11"] == row["alpha22"] == row["alpha12"] == 1.0)

    def y_label(self, scene: Scene) -> str:
        if scene.plot.x == "phi":
            return r"$\eta_c^*(\alpha,\phi)/\eta_c^*(1,\phi)$"
        return self.label
