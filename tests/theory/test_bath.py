"""The stochastic bath on the theory side: its exact limits, symmetries and bad input.

Zeroth order: ``zeta_i T_i = 2 gamma_i (T_b - T_i)`` (kinmix.theory.driven); first order:
``(tau_ij + 2 gamma_i delta_ij) eta_j^k = A_i`` (GDH's framework, docs/theory.md).
"""

import numpy as np
import pytest

from kinmix import Mixture, evaluate, registry
from kinmix.errors import ParameterError
from kinmix.theory import zeroth_order
from kinmix.theory.cooling import partial_cooling_rates
from kinmix.theory.units import collision_frequency
from kinmix_plugins import gdh

BINARY = dict(x1=0.3, mass_ratio=5.0, diameter_ratio=0.6)


def bath(**values):
    return registry.get("thermostat", "bath").configured(**values)


def binary(alpha, phi=0.2, dim=3, **kw):
    return Mixture.from_ratios(**{**BINARY, **kw}, phi=phi, alpha=alpha, dim=dim)


def ternary(alpha, phi=0.15, dim=3):
    return Mixture.from_species([(0.2, 4.0, 1.6), (0.3, 1.0, 1.0), (0.5, 0.3, 0.7)], phi=phi, alpha=alpha, dim=dim)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("friction", [(0.01,), (1.0,), (50.0,), (0.2, 3.0)])
def test_elastic_collisions_leave_every_species_at_the_bath_temperature(dim, friction):
    state = zeroth_order(binary(1.0, dim=dim), thermostat=bath(friction=friction, bath_temperature=3.7))
    T = np.asarray(state.temperatures) * state.thermostat_temperature  # in units of T_b
    np.testing.assert_allclose(T, 1.0, rtol=1e-12)


def test_elastic_ternary_at_the_bath_temperature():
    state = zeroth_order(ternary(1.0), thermostat=bath(friction=(0.1, 1.0, 10.0)))
    np.testing.assert_allclose(np.asarray(state.temperatures) * state.thermostat_temperature, 1.0, rtol=1e-12)


@pytest.mark.parametrize("mix", [binary(0.6, phi=0.3), binary(0.9, phi=0.05, dim=2), ternary(0.7)])
@pytest.mark.parametrize("friction", [0.02, 0.5, 20.0])
def test_each_species_balances_collisional_cooling_against_the_bath(mix, friction):
    """Eq. (3.7) at the solved absolute T_i, recomputed here: zeta_i T_i = 2 gamma_i (T_b - T_i), T_b = 1."""
    state = zeroth_order(mix, thermostat=bath(friction=friction))
    T = np.asarray(state.temperatures) * state.thermostat_temperature
    zeta_i = partial_cooling_rates(mix, state.chi, T)
    gamma = friction * collision_frequency(mix, 1.0)
    np.testing.assert_allclose(zeta_i * T, 2 * gamma * (1 - T), rtol=1e-10)
    assert np.all(T < 1)  # inelastic: colder than the bath


def test_strong_friction_pins_the_temperatures_and_weak_friction_gives_equal_cooling_powers():
    mix = binary(0.7)
    strong = zeroth_order(mix, thermostat=bath(friction=1e5))
    np.testing.assert_allclose(np.asarray(strong.temperatures) * strong.thermostat_temperature, 1.0, rtol=1e-4)
    # gamma -> 0: T << T_b and zeta_i T_i = 2 gamma (T_b - T_i) -> 2 gamma T_b, the same for every
    # species (equal friction), up to the relative T_i/T_b
    weak = zeroth_order(mix, thermostat=bath(friction=1e-6))
    T = np.asarray(weak.temperatures) * weak.thermostat_temperature
    assert np.all(T < 1e-3)
    power = partial_cooling_rates(mix, weak.chi, T) * T
    assert abs(power[0] / power[1] - 1) < 2 * T.max()


@pytest.mark.parametrize("mix", [binary(0.8, phi=0.25), binary(0.5, phi=0.1, dim=2), ternary(0.8)])
def test_brownian_limit_kinetic_viscosity_is_the_drag_closed_form(mix):
    """gamma >> collisions: eta_i^k -> A_i / (2 gamma_i), and A_i -> n_i T_i at phi -> 0."""
    g = 1e5
    state = zeroth_order(mix, thermostat=bath(friction=g))
    (r,) = evaluate(mix, ["gdh"], thermostat=bath(friction=g))
    eta_i = gdh.kinetic_viscosities(state)[0]
    gamma_T1 = g * collision_frequency(mix, 1.0) / np.sqrt(state.thermostat_temperature)  # gamma_i at T = 1
    np.testing.assert_allclose(eta_i * 2 * gamma_T1 / gdh.kinetic_sources(state), 1.0, rtol=1e-4)
    # in reduced units eta_i^k* = nu eta_i^k / (n T): the same closed form
    nu = collision_frequency(mix, 1.0)
    closed = nu * gdh.kinetic_sources(state) / (2 * gamma_T1) / mix.number_density
    np.testing.assert_allclose(r.eta_k_species, closed, rtol=1e-4)


def test_brownian_limit_dilute_is_n_i_T_i_over_two_gamma_i():
    mix = binary(0.8, phi=1e-7)
    g = (1e5, 3e5)
    state = zeroth_order(mix, thermostat=bath(friction=g))
    eta_i = gdh.kinetic_viscosities(state)[0]
    gamma_T1 = np.asarray(g)[:, None].reshape(2) * collision_frequency(mix, 1.0) / np.sqrt(state.thermostat_temperature)
    n_T = mix.densities * np.asarray(state.temperatures)
    np.testing.assert_allclose(eta_i, n_T / (2 * gamma_T1), rtol=1e-4)


def test_relabelling_the_species_changes_nothing():
    a = Mixture.from_ratios(x1=0.3, mass_ratio=5.0, diameter_ratio=0.6, phi=0.2, alpha=0.7)
    b = Mixture.from_species([(0.7, 1.0, 1.0), (0.3, 5.0, 0.6)], phi=0.2, alpha=0.7)
    (ra,) = evaluate(a, ["gdh"], thermostat=bath(friction=(0.3, 2.0)))
    (rb,) = evaluate(b, ["gdh"], thermostat=bath(friction=(2.0, 0.3)))
    np.testing.assert_allclose([rb.eta, rb.eta_k, rb.eta_c], [ra.eta, ra.eta_k, ra.eta_c], rtol=1e-12)
    np.testing.assert_allclose(rb.eta_k_species[::-1], ra.eta_k_species, rtol=1e-12)
    np.testing.assert_allclose(rb.temperature_ratio, 1 / ra.temperature_ratio, rtol=1e-12)


def test_the_bath_temperature_sets_the_scale_only():
    mix = binary(0.7)
    (r1,) = evaluate(mix, ["gdh"], thermostat=bath(friction=0.4, bath_temperature=1.0))
    (r2,) = evaluate(mix, ["gdh"], thermostat=bath(friction=0.4, bath_temperature=250.0))
    assert (r1.eta, r1.temperature_ratio) == (r2.eta, r2.temperature_ratio)


def test_per_species_friction_through_the_numpy_route_equals_the_compiled_one():
    """s > 2 with one friction goes through the compiled GDH kernel, with a list of equal ones through numpy."""
    mix = ternary(0.75)
    (one,) = evaluate(mix, ["gdh"], thermostat=bath(friction=0.7))
    (three,) = evaluate(mix, ["gdh"], thermostat=bath(friction=(0.7, 0.7, 0.7)))
    np.testing.assert_allclose(three.eta_k_species, one.eta_k_species, rtol=1e-12)
    np.testing.assert_allclose(three.eta_c, one.eta_c, rtol=1e-12)


def test_arrays_of_mixtures_equal_the_mixtures_one_by_one():
    alphas = np.array([0.5, 0.75, 1.0])
    mixes = binary(alphas, phi=np.array([0.05, 0.2, 0.3]))
    (arr,) = evaluate(mixes, ["gdh"], thermostat=bath(friction=0.3))
    for k, (al, ph) in enumerate(zip(alphas, [0.05, 0.2, 0.3])):
        (one,) = evaluate(binary(al, phi=ph), ["gdh"], thermostat=bath(friction=0.3))
        np.testing.assert_allclose(arr.eta[k], one.eta, rtol=1e-10)


@pytest.mark.parametrize(
    "values, field",
    [
        (dict(friction=-0.1), "friction"),
        (dict(friction=(0.1, float("nan"))), "friction"),
        (dict(bath_temperature=0.0), "bath_temperature"),
        (dict(bath_temperature=-2.0), "bath_temperature"),
        (dict(noise=1.0), "noise"),
    ],
)
def test_bad_bath_parameters_name_their_field(values, field):
    with pytest.raises(ParameterError) as info:
        bath(**values)
    assert info.value.field == field


def test_a_friction_list_of_the_wrong_length_names_the_field():
    with pytest.raises(ParameterError, match="one per species \\(3\\)") as info:
        evaluate(ternary(0.8), ["gdh"], thermostat=bath(friction=(0.1, 0.2)))
    assert info.value.field == "friction"


def test_a_parameter_given_to_a_thermostat_without_parameters_is_refused():
    with pytest.raises(ParameterError, match="has no such parameter") as info:
        registry.get("thermostat", "gaussian").configured(friction=0.5)
    assert info.value.field == "friction"


def test_a_theory_that_leaves_the_bath_out_is_refused():
    with pytest.raises(ParameterError, match="includes thermostat 'bath'") as info:
        evaluate(binary(0.8), ["sm"], thermostat=bath())
    assert info.value.field == "theory"


def test_the_spec_keeps_every_digit_and_reads_back():
    from kinmix.thermostat_spec import parse

    bath = registry.get("thermostat", "bath")
    near = [bath.configured(friction=f, bath_temperature=1.0).spec() for f in (0.1234567, 0.1234568)]
    assert near[0] != near[1]
    spec = bath.configured(friction=(0.3, 2.0), bath_temperature=1.0).spec()
    assert spec == "bath(friction=0.3,2;bath_temperature=1)"
    assert parse(near[0]) == ("bath", {"friction": (0.1234567,), "bath_temperature": 1.0})
