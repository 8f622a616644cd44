"""Known limits: elastic collisions, one species in disguise, the dilute gas.

Every mixture here has sigma_12 != 1 and m_12 != 1/2, so that a missing factor
of sigma_12 or of a mass cannot hide behind a unit value.
"""

import math
import warnings

import numpy as np
import pytest

from kinmix import Mixture, evaluate, zeroth_order
from kinmix.theory.units import reduced_viscosity
from kinmix_plugins.gdh import eta_c_gdh

from . import reference as ref

# unequal mixtures (x1, m1, m2, sigma1, sigma2)
UNEQUAL = [
    (0.5, 4.0, 1.0, 2.0, 1.0),
    (0.2, 0.3, 2.5, 0.7, 1.9),
    (0.85, 37.0, 1.3, 0.4, 1.1),
    (0.35, 1.7, 0.02, 3.5, 0.8),
]


def _mixture(spec, phi, alpha, dim, **alphas):
    x1, m1, m2, s1, s2 = spec
    coefficients = {"alpha11": alpha, "alpha22": alpha, "alpha12": alpha, **alphas}
    return Mixture(x1=x1, m1=m1, m2=m2, sigma1=s1, sigma2=s2, phi=phi, dim=dim, **coefficients)


# ------------------------------------------------------------------ elastic
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("spec", UNEQUAL)
def test_elastic_equipartition(spec, dim):
    """alpha_ij = 1: T1 = T2 = T and zeta = 0 (sec. IV, after eq. 3.12)."""
    mix = _mixture(spec, phi=0.3, alpha=1.0, dim=dim)
    state = zeroth_order(mix)
    assert abs(float(state.temperature_ratio) - 1) < 1e-12
    np.testing.assert_allclose(state.temperatures, [1.0, 1.0], rtol=1e-12)
    r = evaluate(mix, ["gdh"])[0]
    assert abs(float(r.zeta)) < 1e-12


@pytest.mark.parametrize("spec", UNEQUAL)
def test_elastic_sm_equals_maxwellian_d3(spec):
    """Sec. III: for alpha = 1, eqs. (3.3) and (3.4) agree when d = 3 ..."""
    mix = _mixture(spec, phi=0.25, alpha=1.0, dim=3)
    sm, mx = evaluate(mix, ["sm", "maxwellian"])
    np.testing.assert_allclose(sm.eta_c, mx.eta_c, rtol=1e-12)


@pytest.mark.parametrize("spec", UNEQUAL)
def test_inelastic_sm_differs_from_maxwellian(spec):
    """... but not for alpha < 1 with T1 != T2 (so the test above can fail)."""
    mix = _mixture(spec, phi=0.25, alpha=0.6, dim=3)
    sm, mx = evaluate(mix, ["sm", "maxwellian"])
    assert abs(float(sm.eta_c / mx.eta_c) - 1) > 1e-4


@pytest.mark.parametrize("spec", UNEQUAL)
def test_elastic_gdh_without_kinetic_part_equals_sm(spec):
    """Sec. IV, last paragraph: at alpha = 1, eq. (3.15) with eta_i^k = 0 is eq. (3.3)."""
    mix = _mixture(spec, phi=0.25, alpha=1.0, dim=3)
    state = zeroth_order(mix)
    gdh_c0 = reduced_viscosity(eta_c_gdh(state, np.zeros((2,) + mix.shape)), mix)
    sm, gdh = evaluate(mix, ["sm", "gdh"])
    np.testing.assert_allclose(gdh_c0, sm.eta_c, rtol=1e-12)
    assert float(gdh.eta_c) > 1.05 * float(sm.eta_c)  # the kinetic coefficients do matter


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("alpha", [0.3, 0.8, 1.0])
def test_gdh_without_kinetic_part_equals_maxwellian(dim, alpha):
    """Eq. (3.15) with eta_i^k = 0 is eq. (3.4) term by term, for any alpha and d."""
    mix = _mixture(UNEQUAL[1], phi=0.2, alpha=alpha, dim=dim, alpha11=0.9 * alpha)
    state = zeroth_order(mix)
    gdh_c0 = reduced_viscosity(eta_c_gdh(state, np.zeros((2,) + mix.shape)), mix)
    (mx,) = evaluate(mix, ["maxwellian"])
    np.testing.assert_allclose(gdh_c0, mx.eta_c, rtol=1e-12)


# ------------------------------------------------------------ one species
def _identical(x1, m, sigma, phi, alpha, dim):
    return Mixture(
        x1=x1, m1=m, m2=m, sigma1=sigma, sigma2=sigma, phi=phi, alpha11=alpha, alpha22=alpha, alpha12=alpha, dim=dim
    )


def carnahan_starling(phi):
    return (1 - phi / 2) / (1 - phi) ** 3


def henderson(phi):
    return (1 - 7 * phi / 16) / (1 - phi) ** 2


IDENTICAL = [(0.3, 2.5, 1.7), (0.5, 0.04, 0.3), (0.9, 13.0, 4.2)]  # (x1, m, sigma): m != 1, sigma != 1
ALPHAS = [0.05, 0.3, 0.5, 0.8, 0.95, 1.0]
PHIS = np.array([1e-4, 0.05, 0.2, 0.4])


@pytest.mark.parametrize("x1,m,sigma", IDENTICAL)
def test_single_species_sm_ratio_eq_6_2(x1, m, sigma):
    """Eq. (6.2): eta_c^SM(alpha)/eta_c^SM(1) = (1 + alpha)/2."""
    for alpha in ALPHAS:
        (inel,) = evaluate(_identical(x1, m, sigma, PHIS, alpha, 3), ["sm"])
        (elas,) = evaluate(_identical(x1, m, sigma, PHIS, 1.0, 3), ["sm"])
        np.testing.assert_allclose(inel.eta_c / elas.eta_c, (1 + alpha) / 2, rtol=1e-12)


@pytest.mark.parametrize("x1,m,sigma", IDENTICAL)
def test_single_species_gdh_ratio_eq_6_3_to_6_6(x1, m, sigma):
    """Eqs. (6.3)-(6.6), d = 3, Gaussian thermostat."""
    phi = PHIS
    chi = carnahan_starling(phi)
    C = 5 * math.pi / (96 * phi * chi) * (1 + 8 / 5 * phi * chi)
    (elas,) = evaluate(_identical(x1, m, sigma, phi, 1.0, 3), ["gdh"])
    for alpha in ALPHAS:
        (inel,) = evaluate(_identical(x1, m, sigma, phi, alpha, 3), ["gdh"])
        B = (
            5
            * math.pi
            / (16 * phi * chi)
            * (1 - 2 / 5 * (1 + alpha) * (1 - 3 * alpha) * phi * chi)
            / ((1 + alpha) * (2 + alpha))
        )
        A = (1 + B) / (1 + C)
        np.testing.assert_allclose(inel.eta_c / elas.eta_c, (1 + alpha) / 2 * A, rtol=1e-12)


@pytest.mark.parametrize("thermostat,lam", [("gaussian", 1.0), ("free-cooling", 0.5)])
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("x1,m,sigma", IDENTICAL)
def test_single_species_eta_k(x1, m, sigma, dim, thermostat, lam):
    """Identical species: eta_k = nT [1 - 2^(d-2)/(d+2) (1+a)(1-3a) phi chi] / (nu_eta - lambda zeta)."""
    phi = PHIS if dim == 3 else 1.5 * PHIS
    chi_fn = carnahan_starling if dim == 3 else henderson
    for alpha in ALPHAS:
        mix = _identical(x1, m, sigma, phi, alpha, dim)
        (r,) = evaluate(mix, ["gdh"], thermostat=thermostat)
        for k, ph in enumerate(phi):
            p = ref.Params(
                x1=x1,
                m1=m,
                m2=m,
                sigma1=sigma,
                sigma2=sigma,
                phi=ph,
                alpha11=alpha,
                alpha22=alpha,
                alpha12=alpha,
                dim=dim,
            )
            n = ref.total_density(p)
            eta_phys = ref.single_species_eta_k(dim, n, sigma, m, alpha, chi_fn(ph), lam=lam)
            assert float(r.eta_k[k]) == pytest.approx(ref.reduced(p, eta_phys), rel=1e-12)
            # the species share it in proportion to their mole fractions
            np.testing.assert_allclose(r.eta_k_species[:, k], [x1 * r.eta_k[k], (1 - x1) * r.eta_k[k]], rtol=1e-11)


@pytest.mark.parametrize("dim", [2, 3])
def test_single_species_pair_correlation(dim):
    """One species in disguise: chi_ij is Carnahan-Starling (d=3) / Henderson (d=2) for every pair."""
    phi = np.array([1e-3, 0.1, 0.3, 0.45])
    state = zeroth_order(_identical(0.27, 3.0, 2.3, phi, 0.7, dim))
    expected = carnahan_starling(phi) if dim == 3 else henderson(phi)
    for i in range(2):
        for j in range(2):
            np.testing.assert_allclose(state.chi[i, j], expected, rtol=1e-13)


# ------------------------------------------------------- dilute, elastic
CC_MIXTURES = [
    (0.5, 4.0, 2.0, 3.0, 1.5),
    (0.2, 0.2, 2.0, 4.5, 1.5),
    (0.9, 100.0, 2.0, 0.45, 1.5),
    (0.3, 2.0, 2.0, 2.55, 1.5),
    (0.6, 0.03, 0.7, 0.2, 0.9),
]


@pytest.mark.parametrize("x1,m1,m2,s1,s2", CC_MIXTURES)
def test_dilute_elastic_mixture_is_chapman_cowling(x1, m1, m2, s1, s2):
    """alpha = 1, phi = 1e-9: eta_k^GDH is the first Chapman-Cowling approximation (HCB 8.2-22)."""
    mix = Mixture(x1=x1, m1=m1, m2=m2, sigma1=s1, sigma2=s2, phi=1e-9, alpha11=1, alpha22=1, alpha12=1)
    (r,) = evaluate(mix, ["gdh"])
    eta_k = float(r.eta_k / reduced_viscosity(1.0, mix))  # back to physical units (T = 1)
    expected = ref.chapman_cowling_dilute(x1, m1, m2, s1, s2)
    assert eta_k == pytest.approx(expected, rel=1e-6)
    assert float(r.eta_c / r.eta_k) < 1e-7


def test_chapman_cowling_reference_reduces_to_one_species():
    """The Chapman-Cowling formula itself: equal species give 5/(16 sigma^2) sqrt(m T/pi)."""
    for x1 in (0.1, 0.5, 0.8):
        assert ref.chapman_cowling_dilute(x1, 3.0, 3.0, 1.7, 1.7) == pytest.approx(
            5 / (16 * 1.7**2) * math.sqrt(3.0 / math.pi), rel=1e-13
        )


# ------------------------------------------------------------------ dilute
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("alpha", [0.5, 1.0])
def test_dilute_limit(dim, alpha):
    """phi -> 0: chi_ij -> 1 (chi - 1 ~ phi), eta_c/eta_k -> 0 like phi, eta_k* finite."""
    phi = np.array([1e-3, 1e-4, 1e-5, 1e-6, 1e-7])
    mix = _mixture(UNEQUAL[0], phi=phi, alpha=alpha, dim=dim, alpha11=0.9 * alpha)
    state = zeroth_order(mix)
    excess = (state.chi - 1) / phi  # (2, 2, n)
    assert np.all(excess > 0)
    np.testing.assert_allclose(excess[..., -1], excess[..., -2], rtol=1e-5)  # chi - 1 = c phi + O(phi^2)
    assert np.all(np.abs(state.chi[..., -1] - 1) < 1e-5)

    (r,) = evaluate(mix, ["gdh"])
    ratio = r.eta_c / r.eta_k
    assert np.all(np.diff(ratio) < 0)
    np.testing.assert_allclose(ratio[1:] / phi[1:], ratio[-1] / phi[-1], rtol=2e-3)
    np.testing.assert_allclose(r.eta_k[-1], r.eta_k[-2], rtol=1e-5)
    assert np.all(r.eta_k > 0.1)


def test_free_cooling_and_gaussian_agree_when_elastic():
    """With zeta = 0 the thermostat cannot matter."""
    mix = _mixture(UNEQUAL[2], phi=0.2, alpha=1.0, dim=3)
    (g,) = evaluate(mix, ["gdh"], thermostat="gaussian")
    (f,) = evaluate(mix, ["gdh"], thermostat="free-cooling")
    np.testing.assert_allclose(g.eta, f.eta, rtol=1e-10)


def test_no_numpy_warnings_in_limits():
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        for dim in (2, 3):
            evaluate(_mixture(UNEQUAL[3], phi=np.array([1e-9, 0.3]), alpha=1.0, dim=dim), ["gdh", "maxwellian"])
