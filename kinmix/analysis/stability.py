"""Where do the theories stay finite, physical and well conditioned?  A stability map.

:func:`stability_map` evaluates every theory over one extreme grid of the five
control parameters (a common restitution coefficient):

===============  ==========================================  ===========
axis             range                                       spacing
===============  ==========================================  ===========
``mass_ratio``   ``1e-4 ... 1e4``                            logarithmic
``diameter``     ``0.1 ... 10`` (``sigma1/sigma2``)          logarithmic
``alpha``        ``0.05 ... 1``                              linear
``phi``          ``1e-6 ... phi_max (1 - 1e-3)``             a third logarithmic up
                                                             to 1e-2, the rest linear
``x1``           ``1e-3 ... 1 - 1e-3``                       linear in ``logit(x1)``
===============  ==========================================  ===========

``phi_max`` is the pair correlation's own limit (0.64 for spheres, 0.82 for
disks); above its freezing fraction the plugin warns, and the warning is
recorded, not raised.  Each dimension is one :class:`~kinmix.Mixture` of shape
``(N,)*5``, one zeroth-order solve and one vectorised call per theory: every
registered theory of the dimension (:func:`kinmix.registry.default_theories`;
the built-ins gdh, sm, maxwellian for d=3 and gdh, maxwellian for d=2).

Per point it records every output (``eta, eta_k, eta_c, eta_k_species,
temperature_ratio, zeta``), whether each is finite, whether the result is
physical (``eta_k >= 0``, every ``eta_i^k >= 0``, ``eta_c >= 0``, ``eta > 0``),
the iterations of the temperature-ratio solve and its relative residual
``|ln(P/Q)|`` (:func:`kinmix.theory.cooling.temperature_ratio_residual`), and each
theory's own :meth:`~kinmix.theory.interfaces.KineticTheory.diagnostics` (for GDH the
conditioning of the 2x2 system ``(tau - lambda zeta) eta^k = A``: its relative
determinant, below ``1e-10`` near-singular, and the 2-norm condition number of
the matrix, raw and with its rows scaled to unit size), each summarised in the
columns it declares (:class:`~kinmix.theory.interfaces.Diagnostic`).

:func:`esmc_probes` runs short ESMC simulations at the stiff corners
(``m1/m2 = 100`` and ``1/100``, ``alpha = 0.3``, ``phi = 0.4``), both protocols,
and records whether every estimate came out finite and how long it took.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kinmix import fields, limits, registry
from kinmix.errors import KinmixError, ParameterError, PluginError
from kinmix.outputs import csv_text, figure_bytes, write_output
from kinmix.theory.cooling import partial_cooling_rates, temperature_ratio_residual
from kinmix.theory.evaluation import checked_diagnostics, checked_evaluate, zeroth_order
from kinmix.theory.mixture import Mixture
from kinmix.theory.state import homogeneous_state

AXES = ("mass_ratio", "diameter_ratio", "alpha", "phi", "x1")
AXIS_LABELS = {
    "mass_ratio": r"$\log_{10} m_1/m_2$",
    "diameter_ratio": r"$\log_{10} \sigma_1/\sigma_2$",
    "alpha": r"$\alpha$",
    "phi": r"$\phi$",
    "x1": r"$x_1$",
}
#: heat-map panels: pairs of axes
PAIRS = (("mass_ratio", "alpha"), ("diameter_ratio", "phi"), ("x1", "mass_ratio"))
LOG_AXES = ("mass_ratio", "diameter_ratio")

OUTPUTS = fields.SCALARS[:3] + ("eta_k_species",) + fields.SCALARS[3:]

#: summary columns before the theories' diagnostics (one row per dimension and theory)
HEAD_COLUMNS = (
    "dim",
    "theory",
    "chi",
    "points",
    "finite_fraction",
    "nonfinite_points",
    "unphysical_fraction",
    "eta_k_negative_fraction",
    "species_eta_k_negative_fraction",
    "eta_min",
)
#: summary columns after them
TAIL_COLUMNS = (
    "iterations_max",
    "iterations_median",
    "residual_max",
    "above_freezing_points",
    "seconds",
)
PROBE_COLUMNS = (
    "mass_ratio",
    "diameter_ratio",
    "alpha",
    "phi",
    "x1",
    "protocol",
    "particles",
    "replicas",
    "collisions_per_particle",
    "finite",
    "physical",
    "wall_time_s",
    "eta",
    "eta_err",
    "eta_c",
    "eta_c_err",
    "temperature_ratio",
    "gdh_eta",
    "gdh_eta_c",
    "gdh_temperature_ratio",
    "error",
)

OUTPUT_FILES = (
    "stability.csv",
    "stability.md",
    "stability_d3.png",
    "stability_d3.pdf",
    "stability_d2.png",
    "stability_d2.pdf",
)
PROBE_FILE = "stability_esmc.csv"

#: the ESMC probes' corners
PROBE_MASS_RATIOS = (100.0, 0.01)
PROBE_POINT = {"x1": 0.5, "diameter_ratio": 1.0, "phi": 0.4, "alpha": 0.3}


def grid_axes(points_per_axis: int, phi_max: float) -> dict:
    """The five axes of the grid (1-D arrays of ``points_per_axis`` values each)."""
    n = int(points_per_axis)
    if n < 2:
        raise ParameterError("points", points_per_axis, "an integer >= 2")
    n_log = max(1, n // 3)
    top = phi_max * (1 - 1e-3)
    if n_log >= n:
        phi = np.geomspace(1e-6, top, n)
    else:
        phi = (
            np.concatenate([np.geomspace(1e-6, 1e-2, n_log), np.linspace(0.05, top, n - n_log)])
            if n - n_log > 1
            else np.array([1e-6, top])
        )
    logit = np.linspace(math.log(1e-3 / (1 - 1e-3)), math.log((1 - 1e-3) / 1e-3), n)
    x1 = 1 / (1 + np.exp(-logit))
    x1[0], x1[-1] = 1e-3, 1 - 1e-3
    return {
        "mass_ratio": np.logspace(-4, 4, n),
        "diameter_ratio": np.logspace(-1, 1, n),
        "alpha": np.linspace(0.05, 1.0, n),
        "phi": phi,
        "x1": x1,
    }


def diagnostic_columns(diagnostic) -> tuple[tuple[str, str], ...]:
    """``(column, Markdown header)`` of each summary a :class:`~kinmix.theory.interfaces.Diagnostic` declares."""
    name, label = diagnostic.name, diagnostic.label
    if diagnostic.worst == "high":
        return ((f"log10_{name}_max", f"max log10 {label}"),)
    columns: tuple[tuple[str, str], ...] = (
        (f"{name}_min", f"min {label}"),
        (f"{name}_q001", f"q0.001 {label}"),
        (f"{name}_median", f"median {label}"),
    )
    if diagnostic.threshold is not None:
        flagged = diagnostic.flagged or f"{name}_below_threshold_points"
        columns += ((flagged, f"{label}<{diagnostic.threshold:g}"),)
    return columns


def _diagnostic_summary(diagnostic) -> dict:
    values = np.asarray(diagnostic.values, dtype=float)
    columns = [c for c, _ in diagnostic_columns(diagnostic)]
    if diagnostic.worst == "high":
        with np.errstate(divide="ignore", invalid="ignore"):
            return {columns[0]: _quantile(np.log10(values), 1.0)}
    out = dict(zip(columns, (_quantile(values, 0.0), _quantile(values, 0.001), _quantile(values, 0.5))))
    if diagnostic.threshold is not None:
        out[columns[3]] = int(np.count_nonzero(values < diagnostic.threshold))
    return out


def main_theory(grid) -> str:
    """The theory the heat maps and the marginals show: the reference theory if evaluated, else the first."""
    names = list(grid["theories"])
    return registry.REFERENCE_THEORY if registry.REFERENCE_THEORY in names else names[0]


def _record(caught) -> list[str]:
    return list(dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught))


def evaluate_grid(
    dim: int, points_per_axis: int = 10, theories=None, chi=None, thermostat=registry.DEFAULT_THERMOSTAT
) -> dict:
    """Every theory of ``dim`` over the grid of :func:`grid_axes`; arrays of shape ``(N,)*5``
    (``eta_k_species``: ``(2, N, ...)``), axes in the order of :data:`AXES`.

    ``theories``: names or plugins (default :func:`kinmix.registry.default_theories`);
    ``chi``: the pair correlation, a plugin or its name.  Each theory's entry holds
    its outputs, flags, and its diagnostics by name (their objects in ``"diagnostics"``).
    """
    pair_correlation = registry.get("chi", chi if chi is not None else registry.default_chi(dim))
    axes = grid_axes(points_per_axis, pair_correlation.phi_max(dim))
    mesh = dict(zip(AXES, np.meshgrid(*(axes[a] for a in AXES), indexing="ij")))
    names = theories if theories is not None else registry.default_theories(dim)
    plugins = [registry.get("theory", t) for t in names]
    for p in plugins:
        p.check_dim(dim)
    out = {
        "dim": dim,
        "pair_correlation": pair_correlation.name,
        "axes": axes,
        "shape": mesh["x1"].shape,
        "theories": {},
        "warnings": [],
    }
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mix = Mixture.from_ratios(
            x1=mesh["x1"],
            mass_ratio=mesh["mass_ratio"],
            diameter_ratio=mesh["diameter_ratio"],
            phi=mesh["phi"],
            alpha=mesh["alpha"],
            dim=dim,
        )
        state = zeroth_order(mix, pair_correlation, thermostat)
        with np.errstate(all="ignore"):
            residual = np.abs(temperature_ratio_residual(state))
    out["zeroth_order_seconds"] = time.perf_counter() - t0
    out["warnings"] += _record(caught)
    out["iterations"] = np.asarray(state.iterations)
    out["residual"] = residual
    out["above_freezing"] = mesh["phi"] > pair_correlation.phi_freeze(dim)
    for plugin in plugins:
        t1 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
            warnings.simplefilter("always")
            result = checked_evaluate(plugin, state)
            diagnostics = checked_diagnostics(plugin, state)
        seconds = time.perf_counter() - t1
        arrays = {k: np.asarray(getattr(result, k), dtype=float) for k in OUTPUTS}
        finite = np.ones(out["shape"], dtype=bool)
        for k, v in arrays.items():
            finite &= np.all(np.isfinite(v), axis=0) if k == "eta_k_species" else np.isfinite(v)
        eta_k_negative = arrays["eta_k"] < 0
        species_negative = np.any(arrays["eta_k_species"] < 0, axis=0)
        unphysical = eta_k_negative | species_negative | (arrays["eta_c"] < 0) | (arrays["eta"] <= 0)
        entry = {
            **arrays,
            "finite": finite,
            "eta_k_negative": eta_k_negative,
            "species_negative": species_negative,
            "unphysical": unphysical & finite,
            "seconds": seconds + out["zeroth_order_seconds"],
            "warnings": _record(caught),
            "diagnostics": diagnostics,
        }
        name = plugin.name or type(plugin).__name__
        for d in diagnostics:
            if d.name in entry:
                raise PluginError(f"theory plugin {name!r}: diagnostic {d.name!r} is a name the stability map uses")
            entry[d.name] = np.asarray(d.values)
        out["theories"][name] = entry
    return out


def _quantile(values, q):
    v = np.asarray(values)[np.isfinite(values)]
    return float(np.quantile(v, q)) if v.size else None


def _diagnostic_headers(grids) -> dict:
    """``{column: Markdown header}`` of every diagnostic the theories of ``grids`` declare, in order."""
    headers: dict = {}
    for grid in grids:
        for t in grid["theories"].values():
            for d in t["diagnostics"]:
                headers.update({c: h for c, h in diagnostic_columns(d) if c not in headers})
    return headers


def summarise(grid) -> list[dict]:
    """One row per theory of an :func:`evaluate_grid` result (keys: :data:`HEAD_COLUMNS`, the
    theories' diagnostic columns, :data:`TAIL_COLUMNS`).

    A theory without some diagnostic column has ``None`` there.
    """
    rows = []
    size = int(np.prod(grid["shape"]))
    diagnostic_keys = list(_diagnostic_headers([grid]))
    for name, t in grid["theories"].items():
        row = {
            "dim": grid["dim"],
            "theory": name,
            "chi": grid["pair_correlation"],
            "points": size,
            "finite_fraction": float(np.mean(t["finite"])),
            "nonfinite_points": int(size - t["finite"].sum()),
            "unphysical_fraction": float(np.mean(t["unphysical"])),
            "eta_k_negative_fraction": float(np.mean(t["eta_k_negative"])),
            "species_eta_k_negative_fraction": float(np.mean(t["species_negative"])),
            "eta_min": _quantile(t["eta"], 0.0),
            "iterations_max": int(grid["iterations"].max()),
            "iterations_median": float(np.median(grid["iterations"])),
            "residual_max": _quantile(grid["residual"], 1.0),
            "above_freezing_points": int(grid["above_freezing"].sum()),
            "seconds": t["seconds"],
        }
        row.update(dict.fromkeys(diagnostic_keys))
        for d in t["diagnostics"]:
            row.update(_diagnostic_summary(d))
        rows.append(row)
    return rows


def marginals(grid, key: str = "unphysical", theory: str | None = None) -> dict:
    """Per axis: the fraction of points flagged ``key`` at each value of that axis
    (of ``theory``; default :func:`main_theory`)."""
    flag = grid["theories"][theory if theory is not None else main_theory(grid)][key]
    out = {}
    for i, a in enumerate(AXES):
        other = tuple(j for j in range(len(AXES)) if j != i)
        out[a] = np.mean(flag, axis=other)
    return out


def stability_map(
    points_per_axis: int = 10, *, dims=(3, 2), theories=None, esmc: bool = False, probe_kwargs=None
) -> dict:
    """The stability map: ``{"grids": {dim: evaluate_grid(...)}, "summary": [rows],
    "warnings": [...], "probes": [rows] or None, "polydisperse": [rows]}`` (the last:
    :func:`polydisperse_solve` for each dimension).

    ``theories`` maps a dimension to theory names (default
    :func:`kinmix.registry.default_theories`);
    ``esmc=True`` also runs :func:`esmc_probes` (``probe_kwargs`` passed on).
    """
    grids, summary, messages = {}, [], []
    for d in dims:
        names = None if theories is None else theories.get(d)
        g = evaluate_grid(d, points_per_axis, theories=names)
        grids[d] = g
        summary += summarise(g)
        messages += [f"d={d}: {m}" for m in g["warnings"]]
        for name, t in g["theories"].items():
            messages += [f"d={d} {name}: {m}" for m in t["warnings"]]
    probes = esmc_probes(**(probe_kwargs or {})) if esmc else None
    polydisperse = [r for d in dims for r in polydisperse_solve(d)]
    return {
        "grids": grids,
        "summary": summary,
        "warnings": list(dict.fromkeys(messages)),
        "probes": probes,
        "polydisperse": polydisperse,
    }


#: species counts and mixtures per count of the polydisperse part of the map
POLYDISPERSE_SPECIES = (3, 5, 10)
POLYDISPERSE_MIXTURES = 2000


def polydisperse_solve(
    dim: int = 3, species_counts=POLYDISPERSE_SPECIES, mixtures: int = POLYDISPERSE_MIXTURES, seed: int = 0
) -> list[dict]:
    """The s-species temperature solve (:func:`kinmix.theory.cooling.solve_temperatures`) on random extreme
    mixtures: for each ``s``, the iterations it took and the worst relative spread of the partial
    cooling rates at its solution, ``max_i |zeta_i - zeta| / zeta`` recomputed from eq. (3.7).

    Masses are log-uniform over ``[1e-3, 1e3]``, diameters over ``[0.1, 10]``, mole fractions from
    log-uniform weights over ``[1e-3, 1]`` (tracers included), every ``alpha_ij`` in ``[0.05, 1]`` and
    ``phi`` up to 0.9 of the pair correlation's limit.
    """
    pair_correlation = registry.get("chi", registry.default_chi(dim))
    phi_max = pair_correlation.phi_max(dim)
    rows = []
    for s in species_counts:
        rng = np.random.default_rng([seed, s])
        weights = 10 ** rng.uniform(-3, 0, (s, mixtures))
        x = weights / weights.sum(axis=0)
        m = 10 ** rng.uniform(-3, 3, (s, mixtures))
        sigma = 10 ** rng.uniform(-1, 1, (s, mixtures))
        a = rng.uniform(0.05, 1.0, (s, s, mixtures))
        alpha = np.triu(np.moveaxis(a, -1, 0)) + np.swapaxes(np.triu(np.moveaxis(a, -1, 0), 1), -1, -2)
        mix = Mixture.from_species(
            list(zip(x, m, sigma)),
            phi=rng.uniform(1e-4, 0.9 * phi_max, mixtures),
            alpha=np.moveaxis(alpha, 0, -1),
            dim=dim,
        )
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            state = homogeneous_state(mix, pair_correlation, registry.get("thermostat", registry.DEFAULT_THERMOSTAT))
        seconds = time.perf_counter() - t0
        zeta_i = partial_cooling_rates(mix, state.chi, state.temperatures)
        spread = np.max(np.abs(zeta_i - zeta_i.mean(axis=0)), axis=0) / np.abs(zeta_i.mean(axis=0))
        rows.append(
            {
                "dim": dim,
                "species": s,
                "mixtures": mixtures,
                "finite_fraction": float(np.mean(np.all(np.isfinite(state.temperatures), axis=0))),
                "iterations_median": float(np.median(state.iterations)),
                "iterations_max": int(np.max(state.iterations)),
                "rate_spread_max": float(np.max(spread)),
                "seconds": seconds,
            }
        )
    return rows


# -------------------------------------------------------------------- ESMC
def esmc_probes(
    particles: int = 400,
    replicas: int = 2,
    collisions_per_particle: float = 20.0,
    seed: int = 0,
    mass_ratios=PROBE_MASS_RATIOS,
    protocols=("steady", "transient"),
) -> list[dict]:
    """Short ESMC runs at the stiff corners; a failure is recorded in the row, not raised.

    The kernels are compiled first (a tiny run), so ``wall_time_s`` is the run's own.

    ``finite``: every estimate (eta, eta_k, eta_c, T1/T2, zeta) exists and is
    finite.  ``physical``: also ``T1/T2 > 0`` and ``eta > 0``.  ``converged`` and
    ``warnings`` (``"; "``-joined) are the run's own (:class:`~kinmix.esmc.SimulationResult`),
    as every ESMC output carries them; a run that failed is not converged.
    """
    from kinmix.esmc import RunConfig, Simulator  # numba: only the ESMC probes simulate

    rows = []
    for k, mr in enumerate(mass_ratios):
        mix = Mixture.from_ratios(mass_ratio=mr, **PROBE_POINT)
        sim = Simulator(mix, theories=[registry.REFERENCE_THEORY])  # the theory the design is scaled by
        gdh = sim.theory_values()[registry.REFERENCE_THEORY]
        if k == 0:  # no probe pays for numba's compilation
            try:
                sim.compile_kernels(protocols)
            except (KinmixError, ArithmeticError):
                pass  # the probe itself will record what goes wrong
        for protocol in protocols:
            rates = limits.LEGACY_STEADY_SHEAR_RATES if protocol == "steady" else (limits.DEFAULT_TRANSIENT_SHEAR_RATE,)
            row = {
                "mass_ratio": mr,
                **PROBE_POINT,
                "protocol": protocol,
                "particles": particles,
                "replicas": replicas,
                "collisions_per_particle": float(collisions_per_particle),
                "gdh_eta": gdh["eta"],
                "gdh_eta_c": gdh["eta_c"],
                "gdh_temperature_ratio": gdh["temperature_ratio"],
                "converged": False,
                "warnings": "",
                "error": "",
            }
            start = time.perf_counter()
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    result = sim.run(
                        RunConfig(
                            particles=particles,
                            replicas=replicas,
                            seed=seed,
                            protocol=protocol,
                            shear_rates=rates,
                            collisions_per_particle=collisions_per_particle,
                        )
                    )
                est = result.estimates
                for q in ("eta", "eta_c", "temperature_ratio"):
                    row[q] = est[q].value
                row["eta_err"], row["eta_c_err"] = est["eta"].err, est["eta_c"].err
                values = [est[q].value for q in fields.SCALARS]
                row["finite"] = all(v is not None and math.isfinite(v) for v in values)
                row["physical"] = bool(row["finite"] and est["temperature_ratio"].value > 0 and est["eta"].value > 0)
                row["wall_time_s"] = float(result.wall_time_s)
                row["converged"] = bool(result.converged)
                row["warnings"] = "; ".join(result.warnings)
                if caught:
                    row["error"] = "; ".join(_record(caught))
            except (KinmixError, ArithmeticError, FloatingPointError) as exc:
                row.update(
                    {
                        "finite": False,
                        "physical": False,
                        "wall_time_s": time.perf_counter() - start,
                        "error": f"{type(exc).__name__}: {exc}",
                    }
                )
            rows.append(row)
    return rows


# ------------------------------------------------------------------ output
def _fmt(value, digits=4):
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, float):
        if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e5):
            return f"{value:.{digits - 1}e}"
        return f"{value:.{digits}g}"
    return str(value)


def _markdown_table(headers, rows) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _ranges(axis_values, fractions):
    hit = [v for v, f in zip(axis_values, fractions) if f > 0]
    if not hit:
        return "none"
    return f"{_fmt(float(min(hit)), 3)} ... {_fmt(float(max(hit)), 3)}"


def markdown_summary(result) -> str:
    """The summary as Markdown (what the command prints and saves as ``stability.md``)."""
    n = {d: g["shape"][0] for d, g in result["grids"].items()}
    parts = ["# Stability map", ""]
    parts.append(
        ", ".join(
            f"d={d}: {n[d]} points per axis, {int(np.prod(g['shape']))} mixtures" for d, g in result["grids"].items()
        )
        + "."
    )
    parts += ["", "## Theories over the grid", ""]
    s = result["summary"]
    diagnostics = _diagnostic_headers(result["grids"].values())
    parts.append(
        _markdown_table(
            ["d", "theory", "points", "finite", "unphysical", "eta_k<0", "eta_i^k<0", "min eta*"]
            + list(diagnostics.values())
            + ["max iter", "median iter", "max residual", "phi > freezing", "s"],
            [
                [
                    r["dim"],
                    r["theory"],
                    r["points"],
                    r["finite_fraction"],
                    r["unphysical_fraction"],
                    r["eta_k_negative_fraction"],
                    r["species_eta_k_negative_fraction"],
                    r["eta_min"],
                ]
                + [r.get(c) for c in diagnostics]
                + [
                    r["iterations_max"],
                    r["iterations_median"],
                    r["residual_max"],
                    r["above_freezing_points"],
                    r["seconds"],
                ]
                for r in s
            ],
        )
    )
    for d, g in result["grids"].items():
        main = main_theory(g)
        # the main theory always, any other where it is unphysical somewhere
        for name, t in g["theories"].items():
            if name != main and not t["unphysical"].any():
                continue
            m = marginals(g, theory=name)
            parts += [
                "",
                f"Where {registry.theory_style(name).label} is unphysical (d={d}): fraction of points with "
                "eta_k < 0 or some eta_i^k < 0 at each value of an axis (the others varied over the whole grid).",
                "",
            ]
            header = ["axis"] + [f"v{i + 1}" for i in range(n[d])] + ["unphysical at"]
            rows = []
            for a in AXES:
                rows.append([a + " value"] + [float(v) for v in g["axes"][a]] + [""])
                rows.append([a + " fraction"] + [float(f) for f in m[a]] + [_ranges(g["axes"][a], m[a])])
            parts.append(_markdown_table(header, rows))
    if result.get("polydisperse"):
        parts += [
            "",
            "## The temperature solve of s species",
            "",
            "Random extreme mixtures (masses over six decades, diameters over two, tracers at x ~ 1e-3); "
            "the spread is max_i |zeta_i - zeta|/zeta at the solution, from eq. (3.7).",
            "",
        ]
        parts.append(
            _markdown_table(
                ["d", "s", "mixtures", "finite", "median iter", "max iter", "max rate spread", "s/1e3 mixtures"],
                [
                    [
                        r["dim"],
                        r["species"],
                        r["mixtures"],
                        r["finite_fraction"],
                        r["iterations_median"],
                        r["iterations_max"],
                        r["rate_spread_max"],
                        1e3 * r["seconds"] / r["mixtures"],
                    ]
                    for r in result["polydisperse"]
                ],
            )
        )
    if result.get("probes"):
        parts += ["", "## ESMC probes at the stiff corners", ""]
        parts.append(
            _markdown_table(
                [
                    "m1/m2",
                    "protocol",
                    "N",
                    "replicas",
                    "coll/particle",
                    "finite",
                    "physical",
                    "converged",
                    "s",
                    "eta*",
                    "err",
                    "GDH eta*",
                    "T1/T2",
                    "GDH T1/T2",
                    "note",
                ],
                [
                    [
                        r["mass_ratio"],
                        r["protocol"],
                        r["particles"],
                        r["replicas"],
                        r["collisions_per_particle"],
                        r["finite"],
                        r["physical"],
                        r["converged"],
                        r["wall_time_s"],
                        r.get("eta"),
                        r.get("eta_err"),
                        r["gdh_eta"],
                        r.get("temperature_ratio"),
                        r["gdh_temperature_ratio"],
                        "; ".join(x for x in (r["error"], r["warnings"]) if x),
                    ]
                    for r in result["probes"]
                ],
            )
        )
    if result["warnings"]:
        parts += ["", "## Warnings recorded", ""] + [f"- {w}" for w in result["warnings"]]
    return "\n".join(parts) + "\n"


def summary_csv(rows, columns=None) -> str:
    """The summary rows as CSV; ``columns`` default: :data:`HEAD_COLUMNS`, the rows' diagnostic
    columns in order, :data:`TAIL_COLUMNS`."""
    if columns is None:
        keys = dict.fromkeys(k for r in rows for k in r)
        columns = HEAD_COLUMNS + tuple(k for k in keys if k not in HEAD_COLUMNS + TAIL_COLUMNS) + TAIL_COLUMNS

    return csv_text(
        [{k: (int(v) if isinstance(v, (bool, np.bool_)) else v) for k, v in r.items()} for r in rows], columns
    )


def _tick(axis, value):
    if axis == "x1":
        return f"{value:.3g}" if 0.01 < value < 0.99 else (f"{value:.0e}" if value < 0.5 else f"1-{1 - value:.0e}")
    return f"{value:.2g}"


def plot_grid(grid):
    """A matplotlib Figure (no pyplot state) of the :func:`main_theory`'s stability over :data:`PAIRS`:
    fraction unphysical, maximal iterations, and the worst value of each of its diagnostics
    (``-log10`` of one where low is bad, as GDH's relative determinant; ``log10`` of one where
    high is bad, as its condition numbers)."""
    from matplotlib.figure import Figure  # matplotlib: only when the map is drawn

    name = main_theory(grid)
    t = grid["theories"][name]
    label = registry.theory_style(name).label
    panels: list[tuple[str, Any, Callable, str]] = [
        (f"fraction unphysical ({label})", t["unphysical"].astype(float), np.mean, "viridis"),
        ("max iterations, T1/T2 solve", grid["iterations"].astype(float), np.max, "magma"),
    ]
    colormaps = ("cividis", "plasma", "inferno", "viridis")
    with np.errstate(divide="ignore", invalid="ignore"):
        for i, d in enumerate(t["diagnostics"]):
            values = np.asarray(d.values, dtype=float)
            if d.worst == "low":
                panel = (f"max -log10 {d.label} ({label})", -np.log10(values))
            else:
                panel = (f"max log10 {d.label} ({label})", np.log10(values))
            panels.append((*panel, np.max, colormaps[i % len(colormaps)]))
    fig = Figure(figsize=(4.2 * len(PAIRS), 3.4 * len(panels)))
    axes = fig.subplots(len(panels), len(PAIRS), squeeze=False)
    for r, (title, values, reduce, cmap) in enumerate(panels):
        for c, (xa, ya) in enumerate(PAIRS):
            ix, iy = AXES.index(xa), AXES.index(ya)
            other = tuple(j for j in range(len(AXES)) if j not in (ix, iy))
            reduced = reduce(values, axis=other)  # axes left: min(ix, iy), max(ix, iy)
            img = reduced if ix < iy else reduced.T  # -> (x, y)
            xv = np.log10(grid["axes"][xa]) if xa in LOG_AXES else grid["axes"][xa]
            yv = np.log10(grid["axes"][ya]) if ya in LOG_AXES else grid["axes"][ya]
            ax = axes[r, c]
            mesh = ax.imshow(
                img.T,
                origin="lower",
                aspect="auto",
                cmap=cmap,
                interpolation="nearest",
                extent=(0, len(xv), 0, len(yv)),
            )
            ax.set_xticks(np.arange(len(xv)) + 0.5, [_tick(xa, v) for v in xv], fontsize=6, rotation=60)
            ax.set_yticks(np.arange(len(yv)) + 0.5, [_tick(ya, v) for v in yv], fontsize=6)
            ax.set_xlabel(AXIS_LABELS[xa])
            ax.set_ylabel(AXIS_LABELS[ya])
            ax.set_title(title, fontsize=8)
            fig.colorbar(mesh, ax=ax)
    fig.suptitle(
        f"d={grid['dim']}, chi={grid['pair_correlation']}: {grid['shape'][0]} points per axis "
        "(reduced over the other three axes)",
        fontsize=9,
    )
    # tight_layout ignores the suptitle: keep the top 0.45 inch for it
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.45 / fig.get_figheight()))
    return fig


def write_outputs(result, directory, force: bool = False) -> list:
    """Every output file of the ``stability`` command, written atomically."""
    directory = Path(directory)
    written = [
        write_output(directory / "stability.csv", summary_csv(result["summary"]), force=force),
        write_output(directory / "stability.md", markdown_summary(result), force=force),
    ]
    for d, g in result["grids"].items():
        fig = plot_grid(g)
        for fmt in ("png", "pdf"):
            data = figure_bytes(fig, fmt, tight=False, dpi=110)
            written.append(write_output(directory / f"stability_d{d}.{fmt}", data, force=force))
    if result.get("probes") is not None:
        written.append(
            write_output(
                directory / PROBE_FILE,
                csv_text(
                    [
                        {k: (int(v) if isinstance(v, (bool, np.bool_)) else v) for k, v in r.items()}
                        for r in result["probes"]
                    ],
                    PROBE_COLUMNS,
                ),
                force=force,
            )
        )
    return written


__all__ = [
    "stability_map",
    "polydisperse_solve",
    "evaluate_grid",
    "grid_axes",
    "summarise",
    "marginals",
    "esmc_probes",
    "markdown_summary",
    "plot_grid",
    "write_outputs",
]
