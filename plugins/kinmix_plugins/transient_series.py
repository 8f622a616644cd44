"""``eta_ratio_vs_astar2``: the transient runs' ``eta*(a*)`` over the Navier-Stokes value, against ``a*^2``."""

from __future__ import annotations

from kinmix.plugin import REFERENCE_THEORY, theory_style
from kinmix.plugin import quantity as api
from kinmix.plugin.quantity import (
    Draft,
    PlannedRun,
    Quantity,
    Scene,
    SimulatedPoint,
    TheoryValues,
    refuse,
    row,
    sample_series,
    sample_tail,
)

#: collisions per particle per plotted point of the time series when [simulation] leaves bin_collisions out
BIN_COLLISIONS = 5.0


def _bin_collisions(sim) -> float:
    return BIN_COLLISIONS if sim.bin_collisions is None else sim.bin_collisions


class EtaRatioVsAstar2(Quantity):
    """The replica-averaged ``eta*(a*)`` of each transient run over the reference theory's ``eta_E*``.

    One mixture, one run (and one curve) per initial shear rate ``a0*``.  The
    series is binned every ``simulation.bin_collisions`` collisions per particle
    (:func:`kinmix.esmc.series.binned_series`): per bin and replica
    ``eta* = -<P*_xy a*>/<a*>`` (time-weighted), the bin's value is the mean over
    replicas and its error their standard error (rows of kind ``series``, quantity
    ``eta_ratio``).  The Navier-Stokes value of a run is read at ``a*^2 -> 0``:
    the intercept of ``eta* = eta0* + c a*^2`` fitted over the last 75% of the run
    (``eta_ns_ratio``), not a plain average over the run, which reads low because
    the early, large-``a*`` part is non-Newtonian.  ``eta_ratio_tail`` is the plain
    replica average over the last quarter (:func:`kinmix.esmc.series.tail_ratio`).
    """

    name = "eta_ratio_vs_astar2"
    description = "transient eta*(a*)/eta_E* against a*^2, one curve per initial shear rate"
    label = r"$\eta^*(a^*)/\eta_\mathrm{E}^*$"
    columns = ("a0", "astar2", "collisions_per_particle")
    compared = "eta"
    uses_x = False
    several_shear_rates = True
    plot_keys = {"reference": ""}
    takes_species = False

    def validate(self, draft: Draft) -> None:
        varied = draft.varied
        if varied:
            refuse(
                f"mixture.{varied[0]}",
                draft.mixture[varied[0]],
                "a single value for eta_ratio_vs_astar2 (one mixture, one curve per initial shear rate)",
            )
        reference = draft.plot.setdefault("reference", REFERENCE_THEORY)
        if reference not in draft.theories:
            refuse("plot.reference", reference, "one of theory.names (" + ", ".join(draft.theories) + ")")
        if "x" in draft.plot:
            refuse("plot.x", draft.plot["x"], "left out for eta_ratio_vs_astar2 (the x axis is a*^2)")
        if draft.simulation is not None and draft.simulation["protocol"] != "transient":
            refuse("simulation.protocol", draft.simulation["protocol"], "transient for eta_ratio_vs_astar2")
        if draft.curve is not None:
            refuse("theory.curve", draft.curve, "left out for eta_ratio_vs_astar2")

    def plan(self, scene: Scene) -> list[PlannedRun]:
        sim = scene.simulation_table
        grid = [r.params for r in super().plan(scene)]
        return [PlannedRun(p, "grid", float(a0), sim.replicas) for p in grid for a0 in sim.shear_rates]

    def theory_rows(self, values: TheoryValues) -> list[dict]:
        rows = super().theory_rows(values)
        reference = values.scene.plot.reference
        for p in values.params:
            rows.append(row(values.scene, p, "point", reference, "eta_ratio", 1.0, a0=None, astar2=0.0))
        return rows

    def point_columns(self, point: SimulatedPoint) -> dict:
        return {"a0": point.planned.a0, "astar2": 0.0}

    def esmc_point_rows(self, scene: Scene, point: SimulatedPoint, points: list[SimulatedPoint]) -> list[dict]:

        rows = super().esmc_point_rows(scene, point, points)
        planned = point.planned
        eta_e = TheoryValues.at(scene, [planned.params]).value(scene.plot.reference, "eta", 0)
        tables = point.tables()
        converged = point.converged
        common = {"a0": planned.a0, "converged": converged}
        for b in sample_series(tables, scene.dim, _bin_collisions(scene.simulation_table)):
            err = None if b["eta_err"] is None else b["eta_err"] / eta_e
            rows.append(
                row(
                    scene,
                    planned.params,
                    "series",
                    "esmc",
                    "eta_ratio",
                    b["eta"] / eta_e,
                    err,
                    a0=planned.a0,
                    astar2=b["astar2"],
                    collisions_per_particle=b["cpp"],
                    converged=converged,
                )
            )
        value, err = point.estimate("eta")
        if value is not None:
            ns_err = None if err is None else err / eta_e
            rows.append(
                row(scene, planned.params, "point", "esmc", "eta_ns_ratio", value / eta_e, ns_err, astar2=0.0, **common)
            )
        tail, tail_err, tail_a2 = sample_tail(tables, scene.dim, eta_e)
        rows.append(
            row(scene, planned.params, "point", "esmc", "eta_ratio_tail", tail, tail_err, astar2=tail_a2, **common)
        )
        return rows

    def x_label(self, scene: Scene) -> str:
        return r"$a^{*2}$"

    def draw(self, ax, result) -> None:
        _draw(ax, result)


def _draw(ax, result) -> None:
    """The transient series of ``eta_ratio_vs_astar2``: ``eta*(a*)/eta_E*`` against ``a*^2``, one curve per ``a0*``."""
    from matplotlib.lines import Line2D  # matplotlib: only when the figure is drawn

    scene = result.scene
    reference = scene.plot.reference
    ax.axhline(1.0, color="black", linestyle="-", linewidth=0.9, zorder=1)
    handles = [
        Line2D(
            [],
            [],
            color="black",
            linestyle="-",
            linewidth=0.9,
            label=f"{theory_style(reference).label} (Navier–Stokes)",
        )
    ]
    sim = scene.simulation
    a0s = list(sim.shear_rates) if sim else []
    letters = "abcdefghij"
    xmax = max([a * a for a in a0s], default=0.16)
    unconverged = False
    for i, a0 in enumerate(a0s):
        color = api.SERIES_COLORS[(i + 1) % len(api.SERIES_COLORS)] if i else api.SERIES_COLORS[0]
        rows = sorted(
            (r["astar2"], r["value"], r["err"]) for r in result.rows if r["kind"] == "series" and r["a0"] == a0
        )
        if not rows:
            continue
        x = [r[0] for r in rows]
        y = [r[1] for r in rows]
        ax.plot(x, y, color=color, linewidth=0.9, linestyle=api.SERIES_DASHES[i % len(api.SERIES_DASHES)], zorder=2)
        errs = [r[2] for r in rows]
        if all(e is not None for e in errs):
            ax.fill_between(
                x,
                [v - e for v, e in zip(y, errs)],
                [v + e for v, e in zip(y, errs)],
                color=color,
                alpha=0.15,
                linewidth=0,
                zorder=1,
            )
        ns = [
            r
            for r in result.rows
            if r["kind"] == "point" and r["source"] == "esmc" and r["quantity"] == "eta_ns_ratio" and r["a0"] == a0
        ]
        marker = api.DEFAULT_MARKERS[i % len(api.DEFAULT_MARKERS)]
        api.errorbars(
            ax,
            [(0.0, r["value"], r["err"], not api.is_unconverged(r)) for r in ns],
            marker,
            color,
            ms=4.5,
            capsize=2.0,
            elinewidth=0.9,
            zorder=3,
            clip_on=False,
        )
        unconverged = unconverged or any(api.is_unconverged(r) for r in ns)
        handles.append(
            Line2D(
                [],
                [],
                color=color,
                linestyle=api.SERIES_DASHES[i % len(api.SERIES_DASHES)],
                marker=marker if ns else None,
                mfc=color,
                ms=4.5,
                label=f"({letters[i % len(letters)]}) $a_0^*$$\\,=\\,${api.number_text(a0)}",
            )
        )
    if scene.plot.xlim is None:
        ax.set_xlim(-0.02 * xmax, 1.04 * xmax)
    if scene.plot.ylim is None and a0s:
        ax.set_ylim(0.6, 1.1)
    api.legend(ax, scene, handles, unconverged=unconverged)
