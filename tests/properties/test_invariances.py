"""Symmetries the reduced outputs must have, for any mixture in the full ranges.

* relabelling the species (``Mixture.swapped()``) changes nothing but the labels;
* reduced outputs do not depend on the unit of length or of mass.
"""

import functools
import warnings

import attrs
import numpy as np
from hypothesis import given, settings

from kinmix import evaluate, zeroth_order
from kinmix.theory.units import collision_frequency, reduced_viscosity, thermal_speed

from .checks import THERMOSTATS, close, evaluate_quietly
from .strategies import dims, mixtures, scale_factors

RTOL = 1e-10
_close = functools.partial(close, rtol=RTOL)


def _kinetic_scale(r):
    """The size of the terms that make eta_k: it may cancel to ~0 in the dense, very inelastic corner."""
    return np.max(np.abs(np.asarray(r.eta_k_species))) + abs(float(r.eta_c))


@settings(deadline=None)
@given(mixtures(), THERMOSTATS)
def test_relabelling_species(mix, thermostat):
    swapped = mix.swapped()
    back = swapped.swapped()
    for field in mix.parameter_names():  # x1 -> 1 - x1 -> x1 may round in the last bits
        assert _close(getattr(back, field), getattr(mix, field), rtol=1e-12), field
    for r, s in zip(evaluate_quietly(mix, thermostat), evaluate_quietly(swapped, thermostat)):
        scale = _kinetic_scale(r)
        assert _close(r.eta, s.eta, scale=scale), (r.theory, r.eta, s.eta)
        assert _close(r.eta_k, s.eta_k, scale=scale)
        assert _close(r.eta_c, s.eta_c, scale=scale)
        assert _close(r.eta_k_species, np.asarray(s.eta_k_species)[::-1], scale=scale)
        assert _close(r.temperature_ratio, 1 / s.temperature_ratio)
        assert _close(r.zeta, s.zeta, atol=1e-14)


@settings(deadline=None)
@given(mixtures(), scale_factors(), THERMOSTATS)
def test_unit_of_length(mix, s, thermostat):
    """All diameters times s at fixed phi: reduced eta*, zeta*, gamma unchanged."""
    scaled = attrs.evolve(mix, sigma1=s * mix.sigma1, sigma2=s * mix.sigma2)
    for r, q in zip(evaluate_quietly(mix, thermostat), evaluate_quietly(scaled, thermostat)):
        scale = _kinetic_scale(r)
        for field in ("eta", "eta_k", "eta_c", "eta_k_species"):
            assert _close(getattr(r, field), getattr(q, field), scale=scale), (r.theory, field)
        assert _close(r.temperature_ratio, q.temperature_ratio)
        assert _close(r.zeta, q.zeta, atol=1e-14)


@settings(deadline=None)
@given(mixtures(), scale_factors(), THERMOSTATS)
def test_unit_of_mass(mix, k, thermostat):
    """All masses times k: reduced outputs unchanged."""
    scaled = attrs.evolve(mix, m1=k * mix.m1, m2=k * mix.m2)
    for r, q in zip(evaluate_quietly(mix, thermostat), evaluate_quietly(scaled, thermostat)):
        scale = _kinetic_scale(r)
        for field in ("eta", "eta_k", "eta_c", "eta_k_species"):
            assert _close(getattr(r, field), getattr(q, field), scale=scale), (r.theory, field)
        assert _close(r.temperature_ratio, q.temperature_ratio)
        assert _close(r.zeta, q.zeta, atol=1e-14)


@settings(deadline=None)
@given(mixtures(), scale_factors())
def test_reduced_units_scale_like_the_paper(mix, t):
    """nu ~ sqrt(T), v_th ~ sqrt(T); eta* = nu eta/(nT) is linear in eta."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        nu1, nut = collision_frequency(mix), collision_frequency(mix, temperature=t)
    assert _close(nut, nu1 * np.sqrt(t), rtol=1e-13)
    assert _close(thermal_speed(mix, t), thermal_speed(mix) * np.sqrt(t), rtol=1e-13)
    assert _close(reduced_viscosity(2.0, mix), 2 * reduced_viscosity(1.0, mix), rtol=1e-14)


@settings(deadline=None)
@given(mixtures(elastic=True), THERMOSTATS)
def test_elastic_mixtures_are_equipartitioned(mix, thermostat):
    (r, *_) = evaluate_quietly(mix, thermostat)
    assert abs(float(r.temperature_ratio) - 1) < 1e-10
    assert abs(float(r.zeta)) < 1e-10


@settings(deadline=None)
@given(dims().flatmap(lambda d: mixtures(dim=d, common_alpha=True)))
def test_array_call_equals_scalar_calls(mix):
    """A batch of mixtures (one array call) equals each mixture alone."""
    batch = attrs.evolve(mix, phi=np.array([mix.phi, mix.phi / 3, mix.phi / 10]))
    (rb,) = _evaluate_gdh(batch)
    (r0,) = _evaluate_gdh(mix)
    assert rb.eta.shape == (3,) and rb.eta_k_species.shape == (2, 3)
    assert _close(rb.eta[0], r0.eta, rtol=1e-12, scale=_kinetic_scale(r0))
    assert _close(rb.temperature_ratio[0], r0.temperature_ratio, rtol=1e-12)


def _evaluate_gdh(mix):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=UserWarning)
        return evaluate(mix, ["gdh"])


@settings(deadline=None)
@given(mixtures())
def test_zeroth_order_is_shared(mix):
    """Every theory reports the one temperature ratio and cooling rate of the zeroth order."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=UserWarning)
        state = zeroth_order(mix)
    results = evaluate_quietly(mix)
    for r in results:
        assert float(r.temperature_ratio) == float(state.temperature_ratio)
        assert float(r.zeta) == float(results[0].zeta)
