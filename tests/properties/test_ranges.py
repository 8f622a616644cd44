"""Anywhere in the full ranges: finite results, no numpy floating-point warnings, a converged
temperature ratio that balances the partial cooling rates, and the known identities."""

import math
import warnings

import attrs
import numpy as np
from hypothesis import given, settings

from kinmix import PhysicsWarning, evaluate, zeroth_order
from kinmix.registry import default_chi, get
from kinmix.theory.cooling import partial_cooling_rates, solve_temperature_ratio
from kinmix.theory.units import reduced_viscosity
from kinmix_plugins.gdh import eta_c_gdh

from .strategies import identical_species, mixtures


def _strict(fn, *args, **kwargs):
    """fn(...) with every RuntimeWarning an error (numpy reports over/divide/invalid as
    RuntimeWarning); the freezing UserWarning and PhysicsWarning are let through silently."""
    with warnings.catch_warnings(), np.errstate(divide="warn", over="warn", invalid="warn", under="ignore"):
        warnings.simplefilter("error", RuntimeWarning)
        warnings.filterwarnings("ignore", message=r"phi above .* \(freezing", category=UserWarning)
        warnings.filterwarnings("ignore", category=PhysicsWarning)
        return fn(*args, **kwargs)


@settings(deadline=None)
@given(mixtures())
def test_results_are_finite_without_runtime_warnings(mix):
    theories = ["gdh", "maxwellian"] + (["sm"] if mix.dim == 3 else [])
    for thermostat in ("gaussian", "free-cooling"):
        for r in _strict(evaluate, mix, theories, thermostat=thermostat):
            for field in ("eta", "eta_k", "eta_c", "eta_k_species", "temperature_ratio", "zeta"):
                assert np.all(np.isfinite(getattr(r, field))), (r.theory, field)
            assert float(r.temperature_ratio) > 0


@settings(deadline=None)
@given(mixtures())
def test_temperature_ratio_converges_and_balances(mix):
    chi = _strict(get("chi", default_chi(mix.dim)).chi, mix)
    gamma, iterations = _strict(solve_temperature_ratio, mix, chi)
    assert np.isfinite(gamma) and gamma > 0
    assert 1 <= int(iterations) <= 60
    state = _strict(zeroth_order, mix)
    assert float(state.temperature_ratio) == float(gamma)
    T = state.temperatures
    assert abs(float(mix.x1 * T[0] + (1 - mix.x1) * T[1]) - 1) < 1e-13  # eq. (3.12)
    z1, z2 = _strict(partial_cooling_rates, mix, chi, T)
    # each zeta_i is a sum of terms of both signs: judge the balance on their size
    d = mix.dim
    pref = 4 * math.pi ** ((d - 1) / 2) / (d * math.gamma(d / 2))
    n, m, mu, s, a = mix.densities, mix.masses, mix.mu_ij, mix.sigma_ij, mix.alpha_ij
    size = 0.0
    for i in range(2):
        for j in range(2):
            size += (
                pref
                * n[j]
                * mu[j, i]
                * s[i, j] ** (d - 1)
                * chi[i, j]
                * (1 + a[i, j])
                * math.sqrt(2 * T[i] / m[i] + 2 * T[j] / m[j])
                * (1 + mu[j, i] / 2 * (1 + a[i, j]) * (1 + m[i] * T[j] / (m[j] * T[i])))
            )
    assert abs(float(z1 - z2)) <= 1e-13 * size
    if abs(float(z1)) > 1e-3 * size:
        assert abs(float(z1 - z2)) <= 1e-10 * abs(float(z1))


@settings(deadline=None)
@given(mixtures())
def test_gdh_collisional_part_without_eta_k_is_maxwellian(mix):
    """Eq. (3.15) with eta_i^k = 0 is eq. (3.4) (any alpha, any d)."""
    state = _strict(zeroth_order, mix)
    bare = reduced_viscosity(eta_c_gdh(state, np.zeros(2)), mix)
    (mx,) = _strict(evaluate, mix, ["maxwellian"])
    assert abs(float(bare) / float(mx.eta_c) - 1) < 1e-12


@settings(deadline=None)
@given(identical_species())
def test_identical_species_share_in_proportion(mix):
    """One species in disguise: T1 = T2, eta_i^k = x_i eta_k, and eta* does not depend on x1."""
    (r,) = _strict(evaluate, mix, ["gdh"])
    assert abs(float(r.temperature_ratio) - 1) < 1e-12
    x1 = float(mix.x1)
    scale = abs(float(r.eta_k_species[0])) + abs(float(r.eta_k_species[1])) + abs(float(r.eta_c))
    assert abs(float(r.eta_k_species[0]) - x1 * float(r.eta_k)) <= 1e-10 * scale
    (other,) = _strict(evaluate, attrs.evolve(mix, x1=0.5), ["gdh"])
    assert abs(float(other.eta) - float(r.eta)) <= 1e-10 * scale
