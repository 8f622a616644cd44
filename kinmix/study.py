"""Running a scene: theory values and curves, ESMC points through a sweep, derived quantities.

:func:`run` builds only what the scene names.  A theory-only scene (or a run
with ``simulate=False``) evaluates the theories and never imports the
simulator (nor numba); a simulating scene runs every ESMC point through
:func:`kinmix.sweep.run_sweep`, so its finished tasks are kept in the store
and a rerun continues where it stopped.

The result is a list of tidy rows, one per (point, source, quantity)::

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
(``StudyResult.points[i]["warnings"]``).

Derived quantities
------------------
``eta_c_ratio``
    ``eta_c*(alpha)/eta_c*(1)`` at the same other parameters.  For ESMC the
    denominator is an elastic run (``alpha11 = alpha22 = alpha12 = 1``) added
    for every distinct combination of the other parameters; the two runs are
    independent, so the relative errors add in quadrature.
``eta_ratio`` (``eta_ratio_vs_astar2``)
    the replica-averaged ``eta*(a*)`` of each transient run over the reference
    theory's Navier-Stokes value ``eta_E*``, binned every ``bin_collisions``
    collisions per particle.  Per bin and replica ``eta* = -<P*_xy a*>/<a*>``
    (time-weighted), the bin's value is the mean over replicas and its error
    their standard error.  The Navier-Stokes value of a run is read at
    ``a*^2 -> 0``: the intercept of ``eta* = eta0* + c a*^2`` fitted over the
    last 75% of the run (``eta_ns_ratio``), not a plain average over the run,
    which reads low because the early, large-``a*`` part is non-Newtonian.
    ``eta_ratio_tail`` is the plain replica average over the last quarter.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING

import attrs
import numpy as np

from . import limits as L
from .errors import KinmixError, ParameterError
from .scene import ALPHAS, Scene

if TYPE_CHECKING:
    from .esmc.config import RunConfig
    from .mixture import Mixture
    from .sweep import Point

#: the columns of every row, in the CSV's order
COLUMNS = (
    "dim",
    "x1",
    "mass_ratio",
    "diameter_ratio",
    "phi",
    "alpha",
    "alpha11",
    "alpha22",
    "alpha12",
    "kind",
    "source",
    "quantity",
    "value",
    "err",
    "converged",
)
#: extra columns of an ``eta_ratio_vs_astar2`` scene
SERIES_COLUMNS = ("a0", "astar2", "collisions_per_particle")
#: quantities reported for every theory and every ESMC point
BASIC = ("eta", "eta_k", "eta_c", "temperature_ratio", "zeta")
PARAMETERS = ("x1", "mass_ratio", "diameter_ratio", "phi", "alpha11", "alpha22", "alpha12")
#: the kinetic theories' results, as their attributes
_THEORY_FIELDS = BASIC


class StudyFailed(KinmixError):
    """The scene was valid but it gave no valid result (exit status 1)."""


@attrs.define(eq=False)
class StudyResult:
    """What a scene run produced: rows, each simulated point's provenance, timings."""

    scene: Scene
    rows: list
    points: list
    timings: dict
    simulated: bool
    store: str | None = None

    @property
    def columns(self) -> tuple:
        if self.scene.plot["quantity"] == "eta_ratio_vs_astar2":
            return COLUMNS + SERIES_COLUMNS
        return COLUMNS

    @property
    def unconverged(self) -> list:
        """The provenance of every simulated point whose result is not converged."""
        return [p for p in self.points if not p.get("converged", True)]

    def select(self, **where) -> list:
        """Rows whose fields equal every ``where`` item."""
        return [r for r in self.rows if all(r.get(k) == v for k, v in where.items())]


# ------------------------------------------------------------------ helpers
def _params(point: dict) -> dict:
    """A grid point as the row's parameter columns (``alpha`` expanded)."""
    ratios = Scene.ratios(point)
    return {k: float(ratios[k]) for k in PARAMETERS}


def _row(scene: Scene, params: dict, kind: str, source: str, quantity: str, value, err=None, **extra) -> dict:
    alphas = [params[a] for a in ALPHAS]
    row = {
        "dim": scene.dim,
        **{k: params[k] for k in ("x1", "mass_ratio", "diameter_ratio", "phi")},
        "alpha": alphas[0] if alphas.count(alphas[0]) == 3 else None,
        **{a: params[a] for a in ALPHAS},
        "kind": kind,
        "source": source,
        "quantity": quantity,
        "value": None if value is None else float(value),
        "err": None if err is None else float(err),
        "converged": None,
    }
    row.update(extra)
    return row


def _elastic(params: dict) -> dict:
    return {**params, **{a: 1.0 for a in ALPHAS}}


def _mixture(scene: Scene, params_list: list):
    from .mixture import Mixture

    cols = {k: np.array([p[k] for p in params_list], dtype=float) for k in PARAMETERS}
    return Mixture.from_ratios(
        dim=scene.dim,
        x1=cols["x1"],
        mass_ratio=cols["mass_ratio"],
        diameter_ratio=cols["diameter_ratio"],
        phi=cols["phi"],
        alpha11=cols["alpha11"],
        alpha22=cols["alpha22"],
        alpha12=cols["alpha12"],
    )


def _evaluate(scene: Scene, params_list: list) -> dict:
    """``{theory: {quantity: array}}`` at every parameter set (one vectorised call)."""
    from .theory import evaluate

    if not params_list or not scene.theories:
        return {}
    mixture = _mixture(scene, params_list)
    try:
        results = evaluate(mixture, theories=list(scene.theories), chi=scene.chi, thermostat=scene.thermostat)
    except ParameterError:
        raise
    except (ArithmeticError, FloatingPointError, np.linalg.LinAlgError) as exc:
        raise StudyFailed(f"theory evaluation failed: {exc}") from None
    out = {}
    for name, result in zip(scene.theories, results):
        out[name] = {
            q: np.broadcast_to(np.asarray(getattr(result, q), dtype=float), (len(params_list),)) for q in _THEORY_FIELDS
        }
    return out


def _check_finite(label: str, value) -> None:
    if value is not None and not math.isfinite(value):
        raise StudyFailed(f"{label} is not finite ({value!r}); no result for this scene")


def _ratio(num, den, num_err=None, den_err=None):
    """``num/den`` and its standard error for independent ``num``, ``den``."""
    if num is None or den is None or den == 0:
        return None, None
    r = num / den
    if num_err is None or den_err is None:
        return r, None
    rel = math.hypot(num_err / num if num else 0.0, den_err / den)
    return r, abs(r) * rel


def curve_values(scene: Scene) -> np.ndarray:
    """The x values of the dense theory curve."""
    c = scene.curve
    if c["scale"] == "log":
        return np.geomspace(c["start"], c["stop"], c["points"])
    return np.linspace(c["start"], c["stop"], c["points"])


def series_key(scene: Scene, point: dict) -> tuple:
    """The values of the series axes at a grid point: one curve per distinct key."""
    return tuple(point[a] for a in scene.series_axes)


# ------------------------------------------------------------------ theory
def theory_rows(scene: Scene) -> list:
    """Theory values at every grid point (all of :data:`BASIC`), the derived quantity, and the curves."""
    rows = []
    grid = scene.grid()
    params = [_params(p) for p in grid]
    values = _evaluate(scene, params)
    quantity = scene.plot["quantity"]
    ratio = quantity == "eta_c_ratio"
    ref = _evaluate(scene, [_elastic(p) for p in params]) if ratio else {}
    for i, p in enumerate(params):
        for name, vals in values.items():
            for q in BASIC:
                v = float(vals[q][i])
                _check_finite(f"theory {name!r} {q}", v)
                rows.append(_row(scene, p, "point", name, q, v))
            if ratio:
                v = float(vals["eta_c"][i] / ref[name]["eta_c"][i])
                _check_finite(f"theory {name!r} eta_c_ratio", v)
                rows.append(_row(scene, p, "point", name, "eta_c_ratio", v))
    if quantity == "eta_ratio_vs_astar2":
        for p in params:
            rows.append(_row(scene, p, "point", scene.plot["reference"], "eta_ratio", 1.0, a0=None, astar2=0.0))
    if scene.curve is not None and scene.theories:
        rows.extend(_curve_rows(scene))
    return rows


def _curve_rows(scene: Scene) -> list:
    x_axis = scene.plot["x"]
    xs = curve_values(scene)
    seen, params = set(), []
    for point in scene.grid():
        key = series_key(scene, point)
        if key in seen:
            continue
        seen.add(key)
        for x in xs:
            params.append(_params({**point, x_axis: float(x)}))
    quantity = scene.plot["quantity"]
    values = _evaluate(scene, params)
    ref = _evaluate(scene, [_elastic(p) for p in params]) if quantity == "eta_c_ratio" else {}
    rows = []
    for name, vals in values.items():
        for i, p in enumerate(params):
            if quantity == "eta_c_ratio":
                v = vals["eta_c"][i] / ref[name]["eta_c"][i]
            else:
                v = vals[quantity][i]
            if not math.isfinite(float(v)):
                continue  # a curve only loses that point; grid values are checked strictly
            rows.append(_row(scene, p, "curve", name, quantity, float(v)))
    return rows


# -------------------------------------------------------------- simulation
def point_seed(base: int, params: dict, protocol: str, a0=None) -> int:
    """A seed for one simulated point: the scene's seed and the point's parameters, hashed.

    Adding or removing grid points does not change the seeds (nor the store
    keys) of the others, and different points draw independent streams.
    """
    text = json.dumps({"seed": int(base), "params": params, "protocol": protocol, "a0": a0}, sort_keys=True)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "big")


def _point_mixture(scene: Scene, params: dict) -> Mixture:
    from .mixture import Mixture

    return Mixture(
        x1=params["x1"],
        m1=params["mass_ratio"],
        m2=1.0,
        sigma1=params["diameter_ratio"],
        sigma2=1.0,
        phi=params["phi"],
        alpha11=params["alpha11"],
        alpha22=params["alpha22"],
        alpha12=params["alpha12"],
        dim=scene.dim,
    )


def _config(sim: dict, seed: int, shear_rates: list, replicas: int) -> RunConfig:
    from .esmc.config import RunConfig

    config: dict = {
        "particles": sim["particles"],
        "replicas": int(replicas),
        "seed": seed,
        "protocol": sim["protocol"],
        "collisions_per_particle": float(sim["collisions_per_particle"]),
    }
    if shear_rates is not None:  # else designed (kinmix.esmc.design)
        config["shear_rates"] = [float(a) for a in shear_rates]
    for key in ("warmup", "time_step", "sample_every", "target_error", "max_time"):
        if key in sim:
            config[key] = float(sim[key])
    if "target_quantity" in sim:
        config["target_quantity"] = sim["target_quantity"]
    return RunConfig(**config)


def sweep_point(scene: Scene, params: dict, a0: float | None, replicas: int) -> Point:
    """The sweep point simulating the grid point ``params`` (transient: from ``a0``) with ``replicas`` replicas.

    Its seed is :func:`point_seed` of the scene's seed and the point.
    """
    from .sweep import Point

    sim = scene.simulation
    rates = [a0] if a0 is not None else sim.get("shear_rates")
    seed = point_seed(sim["seed"], params, sim["protocol"], a0)
    return Point(
        mixture=_point_mixture(scene, params),
        chi=scene.chi,
        thermostat=scene.thermostat,
        config=_config(sim, seed, rates, replicas),
        theories=(),
    )


@attrs.frozen
class PlannedPoint:
    """A simulated point of the scene: the sweep's point and what it stands for."""

    point: Point
    params: dict  # the row's parameter columns
    role: str  # "grid" or "reference" (the elastic run of eta_c_ratio)
    a0: float | None  # the initial shear rate (transient series)
    seed: int


def plan(scene: Scene) -> list[PlannedPoint]:
    """Every ESMC point the scene needs (grid points, then elastic references), deduplicated."""
    sim = scene.simulation
    out, keys = [], set()
    ratio = scene.plot["quantity"] == "eta_c_ratio"

    def add(params, role, a0=None):
        elastic = all(params[a] == 1.0 for a in ALPHAS)
        replicas = sim.get("reference_replicas", sim["replicas"]) if ratio and elastic else sim["replicas"]
        point = sweep_point(scene, params, a0, replicas)
        if point.key in keys:
            return
        keys.add(point.key)
        out.append(PlannedPoint(point=point, params=params, role=role, a0=a0, seed=point.config.seed))

    grid = [_params(p) for p in scene.grid()]
    transient_series = scene.plot["quantity"] == "eta_ratio_vs_astar2"
    for params in grid:
        if transient_series:
            for a0 in sim["shear_rates"]:
                add(params, "grid", float(a0))
        else:
            add(params, "grid", float(sim["shear_rates"][0]) if sim["protocol"] == "transient" else None)
    if scene.plot["quantity"] == "eta_c_ratio":
        for params in grid:
            add(_elastic(params), "reference", float(sim["shear_rates"][0]) if sim["protocol"] == "transient" else None)
    return out


def estimated_store_bytes(scene: Scene) -> int:
    """A generous estimate of the store's size for this scene (bytes)."""
    if scene.simulation is None:
        return 0
    sim = scene.simulation
    samples = sim["collisions_per_particle"] / sim.get("sample_every", 0.5) + 2
    per_task = samples * 18 * 8 + 4096
    if "target_error" in sim:  # one task per point, which stores the result alone
        per_task = 65536.0
    n_rates = 1 if sim["protocol"] == "transient" else len(sim.get("shear_rates") or L.DEFAULT_WEISSENBERG)
    n_points = len(scene.grid()) * (len(sim["shear_rates"]) if sim["protocol"] == "transient" else 1)
    replicas = sim["replicas"]
    if scene.plot["quantity"] == "eta_c_ratio":
        n_points *= 2
        replicas = max(replicas, sim.get("reference_replicas", replicas))
    return int(n_points * (n_rates * replicas * per_task + 16384))


def _converged(result) -> bool:
    """Whether a point's result (a :class:`~kinmix.store.StoredResult`) passed the simulator's convergence checks."""
    return result.converged


def _estimate(result, q: str) -> tuple[float | None, float | None]:
    """``(value, err)`` of ``q`` in a point's result (a :class:`~kinmix.store.StoredResult`)."""
    return result.estimate(q)


def stored_tables(store, key: str, replicas: int, shear_rate_index: int = 0) -> list:
    """The sample tables (``kinmix.esmc.replica.COLUMNS``) of a finished point's replicas, from the store."""
    from .store import Store
    from .tasks import ReplicaTask

    tasks = [ReplicaTask(shear_rate_index, r) for r in range(replicas)]
    tables = []
    for task, done in zip(tasks, Store(store).outcomes(key, tasks)):
        if done is None:
            raise StudyFailed(
                f"the sample series of point {key} replica {task.replica} is not in the store {store}; "
                f"delete {Path(store) / key} and run again"
            )
        tables.append(done.outcome.samples)
    return tables


def binned_series(tables: list, dim: int, bin_collisions: float) -> list[dict]:
    """Replica-averaged ``eta*`` and ``a*^2`` in bins of ``bin_collisions`` collisions per particle.

    Returns one dict per bin with ``cpp`` (bin centre), ``astar2``, ``eta`` and
    ``eta_err`` (standard error over replicas; ``None`` for one replica).
    """
    from .esmc.replica import COL

    per_replica = []
    for t in tables:
        cpp = t[:, COL["cpp"]]
        w = t[:, COL["duration"]]
        a = t[:, COL["astar"]]
        pxy = t[:, COL["pk_xy"]] + t[:, COL["pc_xy"]]
        start = np.concatenate([[0.0], cpp[:-1]])
        idx = np.floor((0.5 * (start + cpp)) / bin_collisions).astype(int)
        nbin = int(idx.max()) + 1 if len(idx) else 0
        W = np.bincount(idx, weights=w, minlength=nbin)
        A = np.bincount(idx, weights=w * a, minlength=nbin)
        S = np.bincount(idx, weights=w * pxy, minlength=nbin)
        with np.errstate(divide="ignore", invalid="ignore"):
            per_replica.append((W, A / W, -S / A))
    nbin = min(len(p[0]) for p in per_replica) if per_replica else 0
    out = []
    for b in range(nbin):
        astar = np.array([p[1][b] for p in per_replica])
        eta = np.array([p[2][b] for p in per_replica])
        if not (np.all(np.isfinite(eta)) and np.all(np.isfinite(astar))) or np.any([p[0][b] <= 0 for p in per_replica]):
            continue
        err = float(eta.std(ddof=1) / math.sqrt(len(eta))) if len(eta) > 1 else None
        out.append(
            {
                "cpp": (b + 0.5) * bin_collisions,
                "astar2": float(astar.mean() ** 2),
                "eta": float(eta.mean()),
                "eta_err": err,
            }
        )
    return out


def tail_ratio(tables: list, dim: int, reference: float, fraction: float = 0.25):
    """Plain replica average of ``eta*/eta_E*`` over the last ``fraction`` of each run, with ``<a*^2>``."""
    from .esmc.replica import COL

    values, a2 = [], []
    for t in tables:
        cpp = t[:, COL["cpp"]]
        late = cpp >= (1 - fraction) * cpp[-1]
        w = t[late, COL["duration"]]
        a = t[late, COL["astar"]]
        pxy = t[late, COL["pk_xy"]] + t[late, COL["pc_xy"]]
        values.append(-np.sum(w * pxy) / np.sum(w * a) / reference)
        a2.append(np.sum(w * a * a) / np.sum(w))
    v = np.array(values)
    err = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else None
    return float(v.mean()), err, float(np.mean(a2))


def _esmc_rows(scene: Scene, planned: list, results: dict, store) -> tuple[list, list]:
    rows, provenance = [], []
    quantity = scene.plot["quantity"]
    by_params = {}
    for pp in planned:
        res = results.get(pp.point.key)
        if res is None:
            raise StudyFailed(f"the sweep returned no result for point {pp.point.key}")
        by_params[(json.dumps(pp.params, sort_keys=True), pp.a0)] = res
        provenance.append(
            {
                "key": pp.point.key,
                "role": pp.role,
                "parameters": pp.params,
                "a0": pp.a0,
                "seed": pp.seed,
                "mixture": pp.point.as_dict()["mixture"],
                "config": pp.point.as_dict()["config"],
                "chi": scene.chi,
                "thermostat": scene.thermostat,
                "collisions": res.get("collisions"),
                "wall_time_s": res.get("wall_time_s"),
                "converged": _converged(res),
                "warnings": list(res.get("warnings") or []),
                "warmup": res.get("warmup"),
                "estimates": {q: {"value": res.get(q), "err": res.get(q + "_err")} for q in BASIC},
                "per_shear_rate": res.get("per_shear_rate"),
            }
        )
    series = quantity == "eta_ratio_vs_astar2"
    for pp in planned:
        if pp.role != "grid":
            continue
        res = results[pp.point.key]
        converged = _converged(res)
        extra = {"a0": pp.a0, "astar2": 0.0 if series else None} if series else {}
        for q in BASIC:
            value, err = _estimate(res, q)
            if value is None:
                continue
            _check_finite(f"ESMC {q} at point {pp.point.key}", value)
            rows.append(_row(scene, pp.params, "point", "esmc", q, value, err, converged=converged, **extra))
        if quantity == "eta_c_ratio":
            ref = by_params.get((json.dumps(_elastic(pp.params), sort_keys=True), pp.a0))
            if ref is None:
                raise StudyFailed(f"no elastic reference run for point {pp.point.key}")
            if ref is res:
                value, err = 1.0, 0.0
            else:
                (num, num_err), (den, den_err) = _estimate(res, "eta_c"), _estimate(ref, "eta_c")
                value, err = _ratio(num, den, num_err, den_err)
            if value is not None:
                _check_finite(f"ESMC eta_c_ratio at point {pp.point.key}", value)
                rows.append(
                    _row(
                        scene,
                        pp.params,
                        "point",
                        "esmc",
                        "eta_c_ratio",
                        value,
                        err,
                        converged=converged and _converged(ref),
                    )
                )
        if series:
            rows.extend(_series_rows(scene, pp, res, store))
    return rows, provenance


def _reference_eta(scene: Scene, params: dict) -> float:
    values = _evaluate(scene, [params])
    return float(values[scene.plot["reference"]]["eta"][0])


def _series_rows(scene: Scene, pp: PlannedPoint, res: dict, store) -> list:
    sim = scene.simulation
    eta_e = _reference_eta(scene, pp.params)
    tables = stored_tables(store, pp.point.key, sim["replicas"])
    converged = _converged(res)
    rows = []
    bins = binned_series(tables, scene.dim, sim.get("bin_collisions", 5.0))
    for b in bins:
        err = None if b["eta_err"] is None else b["eta_err"] / eta_e
        rows.append(
            _row(
                scene,
                pp.params,
                "series",
                "esmc",
                "eta_ratio",
                b["eta"] / eta_e,
                err,
                a0=pp.a0,
                astar2=b["astar2"],
                collisions_per_particle=b["cpp"],
                converged=converged,
            )
        )
    value, err = _estimate(res, "eta")
    if value is not None:
        rows.append(
            _row(
                scene,
                pp.params,
                "point",
                "esmc",
                "eta_ns_ratio",
                value / eta_e,
                None if err is None else err / eta_e,
                a0=pp.a0,
                astar2=0.0,
                converged=converged,
            )
        )
    tail, tail_err, tail_a2 = tail_ratio(tables, scene.dim, eta_e)
    rows.append(
        _row(
            scene,
            pp.params,
            "point",
            "esmc",
            "eta_ratio_tail",
            tail,
            tail_err,
            a0=pp.a0,
            astar2=tail_a2,
            converged=converged,
        )
    )
    return rows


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
        Where the tasks run (:func:`kinmix.executors.executor`).
    progress, should_stop
        Passed to :func:`kinmix.sweep.run_sweep`.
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
        from . import executors, sweep

        with executors.executor(scheduler, workers) as executor:
            results = sweep.run_sweep(
                [pp.point for pp in planned], store, executor, progress=progress, should_stop=should_stop
            )
        sim_s = time.perf_counter() - t0
        esmc, provenance = _esmc_rows(scene, planned, results, store)
        rows.extend(esmc)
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
    ``converged`` is the ESMC row's flag.
    """
    scene = result.scene
    quantity = scene.plot["quantity"]
    if quantity == "eta_ratio_vs_astar2":
        quantity = "eta"
    out = []
    theory = {}
    for r in result.rows:
        if r["kind"] == "point" and r["source"] != "esmc" and r["quantity"] == quantity:
            theory[(_param_key(r), r["source"])] = r["value"]
    for r in result.rows:
        if r["kind"] != "point" or r["source"] != "esmc" or r["quantity"] != quantity:
            continue
        entry = {
            k: r[k] for k in ("x1", "mass_ratio", "diameter_ratio", "phi", "alpha", "alpha11", "alpha22", "alpha12")
        }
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
            t = theory.get((_param_key(r), name))
            if t is None:
                continue
            dev = t / r["value"] - 1 if r["value"] else None
            sig = (t - r["value"]) / r["err"] if r["err"] else None
            entry["theories"][name] = {"value": t, "deviation": dev, "sigmas": sig}
        out.append(entry)
    return out


def _param_key(row: dict) -> tuple:
    return tuple(row[k] for k in PARAMETERS)


__all__ = [
    "run",
    "StudyResult",
    "StudyFailed",
    "theory_rows",
    "plan",
    "comparison",
    "binned_series",
    "COLUMNS",
    "SERIES_COLUMNS",
]
