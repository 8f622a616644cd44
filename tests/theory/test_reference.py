"""The vectorised kinmix against the slow scalar reference, point by point.

About 200 random mixtures per case (one array call of kinmix each): unequal
sizes and masses (so sigma_12 != 1 and m_12 != 1/2), three independent
restitution coefficients, d = 2 and 3, both thermostats, every theory.
"""

import warnings

import numpy as np
import pytest

from kinmix import Mixture, evaluate, zeroth_order
from kinmix.theory.pressure import pressure_parts

from . import reference as ref

N = 200
RTOL = 1e-9

THERMOSTATS = {"gaussian": 1.0, "free-cooling": 0.5}


def random_mixtures(dim, seed):
    """N random mixtures as (list of reference Params, one array-valued kinmix Mixture)."""
    rng = np.random.default_rng(seed)
    x1 = rng.uniform(0.02, 0.98, N)
    m1 = 10 ** rng.uniform(-2, 2, N)
    m2 = 10 ** rng.uniform(-1, 1, N)
    s1 = 10 ** rng.uniform(-1, 1, N)
    s2 = 10 ** rng.uniform(-0.5, 0.5, N)
    phi = rng.uniform(1e-3, 0.45 if dim == 3 else 0.65, N)  # below freezing
    a11, a22, a12 = rng.uniform(0.05, 1.0, (3, N))
    params = [
        ref.Params(
            x1=x1[k],
            m1=m1[k],
            m2=m2[k],
            sigma1=s1[k],
            sigma2=s2[k],
            phi=phi[k],
            alpha11=a11[k],
            alpha22=a22[k],
            alpha12=a12[k],
            dim=dim,
        )
        for k in range(N)
    ]
    mix = Mixture(x1=x1, m1=m1, m2=m2, sigma1=s1, sigma2=s2, phi=phi, alpha11=a11, alpha22=a22, alpha12=a12, dim=dim)
    return params, mix


@pytest.fixture(scope="module", params=[(d, t) for d in (2, 3) for t in THERMOSTATS], ids=lambda p: f"d{p[0]}-{p[1]}")
def case(request):
    dim, thermostat = request.param
    params, mix = random_mixtures(dim, seed=10 * dim + len(thermostat))
    theories = ["gdh", "maxwellian"] + (["sm"] if dim == 3 else [])
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        results = {r.theory: r for r in evaluate(mix, theories, thermostat=thermostat)}
        state = zeroth_order(mix, thermostat=thermostat)
    expected = [ref.evaluate(p, lam=THERMOSTATS[thermostat]) for p in params]
    return dim, thermostat, mix, state, results, expected


def test_sigma12_and_m12_are_not_one(case):
    _, _, mix, *_ = case
    assert np.mean(np.abs(mix.sigma_ij[0, 1] - 1) > 0.05) > 0.9
    assert np.mean(np.abs(mix.reduced_mass_ij[0, 1] - 0.5) > 0.05) > 0.9


def test_contact_values(case):
    _, _, _, state, _, expected = case
    want = np.array([e["chi"] for e in expected])  # (N, 2, 2)
    np.testing.assert_allclose(np.moveaxis(state.chi, -1, 0), want, rtol=RTOL)


def test_temperature_ratio_and_cooling_rate(case):
    _, _, _, state, results, expected = case
    np.testing.assert_allclose(state.temperature_ratio, [e["gamma"] for e in expected], rtol=RTOL)
    np.testing.assert_allclose(state.temperatures.T, [e["temperatures"] for e in expected], rtol=RTOL)
    np.testing.assert_allclose(results["gdh"].zeta, [e["zeta"] for e in expected], rtol=RTOL)
    assert np.ptp(state.temperature_ratio) > 0.1  # the mixtures really are non-equipartitioned


@pytest.mark.parametrize("field", ["eta", "eta_k", "eta_c"])
def test_gdh(case, field):
    _, _, _, _, results, expected = case
    np.testing.assert_allclose(getattr(results["gdh"], field), [e["gdh"][field] for e in expected], rtol=RTOL)


def test_gdh_species(case):
    _, _, _, _, results, expected = case
    np.testing.assert_allclose(results["gdh"].eta_k_species.T, [e["eta_k_species"] for e in expected], rtol=RTOL)


def test_collisional_theories(case):
    """SM (eq. 3.3, d=3 only) and Maxwellian (eq. 3.4): eta = eta_c, eta_k = 0."""
    dim, _, _, _, results, expected = case
    assert ("sm" in results) == (dim == 3)
    for theory in ("sm", "maxwellian"):
        if theory not in results:
            continue
        r = results[theory]
        np.testing.assert_allclose(r.eta_c, [e[theory]["eta_c"] for e in expected], rtol=RTOL)
        np.testing.assert_allclose(r.eta, r.eta_c, rtol=0)
        assert np.all(r.eta_k == 0) and np.all(r.eta_k_species == 0)
        np.testing.assert_allclose(r.temperature_ratio, results["gdh"].temperature_ratio, rtol=0)


def test_pressure(case):
    _, _, _, state, _, expected = case
    kinetic, collisional = pressure_parts(state)
    np.testing.assert_allclose(kinetic, [e["pressure"][0] for e in expected], rtol=RTOL)
    np.testing.assert_allclose(collisional, [e["pressure"][1] for e in expected], rtol=RTOL)


def test_scalar_call_equals_array_element(case):
    """A single mixture (scalar fields) gives the same numbers as its slot in the array call."""
    dim, thermostat, mix, _, results, _ = case
    k = 17
    single = Mixture(**{f: float(np.ravel(getattr(mix, f))[k]) for f in mix.parameter_names()}, dim=dim)
    r = evaluate(single, ["gdh"], thermostat=thermostat)[0]
    assert np.ndim(r.eta) == 0 and np.shape(r.eta_k_species) == (2,)
    np.testing.assert_allclose(r.eta, results["gdh"].eta[k], rtol=1e-12)
    np.testing.assert_allclose(r.eta_k_species, results["gdh"].eta_k_species[:, k], rtol=1e-12)
