"""The steady protocol's designed shear rates and the extrapolation through them."""

from __future__ import annotations

import math

import attrs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinmix import Mixture, evaluate
from kinmix.errors import ParameterError
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc.config import ResolvedRun
from kinmix.esmc.design import MAX_DESIGN_SHEAR_RATE, MIN_LENGTH_FRACTION, design, lagrange_at_zero, optimal_lengths
from kinmix.esmc.estimate import Estimate, extrapolate
from kinmix.limits import DEFAULT_WEISSENBERG

FIG1 = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(0.02, 0.5), min_size=2, max_size=5, unique=True),
    st.lists(st.floats(-3, 3), min_size=5, max_size=5),
)
def test_lagrange_weights_reproduce_a_polynomial_at_zero(rates, coef):
    x = np.array(rates) ** 2
    if np.min(np.diff(np.sort(x))) < 1e-3:
        return
    c = np.array(coef[: len(x)])
    y = np.polyval(c[::-1], x)
    L = lagrange_at_zero(x)
    # rounding of sum L_k y_k: a few ulp of its largest term
    assert np.sum(L * y) == pytest.approx(c[0], abs=1e-12 * (1 + np.sum(np.abs(L * y))))


def test_optimal_lengths_minimise_the_extrapolated_variance():
    rates = np.array([0.1, 0.2, 0.3])
    L = lagrange_at_zero(rates**2)

    def variance(t):
        return float(np.sum(L**2 / (rates**2 * np.asarray(t))))

    best = np.array(optimal_lengths(rates))
    assert best.mean() == pytest.approx(1.0)
    assert best.min() / best.sum() >= MIN_LENGTH_FRACTION - 1e-12
    rng = np.random.default_rng(0)
    for _ in range(2000):  # any other split with the same floor and total is no better
        t = rng.dirichlet(np.ones(3)) * 3
        if t.min() / 3 >= MIN_LENGTH_FRACTION:
            assert variance(t) >= variance(best) * (1 - 1e-9)
    # without the floor, t_k ~ |L_k| / a_k exactly
    free = np.array(optimal_lengths(rates, floor=0.0))
    assert free / free.sum() == pytest.approx(np.abs(L) / rates / np.sum(np.abs(L) / rates))


def test_design_sets_the_weissenberg_numbers_and_caps_large_rates():
    d = design(0.73)
    assert np.array(d.shear_rates) * 0.73 == pytest.approx(DEFAULT_WEISSENBERG, rel=1e-5)
    assert d.degree == 2 and np.mean(d.lengths) == pytest.approx(1.0)
    assert d.lengths[0] > d.lengths[1] >= d.lengths[2]
    small = design(0.2)  # 0.3 / 0.2 = 1.5 would leave Navier-Stokes: scaled down to end at the cap
    assert max(small.shear_rates) == pytest.approx(MAX_DESIGN_SHEAR_RATE)
    assert np.array(small.shear_rates) / max(small.shear_rates) == pytest.approx(
        np.array(DEFAULT_WEISSENBERG) / max(DEFAULT_WEISSENBERG), rel=1e-5
    )
    with pytest.raises(ValueError):
        design(float("nan"))


def test_quadratic_extrapolation_is_exact_on_a_quadratic_and_propagates_errors():
    rates = (0.1, 0.2, 0.3)
    x = np.array(rates) ** 2
    y = 2.0 - 3.0 * x + 7.0 * x**2
    errs = np.array([0.01, 0.004, 0.002])
    est, warning = extrapolate(rates, [Estimate(v, e) for v, e in zip(y, errs)], degree=2)
    assert warning is None
    assert est.value == pytest.approx(2.0, rel=1e-12)
    assert est.err == pytest.approx(math.sqrt(np.sum(lagrange_at_zero(x) ** 2 * errs**2)), rel=1e-9)
    # a line through the same points is biased by the a*^4 term
    line, _ = extrapolate(rates, [Estimate(v, e) for v, e in zip(y, errs)], degree=1)
    assert abs(line.value - 2.0) > 0.01


def test_extrapolation_flags_points_off_the_polynomial():
    rates = (0.1, 0.15, 0.2, 0.3)
    x = np.array(rates) ** 2
    y = 1.0 - x + np.array([0.0, 0.05, 0.0, 0.0])  # one point 50 errors off
    _, warning = extrapolate(rates, [Estimate(v, 0.001) for v in y], degree=2)
    assert warning is not None and "degree 2" in warning


def test_resolve_designs_steady_runs_from_gdh_and_keeps_given_rates():
    sim = Simulator(FIG1)
    resolved = sim.resolve(RunConfig())
    eta_k = float(evaluate(FIG1, theories=["gdh"])[0].eta_k)
    assert np.array(resolved.shear_rates) * eta_k == pytest.approx(DEFAULT_WEISSENBERG, rel=1e-4)
    assert resolved.fit_degree == 2 and resolved.lengths == design(eta_k).lengths
    assert sim.resolve(resolved) == resolved  # idempotent
    given = RunConfig(shear_rates=(0.05, 0.1))
    kept = sim.resolve(given)
    assert attrs.asdict(kept) == attrs.asdict(given) and given.fit_degree == 1 and given.lengths is None
    assert isinstance(resolved, ResolvedRun) and isinstance(kept, ResolvedRun)
    assert RunConfig(protocol="transient").shear_rates == (0.2,)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(shear_rates=(0.1, 0.2), lengths=(1.0,)), "lengths"),
        (dict(shear_rates=(0.1, 0.2), lengths=(1.5, 1.0)), "lengths"),  # mean must be 1
        (dict(shear_rates=(0.1, 0.2), fit_degree=2), "fit_degree"),  # needs 3 distinct rates
        (dict(fit_degree=0), "fit_degree"),
        (dict(weissenberg=(0.1, 0.1)), "weissenberg"),
        (dict(weissenberg=(0.1, 1.5)), "weissenberg"),
        (dict(target_error=0.0), "target_error"),
        (dict(target_error=float("nan")), "target_error"),
        (dict(target_error=0.01, protocol="transient"), "target_error"),
        (dict(target_error=0.01, target_quantity="pressure_k"), "target_quantity"),
        (dict(max_time=10.0), "max_time"),
        (dict(target_error=0.01, max_time=-1.0), "max_time"),
    ],
)
def test_bad_design_and_target_settings_name_their_field(kwargs, field):
    with pytest.raises(ParameterError) as info:
        RunConfig(**kwargs)
    assert info.value.field == field


def test_run_lengths_follow_the_design():
    cfg = Simulator(FIG1).resolve(RunConfig(collisions_per_particle=200))
    assert cfg.run_lengths() == pytest.approx(tuple(200 * f for f in cfg.lengths))
    res = Simulator(FIG1).run(RunConfig(particles=400, replicas=1, collisions_per_particle=16, sample_every=0.5))
    assert res.lengths == pytest.approx(res.config.run_lengths(), abs=0.5)


@pytest.mark.slow
def test_designed_errors_are_calibrated_seed_to_seed():
    """80 independent default-design runs: their scatter matches their reported errors.

    The reported error is the one the quadratic propagates from the three points'
    calibrated errors; the z-scores' standard deviation from 80 runs is known to
    about 8 %, so the band [0.8, 1.25] is about 2.5 sigma wide and a 1.3x
    miscalibration fails it. The mean is also checked against the long-run value
    of the Fig. 1 mixture (0.934 +- 0.003, docs/simulation.md) -- a 1 % bias fails.
    """
    sim = Simulator(FIG1)
    runs = [
        sim.run(RunConfig(particles=1000, replicas=4, collisions_per_particle=400, seed=2000 + s)) for s in range(80)
    ]
    v = np.array([r.estimates["eta"].value for r in runs])
    e = np.array([r.estimates["eta"].err for r in runs])
    assert all(r.converged for r in runs)
    z = (v - v.mean()) / e
    assert 0.8 <= z.std(ddof=1) <= 1.25, z.std(ddof=1)
    sem = v.std(ddof=1) / math.sqrt(len(v))
    assert abs(v.mean() - 0.934) <= 3 * math.hypot(sem, 0.003), (v.mean(), sem)


def test_a_resolved_run_has_the_fields_of_a_config_in_its_order():
    """The records of a run (store key, checkpoint) read a RunConfig and its ResolvedRun alike."""
    assert [f.name for f in attrs.fields(ResolvedRun)] == [f.name for f in attrs.fields(RunConfig)]
    with pytest.raises(ValueError, match="not resolved"):
        ResolvedRun.of(RunConfig())
    run = ResolvedRun.of(RunConfig(protocol="transient", collisions_per_particle=10))
    assert run.shear_rates == (0.2,) and run.fit_degree == 1 and run.run_lengths() == (10.0,)
