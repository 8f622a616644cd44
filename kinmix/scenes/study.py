"""Running a scene: theory values and curves, ESMC points through a sweep; the rows come from its quantity.

:func:`run` builds only what the scene names.  A theory-only scene (or a run
with ``simulate=False``) evaluates the theories and never imports the
simulator (nor numba); a simulating scene runs every ESMC point through
:func:`kinmix.sweep.run.run_sweep`, so its finished tasks are kept in the store
and a rerun continues where it stopped.

This module orchestrates; what is particular to the plotted quantity (the
runs it needs, its rows, its figure) is the quantity's
(:class:`kinmix.scenes.quantity.Quantity`, ``plot.quantity`` of the scene), and
the rows are those of :mod:`kinmix.scenes.rows`: one per (point, source, quantity)::

    dim x1 mass_ratio diameter_ratio phi alpha alpha11 alpha22 alpha12 kind source quantity value err converged

``kind`` is ``point`` (a value at a grid point of the scene), ``curve`` (a
theory evaluated along the dense curve of ``[theory.curve]``) or ``series``
(the binned transient time series of ``eta_ratio_vs_astar2``, with the extra
columns ``a0``, ``astar2`` and ``collisions_per_particle``).  ``source`` is a
theory name (``gdh``, ``sm``, ``maxwellian`` ...) or ``esmc``; ``err`` is the
standard error of an ESMC value and empty (``None``) for theories.  ``converged``
is ``True``/``False`` for an ESMC row (whether its run passed the simulator's
convergence checks; a derived ratio needs both its runs converged) and ``None``
for theories; an unconverged point's reasons are in its provenance
(``StudyResult.points[i]["warnings"]``).  The derived quantities
(``eta_c_ratio``, ``eta_ratio_vs_astar2``) are described with their classes in
``plugins/kinmix_plugins/``.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

from kinmix import limits as L
from kinmix.errors import ParameterError
from kinmix.esmc.config import RunConfig
from kinmix.scenes.plan import PlannedPoint, PlannedRun, SimulatedPoint, StudyResult
from kinmix.scenes.point import GridPoint
from kinmix.scenes.rows import BASIC, PARAMETERS, StudyFailed, TheoryValues, parameter_names, parameters
from kinmix.scenes.scene import Scene, SimulationTable
from kinmix.scenes.species import alpha_matrix
from kinmix.theory.mixture import Mixture

if TYPE_CHECKING:
    from kinmix.esmc.config import RunConfig
    from kinmix.sweep.run import Point
    from kinmix.theory.mixture import Mixture


# ------------------------------------------------------------------ theory
def theory_rows(scene: Scene) -> list:
    """Theory values at every grid point (all of :data:`~kinmix.scenes.rows.BASIC` and the quantity's), and curves."""
    quantity = scene.quantity
    rows = quantity.theory_rows(TheoryValues.at(scene, [parameters(p) for p in scene.grid()]))
    if scene.curve is not None and scene.theories:
        rows.extend(quantity.curve_rows(scene))
    return rows


# -------------------------------------------------------------- simulation
def point_seed(base: int, params: GridPoint, protocol: str, a0=None) -> int:
    """A seed for one simulated point: the scene's seed and the point's parameters, hashed.

    Adding or removing grid points does not change the seeds (nor the store
    keys) of the others, and different points draw independent streams.
    """
    text = json.dumps({"seed": int(base), "params": params.as_dict(), "protocol": protocol, "a0": a0}, sort_keys=True)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "big")


def _point_mixture(scene: Scene, params: GridPoint) -> Mixture:

    if scene.species is not None:
        species = params.triples()
        alpha = alpha_matrix(len(species), params.number("alpha"), scene.species.pairs)
        return Mixture.from_species(species, phi=params.number("phi"), alpha=alpha, dim=scene.dim)
    return Mixture(
        x1=params.number("x1"),
        m1=params.number("mass_ratio"),
        m2=1.0,
        sigma1=params.number("diameter_ratio"),
        sigma2=1.0,
        phi=params.number("phi"),
        alpha11=params.number("alpha11"),
        alpha22=params.number("alpha22"),
        alpha12=params.number("alpha12"),
        dim=scene.dim,
    )


def _config(sim: SimulationTable, seed: int, shear_rates: list | None, replicas: int) -> RunConfig:
    """The run configuration of one point of a scene's ``[simulation]`` table (the keys it leaves out: the
    configuration's defaults)."""
    config: dict = {
        "particles": sim.particles,
        "replicas": int(replicas),
        "seed": seed,
        "protocol": sim.protocol,
        "collisions_per_particle": float(sim.collisions_per_particle),
    }
    if shear_rates is not None:  # else designed (kinmix.esmc.design)
        config["shear_rates"] = [float(a) for a in shear_rates]
    for key in ("warmup", "time_step", "sample_every", "target_error", "max_time"):
        if getattr(sim, key) is not None:
            config[key] = float(getattr(sim, key))
    if sim.target_quantity is not None:
        config["target_quantity"] = sim.target_quantity
    if sim.weissenberg is not None:
        config["weissenberg"] = tuple(float(w) for w in sim.weissenberg)
    return RunConfig(**config)


def sweep_point(scene: Scene, params: GridPoint, a0: float | None, replicas: int) -> Point:
    """The sweep point simulating the grid point ``params`` (transient: from ``a0``) with ``replicas`` replicas.

    Its seed is :func:`point_seed` of the scene's seed and the point.
    """
    from kinmix.sweep.run import Point  # the sweep layer loads only when a scene simulates

    sim = scene.simulation_table
    rates = [a0] if a0 is not None else sim.shear_rates
    seed = point_seed(sim.seed, params, sim.protocol, a0)
    return Point(
        mixture=_point_mixture(scene, params),
        chi=scene.chi,
        thermostat=scene.thermostat_of(params),
        config=_config(sim, seed, rates, replicas),
        theories=(),
    )


def plan(scene: Scene) -> list[PlannedPoint]:
    """Every ESMC point the scene's quantity needs (:meth:`~kinmix.scenes.quantity.Quantity.plan`), deduplicated."""
    out, keys = [], set()
    for run in scene.quantity.plan(scene):
        point = sweep_point(scene, run.params, run.a0, run.replicas)
        if point.key in keys:
            continue
        keys.add(point.key)
        out.append(
            PlannedPoint(
                point=point, params=run.params, role=run.role, a0=run.a0, seed=point.config.seed, replicas=run.replicas
            )
        )
    return out


def estimated_store_bytes(scene: Scene) -> int:
    """A generous estimate of the store's size for this scene (bytes)."""
    if scene.simulation is None:
        return 0
    sim = scene.simulation
    samples = sim.collisions_per_particle / (0.5 if sim.sample_every is None else sim.sample_every) + 2
    per_task = samples * 20 * 8 + 4096  # a binary's 20 columns of float64
    if sim.target_error is not None:  # one task per point, which stores the result alone
        per_task = 65536.0
    n_rates = 1 if sim.protocol == "transient" else len(sim.shear_rates or sim.weissenberg or L.DEFAULT_WEISSENBERG)
    runs: list[PlannedRun] = scene.quantity.plan(scene)  # before deduplication: generous
    n_points = len(runs)
    replicas = max((r.replicas for r in runs), default=sim.replicas)
    return int(n_points * (n_rates * replicas * per_task + 16384))


def _converged(result) -> bool:
    """Whether a point's result (a :class:`~kinmix.sweep.store.StoredResult`) passed the convergence checks."""
    return result.converged


def _estimate(result, q: str) -> tuple[float | None, float | None]:
    """``(value, err)`` of ``q`` in a point's result (a :class:`~kinmix.sweep.store.StoredResult`)."""
    return result.estimate(q)


def _simulated(scene: Scene, planned: list, results: dict, store) -> tuple[list, list]:
    """Each planned point with its estimates (:class:`~kinmix.scenes.quantity.SimulatedPoint`), and the provenance."""
    points, provenance = [], []
    for pp in planned:
        res = results.get(pp.point.key)
        if res is None:
            raise StudyFailed(f"the sweep returned no result for point {pp.point.key}")
        points.append(
            SimulatedPoint(
                planned=pp,
                estimates={q: _estimate(res, q) for q in BASIC},
                converged=_converged(res),
                store=Path(store),
            )
        )
        provenance.append(
            {
                "key": pp.point.key,
                "role": pp.role,
                "parameters": pp.params.as_dict(),
                "a0": pp.a0,
                "seed": pp.seed,
                "mixture": pp.point.as_dict()["mixture"],
                "config": pp.point.as_dict()["config"],
                "chi": scene.chi,
                "thermostat": pp.point.thermostat,
                "collisions": res.get("collisions"),
                "wall_time_s": res.get("wall_time_s"),
                "converged": _converged(res),
                "warnings": list(res.get("warnings") or []),
                "warmup": res.get("warmup"),
                "estimates": {q: {"value": res.get(q), "err": res.get(q + "_err")} for q in BASIC},
                "per_shear_rate": res.get("per_shear_rate"),
            }
        )
    return points, provenance


# --------------------------------------------------------------------- run
def run(
    scene: Scene, store=None, *, simulate: bool = True, scheduler=None, workers=None, progress=None, should_stop=None
) -> StudyResult:
    """Evaluate the scene's theories and, if it simulates (and ``simulate``), its ESMC points.

    Parameters
    ----------
    store : path
        The sweep's store (required when simulating): finished tasks are kept
        there, and a rerun recomputes none of them.
    scheduler, workers
        Where the tasks run (:func:`kinmix.sweep.executors.executor`).
    progress, should_stop
        Passed to :func:`kinmix.sweep.run.run_sweep`.
    """
    start = time.perf_counter()
    rows = theory_rows(scene)
    theory_s = time.perf_counter() - start
    provenance: list[dict] = []
    simulated = bool(simulate and scene.simulates)
    sim_s = 0.0
    if simulated:
        if store is None:
            raise ParameterError("store", None, "a directory for the simulation store")
        planned = plan(scene)
        t0 = time.perf_counter()
        # the sweep layer (executors, the store, the tasks) loads only when a scene simulates
        from kinmix.sweep import executors
        from kinmix.sweep import run as sweep

        with executors.executor(scheduler, workers) as executor:
            results = sweep.run_sweep(
                [pp.point for pp in planned], store, executor, progress=progress, should_stop=should_stop
            )
        sim_s = time.perf_counter() - t0
        points, provenance = _simulated(scene, planned, results, store)
        rows.extend(scene.quantity.esmc_rows(scene, points))
    total = time.perf_counter() - start
    return StudyResult(
        scene=scene,
        rows=rows,
        points=provenance,
        simulated=simulated,
        store=None if store is None else str(store),
        timings={"theory_s": theory_s, "simulation_s": sim_s, "total_s": total},
    )


def comparison(result: StudyResult) -> list[dict]:
    """For the plotted quantity at every ESMC point: ESMC +- err, each theory, relative deviations.

    ``deviation`` is ``theory/esmc - 1``; ``sigmas`` is ``(theory - esmc)/err``;
    ``converged`` is the ESMC row's flag.  The rows compared are those of the
    quantity's :attr:`~kinmix.scenes.quantity.Quantity.compared_quantity`.
    """
    scene = result.scene
    quantity = scene.quantity.compared_quantity
    out = []
    theory = {}
    names = parameter_names(scene)
    shown = (
        ("x1", "mass_ratio", "diameter_ratio", "phi", "alpha", "alpha11", "alpha22", "alpha12")
        + names[len(PARAMETERS) :]  # the thermostat, where the scene lists several
        if scene.species is None
        else names
    )
    for r in result.rows:
        if r["kind"] == "point" and r["source"] != "esmc" and r["quantity"] == quantity:
            theory[(_param_key(r, names), r["source"])] = r["value"]
    for r in result.rows:
        if r["kind"] != "point" or r["source"] != "esmc" or r["quantity"] != quantity:
            continue
        entry = {k: r[k] for k in shown}
        if "a0" in r:
            entry["a0"] = r["a0"]
        entry.update(
            {
                "quantity": quantity,
                "esmc": r["value"],
                "esmc_err": r["err"],
                "converged": r.get("converged"),
                "theories": {},
            }
        )
        for name in scene.theories:
            t = theory.get((_param_key(r, names), name))
            if t is None:
                continue
            dev = t / r["value"] - 1 if r["value"] else None
            sig = (t - r["value"]) / r["err"] if r["err"] else None
            entry["theories"][name] = {"value": t, "deviation": dev, "sigmas": sig}
        out.append(entry)
    return out


def _param_key(row: dict, names: tuple) -> tuple:
    return tuple(row[k] for k in names)


__all__ = [
    "run",
    "StudyResult",
    "StudyFailed",
    "theory_rows",
    "plan",
    "sweep_point",
    "PlannedPoint",
    "comparison",
    "estimated_store_bytes",
]
