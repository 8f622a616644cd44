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

:func:`kinmix.analysis.fits.analyse` fits and compares the rows,
:func:`kinmix.plot.convergence.plot_convergence` draws them and
:mod:`kinmix.commands.convergence_files` writes the ``convergence`` command's files.
This module runs the study.
"""

from __future__ import annotations

import math
import time

import numpy as np

from kinmix import limits, registry
from kinmix.errors import ParameterError
from kinmix.esmc import RunConfig
from kinmix.parameters import RUN
from kinmix.theory.mixture import Mixture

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

#: the estimators a convergence study compares (steady-0.1: kinmix 0.1's steady shear rates)
STUDY_PROTOCOLS = ("steady", "transient", "steady-0.1")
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

#: the quantities whose error a convergence study follows
STUDY_QUANTITIES = ("eta", "eta_c")


def point_mixture(name: str = "benchmark", **overrides):
    """The :class:`~kinmix.Mixture` of a named point (``benchmark``, ``fig1`` ... ``fig5``),
    any of ``x1, mass_ratio, diameter_ratio, phi, alpha, dim`` replaced."""
    if name not in POINTS:
        raise ParameterError("point", name, "one of: " + ", ".join(POINTS))
    values = dict(POINTS[name])
    values.update({k: v for k, v in overrides.items() if v is not None})
    return Mixture.from_ratios(**values)


def _run_seed(seed: int, protocol_index: int, length_index: int) -> int:
    return int(np.random.SeedSequence([seed, protocol_index, length_index]).generate_state(1)[0])


def _config(protocol, cpp, particles, replicas, seed, workers, steady_rates, transient_rate):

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


def convergence_study(
    mixture,
    budget_s: float = STUDY_BUDGET_S,
    *,
    protocols=STUDY_PROTOCOLS,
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
    thermostat=registry.DEFAULT_THERMOSTAT,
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
        At most this many lengths per protocol; the study also ends before a run longer or with more
        replicas than a run may have (``collisions_per_particle``, ``replicas`` in :mod:`kinmix.parameters`).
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
    from kinmix.esmc import Simulator  # numba: only when a run is made

    if not (isinstance(budget_s, (int, float)) and math.isfinite(budget_s) and budget_s > 0):
        raise ParameterError("budget", budget_s, "a finite number of seconds > 0")
    if not (isinstance(start_collisions, (int, float)) and math.isfinite(start_collisions) and start_collisions > 0):
        raise ParameterError("start", start_collisions, "a finite number of collisions per particle > 0")
    if grow not in ("length", "replicas"):
        raise ParameterError("grow", grow, "length or replicas")
    protocols = tuple(dict.fromkeys(protocols))
    for p in protocols:
        if p not in STUDY_PROTOCOLS:
            raise ParameterError("protocol", p, "one of: " + ", ".join(STUDY_PROTOCOLS))
    # validate every setting before anything runs
    for p in protocols:
        _config(
            p, start_collisions, particles, replicas, seed, workers, steady_shear_rates, transient_shear_rate
        ).species_counts(float(mixture.x1))
    sim = Simulator(mixture, chi=chi, thermostat=thermostat, theories=[registry.REFERENCE_THEORY])
    gdh = sim.theory_values()[registry.REFERENCE_THEORY]
    sim.compile_kernels(["transient" if p == "transient" else "steady" for p in protocols])

    share = budget_s / len(protocols)
    spent = {p: 0.0 for p in protocols}
    last = {p: 0.0 for p in protocols}
    active = list(protocols)
    rows = []
    for k in range(max_lengths):
        cpp = start_collisions * 2**k if grow == "length" else start_collisions
        n_rep = replicas if grow == "length" else replicas * 2**k
        if not (RUN["collisions_per_particle"].within(cpp) and RUN["replicas"].within(n_rep)):
            break  # the next doubling is larger than a run may be: the study ends with the runs it has
        for p in list(active):
            if k > 0 and spent[p] + 2.0 * last[p] > share:
                active.remove(p)
                continue
            run_seed = _run_seed(seed, STUDY_PROTOCOLS.index(p), k)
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
            for q in STUDY_QUANTITIES:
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
