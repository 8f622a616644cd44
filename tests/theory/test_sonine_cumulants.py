"""The sonine theory with the fourth cumulants in its zeroth order (``zeroth_order = 1``): the
distribution ``f_i,M [1 + a_2,i S(x_i^2)]`` in the viscosity's collision integrals, its source and the
collisional transfer, against independent routes: the Maxwellian path at a_2 = 0, the published
one-component first Sonine viscosity with a_2 (dilute, and the dense Enskog form), a temperature
derivative of the Maxwellian integrals, the Mehler formula, the symmetries of the species, and the
elastic limit."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from kinmix import Mixture, evaluate, zeroth_order
from kinmix_plugins import gdh, sonine
from kinmix_plugins import sonine_hcs as sonhcs
from kinmix_plugins import sonine_integrals as si


def quiet(mixture, theories, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return evaluate(mixture, theories, **kw)


def binary(d, alpha=0.7, phi=0.2):
    return Mixture.from_species([(0.3, 2.0, 1.3), (0.7, 1.0, 1.0)], phi=phi, alpha=np.full((2, 2), alpha), dim=d)


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("thermostat", ["gaussian", "free-cooling"])
def test_zero_cumulants_give_the_maxwellian_zeroth_order(d, thermostat):
    """a_2,i = 0 forced through the path with the cumulant corrections equals the Maxwellian path."""
    state = zeroth_order(binary(d), thermostat=thermostat)
    for order in (1, 3):
        plain = sonine.Sonine(order)._evaluate(state)
        forced = sonine.Sonine(order)._evaluate(state, np.zeros(2))
        np.testing.assert_allclose(forced.eta_k_species, plain.eta_k_species, rtol=1e-12, atol=0)
        assert float(forced.eta_c) == pytest.approx(float(plain.eta_c), rel=1e-12)


def one_species(d, alpha, phi, thermostat):
    """Two identical species: the order-1 result with the cumulants, the cumulant and the state."""
    mix = Mixture.from_species([(0.3, 1.7, 0.9), (0.7, 1.7, 0.9)], phi=phi, alpha=np.full((2, 2), alpha), dim=d)
    state = zeroth_order(mix, thermostat=thermostat)
    (r,) = quiet(mix, [sonine.Sonine(1, zeroth_order=1)], thermostat=thermostat)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a2 = float(sonhcs.non_gaussian_state(state).a2[0])
    return r, a2, state


ETA0 = {d: (d + 2) * math.gamma(d / 2) * math.pi ** (1 - d / 2) / 4 for d in (2, 3)}


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("thermostat", ["free-cooling", "gaussian"])
def test_identical_dilute_species_give_the_published_first_sonine_viscosity_with_a2(d, thermostat):
    """Brey, Dufty, Kim and Santos, PRE 58, 4638 (1998); Garzo and Dufty, PRE 59, 5895 (1999):
    eta/eta_0 = 1/(nu_eta* - lambda zeta*), nu_eta* = 3/(4d)(1 - alpha + 2d/3)(1 + alpha)(1 - a_2/32),
    zeta* = (d + 2)/(4d)(1 - alpha^2)(1 + 3 a_2/16) (lambda = 1/2 in free cooling, their HCS)."""
    lam = 0.5 if thermostat == "free-cooling" else 1.0
    for alpha in (0.3, 0.5, 0.8, 0.95):
        r, a2, _ = one_species(d, alpha, 1e-12, thermostat)
        assert abs(a2) > 1e-3
        nu = 3 / (4 * d) * (1 - alpha + 2 * d / 3) * (1 + alpha) * (1 - a2 / 32)
        zeta = (d + 2) / (4 * d) * (1 - alpha**2) * (1 + 3 * a2 / 16)
        assert float(r.eta) / ETA0[d] == pytest.approx(1 / (nu - lam * zeta), rel=1e-10), alpha


@pytest.mark.parametrize("d", [2, 3])
def test_identical_dense_species_give_the_enskog_first_sonine_form_with_a2(d):
    """The dense one-component first Sonine viscosity (Garzo and Dufty 1999, Enskog):
    eta_k* = [1 - 2^(d-2)/(d+2) (1 + alpha)(1 - 3 alpha) phi chi]/(nu_eta* - zeta*/2) with chi in nu_eta* and
    zeta* (the a_2 leaves the collisional source unchanged), and the f^(0) f^(0) part of eta_c
    (GDH's eta_c at eta_k = 0) times 1 - a_2/16."""
    phi = 0.2
    for alpha in (0.4, 0.8):
        r, a2, state = one_species(d, alpha, phi, "free-cooling")
        chi = float(state.chi[0, 0])
        nu = chi * 3 / (4 * d) * (1 - alpha + 2 * d / 3) * (1 + alpha) * (1 - a2 / 32)
        zeta = chi * (d + 2) / (4 * d) * (1 - alpha**2) * (1 + 3 * a2 / 16)
        source = 1 - 2 ** (d - 2) / (d + 2) * (1 + alpha) * (1 - 3 * alpha) * phi * chi
        assert float(r.eta_k) / ETA0[d] == pytest.approx(source / (nu - zeta / 2), rel=1e-12), alpha
        # eta_c in physical units at T = 1 (identical species keep T_i = 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            shifted, moved = sonine.cumulant_state(state)
            parts = sonine.Sonine(1)._evaluate(shifted, moved.a2)
        bulk = gdh.eta_c_gdh(shifted, np.zeros(2))
        expected = gdh.eta_c_gdh(shifted, np.asarray(parts.eta_k_species)) - a2 / 16 * bulk
        assert float(parts.eta_c) == pytest.approx(float(expected), rel=1e-12), alpha
        assert float(parts.eta_c) / float(np.sum(parts.eta_k_species)) == pytest.approx(
            float(r.eta_c) / float(r.eta_k), rel=1e-12
        )


@pytest.mark.parametrize("d", [2, 3])
def test_the_mean_relative_speed_weight_is_mehlers(d):
    """<S(x_i^2) |g|> / <|g|> = -s^4/8 (the factor of the f^(0) f^(0) term of eta_c) by the exact rule,
    whose kernel Theta(sigma.g)(sigma.g) integrates to a multiple of |g|."""
    w, G, g = si.rule(d, 8)
    for c in (0.3, 0.6, 0.9):
        s = math.sqrt(1 - c * c)
        xi, xj = c * G + s * g, s * G - c * g
        ratio_i = np.sum(w * si.scalar_sonine(np.sum(xi * xi, axis=1), d)) / np.sum(w)
        ratio_j = np.sum(w * si.scalar_sonine(np.sum(xj * xj, axis=1), d)) / np.sum(w)
        assert ratio_i == pytest.approx(-(s**4) / 8, rel=1e-12)
        assert ratio_j == pytest.approx(-(c**4) / 8, rel=1e-12)


@pytest.mark.parametrize("d", [2, 3])
def test_the_partner_weight_is_a_temperature_derivative_of_the_maxwellian_integrals(d):
    """``S(x_j^2) f_j,M = (1/2) d^2/dt^2 f_j,M(T_j (1 - t))`` at ``t = 0`` (the Laguerre generating
    function), so ``self_a`` and ``source_j`` are second derivatives in the partner's temperature of the
    Maxwellian integrals with their prefactors (the tables; five-point differences)."""
    order, mi, mj, Ti, alpha = 3, 1.3, 0.6, 1.2, 0.7

    def physical(Tj):
        ai, aj = mi / (2 * Ti), mj / (2 * Tj)
        c, s, B = math.sqrt(ai / (ai + aj)), math.sqrt(aj / (ai + aj)), ai * aj / (ai + aj)
        kappa = mj / (mi + mj) * (1 + alpha) / s
        self_, _, source = si.pair_integrals(c, kappa, order, d)
        return self_ / math.sqrt(B), source * math.sqrt(aj) / math.sqrt(B), (c, kappa, B, aj)

    Tj, h = 0.8, 2e-2
    values = [physical(Tj * (1 - k * h)) for k in (-2, -1, 0, 1, 2)]
    c, kappa, B, aj = values[2][2]
    weights = np.array([-1, 16, -30, 16, -1]) / (12 * h * h) / 2
    self_fd = sum(wt * v[0] for wt, v in zip(weights, values)) * math.sqrt(B)
    source_fd = sum(wt * v[1] for wt, v in zip(weights, values)) * math.sqrt(B) / math.sqrt(aj)
    self_a, _, _, source_j = si.weighted_pair_integrals(c, kappa, order, d)
    scale = np.max(np.abs(self_a))
    np.testing.assert_allclose(self_a, self_fd, rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(source_j, source_fd, rtol=0, atol=1e-5 * np.max(np.abs(source_j)))


def physical(mixture, order=2):
    """``(eta_k_species, eta_c)`` in physical units at ``T = 1`` (the reduced ones depend on the labels)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        shifted, moved = sonine.cumulant_state(zeroth_order(mixture))
        out = sonine.Sonine(order, zeroth_order=1)._evaluate(shifted, moved.a2)
    return np.asarray(out.eta_k_species), float(out.eta_c)


@pytest.mark.parametrize("d", [2, 3])
def test_relabelled_species_with_the_cumulants_give_the_same_viscosity(d):
    species = [(0.2, 3.0, 1.4), (0.5, 0.7, 0.6), (0.3, 1.5, 1.0)]
    alpha = np.array([[0.7, 0.8, 0.6], [0.8, 0.9, 0.75], [0.6, 0.75, 0.85]])
    order = [2, 0, 1]
    a = Mixture.from_species(species, phi=0.2, alpha=alpha, dim=d)
    b = Mixture.from_species([species[k] for k in order], phi=0.2, alpha=alpha[np.ix_(order, order)], dim=d)
    (ka, ca), (kb, cb) = physical(a), physical(b)
    assert cb == pytest.approx(ca, rel=1e-10)
    assert kb.tolist() == pytest.approx(ka[order].tolist(), rel=1e-10)


@pytest.mark.parametrize("d", [2, 3])
def test_a_species_split_in_two_with_the_cumulants_gives_the_same_viscosity(d):
    alpha = np.array([[0.8, 0.7], [0.7, 0.9]])
    two = Mixture.from_species([(0.35, 4.0, 1.6), (0.65, 1.0, 1.0)], phi=0.15, alpha=alpha, dim=d)
    split = Mixture.from_species(
        [(0.1, 4.0, 1.6), (0.25, 4.0, 1.6), (0.65, 1.0, 1.0)],
        phi=0.15,
        alpha=np.array([[0.8, 0.8, 0.7], [0.8, 0.8, 0.7], [0.7, 0.7, 0.9]]),
        dim=d,
    )
    (kb, cb), (ks, cs) = physical(two), physical(split)
    assert cs == pytest.approx(cb, rel=1e-10)
    assert [ks[0] + ks[1], ks[2]] == pytest.approx(kb.tolist(), rel=1e-10)


@pytest.mark.parametrize("d", [2, 3])
def test_elastic_collisions_give_zero_cumulants_and_the_elastic_values(d):
    mix = binary(d, alpha=1.0)
    (r0,) = quiet(mix, [sonine.Sonine(3)])
    (r1,) = quiet(mix, [sonine.Sonine(3, zeroth_order=1)])
    assert np.all(sonhcs.non_gaussian_state(zeroth_order(mix)).a2 == 0)
    for field in ("eta", "eta_k", "eta_c", "temperature_ratio"):
        assert float(getattr(r1, field)) == pytest.approx(float(getattr(r0, field)), rel=1e-12), field


@pytest.mark.parametrize("d", [2, 3])
def test_the_series_route_equals_the_direct_quadrature(d):
    """The weighted integrals from the Maxwellian tables (t^2 coefficients by series arithmetic) against the
    direct quadrature of degree 4 N + 4, on unequal masses and temperatures (and one equal pair)."""
    order = 4
    mi, mj = np.array([1.3, 0.4, 1.0, 20.0]), np.array([0.6, 5.0, 1.0, 1.0])
    Ti, Tj = np.array([1.2, 0.3, 1.0, 3.0]), np.array([0.8, 2.0, 1.0, 0.5])
    alpha = np.array([0.7, 0.5, 0.9, 0.3])
    fast = sonine.cumulant_integrals(mi, mj, Ti, Tj, alpha, order, d)
    ai, aj = mi / (2 * Ti), mj / (2 * Tj)
    c, s = np.sqrt(ai / (ai + aj)), np.sqrt(aj / (ai + aj))
    slow = sonine.quadrature_cumulant_integrals(c, mj / (mi + mj) * (1 + alpha) / s, order, d)
    for f, r in zip(fast, slow):
        np.testing.assert_allclose(f, r, rtol=0, atol=1e-10 * np.max(np.abs(r)))


def test_the_diagnostics_follow_the_zeroth_order():
    """With zeroth_order = 1 the order-to-order change is that of its own viscosity (the one evaluate warns
    about) and max |a2| that of the cumulants it uses."""
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=2, diameter_ratio=0.5, phi=0.2, alpha=0.5)
    state = zeroth_order(mix)
    change, a2max = sonine.Sonine(5, zeroth_order=1).diagnostics(state)
    (r4,), (r5,) = (quiet(mix, [sonine.Sonine(N, zeroth_order=1)]) for N in (4, 5))
    assert float(change.values) == pytest.approx(abs(float(r5.eta) / float(r4.eta) - 1), rel=1e-10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a2 = sonhcs.non_gaussian_state(state).a2
    assert float(a2max.values) == pytest.approx(float(np.max(np.abs(a2))), rel=1e-12)
