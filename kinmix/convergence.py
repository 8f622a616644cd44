"""Error against run time: how fast does an ESMC estimate of eta* converge, per protocol?

:func:`convergence_study` runs one mixture with run lengths (collisions per
particle) doubling from ``start_collisions``, for each protocol:

* ``steady``: the simulator's own estimator (three shear rates designed from the
  Weissenberg number, a quadratic in ``a*^2`` extrapolated to 0;
  :mod:`kinmix.esmc.design`);
* ``transient``: the paper's protocol, constant shear rate from ``a0* = 0.2``,
  the late part of the run fitted by ``y0 + c a*^2``;
* ``steady-0.1``: kinmix 0.1's estimator, a* held at 0.05 and 0.1 and the two
  values extrapolated linearly in ``a*^2`` -- so that one run measures what the
  design gained (``analysis["comparison_legacy"]``).

Each length runs ``replicas`` independent replicas; the standard error is the
replicas' scatter.  Lengths double until the next one would not fit the
protocol's share of the budget (the cost of a run is linear in its length, so
the next one is predicted to take twice the last).  Wall times are the
simulator's own (``SimulationResult.wall_time_s``), measured after the kernels
are compiled.

:func:`analyse` fits ``err = c t^(-1/2)`` to the longer runs of each protocol,
locates where the standard error falls below the first-Sonine theory's own
deviation ``|ESMC - GDH|`` (the crossing), and compares the protocols: the
ratio of the times they need for the same standard error is ``(c_1/c_2)^2``.
:func:`plot_convergence` draws it, :func:`write_table` writes the rows.

Outputs are written atomically through :mod:`kinmix.outputs` (temporary file,
fsync, rename) and an existing file is never replaced unless asked (``force=True``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import limits
from .errors import ParameterError

#: the issue's benchmark: Fig. 2's mixture at alpha = 0.7
BENCHMARK = {"x1": 0.5, "mass_ratio": 10.0, "diameter_ratio": 0.5, "phi": 0.2, "alpha": 0.7, "dim": 3}

#: one representative point of each figure of the paper (d = 3, x1 = 1/2).  Where a
#: caption sweeps a parameter the point takes a value inside the sweep.
POINTS = {
    "benchmark": BENCHMARK,
    "fig1": {"x1": 0.5, "mass_ratio": 4.0, "diameter_ratio": 2.0, "phi": 0.1, "alpha": 0.8, "dim": 3},
    "fig2": BENCHMARK,  # sweeps alpha at m1/m2 = 10 (and 2)
    "fig3": {"x1": 0.5, "mass_ratio": 10.0, "diameter_ratio": 2.0, "phi": 0.25, "alpha": 0.5, "dim": 3},
    "fig4": {"x1": 0.5, "mass_ratio": 4.0, "diameter_ratio": 1.0, "phi": 0.3, "alpha": 0.7, "dim": 3},
    "fig5": {"x1": 0.5, "mass_ratio": 10.0, "diameter_ratio": 1.0, "phi": 0.1, "alpha": 0.7, "dim": 3},
}

PROTOCOLS = ("steady", "transient", "steady-0.1")
#: None: designed (kinmix.esmc.design)
STEADY_SHEAR_RATES = None
LEGACY_SHEAR_RATES = limits.LEGACY_STEADY_SHEAR_RATES
TRANSIENT_SHEAR_RATE = limits.DEFAULT_TRANSIENT_SHEAR_RATE
#: the study's run sizes unless told otherwise (convergence_study, kinmix convergence): runs smaller than
#: RunConfig's default and more replicas, so that the shortest ones are cheap and their scatter is measured
STUDY_PARTICLES = 2000
STUDY_REPLICAS = 8
STUDY_START_COLLISIONS = 10.0
STUDY_BUDGET_S = 120.0

#: columns of the table, in order
COLUMNS = (
    "protocol",
    "collisions_per_particle",
    "particles",
    "replicas",
    "wall_time_s",
    "eta",
    "eta_err",
    "eta_c",
    "eta_c_err",
    "gdh_eta",
    "gdh_eta_c",
    "abs_dev_eta",
    "abs_dev_eta_c",
    "cpu_time_s",
    "sample_every",
    "seed",
    "converged",
)

#: output files of the ``convergence`` command, in the folder given
OUTPUT_FILES = ("convergence.csv", "convergence.json", "convergence.png", "convergence.pdf")

QUANTITIES = ("eta", "eta_c")

#: a run agrees with the reference if within this many combined standard errors
CONSISTENT_SIGMA = 3.5
#: a run meets an error target if its standard error is below it and its value within this many targets
TARGET_BAND = 1.5


def point_mixture(name: str = "benchmark", **overrides):
    """The :class:`~kinmix.Mixture` of a named point (``benchmark``, ``fig1`` ... ``fig5``),
    any of ``x1, mass_ratio, diameter_ratio, phi, alpha, dim`` replaced."""
    from .mixture import Mixture

    if name not in POINTS:
        raise ParameterError("point", name, "one of: " + ", ".join(POINTS))
    values = dict(POINTS[name])
    values.update({k: v for k, v in overrides.items() if v is not None})
    return Mixture.from_ratios(**values)


def _run_seed(seed: int, protocol_index: int, length_index: int) -> int:
    return int(np.random.SeedSequence([seed, protocol_index, length_index]).generate_state(1)[0])


def _config(protocol, cpp, particles, replicas, seed, workers, steady_rates, transient_rate):
    from .esmc import RunConfig

    if protocol == "steady":
        rates = None if steady_rates is None else tuple(steady_rates)
    elif protocol == "steady-0.1":
        rates = LEGACY_SHEAR_RATES
    else:
        rates = (float(transient_rate),)
    return RunConfig(
        particles=particles,
        replicas=replicas,
        seed=seed,
        shear_rates=rates,
        protocol="transient" if protocol == "transient" else "steady",
        collisions_per_particle=float(cpp),
        workers=workers,
    )


def _compile_kernels(sim, protocols, steady_rates, transient_rate):
    """One tiny run per protocol, so that no timed run pays for numba's compilation."""
    from .limits import MIN_PER_SPECIES

    x1 = float(sim.mixture.x1)
    n = int(math.ceil(MIN_PER_SPECIES / min(x1, 1 - x1))) + 2
    for protocol in protocols:
        sim.run(_config(protocol, 2.0, n, 1, 0, 1, steady_rates, transient_rate))


def convergence_study(
    mixture,
    budget_s: float = STUDY_BUDGET_S,
    *,
    protocols=PROTOCOLS,
    particles: int = STUDY_PARTICLES,
    replicas: int = STUDY_REPLICAS,
    start_collisions: float = STUDY_START_COLLISIONS,
    seed: int = 0,
    workers: int = 1,
    steady_shear_rates=STEADY_SHEAR_RATES,
    transient_shear_rate: float = TRANSIENT_SHEAR_RATE,
    max_lengths: int = 20,
    grow: str = "length",
    chi=None,
    thermostat="gaussian",
    progress=None,
) -> list[dict]:
    """Run ``mixture`` at doubling run lengths for each protocol; one row per (protocol, length).

    Parameters
    ----------
    mixture : Mixture
        One mixture (scalar parameters).
    budget_s : float
        Total wall time in seconds for all timed runs; each protocol gets an equal
        share and stops doubling when the next length (predicted to cost twice the
        last) would exceed its share.  The shortest length always runs.
    protocols : sequence of str
        Any of ``"steady"``, ``"transient"``, ``"steady-0.1"``.
    particles, replicas, workers : int
        Per run (see :class:`~kinmix.esmc.RunConfig`); with ``workers=1`` the wall
        times are single-core times.
    start_collisions : float
        The shortest run length, in collisions per particle (per replica and, for
        ``steady``, per shear rate).
    seed : int
        Root seed; every (protocol, length) gets its own stream derived from it.
    steady_shear_rates, transient_shear_rate
        The reduced shear rates a* of the steady protocol (None: designed) and the
        initial one of the transient.
    max_lengths : int
        At most this many lengths per protocol.
    grow : str
        ``"length"`` (default): the run length doubles, ``replicas`` fixed;
        ``"replicas"``: the number of replicas doubles from ``replicas``, each run
        ``start_collisions`` long (the other way to buy precision, and the only one
        for a protocol whose error stops falling with length).
    progress : callable, optional
        ``progress(row)`` after each run.

    Returns
    -------
    list of dict
        Rows with the keys of :data:`COLUMNS` (reduced units, eq. 5.1.1; seconds),
        interleaved by length: the shortest of each protocol first.  ``converged``
        and ``warnings`` are the run's own (:class:`~kinmix.esmc.SimulationResult`):
        the short runs are expected to fail the checks, and they stay in the study
        (and the analysis), marked.
    """
    from .esmc import Simulator

    if not (isinstance(budget_s, (int, float)) and math.isfinite(budget_s) and budget_s > 0):
        raise ParameterError("budget", budget_s, "a finite number of seconds > 0")
    if not (isinstance(start_collisions, (int, float)) and math.isfinite(start_collisions) and start_collisions > 0):
        raise ParameterError("start", start_collisions, "a finite number of collisions per particle > 0")
    if grow not in ("length", "replicas"):
        raise ParameterError("grow", grow, "length or replicas")
    protocols = tuple(dict.fromkeys(protocols))
    for p in protocols:
        if p not in PROTOCOLS:
            raise ParameterError("protocol", p, "one of: " + ", ".join(PROTOCOLS))
    # validate every setting before anything runs
    for p in protocols:
        _config(
            p, start_collisions, particles, replicas, seed, workers, steady_shear_rates, transient_shear_rate
        ).species_counts(float(mixture.x1))
    sim = Simulator(mixture, chi=chi, thermostat=thermostat, theories=["gdh"])
    gdh = sim.theory_values()["gdh"]
    _compile_kernels(sim, protocols, steady_shear_rates, transient_shear_rate)

    share = budget_s / len(protocols)
    spent = {p: 0.0 for p in protocols}
    last = {p: 0.0 for p in protocols}
    active = list(protocols)
    rows = []
    for k in range(max_lengths):
        cpp = start_collisions * 2**k if grow == "length" else start_collisions
        n_rep = replicas if grow == "length" else replicas * 2**k
        for p in list(active):
            if k > 0 and spent[p] + 2.0 * last[p] > share:
                active.remove(p)
                continue
            run_seed = _run_seed(seed, PROTOCOLS.index(p), k)
            config = _config(p, cpp, particles, n_rep, run_seed, workers, steady_shear_rates, transient_shear_rate)
            cpu0 = time.process_time()
            result = sim.run(config)
            cpu = time.process_time() - cpu0
            est = result.estimates
            row = {
                "protocol": p,
                "collisions_per_particle": float(cpp),
                "particles": int(particles),
                "replicas": int(n_rep),
                "wall_time_s": float(result.wall_time_s),
                "eta": est["eta"].value,
                "eta_err": est["eta"].err,
                "eta_c": est["eta_c"].value,
                "eta_c_err": est["eta_c"].err,
                "gdh_eta": float(gdh["eta"]),
                "gdh_eta_c": float(gdh["eta_c"]),
                "cpu_time_s": float(cpu),
                "sample_every": config.sample_every,
                "seed": run_seed,
                "converged": bool(result.converged),
                "warnings": list(result.warnings),
            }
            for q in QUANTITIES:
                v = row[q]
                row["abs_dev_" + q] = None if v is None else abs(float(v) - row["gdh_" + q])
            rows.append(row)
            spent[p] += row["wall_time_s"]
            last[p] = row["wall_time_s"]
            if progress is not None:
                progress(row)
        if not active:
            break
    return rows


# ---------------------------------------------------------------- analysis
def _usable(rows, protocol, quantity, clock="wall_time_s"):
    out = [
        r
        for r in rows
        if r["protocol"] == protocol
        and r[quantity] is not None
        and r[quantity + "_err"] is not None
        and r[quantity + "_err"] > 0
        and r[clock] > 0
    ]
    # by cost: length x replicas (either doubles, see ``grow``)
    return sorted(
        out, key=lambda r: (r["collisions_per_particle"] * r.get("replicas", 1), r["collisions_per_particle"])
    )


def _interpolate_crossing(t0, e0, t1, e1, level):
    """Wall time where the log-log segment (t0, e0)-(t1, e1) reaches ``level``."""
    if e0 == e1 or t0 == t1:
        return t1
    s = (math.log(level) - math.log(e0)) / (math.log(e1) - math.log(e0))
    s = min(max(s, 0.0), 1.0)
    return math.exp(math.log(t0) + s * (math.log(t1) - math.log(t0)))


def first_time_below(times, errors, level):
    """``(time, index)``: where ``errors`` falls below ``level`` for good, interpolated in log-log
    between the last run above and the first run below; ``(None, None)`` if the last run is above."""
    if not len(errors) or not errors[-1] < level:
        return None, None
    i = len(errors) - 1
    while i > 0 and errors[i - 1] < level:
        i -= 1
    if i == 0:
        return float(times[0]), 0
    return _interpolate_crossing(times[i - 1], errors[i - 1], times[i], errors[i], level), i


def _reference(rows, protocols, quantity):
    """Inverse-variance mean of the longest run of each protocol: the best ESMC value."""
    finals = {p: _usable(rows, p, quantity)[-1] for p in protocols if _usable(rows, p, quantity)}
    if not finals:
        return None
    v = np.array([f[quantity] for f in finals.values()], dtype=float)
    e = np.array([f[quantity + "_err"] for f in finals.values()], dtype=float)
    w = 1 / e**2
    value, err = float(np.sum(w * v) / np.sum(w)), float(1 / np.sqrt(np.sum(w)))
    gdh = float(next(iter(finals.values()))["gdh_" + quantity])
    out = {
        "value": value,
        "err": err,
        "gdh": gdh,
        "deviation": abs(value - gdh),
        "deviation_err": err,
        "deviation_significant": bool(abs(value - gdh) > 2 * err),
        "relative_deviation": abs(value - gdh) / abs(gdh),
        "from": {
            p: {
                "value": float(f[quantity]),
                "err": float(f[quantity + "_err"]),
                "collisions_per_particle": float(f["collisions_per_particle"]),
            }
            for p, f in finals.items()
        },
    }
    if len(finals) == 2:
        (a, b) = finals.values()
        out["protocols_z"] = float((a[quantity] - b[quantity]) / math.hypot(a[quantity + "_err"], b[quantity + "_err"]))
    return out


def _protocol_fit(runs, quantity, ref, targets, clock="wall_time_s"):
    t = np.array([r[clock] for r in runs])
    e = np.array([r[quantity + "_err"] for r in runs])
    v = np.array([r[quantity] for r in runs], dtype=float)
    n_fit = max(2, int(math.ceil(len(runs) / 2))) if len(runs) >= 2 else len(runs)
    tf, ef = t[-n_fit:], e[-n_fit:]
    c = float(np.exp(np.mean(np.log(ef) + 0.5 * np.log(tf))))
    slope = float(np.polyfit(np.log(tf), np.log(ef), 1)[0]) if n_fit >= 3 else None
    dev = ref["deviation"]
    # runs whose value agrees with the reference within 3.5 combined standard errors, from some length on
    # (3.5, not 3: with a few replicas the standard error is itself uncertain, t-distributed)
    consistent = np.abs(v - ref["value"]) <= CONSISTENT_SIGMA * np.sqrt(e**2 + ref["err"] ** 2)
    first = len(runs)
    while first > 0 and consistent[first - 1]:
        first -= 1
    cross, ci = first_time_below(t, e, dev) if dev > 0 else (None, None)
    out = {
        "prefactor": c,
        "slope": slope,
        "fit_runs": n_fit,
        "efficiency_longest": float(e[-1] ** 2 * t[-1]),
        "final_value": float(v[-1]),
        "final_err": float(e[-1]),
        "final_wall_time_s": float(t[-1]),
        "final_collisions_per_particle": float(runs[-1]["collisions_per_particle"]),
        "consistent_from_collisions_per_particle": float(runs[first]["collisions_per_particle"])
        if first < len(runs)
        else None,
        "consistent_from_replicas": int(runs[first].get("replicas", 0)) if first < len(runs) else None,
        "consistent_runs": int(np.count_nonzero(consistent)),
        "runs": len(runs),
        "crossing_time_s": cross,
        "crossing_collisions_per_particle": None if ci is None else float(runs[ci]["collisions_per_particle"]),
        "crossing_time_fit_s": (c / dev) ** 2 if dev > 0 else None,
        "time_to_target_s": {},
    }
    for target in targets:
        level = target * abs(ref["gdh"])
        # a run meets the target if its standard error is at most the target and its value lies
        # within TARGET_BAND targets of the best value (a short run's small error can hide a bias)
        meets = (e <= level) & (np.abs(v - ref["value"]) <= TARGET_BAND * level) & consistent
        tt = None
        if meets[-1]:
            i = len(runs) - 1
            while i > 0 and meets[i - 1]:
                i -= 1
            # interpolate only across a run that failed on its standard error alone
            if i > 0 and consistent[i - 1] and abs(v[i - 1] - ref["value"]) <= TARGET_BAND * level:
                tt = _interpolate_crossing(t[i - 1], e[i - 1], t[i], e[i], level)
            else:
                tt = float(t[i])
        out["time_to_target_s"][f"{target:g}"] = tt
    return out


def analyse(rows, targets=(0.05, 0.02, 0.01), clock: str = "wall_time_s") -> dict:
    """Reference, fits, crossings and the protocol comparison for :func:`convergence_study`'s rows.

    ``reference[q]`` (``q`` in ``eta``, ``eta_c``): the inverse-variance mean of
    the longest run of each protocol, its standard error, and the deviation
    ``|ESMC - GDH|`` of the first-Sonine theory from it (``protocols_z``: how many
    standard errors the two longest runs differ).

    ``protocols[p][q]``:

    * ``prefactor`` ``c`` of ``err = c t^(-1/2)`` (geometric mean of ``err sqrt(t)``
      over the longer half of the runs) and the free log-log ``slope`` there;
    * ``crossing_time_s``: the wall time at which the standard error falls below
      the deviation for good (interpolated in log-log between runs; ``None`` if it
      never does), ``crossing_time_fit_s = (c/deviation)^2``;
    * ``consistent_from_collisions_per_particle``: the length from which every run
      agrees with the reference within :data:`CONSISTENT_SIGMA` standard errors
      (shorter runs are biased);
    * ``time_to_target_s[target]``: the wall time from which every run meets the
      target ``eps = target |GDH|``: standard error at most ``eps``, value within
      :data:`TARGET_BAND` ``eps`` of the reference (and consistent with it);
      interpolated in log-log where the run before failed on its standard error only;
    * ``efficiency_longest``: ``err^2 t`` of the longest run (the time for a unit
      error at that length, adding replicas).

    ``comparison[q]``: ``time_ratio_steady_over_transient = (c_steady/c_transient)^2``,
    ``target_time_ratio_steady_over_transient`` (measured, per target) and
    ``efficiency_ratio_steady_over_transient``; ``comparison_legacy[q]`` the same
    for kinmix 0.1's estimator against the design (``..._legacy_over_steady``: how
    many times longer 0.1 takes for the same error), when both ran.

    ``clock``: ``"wall_time_s"`` (default) or ``"cpu_time_s"`` (the process's CPU
    time, which other load on the machine does not inflate).  Times in the result
    are on that clock.
    """
    if clock not in ("wall_time_s", "cpu_time_s"):
        raise ParameterError("clock", clock, "wall_time_s or cpu_time_s")
    protocols = [p for p in PROTOCOLS if any(r["protocol"] == p for r in rows)]
    out: dict[str, Any] = {
        "clock": clock,
        "reference": {},
        "protocols": {p: {} for p in protocols},
        "comparison": {},
        "targets": [float(t) for t in targets],
    }
    for q in QUANTITIES:
        ref = _reference(rows, protocols, q)
        out["reference"][q] = ref
        for p in protocols:
            runs = _usable(rows, p, q, clock)
            out["protocols"][p][q] = _protocol_fit(runs, q, ref, targets, clock) if runs and ref else None
        fits = {p: out["protocols"][p][q] for p in protocols if out["protocols"][p][q] is not None}
        if "steady" in fits and "transient" in fits:
            s, tr = fits["steady"], fits["transient"]
            comp = {
                "time_ratio_steady_over_transient": (s["prefactor"] / tr["prefactor"]) ** 2,
                "efficiency_ratio_steady_over_transient": s["efficiency_longest"] / tr["efficiency_longest"],
                "target_time_ratio_steady_over_transient": {},
            }
            for key in s["time_to_target_s"]:
                a, b = s["time_to_target_s"][key], tr["time_to_target_s"][key]
                comp["target_time_ratio_steady_over_transient"][key] = a / b if a and b else None
            out["comparison"][q] = comp
        if "steady" in fits and "steady-0.1" in fits:
            s, old = fits["steady"], fits["steady-0.1"]
            comp = {
                "time_ratio_legacy_over_steady": (old["prefactor"] / s["prefactor"]) ** 2,
                "efficiency_ratio_legacy_over_steady": old["efficiency_longest"] / s["efficiency_longest"],
                "target_time_ratio_legacy_over_steady": {},
            }
            for key in s["time_to_target_s"]:
                a, b = old["time_to_target_s"][key], s["time_to_target_s"][key]
                comp["target_time_ratio_legacy_over_steady"][key] = a / b if a and b else None
            out.setdefault("comparison_legacy", {})[q] = comp
    return out


# ------------------------------------------------------------------ output
def check_outputs(directory, names, force: bool = False) -> list[Path]:
    """The output paths in ``directory``; an :class:`~kinmix.outputs.OutputError` (exit status 2)
    if ``directory`` is a file, or an output exists and not ``force`` -- checked before any work."""
    from .outputs import OutputError, check_overwrite

    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise OutputError(directory, f"{directory} is not a directory; choose another --out")
    paths = [directory / n for n in names]
    check_overwrite(paths, force)
    return paths


def write_atomic(path, data, force: bool = False) -> Path:
    """Write ``data`` (bytes or str) to ``path`` atomically (:func:`kinmix.outputs.write_file`:
    temporary file in the same folder, fsync, rename); an existing ``path`` is replaced only
    with ``force``."""
    from .outputs import check_overwrite, write_file

    path = Path(path)
    if isinstance(data, str):
        data = data.encode("utf-8")
    check_overwrite([path], force)
    (path.parent if str(path.parent) else Path(".")).mkdir(parents=True, exist_ok=True)
    write_file(path, data)
    return path


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def table_text(rows, columns=COLUMNS) -> str:
    """The rows as CSV text (empty cells for missing values)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for r in rows:
        writer.writerow([_cell(r.get(c)) for c in columns])
    return buf.getvalue()


def write_table(path, rows, force: bool = False) -> Path:
    """The rows as CSV (columns :data:`COLUMNS`), written atomically."""
    return write_atomic(path, table_text(rows), force=force)


def figure_bytes(fig, fmt: str, tight: bool = True, dpi: int = 150) -> bytes:
    """A matplotlib figure rendered to ``fmt`` (``png``, ``pdf`` ...) in memory."""
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight" if tight else None)
    return buf.getvalue()


_COLOURS = {"steady": "tab:blue", "transient": "tab:orange", "steady-0.1": "tab:grey"}
_MARKERS = {"steady": "o", "transient": "s", "steady-0.1": "D"}
_LABELS = {"eta": r"$\eta^*$", "eta_c": r"$\eta_c^*$"}


def plot_convergence(rows, analysis, title: str = ""):
    """A matplotlib Figure (no pyplot state): standard error and |ESMC - GDH| against wall time.

    One panel per quantity; per protocol the standard error of each run (filled
    markers) and that run's own ``|ESMC - GDH|`` (open markers); the dashed line
    is GDH's deviation from the best ESMC value (the reference of :func:`analyse`),
    the stars where each protocol's standard error falls below it; the grey line
    is a ``1/sqrt(t)`` guide.  A black cross marks the standard error of each run
    that is not converged (``converged`` false: too short for a trustworthy error).
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    fig = Figure(figsize=(11, 7.2))
    axes = fig.subplots(1, 2)
    for ax, q in zip(axes, QUANTITIES):
        t_all: list[float] = []
        c_all: list[float] = []
        crossed = False
        ref = analysis["reference"].get(q)
        for p, fits in analysis["protocols"].items():
            fit = fits[q]
            clock = analysis.get("clock", "wall_time_s")
            runs = _usable(rows, p, q, clock)
            if not runs or fit is None:
                continue
            t = np.array([r[clock] for r in runs])
            e = np.array([r[q + "_err"] for r in runs])
            dev = np.array([r["abs_dev_" + q] for r in runs])
            t_all.extend(t)
            c_all.append(fit["prefactor"])
            c = _COLOURS[p]
            ax.plot(t, e, "-", marker=_MARKERS[p], color=c, label=f"{p}: standard error")
            ax.plot(
                t,
                np.maximum(dev, 1e-12),
                ":",
                marker=_MARKERS[p],
                mfc="none",
                color=c,
                label=f"{p}: |ESMC - GDH| of the run",
            )
            bad = np.array([r.get("converged", True) is False for r in runs])
            if bad.any():
                ax.plot(
                    t[bad],
                    e[bad],
                    "x",
                    color="k",
                    ms=7,
                    mew=1.2,
                    zorder=4,
                    linestyle="none",
                    label=None if crossed else "x: run not converged (too short)",
                )
                crossed = True
            if fit["crossing_time_s"] is not None:
                ax.plot(
                    [fit["crossing_time_s"]],
                    [ref["deviation"]],
                    marker="*",
                    ms=16,
                    color=c,
                    mec="k",
                    zorder=5,
                    label=f"{p}: error < GDH's deviation from {fit['crossing_time_s']:.3g} s",
                )
        if ref is not None:
            ax.axhline(
                ref["deviation"],
                color="k",
                lw=1,
                ls="--",
                label=f"GDH's deviation |ESMC - GDH| = {ref['deviation']:.3g} +- {ref['err']:.2g}",
            )
        if t_all:
            tg = np.geomspace(min(t_all), max(t_all), 50)
            c0 = float(np.exp(np.mean(np.log(c_all))))
            ax.plot(tg, c0 / np.sqrt(tg), color="0.5", lw=1, label=r"guide $\propto 1/\sqrt{t}$")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(("CPU" if analysis.get("clock") == "cpu_time_s" else "wall") + " time of the run (s)")
        ax.set_ylabel(f"error of {_LABELS[q]}")
        ax.set_title(_LABELS[q])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1, frameon=False)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def write_plot(stem, rows, analysis, title: str = "", force: bool = False) -> list[Path]:
    """PNG and PDF of :func:`plot_convergence` at ``stem.png`` and ``stem.pdf``."""
    fig = plot_convergence(rows, analysis, title)
    stem = Path(stem)
    return [write_atomic(stem.with_suffix("." + fmt), figure_bytes(fig, fmt), force=force) for fmt in ("png", "pdf")]


def run_flags(rows) -> list[dict]:
    """Per run: which one it is, whether it converged and, if not, why (the simulator's warnings)."""
    return [
        {
            "protocol": r["protocol"],
            "collisions_per_particle": r["collisions_per_particle"],
            "replicas": r["replicas"],
            "seed": r["seed"],
            "converged": bool(r.get("converged", True)),
            "warnings": list(r.get("warnings") or []),
        }
        for r in rows
    ]


def write_summary(path, mixture, rows, analysis, settings: dict, force: bool = False, extra=None) -> Path:
    """A JSON summary: the mixture, the settings, the analysis (crossings, fits, comparison),
    each run's convergence flag and warnings (``runs``) and whatever ``extra`` holds (e.g.
    the analysis on the CPU clock)."""
    payload = {
        "mixture": mixture.as_dict(),
        "settings": settings,
        "analysis": analysis,
        "runs": run_flags(rows),
        "total_wall_time_s": sum(r["wall_time_s"] for r in rows),
        "total_cpu_time_s": sum(r["cpu_time_s"] for r in rows),
        **(extra or {}),
    }
    return write_atomic(path, json.dumps(payload, indent=2, allow_nan=False) + "\n", force=force)
