"""From recorded samples to Navier-Stokes estimates with calibrated errors.

Steady protocol, at each shear rate (docs/simulation.md, "Errors"):

* **Warm-up from the data.** The production part, common to the replicas, starts
  after at least :data:`WARMUP_G` statistical inefficiencies of the slowest
  observable in :func:`followed` (never before ``min_warmup``), and after the
  relaxation that :func:`~kinmix.esmc.timeseries.detect_equilibration` finds on the
  replica average of each of them -- so it follows the slowest relaxation: the
  temperature ratio at large mass ratios, the kinetic stress of heavy species.
* **Errors from the correlations.** Per replica the time-weighted mean and its
  error ``sqrt(C(0) g/(N - g))``, with the statistical inefficiency ``g`` pooled over
  the replicas, summed over Sokal's window ``M`` of ``10 g`` and corrected for the bias of
  an autocorrelation about the sample mean
  (:func:`~kinmix.esmc.timeseries.error_inefficiency`); the replicas are combined with weights ``N_r``. With two or more
  replicas their scatter is a second, independent estimate of the same variance; the
  two are pooled by their degrees of freedom (``sum N_r/(2M + 1)`` for the
  autocorrelation estimate summed over ``M`` lags, ``R - 1`` for the scatter), and the
  reported error is the half-width of the 68.27 % Student-t interval with those
  degrees of freedom, so that ``value +- err`` covers the true mean 68 % of the time.
* **Checks.** A result is flagged (a warning line each, see :func:`steady`) when a
  replica's production part is shorter than :data:`MIN_PRODUCTION_SAMPLES`, when the
  pooled production is shorter than :data:`MIN_LENGTH_OVER_G` statistical
  inefficiencies, when the two halves of the production differ by more than :data:`DRIFT_Z` errors, or when the
  replicas disagree beyond their errors (chi-square p < :data:`REPLICA_P`).

Several steady shear rates are extrapolated in ``a*^2 -> 0`` by weighted least
squares (errors propagated). A transient run is fitted per replica by
``y(a*) = y0 + c a*^2`` over the samples after ``TRANSIENT_SKIP`` of its length; its
error is the Student-t interval of the replica scatter alone (docs/simulation.md says
what that is and is not).
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from kinmix import fields
from kinmix.esmc.replica import COL, common_columns, has_species_stresses, table_columns, table_species
from kinmix.esmc.schema import SampleSchema
from kinmix.esmc.timeseries import detect_equilibration, error_inefficiency, mean_error, statistical_inefficiency

TRANSIENT_SKIP = 0.25
#: the quantities estimated for every number of species (``temperature_ratio`` is ``T_1/T_2``)
QUANTITIES = fields.SCALARS + ("pressure_k", "pressure_c")
#: the observables whose relaxation sets the warm-up (the slowest of them wins): the scalars but ``eta``,
#: which is ``eta_k + eta_c``
FOLLOWED = tuple(q for q in fields.SCALARS if q != "eta")
#: the warm-up spans at least this many statistical inefficiencies of the slowest observable
#: (about 6 exponential relaxation times: the initial deviation decays to 0.25 %)
WARMUP_G = 3.0
#: a replica's production part must have at least this many samples
MIN_PRODUCTION_SAMPLES = 100
#: the pooled production must span this many statistical inefficiencies
MIN_LENGTH_OVER_G = 50.0
#: first and second halves of the production differing by more than this many errors: drift
DRIFT_Z = 4.0
#: replicas whose scatter has a chi-square p-value below this disagree
REPLICA_P = 1e-6
#: one standard deviation of a normal distribution covers this probability
ONE_SIGMA = 0.6826894921370859
#: the estimators of the collisional stress ``P^c_xy`` (and so of ``eta_c``, ``eta``): the
#: transfer of the accepted collisions sampled (``pc_xy``), and the Rao-Blackwellised expected
#: transfer of every candidate (:mod:`kinmix.esmc.rao_blackwell`; column ``pc_xy_rb``)
COLLISIONAL_ESTIMATORS = ("sampled", "rao-blackwell")
#: the default: the Rao-Blackwellised one, which has 3-6x less variance on ``eta_c*`` at equal run
#: length and passes the calibration test (docs/simulation.md, "The Rao-Blackwellised collisional
#: stress"); a sample table written before it (no ``pc_xy_rb``) is estimated with the sampled one
#: (:func:`resolve_collisional`)
DEFAULT_COLLISIONAL = "rao-blackwell"


@attrs.frozen
class Estimate:
    """A value with its error (``err`` is ``None`` where it cannot be estimated).

    ``err`` is the half-width of the 68.27 % interval (one standard error, Student-t
    corrected for the degrees of freedom of the error estimate itself).
    """

    value: float | None
    err: float | None


def species_quantities(n_species: int, kinetic: bool = True) -> tuple:
    """The per-species quantities estimated for ``n_species`` species (species numbered from 1).

    ``temperature_i = T_i/T``, and with ``kinetic`` the kinetic parts
    ``eta_k_i = -P^k_xy,i/(n T a*)`` (eq. 5.1.1, as for ``eta_k``; ``sum_i eta_k_i =
    eta_k``) from the species' kinetic shear stresses of the sample tables
    (:func:`kinmix.esmc.kernel.sample_columns`). ``kinetic=False`` is an old binary
    table's, which has no such columns (:func:`table_quantities`).
    """
    temperatures = tuple(f"temperature_{i + 1}" for i in range(n_species))
    kinetic_parts = tuple(f"eta_k_{i + 1}" for i in range(n_species)) if kinetic else ()
    return temperatures + kinetic_parts


def quantities(n_species: int, kinetic: bool = True) -> tuple:
    """Every quantity estimated for ``n_species`` species: :data:`QUANTITIES`, then :func:`species_quantities`."""
    return QUANTITIES + species_quantities(n_species, kinetic)


def table_quantities(table: np.ndarray) -> tuple:
    """The quantities a sample table gives: :func:`quantities` of its species (``eta_k_i`` if it has their stresses)."""
    return quantities(table_species(table), has_species_stresses(table))


def injection_quantities(n_species: int) -> tuple:
    """The thermostat's energy input estimated where the replicas recorded it: ``injected`` (every species)
    and ``injected_1 .. injected_s``, per unit time and reduced as ``zeta`` (:func:`kinmix.esmc.schema.
    injection_columns`): in a steady state ``injected = zeta - (2/d) a*^2 eta*`` (the energy balance)."""
    return ("injected",) + tuple(f"injected_{i + 1}" for i in range(n_species))


def followed(n_species: int) -> tuple:
    """The observables whose relaxation sets the warm-up and whose convergence is checked.

    :data:`FOLLOWED`; for ``s > 2`` also ``T_i/T`` of species 3 to s, whose relaxation
    ``T1/T2`` does not show.
    """
    return FOLLOWED + tuple(f"temperature_{i}" for i in range(3, n_species + 1))


def _shear_viscosity(stress: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``-P_xy/(n T a*)`` per sample (eq. 5.1.1), NaN where ``a* = 0``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a > 0, -stress / a, np.nan)


def collisional_estimators(table: np.ndarray) -> tuple:
    """The estimators of ``P^c_xy`` a sample table allows (of :data:`COLLISIONAL_ESTIMATORS`).

    ``"rao-blackwell"`` needs ``pc_xy_rb``, which every table written since it was added
    has (:func:`kinmix.esmc.kernel.columns_of_width`).
    """
    return COLLISIONAL_ESTIMATORS if SampleSchema.of_table(table).has_rao_blackwell else ("sampled",)


def resolve_collisional(collisional: str | None, tables: list | None = None) -> str:
    """The estimator of ``P^c_xy`` asked for; ``None``: the default for ``tables``.

    The default is :data:`DEFAULT_COLLISIONAL` where every table allows it
    (:func:`collisional_estimators`), else ``"sampled"``: a store or checkpoint of tables written
    before ``pc_xy_rb`` keeps the estimator it was estimated with. Without ``tables``:
    :data:`DEFAULT_COLLISIONAL`.
    """
    if collisional is not None:
        return collisional
    if tables is not None and not all(DEFAULT_COLLISIONAL in collisional_estimators(t) for t in tables):
        return "sampled"
    return DEFAULT_COLLISIONAL


def _collisional_column(table: np.ndarray, collisional: str | None) -> str:
    """The column of ``P^c_xy`` for ``collisional`` (``None``: the default for this table)."""
    chosen = resolve_collisional(collisional, [table])
    allowed = collisional_estimators(table)
    if chosen not in allowed:
        raise ValueError(f"collisional estimator {chosen!r}: this sample table allows one of {allowed}")
    return "pc_xy_rb" if chosen == "rao-blackwell" else "pc_xy"


def sample_observables(table: np.ndarray, dim: int, collisional: str | None = None) -> dict:
    """Per-sample reduced observables (arrays), from a replica's sample table of any number of species.

    ``eta_c`` (and ``eta``) from the estimator ``collisional`` of ``P^c_xy``
    (:data:`COLLISIONAL_ESTIMATORS`; ``None``: :data:`DEFAULT_COLLISIONAL`).
    """
    s = table_species(table)
    col = {name: i for i, name in enumerate(table_columns(table))}
    a = table[:, col["astar"]]
    eta_k = _shear_viscosity(table[:, col["pk_xy"]], a)
    eta_c = _shear_viscosity(table[:, col[_collisional_column(table, collisional)]], a)
    trace = ["xx", "yy", "zz"][:dim]
    out = {
        "astar": a,
        "eta_k": eta_k,
        "eta_c": eta_c,
        "eta": eta_k + eta_c,
        "temperature_ratio": table[:, col["t1"]] / table[:, col["t2"]],
        "zeta": table[:, col["zeta"]],
        "pressure_k": sum(table[:, col["pk_" + c]] for c in trace) / dim,
        "pressure_c": sum(table[:, col["pc_" + c]] for c in trace) / dim,
    }
    for i in range(1, s + 1):
        out[f"temperature_{i}"] = table[:, col[f"t{i}"]]
        if f"pk_xy_{i}" in col:
            out[f"eta_k_{i}"] = _shear_viscosity(table[:, col[f"pk_xy_{i}"]], a)
    return out


def _series(obs: dict, q: str) -> np.ndarray:
    """The series whose mean estimates ``q``: stresses for the viscosities (eta = <stress>/<a*>)."""
    if q.startswith("eta"):
        return obs[q] * obs["astar"]
    return obs[q]


def _weighted_mean(values, weights):
    return float(np.sum(values * weights) / np.sum(weights))


def student_factor(dof: float) -> float:
    """``t_dof`` quantile of the central 68.27 % interval (1 for infinite ``dof``)."""
    if not math.isfinite(dof):
        return 1.0
    from scipy.stats import t  # scipy: only for an error bar of few samples

    return float(t.ppf(0.5 + ONE_SIGMA / 2, max(dof, 1.0)))


@attrs.frozen
class SteadyRate:
    """The analysis of one steady shear rate: estimates, warm-ups, warnings."""

    estimates: dict
    warmup: tuple  # collisions per particle discarded, per replica
    warnings: tuple


def _equilibration(observables: list, cpps: list, min_warmup: float, watched: tuple = FOLLOWED) -> int:
    """The first production sample, common to all replicas.

    At least ``WARMUP_G`` statistical inefficiencies of the slowest followed
    observable (the relaxation from the initial state decays like its slowest
    correlation), and beyond the end of the relaxation that
    :func:`~kinmix.esmc.timeseries.detect_equilibration` finds on the replica average
    of each (the replicas start alike, so their mean shows the relaxation with the
    noise reduced). A start chosen replica by replica, at the maximum of the
    effective sample count, followed each replica's own fluctuations: measured on
    200 runs at m1/m2 = 10, the values then scattered 1.12x their errors (1.08x
    with this rule; docs/simulation.md, "Errors"). ``watched``: the observables
    followed (:func:`followed`).
    """
    n = min(len(c) for c in cpps)
    start = max(int(np.searchsorted(c, min_warmup, side="right")) for c in cpps)
    series = {}
    for q in watched:
        ys = [_series(o, q)[:n] for o in observables]
        if all(np.all(np.isfinite(y[start:])) for y in ys):
            series[q] = ys
    # the relaxation from the initial state decays like the slowest correlation:
    # discard at least WARMUP_G statistical inefficiencies of it (measured on the
    # second half of the run)
    g_slow = max([statistical_inefficiency([y[n // 2 :] for y in ys]) for ys in series.values()], default=1.0)
    t0 = max(start, int(math.ceil(WARMUP_G * g_slow)))
    for ys in series.values():
        t0 = max(t0, detect_equilibration(np.mean(ys, axis=0), min(t0, n // 2)))
    return min(t0, n)  # a run too short for any production keeps none (and is flagged)


def _combine(values, series) -> tuple[Estimate, float, list]:
    """Pool replicas: the estimate, the pooled g (Sokal window M), per-replica errors.

    The errors use :func:`~kinmix.esmc.timeseries.error_inefficiency` (the wider window,
    corrected for the mean's bias); the ``g`` returned, which the length check compares
    with the run, is the plain one.
    """
    g_err, m, g, _ = error_inefficiency(series)
    errs = [mean_error(s, g_err) for s in series]
    n = np.array([len(s) for s in series], dtype=float)
    v = np.asarray(values, dtype=float)
    w = n / n.sum()
    value = float(np.sum(w * v))
    var_w = float(np.sum(w**2 * np.asarray(errs) ** 2))
    dof_w = float(n.sum() / (2 * m + 1))
    var, dof = var_w, dof_w
    if len(v) >= 2:
        var_b = float(np.sum(w * (v - value) ** 2) / (len(v) - 1))
        dof_b = float(len(v) - 1)
        var = (dof_w * var_w + dof_b * var_b) / (dof_w + dof_b)
        dof = dof_w + dof_b
    err = math.sqrt(var) * student_factor(dof) if var > 0 else 0.0
    return Estimate(value, err), g, errs


def _time_average(obs: dict, w: np.ndarray, q: str) -> tuple[float, np.ndarray]:
    """One replica's time average of ``q`` and the residual series that carries its error.

    A time average is a ratio of means, ``sum(w y)/sum(w)`` (and eta* is
    ``<stress>/<a*>``); its error is that of the mean of the linearised residual
    ``(w/<w>)(y - value)`` (for eta*, ``(w/<w>)(stress - eta a*)/<a*>``), which gives
    the short samples at segment ends their small weight and removes what the
    stress and ``a*`` share.
    """
    y = _series(obs, q)
    if q.startswith("eta"):
        den = _weighted_mean(obs["astar"], w)
        value = _weighted_mean(y, w) / den
        return value, (w / w.mean()) * (y - value * obs["astar"]) / den
    value = _weighted_mean(y, w)
    return value, (w / w.mean()) * (y - value)


def _halves(series: list, value: float):
    """``((mean, err), (mean, err))`` of the first and second halves of the production."""
    halves = [(r[: len(r) // 2], r[len(r) // 2 :]) for r in series]
    if min(len(h[0]) for h in halves) < 2:
        return None
    out = []
    for part in (0, 1):
        parts = [h[part] for h in halves]
        n = np.array([len(p) for p in parts], dtype=float)
        g = statistical_inefficiency(parts)
        mean = value + float(np.sum(n * [np.mean(p) for p in parts]) / n.sum())
        err = math.sqrt(float(np.sum(n**2 * np.array([mean_error(p, g) for p in parts]) ** 2))) / n.sum()
        out.append((mean, err))
    return tuple(out)


def steady(
    tables: list,
    dim: int,
    min_warmup: float = 0.0,
    astar: float | None = None,
    collisional: str | None = None,
    injection: list | None = None,
) -> SteadyRate:
    """Estimates at one steady shear rate from the replicas' sample tables.

    ``collisional``: the estimator of ``P^c_xy`` (:func:`sample_observables`). ``injection``: each
    replica's thermostat energy input per species (a row per sample, :func:`kinmix.esmc.schema.
    injection_columns`), estimated as :func:`injection_quantities` (time averages, like ``zeta``).
    """
    label = "" if astar is None else f" at a* = {astar:g}"
    tables = common_columns(tables)
    n_species = table_species(tables[0])
    watched = followed(n_species)
    full = [sample_observables(table, dim, collisional) for table in tables]
    names = table_quantities(tables[0])
    if injection is not None:
        names = names + injection_quantities(n_species)
        for o, inj in zip(full, injection):
            o["injected"] = inj.sum(axis=1)
            for i in range(n_species):
                o[f"injected_{i + 1}"] = inj[:, i]
    t0 = _equilibration(full, [table[:, COL["cpp"]] for table in tables], min_warmup, watched)
    obs = [{k: v[t0:] for k, v in o.items()} for o in full]
    weights = [table[t0:, COL["duration"]] for table in tables]
    warmup = tuple(float(t[t0 - 1, COL["cpp"]]) if t0 > 0 else 0.0 for t in tables)
    lengths = [len(w) for w in weights]
    warnings = []
    if min(lengths) < MIN_PRODUCTION_SAMPLES:
        warnings.append(
            f"production too short{label}: {min(lengths)} samples after the warm-up in a replica, "
            f"need >= {MIN_PRODUCTION_SAMPLES} (run longer)"
        )
    estimates, short, drift, disagree = {}, [], [], []
    mean_a = [_weighted_mean(o["astar"], w) if len(w) else 0.0 for o, w in zip(obs, weights)]
    for q in names:
        if q.startswith("eta") and min(mean_a) <= 0:
            estimates[q] = Estimate(None, None)
            continue
        if min(lengths) < 2:
            estimates[q] = Estimate(None, None)
            continue
        values, series = zip(*(_time_average(o, w, q) for o, w in zip(obs, weights)))
        est, g, errs = _combine(values, series)
        estimates[q] = est
        if q not in watched or not est.err:
            continue
        if sum(lengths) < MIN_LENGTH_OVER_G * g:
            short.append(f"{q} ({sum(lengths)} samples, g = {g:.1f})")
        halves = None if est.value is None else _halves(series, est.value)
        if halves is not None:
            (m1, e1), (m2, e2) = halves
            if math.hypot(e1, e2) > 0 and abs(m1 - m2) > DRIFT_Z * math.hypot(e1, e2):
                drift.append(f"{q} ({m1:.4g} then {m2:.4g})")
        if len(values) >= 2 and all(e > 0 for e in errs):
            chi2 = float(np.sum(((np.asarray(values) - est.value) / np.asarray(errs)) ** 2))
            from scipy.stats import chi2 as chi2_dist  # scipy: only for a fit's goodness

            if chi2_dist.sf(chi2, len(values) - 1) < REPLICA_P:
                disagree.append(f"{q} (chi2 = {chi2:.1f} for {len(values) - 1} dof)")
    if short:
        warnings.append(
            f"too few independent samples for a trustworthy error{label}: {', '.join(short)}; "
            f"need >= {MIN_LENGTH_OVER_G:g} g (run longer or add replicas)"
        )
    if drift:
        warnings.append(
            f"drift{label}: the two halves of the production differ by > {DRIFT_Z:g} errors in "
            f"{', '.join(drift)} (run longer)"
        )
    if disagree:
        warnings.append(f"replicas disagree beyond their errors{label}: {', '.join(disagree)}")
    return SteadyRate(estimates=estimates, warmup=warmup, warnings=tuple(warnings))


def combine_replicas(values: list) -> Estimate:
    """Mean over independent replica values; the error is the Student-t 68.27 % half-width."""
    if not values or any(v is None for v in values):
        return Estimate(None, None)
    vals = np.asarray(values, dtype=float)
    if len(vals) < 2:
        return Estimate(float(vals[0]), None)
    sem = float(vals.std(ddof=1) / np.sqrt(len(vals)))
    return Estimate(float(vals.mean()), sem * student_factor(len(vals) - 1))


def extrapolate(shear_rates, estimates: list, degree: int = 1) -> tuple[Estimate, str | None]:
    """Weighted least-squares polynomial of ``degree`` in ``a*^2`` through the estimates, read at ``a* = 0``.

    ``degree = 1`` is a line in ``a*^2``; the design (:mod:`kinmix.esmc.design`) uses
    a quadratic through three points (then an interpolation, whose value at 0 is
    ``sum_k L_k y_k`` with the Lagrange weights ``L_k``). The error is propagated
    from the points' errors. Returns the estimate and, when the points outnumber
    the coefficients and their residuals are improbable (chi-square p <
    :data:`REPLICA_P`), a warning.
    """
    pts = [(a, e) for a, e in zip(shear_rates, estimates) if e.value is not None]
    if not pts:
        return Estimate(None, None), None
    if len(pts) == 1:
        return pts[0][1], None
    x = np.array([a * a for a, _ in pts])
    degree = max(1, min(int(degree), len(set(x.tolist())) - 1))
    y = np.array([e.value for _, e in pts])
    errs = np.array([np.nan if e.err is None else e.err for _, e in pts])
    errs = np.maximum(errs, 1e-9 * np.max(np.abs(y)))  # exactly held quantities (p_k in steady runs)
    known = bool(np.all(np.isfinite(errs)) and np.all(errs > 0))
    w = 1.0 / errs**2 if known else np.ones_like(x)
    A = np.vander(x, degree + 1, increasing=True)
    cov = np.linalg.inv(A.T @ (w[:, None] * A))
    beta = cov @ (A.T @ (w * y))
    err = float(np.sqrt(cov[0, 0])) if known else None
    warning = None
    dof = len(pts) - (degree + 1)
    if known and dof >= 1:
        chi2 = float(np.sum(w * (y - A @ beta) ** 2))
        from scipy.stats import chi2 as chi2_dist  # scipy: only for a fit's goodness

        if chi2_dist.sf(chi2, dof) < REPLICA_P:
            shape = "linear" if degree == 1 else f"a polynomial of degree {degree}"
            warning = f"not {shape} in a*^2 (chi2 = {chi2:.1f} for {dof} dof)"
    return Estimate(float(beta[0]), err), warning


def transient_fit(table: np.ndarray, dim: int, quantity: str, collisional: str | None = None) -> float | None:
    """``y0`` of ``y(a*) = y0 + c a*^2`` over the late part of one transient run.

    ``collisional``: the estimator of ``P^c_xy``, as for :func:`steady`.
    """
    obs = sample_observables(table, dim, collisional)
    if quantity not in obs:
        return None
    cpp = table[:, COL["cpp"]]
    late = cpp >= TRANSIENT_SKIP * cpp[-1]
    y = obs[quantity][late]
    a = obs["astar"][late]
    w = table[late, COL["duration"]]
    ok = np.isfinite(y)
    if ok.sum() < 3:
        return None
    y, a, w = y[ok], a[ok], w[ok]
    if np.ptp(a) <= 0:
        return _weighted_mean(y, w)
    A = np.stack([np.ones_like(a), a * a], axis=1)
    beta, *_ = np.linalg.lstsq(A * np.sqrt(w)[:, None], y * np.sqrt(w), rcond=None)
    return float(beta[0])
