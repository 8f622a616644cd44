"""The Sonine theory (N Sonine terms per species) against independent routes: GDH's closed forms at
N = 1, the exact elastic Enskog reference order by order, the one-component gas, the symmetries of
the species, and the quadrature's exactness on Gaussian moments.  Unequal masses and sizes throughout."""

from __future__ import annotations

import json
import math
import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest

from kinmix import Mixture, ParameterError, PointsWarning, evaluate, zeroth_order
from kinmix.theory.cooling import partial_cooling_rates
from kinmix_plugins import gdh, sonine
from kinmix_plugins import sonine_hcs as sonhcs
from kinmix_plugins import sonine_integrals as si
from support import random_species_mixtures

REFERENCE = json.loads((Path(__file__).parents[1] / "data" / "enskog_reference.json").read_text())
#: the same for hard disks (benchmarks/exact_enskog/make_reference_d2.py: an independent route, which
#: reproduces the d = 3 reference to 4e-15 with the same code)
REFERENCE_D2 = json.loads((Path(__file__).parents[1] / "data" / "enskog_reference_d2.json").read_text())


def quiet(mixture, theories, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return evaluate(mixture, theories, **kw)


def close(a, b, rel):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)) <= rel


# ------------------------------------------------------------------ the quadrature
@pytest.mark.parametrize("d", [2, 3])
def test_the_rule_integrates_gaussian_moments_exactly(d):
    """int dG dg exp(-G^2-g^2) int dsigma Theta(u) u F for F = u^k G^2l g^2: closed forms
    (the sphere's area times one-dimensional Gaussian moments)."""
    area = 2 * math.pi ** (d / 2) / math.gamma(d / 2)
    w, G, g = si.rule(d, 12)
    u = g[:, -1]
    for k in range(0, 9):
        for l in range(0, 3):
            F = u**k * np.sum(G**2, axis=1) ** l * np.sum(g[:, :-1] ** 2, axis=1)
            # int_0^inf u^(k+1) e^(-u^2) = Gamma((k+2)/2)/2; <|G|^2l> = Gamma(d/2 + l)/Gamma(d/2) pi^(d/2)
            exact = (
                area
                * math.gamma((k + 2) / 2)
                / 2
                * math.pi ** (d / 2)
                * math.gamma(d / 2 + l)
                / math.gamma(d / 2)
                * (d - 1)
                / 2
                * math.pi ** ((d - 1) / 2)
            )
            if k + 2 * l + 2 <= 12:
                assert np.sum(w * F) == pytest.approx(exact, rel=1e-13), (k, l)


@pytest.mark.parametrize("d", [2, 3])
def test_the_tables_equal_the_direct_quadrature(d):
    rng = np.random.default_rng(5)
    c, kappa = rng.uniform(0.02, 0.99, 4), rng.uniform(0.1, 3.0, 4)
    for order in (1, 2, 3):
        tab = sonine.tabulated_integrals(c, kappa, order, d)
        direct = sonine.quadrature_integrals(c, kappa, order, d)
        for a, b in zip(tab, direct):
            assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))


def test_the_shipped_tables_are_those_the_builder_makes_at_low_order():
    """Sliced to order 2, the shipped order-6 tables equal a fresh build at order 2, and their
    higher harmonics vanish there (the quadrature is exact at both degrees)."""
    for d in (2, 3):
        shipped = si.tables(si.TABLE_ORDER, d)
        assert shipped[0].shape[2] == si.TABLE_ORDER
        for a, b in zip(shipped, si.build_tables(2, d)):
            H, K = b.shape[:2]
            low = (slice(None), slice(0, K)) + tuple(slice(0, 2) for _ in b.shape[2:])
            scale = np.max(np.abs(b))
            assert np.max(np.abs(a[low][:H] - b)) <= 1e-13 * scale
            assert np.max(np.abs(a[low][H:])) <= 1e-13 * scale


def test_the_table_block_drops_only_harmonics_that_vanish():
    """Order ``N`` reads the harmonics up to ``4 N`` of the shipped tables (its integrals have degree
    ``<= 4 N`` in ``(c, s)``): those left out are rounding (< 1e-14 of the block), and the evaluation
    from the shipped tables equals the one from a fresh build at order 2 (which has no higher harmonics)."""
    for d in (2, 3):
        shipped = si.tables(si.TABLE_ORDER, d)
        for N in range(1, si.TABLE_ORDER + 1):
            for t in shipped:
                block = si.table_block(t, N)
                assert block.shape == (8 * N + 1, 2 * N + 1) + (N,) * (t.ndim - 2)
                rest = t[8 * N + 1 :, : 2 * N + 1][(slice(None), slice(None)) + (slice(0, N),) * (t.ndim - 2)]
                assert rest.size == 0 or np.max(np.abs(rest)) <= 1e-14 * np.max(np.abs(block))
        rng = np.random.default_rng(11)
        c, kappa = rng.uniform(0.02, 0.99, 6), rng.uniform(0.1, 3.0, 6)
        fresh = si.build_tables(2, d)
        for a, b in zip(si.evaluate_tables(shipped, c, kappa, 2), si.evaluate_tables(fresh, c, kappa, 2)):
            assert np.max(np.abs(a - b)) <= 1e-13 * np.max(np.abs(b))


def test_real_fourier_recovers_a_trigonometric_polynomial():
    """The coefficients of ``(1, cos phi, sin phi, ..., cos D phi, sin D phi)`` from ``2 D + 1`` samples."""
    D = 5
    coef = np.random.default_rng(2).normal(size=(2 * D + 1, 3))
    phi = 2 * math.pi * np.arange(2 * D + 1) / (2 * D + 1)
    samples = si.harmonics(phi, D).T @ coef
    np.testing.assert_allclose(si.real_fourier(samples), coef, rtol=0, atol=1e-14 * np.max(np.abs(coef)))


def test_the_pair_set_up_is_that_of_the_reduced_variables():
    """``c^2 + s^2 = 1`` with ``s = mu_ji (1 + alpha)/kappa``, ``B = a_i a_j/(a_i + a_j)``, and the flat
    inputs are the mixture's arrays broadcast to its shape (a scalar mass ratio with array ``phi``)."""
    m_i, m_j, T_i, T_j, alpha = 2.0, 0.5, 1.3, 0.8, 0.7
    c, kappa, B, a_j = si.pair_parameters(m_i, m_j, T_i, T_j, m_j / (m_i + m_j), alpha)
    s = m_j / (m_i + m_j) * (1 + alpha) / kappa
    a_i = m_i / (2 * T_i)
    assert c**2 + s**2 == pytest.approx(1, rel=1e-15) and a_j == m_j / (2 * T_j)
    assert B == pytest.approx(a_i * a_j / (a_i + a_j), rel=1e-15) and c**2 == pytest.approx(a_i / (a_i + a_j))
    mix = Mixture.from_ratios(x1=0.3, mass_ratio=2.0, diameter_ratio=1.5, phi=np.array([[0.1, 0.2, 0.3]]), alpha=0.8)
    state = zeroth_order(mix)
    n, m, sig, T, chi, alph = si.flat_inputs(mix, state.chi, state.temperatures)
    assert n.shape == m.shape == T.shape == (2, 3) and chi.shape == alph.shape == (2, 2, 3)
    np.testing.assert_array_equal(n, np.asarray(mix.densities).reshape(2, 3))
    np.testing.assert_array_equal(m, np.broadcast_to(np.asarray(mix.masses).reshape(2, -1), (2, 3)))


# ------------------------------------------------------------------ N = 1 is GDH
@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("s", [2, 3, 5])
@pytest.mark.parametrize("thermostat", ["gaussian", "free-cooling"])
def test_order_one_is_gdh(d, s, thermostat):
    mix = random_species_mixtures(12, s, seed=100 * s + d, dim=d, phi=(1e-3, 0.3))
    ours, theirs = quiet(mix, [sonine.Sonine(1), "gdh"], thermostat=thermostat)
    for field in ("eta", "eta_k", "eta_c"):
        assert close(getattr(ours, field), getattr(theirs, field), 1e-12), field
    assert close(ours.eta_k_species, theirs.eta_k_species, 1e-11)


# ------------------------------------------------------------------ alpha = 1: the exact Enskog reference
@pytest.mark.parametrize("entry", REFERENCE["mixtures"], ids=lambda e: e["name"])
def test_elastic_orders_equal_the_exact_enskog_reference(entry):
    mix = Mixture.from_ratios(
        x1=entry["x1"],
        mass_ratio=entry["mass_ratio"],
        diameter_ratio=entry["diameter_ratio"],
        phi=entry["phi"],
        alpha=1.0,
    )
    for N in range(1, si.TABLE_ORDER + 1):
        (r,) = quiet(mix, [sonine.Sonine(N)], chi="grundke-henderson")
        ref = entry["orders"][str(N)]
        for field in ("eta", "eta_k", "eta_c"):
            assert float(getattr(r, field)) == pytest.approx(ref[field], rel=1e-10), (N, field)
        assert np.asarray(r.eta_k_species).tolist() == pytest.approx(ref["eta_k_species"], rel=1e-10)


@pytest.mark.parametrize("entry", REFERENCE_D2["mixtures"], ids=lambda e: e["name"])
def test_elastic_disks_equal_the_exact_enskog_reference_order_by_order(entry):
    mix = Mixture.from_ratios(
        x1=entry["x1"],
        mass_ratio=entry["mass_ratio"],
        diameter_ratio=entry["diameter_ratio"],
        phi=entry["phi"],
        alpha=1.0,
        dim=2,
    )
    assert entry["dim"] == 2 and entry["sonine_order"] >= si.TABLE_ORDER
    for N in range(1, si.TABLE_ORDER + 1):
        (r,) = quiet(mix, [sonine.Sonine(N)], chi="jenkins-mancini")
        ref = entry["orders"][str(N)]
        for field in ("eta", "eta_k", "eta_c"):
            assert float(getattr(r, field)) == pytest.approx(ref[field], rel=1e-10), (N, field)
        assert np.asarray(r.eta_k_species).tolist() == pytest.approx(ref["eta_k_species"], rel=1e-10)


def test_the_disk_reference_route_reproduces_the_sphere_reference():
    """The route that made the d = 2 reference, run at d = 3, agrees with the d = 3 one (pykingas'
    brackets in exact arithmetic), as its checks record; and N = 1 is GDH there."""
    assert REFERENCE_D2["checks"]["d3_max_rel_diff_vs_enskog_reference_json"] < 1e-13
    assert REFERENCE_D2["checks"]["d3_orders_checked"] >= 4
    for entry in REFERENCE_D2["mixtures"]:
        assert max(abs(v) for v in entry["checks"]["N1_rel_diff_gdh"].values()) < 1e-13


def dilute_factors(d, orders):
    """``f_N = eta_N / eta_1`` of the dilute elastic one-component gas (two identical species)."""
    mix = Mixture.from_ratios(x1=0.4, mass_ratio=1.0, diameter_ratio=1.0, phi=1e-9, alpha=1.0, dim=d)
    first = quiet(mix, ["gdh"])[0].eta
    return [float(quiet(mix, [sonine.Sonine(N)])[0].eta / first) for N in orders]


def test_dilute_hard_spheres_give_the_known_sonine_factors():
    """f_2 = 205/202 (Chapman-Cowling), f_N -> 1.016034 (Pekeris-Alterman)."""
    f2, f6 = dilute_factors(3, (2, 6))
    assert f2 == pytest.approx(205 / 202, rel=1e-9)
    assert f6 == pytest.approx(1.016034, abs=5e-6)


def test_dilute_hard_disks_approach_the_converged_factor():
    """f_N -> 1.022 for hard disks (Gass, J. Chem. Phys. 54, 1898 (1971), three digits), from below and
    with shrinking steps, as the variational principle of the elastic equation requires."""
    f = dilute_factors(2, range(1, 7))
    steps = np.diff(f)
    assert np.all(steps > 0) and np.all(steps[1:] < steps[:-1])
    assert f[-1] == pytest.approx(1.022, abs=5e-4)


# ------------------------------------------------------------------ the one-component gas and the species' symmetries
def one_component(n, m, sigma, T, chi, alpha, lam, zeta, order, d):
    M, R = sonine.linear_system(
        np.array([[n]]), np.array([[m]]), np.array([[sigma]]), np.array([[T]]), np.array([[[chi]]]),
        np.array([[[alpha]]]), np.array([lam * zeta]), np.array([zeta]), order, d,
    )  # fmt: skip
    return sonine.kinetic_viscosities(M, R, np.array([[n]]), np.array([[T]]), order, d)[0, 0]


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("thermostat", ["gaussian", "free-cooling"])
def test_identical_species_are_the_one_component_gas_order_by_order(d, thermostat):
    mix = Mixture.from_species([(0.3, 2.5, 0.8), (0.7, 2.5, 0.8)], phi=0.25, alpha=np.full((2, 2), 0.6), dim=d)
    state = zeroth_order(mix, thermostat=thermostat)
    n = float(np.sum(mix.densities))
    chi, zeta, lam = float(state.chi[0, 0]), float(state.zeta), state.thermostat.zeta_weight()
    for N in range(1, 5):
        mixture_eta_k = float(np.sum(sonine.Sonine(N)._solve_all(state, (N,))[0]))
        assert mixture_eta_k == pytest.approx(one_component(n, 2.5, 0.8, 1.0, chi, 0.6, lam, zeta, N, d), rel=1e-12)


def dilute_one_component(alpha, d, thermostat, order):
    """``eta/eta_0`` of two identical species at phi -> 0 (eta_0: the elastic first Sonine value; in
    kinmix's units eta_0* = (d + 2) Gamma(d/2) pi^(1 - d/2)/4: 5/8 for spheres, 1 for disks)."""
    mix = Mixture.from_species([(0.3, 1.7, 0.9), (0.7, 1.7, 0.9)], phi=1e-10, alpha=np.full((2, 2), alpha), dim=d)
    (r,) = quiet(mix, [sonine.Sonine(order)], thermostat=thermostat)
    return float(r.eta) / ((d + 2) * math.gamma(d / 2) * math.pi ** (1 - d / 2) / 4), float(r.zeta)


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("thermostat", ["free-cooling", "gaussian"])
def test_identical_dilute_species_give_the_published_first_sonine_viscosity(d, thermostat):
    """The standard first Sonine shear viscosity of the dilute IHS gas (Brey, Dufty, Kim and Santos,
    PRE 58, 4638 (1998); d dimensions: Garzo and Dufty, PRE 59, 5895 (1999); the modified one of Garzo,
    Santos and Montanero, Physica A 376, 94 (2007) has the same structure) with a Maxwellian zeroth
    order, a_2 = 0: eta/eta_0 = 1/(nu_eta* - lambda zeta*), nu_eta* = 3/(4d) (1 - alpha + 2d/3)(1 + alpha),
    zeta* = (d + 2)/(4d) (1 - alpha^2), in units of nu_0 = n T/eta_0; lambda = 1/2 in free cooling (their
    HCS), 1 for the Gaussian thermostat (eq. 3.17).  Order 1 of the plugin, two identical species."""
    lam = 0.5 if thermostat == "free-cooling" else 1.0
    for alpha in (0.2, 0.5, 0.8, 0.95, 1.0):
        nu = 3 / (4 * d) * (1 - alpha + 2 * d / 3) * (1 + alpha)
        zeta = (d + 2) / (4 * d) * (1 - alpha**2)
        eta, reduced_zeta = dilute_one_component(alpha, d, thermostat, 1)
        assert eta == pytest.approx(1 / (nu - lam * zeta), rel=1e-8), alpha  # phi = 1e-10, not 0
        # kinmix's zeta* = zeta/nu with nu = sqrt(pi) n sigma^(d-1) sqrt(2T/m_12) = nu_0 eta_0*
        eta0 = (d + 2) * math.gamma(d / 2) * math.pi ** (1 - d / 2) / 4
        assert reduced_zeta == pytest.approx(zeta / eta0, rel=1e-8, abs=1e-15), alpha


def physical(mixture, order=4):
    """``(eta_k_species, eta_c)`` in physical units (the reduced ones depend on which species are 1 and 2)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = sonine.Sonine(order).evaluate(zeroth_order(mixture))
    return np.asarray(out.eta_k_species), float(out.eta_c)


@pytest.mark.parametrize("d", [2, 3])
def test_relabelled_species_give_the_same_viscosity(d):
    species = [(0.2, 3.0, 1.4), (0.5, 0.7, 0.6), (0.3, 1.5, 1.0)]
    alpha = np.array([[0.7, 0.8, 0.6], [0.8, 0.9, 0.75], [0.6, 0.75, 0.85]])
    order = [2, 0, 1]
    a = Mixture.from_species(species, phi=0.2, alpha=alpha, dim=d)
    b = Mixture.from_species([species[k] for k in order], phi=0.2, alpha=alpha[np.ix_(order, order)], dim=d)
    (ka, ca), (kb, cb) = physical(a), physical(b)
    assert cb == pytest.approx(ca, rel=1e-12)
    assert kb.tolist() == pytest.approx(ka[order].tolist(), rel=1e-11)


@pytest.mark.parametrize("d", [2, 3])
def test_a_species_split_in_two_gives_the_same_viscosity(d):
    alpha = np.array([[0.8, 0.7], [0.7, 0.9]])
    binary = Mixture.from_species([(0.35, 4.0, 1.6), (0.65, 1.0, 1.0)], phi=0.15, alpha=alpha, dim=d)
    split = Mixture.from_species(
        [(0.1, 4.0, 1.6), (0.25, 4.0, 1.6), (0.65, 1.0, 1.0)],
        phi=0.15,
        alpha=np.array([[0.8, 0.8, 0.7], [0.8, 0.8, 0.7], [0.7, 0.7, 0.9]]),
        dim=d,
    )
    (kb, cb), (ks, cs) = physical(binary), physical(split)
    assert cs == pytest.approx(cb, rel=1e-11)
    assert [ks[0] + ks[1], ks[2]] == pytest.approx(kb.tolist(), rel=1e-11)


# ------------------------------------------------------------------ the plugin's contract
@pytest.mark.parametrize("order", [0, 9, 2.5, True, "3"])
def test_a_bad_order_is_one_parameter_error(order):
    with pytest.raises(ParameterError) as err:
        sonine.Sonine(order)
    assert err.value.field == "order"


def test_order_one_matrix_is_gdh_tau_and_source():
    mix = Mixture.from_ratios(x1=0.3, mass_ratio=4.0, diameter_ratio=1.7, phi=0.2, alpha=0.7)
    state = zeroth_order(mix)
    n, T = mix.densities[:, None], state.temperatures[:, None]
    M, R = sonine.linear_system(
        n, mix.masses[:, None], mix.diameters[:, None], T, np.asarray(state.chi)[..., None],
        np.asarray(mix.alpha_ij)[..., None], np.zeros(1), np.zeros(1), 1, 3,
    )  # fmt: skip
    N00 = 4 * n[:, 0] * T[:, 0] ** 2 * (2 / 3) * si.sonine_norms(1, 3)[0]
    assert M[0] / N00[None, :] == pytest.approx(gdh.collision_matrix(state), rel=1e-13)
    assert R[0] / 10 == pytest.approx(gdh.kinetic_sources(state), rel=1e-13)


# ------------------------------------------------------------------ the reduced variables against direct sampling
def traceless(v, d):
    return v[:, :, None] * v[:, None, :] - np.eye(d) * np.sum(v * v, axis=1)[:, None, None] / d


@pytest.mark.parametrize("d", [2, 3])
def test_the_integrals_equal_monte_carlo_in_the_physical_velocities(d):
    """The collision integrals of one pair with unequal masses and temperatures, sampled in the
    velocities themselves (V_i, V_j Maxwellian at T_i, T_j; sigma uniform; the collision rule as
    written): no reduced variable, no quadrature.  Agreement within 5 standard errors (400k samples,
    fixed seed; the standard error is 1-2 % of the leading diagonal elements, more off it)."""
    m_i, m_j, T_i, T_j, alpha, order = 3.0, 0.7, 1.6, 0.55, 0.7, 3
    rng = np.random.default_rng(11)
    P = 400_000
    Vi = rng.normal(0.0, math.sqrt(T_i / m_i), (P, d))
    Vj = rng.normal(0.0, math.sqrt(T_j / m_j), (P, d))
    sig = rng.normal(size=(P, d))
    sig /= np.linalg.norm(sig, axis=1)[:, None]
    gs = np.sum((Vi - Vj) * sig, axis=1)
    kernel = np.where(gs > 0, gs, 0.0)
    mu_ji = m_j / (m_i + m_j)
    Vp = Vi - (mu_ji * (1 + alpha) * gs)[:, None] * sig
    a_i, a_j = m_i / (2 * T_i), m_j / (2 * T_j)

    def psi(V, m, a):  # m (V V)_T S_q(a V^2), for every q: (order, P, d, d)
        return m * traceless(V, d)[None] * si.sonine_values(a * np.sum(V * V, axis=1), order, d)[:, :, None, None]

    dpsi = psi(Vp, m_i, a_i) - psi(Vi, m_i, a_i)
    area = 2 * math.pi ** (d / 2) / math.gamma(d / 2)
    samples = {
        "self": area * kernel[None, None] * np.einsum("qPab,pPab->qpP", dpsi, psi(Vi, m_i, a_i)),
        "cross": area * kernel[None, None] * np.einsum("qPab,pPab->qpP", dpsi, psi(Vj, m_j, a_j)),
        "source": area * kernel[None] * np.einsum("Pa,qPab,Pb->qP", sig, dpsi, m_j * Vj / T_j),
    }
    c, kappa, B, _ = sonine.pair_parameters(m_i, m_j, T_i, T_j, mu_ji, alpha)
    self_, cross, source = si.pair_integrals(float(c), float(kappa), order, d)
    scale = math.pi ** (-d) / math.sqrt(B)
    exact = {"self": scale * 4 * T_i**2 * self_, "cross": scale * 4 * T_i * T_j * cross}
    exact["source"] = scale * 4 * T_i * math.sqrt(a_j) * source
    for key, value in samples.items():
        mean, err = value.mean(axis=-1), value.std(axis=-1) / math.sqrt(P)
        assert np.all(np.abs(mean - exact[key]) <= 5 * err), (key, mean, exact[key], err)
        if key == "cross":
            continue  # its errors are 15-20 % even at (0, 0): tested within them only (and at N = 1 by GDH)
        # its power: about 1 % on the (0, 0) elements, <= 10 % on the diagonal (the high Sonine weights
        # fluctuate more; the off-diagonal elements are tested within their larger errors only)
        rel = err / np.abs(exact[key])
        diagonal = np.diagonal(rel) if rel.ndim == 2 else rel
        assert diagonal[0] < 0.02 and np.max(diagonal[:2]) < 0.1, (key, rel)


# ------------------------------------------------------------------ the fourth cumulants of the homogeneous state
@pytest.mark.parametrize("d", [2, 3])
def test_one_species_a2_is_van_noije_ernst(d):
    """a2 = 16 (1 - a)(1 - 2 a^2)/(9 + 24 d - a (41 - 8 d) + 30 a^2 (1 - a)) (van Noije and Ernst 1998),
    for two identical species (unequal x); the Maxwellian cooling rate is eq. (3.7)'s."""
    for alpha in (0.2, 0.5, 0.7071, 0.9, 1.0):
        mix = Mixture.from_species([(0.3, 2.5, 0.8), (0.7, 2.5, 0.8)], phi=0.2, alpha=np.full((2, 2), alpha), dim=d)
        state = zeroth_order(mix)
        a2, zeta = sonhcs.cumulants(state)
        denominator = 9 + 24 * d - alpha * (41 - 8 * d) + 30 * alpha**2 * (1 - alpha)
        exact = 16 * (1 - alpha) * (1 - 2 * alpha**2) / denominator
        assert a2.tolist() == pytest.approx([exact, exact], rel=1e-12, abs=1e-14)
        assert zeta.tolist() == pytest.approx([float(state.zeta)] * 2, rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("d", [2, 3])
def test_one_species_non_gaussian_cooling_rate_is_the_published_one(d):
    """To first order in a2 the cooling rate of the one-component HCS is zeta_M (1 + 3 a2/16) (van Noije
    and Ernst 1998; Brey, Dufty, Kim and Santos 1998): the second-moment row of the cumulant system, and
    the temperatures of two identical species stay equal."""
    for alpha in (0.2, 0.5, 0.8, 0.95):
        mix = Mixture.from_species([(0.3, 2.5, 0.8), (0.7, 2.5, 0.8)], phi=0.2, alpha=np.full((2, 2), alpha), dim=d)
        state = zeroth_order(mix)
        ng = sonhcs.non_gaussian_state(state)
        a2 = 16 * (1 - alpha) * (1 - 2 * alpha**2) / (9 + 24 * d - alpha * (41 - 8 * d) + 30 * alpha**2 * (1 - alpha))
        assert ng.temperatures.tolist() == pytest.approx([1.0, 1.0], rel=1e-13)
        assert ng.a2.tolist() == pytest.approx([a2, a2], rel=1e-12)
        assert float(ng.zeta) == pytest.approx(float(state.zeta) * (1 + 3 * a2 / 16), rel=1e-12)


@pytest.mark.parametrize("d", [2, 3])
def test_the_non_gaussian_temperatures_equalise_the_cooling_rates(d):
    """On random mixtures of 2 and 3 species the T_i of non_gaussian_state make every zeta_i(a) equal
    (recomputed here from the moments at those T_i), keep sum x_i T_i = 1, and give the Maxwellian state
    back at alpha = 1 (a2 = 0, zeta = 0)."""
    for s in (2, 3):
        mix = random_species_mixtures(8, s, seed=60 + s + d, dim=d, alpha=(0.3, 1.0), phi=(1e-3, 0.3))
        state = zeroth_order(mix)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # one of the ternaries has |a2| > 0.5 (warned): still a solution
            ng = sonhcs.non_gaussian_state(state)
        n, m, sig, T, chi, alpha = si.flat_inputs(mix, state.chi, ng.temperatures)
        a2, zeta0, Z = sonhcs.moments(n, m, sig, T, chi, alpha, d)
        zeta = zeta0 + np.einsum("ikK,kK->iK", Z, a2)
        assert np.max(np.abs(zeta / zeta.mean(axis=0) - 1)) < 1e-12
        assert np.allclose(a2, ng.a2, rtol=1e-12, atol=1e-14)
        assert np.allclose(np.sum(mix.x * ng.temperatures, axis=0), 1.0, rtol=1e-13)
    elastic = Mixture.from_species([(0.3, 3.0, 1.4), (0.7, 1.0, 1.0)], phi=0.2, alpha=np.ones((2, 2)), dim=d)
    ng = sonhcs.non_gaussian_state(zeroth_order(elastic))
    assert ng.temperatures.tolist() == pytest.approx([1.0, 1.0], rel=1e-13)
    assert np.max(np.abs(ng.a2)) < 1e-13 and abs(float(ng.zeta)) < 1e-13


def test_a_non_gaussian_state_far_from_gaussian_says_so():
    """A light species among heavy ones at strong inelasticity: |a_2| ~ 3, a warning and no silent number."""
    mix = random_species_mixtures(8, 3, seed=65, dim=2, alpha=(0.3, 1.0), phi=(1e-3, 0.3))
    with pytest.warns(PointsWarning, match=r"above 0.5 at 1 point"):
        ng = sonhcs.non_gaussian_state(zeroth_order(mix))
    assert np.all(np.isfinite(ng.temperatures)) and np.max(np.abs(ng.a2[:, 7])) > 0.5


@pytest.mark.parametrize("d", [2, 3])
def test_the_non_gaussian_state_moves_with_its_species_and_splits(d):
    species = [(0.2, 3.0, 1.4), (0.5, 0.7, 0.6), (0.3, 1.5, 1.0)]
    alpha = np.array([[0.7, 0.8, 0.6], [0.8, 0.9, 0.75], [0.6, 0.75, 0.85]])
    order = [2, 0, 1]
    a = sonhcs.non_gaussian_state(zeroth_order(Mixture.from_species(species, phi=0.2, alpha=alpha, dim=d)))
    relabelled = Mixture.from_species([species[k] for k in order], phi=0.2, alpha=alpha[np.ix_(order, order)], dim=d)
    b = sonhcs.non_gaussian_state(zeroth_order(relabelled))
    assert b.temperatures.tolist() == pytest.approx(a.temperatures[order].tolist(), rel=1e-10)
    assert b.a2.tolist() == pytest.approx(a.a2[order].tolist(), rel=1e-9)
    doubled = alpha[np.ix_([0, 0, 1, 2], [0, 0, 1, 2])]
    split = Mixture.from_species([(0.05, 3.0, 1.4), (0.15, 3.0, 1.4)] + species[1:], phi=0.2, alpha=doubled, dim=d)
    c = sonhcs.non_gaussian_state(zeroth_order(split))
    t = a.temperatures
    assert c.temperatures.tolist() == pytest.approx([t[0], t[0], t[1], t[2]], rel=1e-10)
    assert float(c.zeta) == pytest.approx(float(a.zeta), rel=1e-10)


@pytest.mark.parametrize("d", [2, 3])
def test_the_scalar_tables_equal_the_direct_quadrature(d):
    rng = np.random.default_rng(8)
    c, kappa = rng.uniform(0.01, 0.99, 6), rng.uniform(0.0, 6.0, 6)
    tab, direct = sonhcs.scalar_integrals(c, kappa, d), sonhcs.direct_scalar_integrals(c, kappa, d)
    assert np.max(np.abs(tab - direct)) <= 1e-12 * np.max(np.abs(direct))


@pytest.mark.parametrize("d", [2, 3])
def test_mixture_cooling_rates_by_the_quadrature_are_eq_3_7(d):
    mix = random_species_mixtures(6, 3, seed=40 + d, dim=d, phi=(1e-3, 0.3))
    state = zeroth_order(mix)
    _, zeta = sonhcs.cumulants(state)
    exact = partial_cooling_rates(mix, state.chi, state.temperatures)
    assert np.max(np.abs(zeta - exact) / np.abs(exact).max(axis=0)) <= 1e-12


@pytest.mark.parametrize("d", [2, 3])
def test_a2_moves_with_its_species_and_splits(d):
    species = [(0.2, 3.0, 1.4), (0.5, 0.7, 0.6), (0.3, 1.5, 1.0)]
    alpha = np.array([[0.7, 0.8, 0.6], [0.8, 0.9, 0.75], [0.6, 0.75, 0.85]])
    order = [2, 0, 1]
    a = sonhcs.cumulants(zeroth_order(Mixture.from_species(species, phi=0.2, alpha=alpha, dim=d)))[0]
    relabelled = Mixture.from_species([species[k] for k in order], phi=0.2, alpha=alpha[np.ix_(order, order)], dim=d)
    b = sonhcs.cumulants(zeroth_order(relabelled))[0]
    assert b.tolist() == pytest.approx(a[order].tolist(), rel=1e-10)
    assert not np.allclose(a, a[0])  # the species differ
    doubled = alpha[np.ix_([0, 0, 1, 2], [0, 0, 1, 2])]
    split = Mixture.from_species([(0.05, 3.0, 1.4), (0.15, 3.0, 1.4)] + species[1:], phi=0.2, alpha=doubled, dim=d)
    c = sonhcs.cumulants(zeroth_order(split))[0]
    assert c.tolist() == pytest.approx([a[0], a[0], a[1], a[2]], rel=1e-10)


@pytest.mark.parametrize("d", [2, 3])
def test_the_drift_matrix_is_its_defining_integral(d):
    """``E_qp = <x^4 S_p 2 x^2 S_q'> / <x^4>`` by generalised Gauss-Laguerre quadrature in ``y = x^2``
    (exact for these polynomials), against the closed form the plugin builds from the recurrence: at
    alpha = 1 zeta = 0 and at order 1 E = 0, so no other test reaches it."""
    from scipy.special import genlaguerre, roots_genlaguerre

    order = 5
    a = d / 2 + 1  # S_p = L_p^(d/2 + 1); <x^4 F(x^2)> is int y^(d/2+1) F(y) e^-y dy / Gamma(d/2)
    y, w = roots_genlaguerre(2 * order + 2, a)
    S = [genlaguerre(p, a) for p in range(order)]
    norm = np.sum(w)  # <x^4> up to the common factor 1/Gamma(d/2)
    direct = np.array(
        [[np.sum(w * S[p](y) * 2 * y * S[q].deriv()(y)) / norm for p in range(order)] for q in range(order)]
    )
    np.testing.assert_allclose(sonine.drift_matrix(order, d), direct, rtol=1e-12, atol=1e-12)


def _diagnostic_values(diagnostics):
    return {d.name: np.asarray(d.values) for d in diagnostics}


@pytest.mark.parametrize("zeroth", [0, 1])
def test_diagnostics_after_evaluate_reuse_its_solve_and_are_bitwise_those_solved_afresh(zeroth, monkeypatch):
    """evaluate then diagnostics of the same state solve the system once; the diagnostics equal, bit for
    bit, those of a theory that never evaluated; another state (or the same one changed in place) gets
    its own."""
    rng = np.random.default_rng(3)
    mix = Mixture.from_ratios(
        x1=rng.uniform(0.1, 0.9, 6), mass_ratio=10 ** rng.uniform(-1, 1, 6), diameter_ratio=rng.uniform(0.5, 2, 6),
        phi=rng.uniform(0.01, 0.3, 6), alpha=rng.uniform(0.6, 1.0, 6),
    )  # fmt: skip
    state, other = zeroth_order(mix), zeroth_order(mix, thermostat="free-cooling")
    fresh = {
        k: _diagnostic_values(sonine.Sonine(4, zeroth_order=zeroth).diagnostics(st))
        for k, st in (("state", state), ("other", other))
    }
    theory = sonine.Sonine(4, zeroth_order=zeroth)
    calls = []
    solve_all = sonine.Sonine._solve_all
    monkeypatch.setattr(sonine.Sonine, "_solve_all", lambda self, *a: calls.append(1) or solve_all(self, *a))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theory.evaluate(state)
        kept = _diagnostic_values(theory.diagnostics(state))
        assert len(calls) == 1
        assert kept.keys() == fresh["state"].keys() == {"order_change", "max_abs_a2"}
        for name, values in kept.items():
            assert np.array_equal(values, fresh["state"][name]), name
        for name, values in _diagnostic_values(theory.diagnostics(other)).items():
            assert np.array_equal(values, fresh["other"][name]), name
        assert len(calls) == 2
        assert not np.array_equal(fresh["other"]["order_change"], kept["order_change"])
        state.temperatures[...] *= 1.01  # in place: the kept solve is stale
        changed = _diagnostic_values(theory.diagnostics(state))
        assert len(calls) == 3
        assert not np.array_equal(changed["order_change"], kept["order_change"])
        again = _diagnostic_values(sonine.Sonine(4, zeroth_order=zeroth).diagnostics(state))
        assert all(np.array_equal(changed[name], again[name]) for name in again)
    pickle.loads(pickle.dumps(theory))  # what evaluate keeps does not travel
