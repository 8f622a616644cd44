"""The s-species pieces against independent routes: explicit loops over the species written
from eqs. (3.7), (3.11), (6.1), the binary code, brute-force permanents, and numpy's own
linear algebra.  Unequal masses and sizes throughout."""

from __future__ import annotations

import itertools
import json
import math
import warnings

import attrs
import numpy as np
import pytest

from kinmix import Mixture, ParameterError, PhysicsWarning, evaluate, zeroth_order
from kinmix.registry import get
from kinmix.theory.cooling import (
    partial_cooling_rates,
    solve_temperature_ratio,
    solve_temperatures,
    temperature_ratio_residual,
)
from kinmix.theory.pressure import pressure_parts
from kinmix_plugins import gdh

from . import reference as ref

SPECIES = [(0.15, 2.0, 1.3), (0.35, 0.5, 0.7), (0.2, 9.0, 2.1), (0.3, 0.05, 0.4)]
ALPHA = np.array([[0.9, 0.7, 0.8, 0.6], [0.7, 0.95, 0.5, 0.85], [0.8, 0.5, 0.65, 0.75], [0.6, 0.85, 0.75, 1.0]])


def quaternary(dim=3, phi=0.3):
    return Mixture.from_species(SPECIES, phi=phi, alpha=ALPHA, dim=dim)


def random_binaries(n, seed):
    rng = np.random.default_rng(seed)
    return Mixture(
        x1=rng.uniform(1e-3, 1 - 1e-3, n),
        m1=10 ** rng.uniform(-4, 4, n),
        m2=10 ** rng.uniform(-1, 1, n),
        sigma1=10 ** rng.uniform(-1, 1, n),
        sigma2=10 ** rng.uniform(-0.5, 0.5, n),
        phi=rng.uniform(1e-6, 0.45, n),
        alpha11=rng.choice([0.05, 0.5, 1.0], n),
        alpha22=rng.uniform(0.05, 1, n),
        alpha12=rng.choice([0.05, 0.7, 1.0], n),
        dim=3,
    )


# ------------------------------------------------------------------ the mixture
def test_from_species_arrays_have_species_axes_of_length_s():
    mix = Mixture.from_species(
        [(0.2, 1.0, np.linspace(1, 2, 5)), (0.3, 2.0, 1.5), (0.5, 4.0, 0.5)], phi=0.2, alpha=0.8, dim=2
    )
    assert mix.n_species == 3 and mix.shape == (5,)
    assert mix.x.shape == mix.masses.shape == mix.diameters.shape == mix.densities.shape == (3, 5)
    for pair in (mix.sigma_ij, mix.mu_ij, mix.reduced_mass_ij, mix.alpha_ij):
        assert pair.shape == (3, 3, 5)
    assert np.allclose(mix.sigma_ij[0, 2], (np.linspace(1, 2, 5) + 0.5) / 2)
    v2 = math.pi / 4
    assert np.allclose(0.2 * np.sum(mix.x * mix.diameters**2, axis=0) ** -1 / v2, mix.number_density)


def test_two_species_from_species_has_the_binary_arrays():
    listed = Mixture.from_species([(0.3, 7.0, 2.5), (0.7, 0.4, 0.6)], phi=0.2, alpha=[[0.7, 0.55], [0.55, 0.9]])
    binary = Mixture(x1=0.3, m1=7.0, m2=0.4, sigma1=2.5, sigma2=0.6, phi=0.2, alpha11=0.7, alpha22=0.9, alpha12=0.55)
    for name in ("x", "masses", "diameters", "number_density", "densities", "sigma_ij", "mu_ij", "alpha_ij"):
        np.testing.assert_allclose(getattr(listed, name), getattr(binary, name), rtol=1e-15, err_msg=name)
    assert (listed.x1, listed.m2, listed.alpha12) == (0.3, 0.4, 0.55)


def test_swapped_and_as_dict_of_an_s_species_mixture():
    mix = quaternary()
    swapped = mix.swapped()
    assert swapped.masses.tolist() == [0.5, 2.0, 9.0, 0.05]
    assert swapped.alpha_ij[0, 2] == ALPHA[1, 2] and swapped.alpha_ij[1, 3] == ALPHA[0, 3]
    out = mix.as_dict()
    assert out["species"][2] == {"x": 0.2, "m": 9.0, "sigma": 2.1} and out["alpha"] == ALPHA.tolist()


@pytest.mark.parametrize(
    "species, alpha, field",
    [
        ([(1.0, 1.0, 1.0)], 0.9, "species"),
        ("abc", 0.9, "species"),
        ([(0.5, 1.0), (0.5, 1.0)], 0.9, "species"),
        ([(0.5, 1.0, 1.0), (0.4, 1.0, 1.0)], 0.9, "species.x"),
        ([(0.5, 1.0, 1.0), (0.3, 1.0, 1.0), (0.2, -1.0, 1.0)], 0.9, "species[2].m"),
        ([(0.5, 1.0, 1.0), (0.3, 1.0, 1.0), (0.2, 1.0, "a")], 0.9, "species[2].sigma"),
        ([(0.5, 1.0, 1.0), (0.3, 1.0, 1.0), (0.2, 1.0, 1e4)], 0.9, "species[2].sigma"),
        ([(0.5, 1.0, 1.0), (0.3, 1e7, 1.0), (0.2, 1.0, 1.0)], 0.9, "species[1].m"),
        ([(0.5, 1.0, 1.0), (0.5, 1.0, 1.0)], [[0.9, 0.8], [0.7, 0.9]], "alpha[0][1]"),
        ([(0.5, 1.0, 1.0), (0.5, 1.0, 1.0)], [[0.9, 1.2], [1.2, 0.9]], "alpha[0][1]"),
        ([(0.5, 1.0, 1.0), (0.5, 1.0, 1.0)], [0.9, 0.8], "alpha"),
        ([(0.5, 1.0, 1.0), (0.5, 1.0, 1.0)], None, "alpha"),
    ],
)
def test_a_bad_species_list_is_a_parameter_error_naming_the_entry(species, alpha, field):
    with pytest.raises(ParameterError) as info:
        Mixture.from_species(species, phi=0.2, alpha=alpha)
    assert info.value.field == field


def test_binary_fields_must_agree_with_the_species_table():
    mix = quaternary()
    with pytest.raises(ParameterError) as info:
        attrs.evolve(mix, m1=3.0)
    assert info.value.field == "m1"


# ------------------------------------------------------------------ zeroth order
def _loop_cooling_rates(mix, chi, T):
    """Eq. (3.7) term by term."""
    d, s = mix.dim, mix.n_species
    C = 4 * math.pi ** ((d - 1) / 2) / (d * math.gamma(d / 2))
    x, m, sig = mix.x, mix.masses, mix.diameters
    n = mix.number_density * x
    out = []
    for i in range(s):
        z = 0.0
        for j in range(s):
            sij = (sig[i] + sig[j]) / 2
            mu_ji = m[j] / (m[i] + m[j])
            a = mix.alpha_ij[i, j]
            speed = math.sqrt(2 * T[i] / m[i] + 2 * T[j] / m[j])
            bracket = 1 - mu_ji / 2 * (1 + a) * (1 + m[i] * T[j] / (m[j] * T[i]))
            z += C * n[j] * sij ** (d - 1) * chi[i, j] * mu_ji * (1 + a) * speed * bracket
        out.append(z)
    return np.array(out)


@pytest.mark.parametrize("dim", [2, 3])
def test_partial_cooling_rates_equal_eq_3_7_term_by_term(dim):
    mix = quaternary(dim)
    chi = get("chi", "grundke-henderson" if dim == 3 else "jenkins-mancini").chi(mix)
    T = np.array([1.3, 0.6, 2.2, 0.9])
    np.testing.assert_allclose(partial_cooling_rates(mix, chi, T), _loop_cooling_rates(mix, chi, T), rtol=1e-13)


def test_solved_temperatures_equalise_the_rates():
    mix = quaternary()
    state = zeroth_order(mix)
    z = _loop_cooling_rates(mix, state.chi, state.temperatures)
    np.testing.assert_allclose(z, z[0], rtol=1e-12)
    assert math.isclose(float(np.sum(mix.x * state.temperatures)), 1.0, rel_tol=1e-15)
    assert math.isclose(float(state.zeta), z[0], rel_tol=1e-12)
    assert abs(float(temperature_ratio_residual(state))) < 1e-13
    assert state.temperature_ratio == pytest.approx(state.temperatures[0] / state.temperatures[1], rel=1e-15)
    assert int(state.iterations) >= 1


def test_the_s_species_solve_gives_the_binary_solve_on_binaries():
    """The kept bracketed binary solve and the general damped Newton agree (1e-12) over the full ranges."""
    mix = random_binaries(4000, seed=3)
    chi = get("chi", "grundke-henderson").chi(mix)
    gamma, _ = solve_temperature_ratio(mix, chi)
    T, iterations = solve_temperatures(mix, chi)
    np.testing.assert_allclose(T[0] / T[1], gamma, rtol=1e-12)
    assert iterations.shape == mix.shape and iterations.min() >= 1


def test_the_s_species_solve_converges_on_extreme_mixtures():
    """Masses over six decades, 0.1% tracers, alpha down to 0.05, dense: every point converges."""
    rng = np.random.default_rng(7)
    s, n = 5, 3000
    w = rng.dirichlet(np.full(s, 0.3), size=n).T
    x = np.clip(w, 1e-3, None)
    x /= x.sum(axis=0)
    m = 10 ** rng.uniform(-3, 3, (s, n))
    sigma = 10 ** rng.uniform(-0.5, 0.5, (s, n))
    a = rng.choice([0.05, 0.5, 1.0], size=(s, s, n))
    a = np.triu(np.moveaxis(a, -1, 0)) + np.swapaxes(np.triu(np.moveaxis(a, -1, 0), 1), -1, -2)
    mix = Mixture.from_species(list(zip(x, m, sigma)), phi=rng.uniform(1e-6, 0.6, n), alpha=np.moveaxis(a, 0, -1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        state = zeroth_order(mix)
    plus, minus = _parts(mix, state)
    # every zeta_i equal to rounding of its own gain and loss terms
    z = plus - minus
    assert np.all(np.abs(z - z[0]) <= 1e-11 * np.max(plus, axis=0))
    assert np.all(np.isfinite(state.temperatures))


def _parts(mix, state):
    from kinmix.theory.cooling import _PairRates

    return _PairRates.of(mix, state.chi).parts(state.temperatures)


def test_pressure_is_eq_3_11_term_by_term():
    mix = quaternary()
    state = zeroth_order(mix)
    d, s = 3, 4
    n = mix.densities
    T = state.temperatures
    kinetic = sum(n[i] * T[i] for i in range(s))
    collisional = 0.0
    for i, j in itertools.product(range(s), repeat=2):
        sij = (mix.diameters[i] + mix.diameters[j]) / 2
        mu_ji = mix.masses[j] / (mix.masses[i] + mix.masses[j])
        collisional += sij**d * state.chi[i, j] * n[i] * n[j] * mu_ji * (1 + mix.alpha_ij[i, j]) * T[i]
    collisional *= math.pi ** (d / 2) / (d * math.gamma(d / 2))
    pk, pc = pressure_parts(state)
    assert math.isclose(pk, kinetic / mix.number_density, rel_tol=1e-13)
    assert math.isclose(pc, collisional / mix.number_density, rel_tol=1e-13)


# ------------------------------------------------------------------ contact values
def test_grundke_henderson_is_bmcsl_for_s_species():
    """BMCSL in its xi form: g_ij = 1/(1-x3) + 3 x2 D/(1-x3)^2 + 2 x2^2 D^2/(1-x3)^3, D = s_i s_j/(s_i + s_j)."""
    mix = quaternary(phi=0.35)
    chi = get("chi", "grundke-henderson").chi(mix)
    n = mix.densities
    xi2 = math.pi / 6 * sum(n[k] * mix.diameters[k] ** 2 for k in range(4))
    xi3 = math.pi / 6 * sum(n[k] * mix.diameters[k] ** 3 for k in range(4))
    assert math.isclose(xi3, 0.35, rel_tol=1e-14)
    for i, j in itertools.product(range(4), repeat=2):
        D = mix.diameters[i] * mix.diameters[j] / (mix.diameters[i] + mix.diameters[j])
        want = 1 / (1 - xi3) + 3 * xi2 * D / (1 - xi3) ** 2 + 2 * xi2**2 * D**2 / (1 - xi3) ** 3
        assert math.isclose(chi[i, j], want, rel_tol=1e-13)


def test_disk_contact_values_for_s_species():
    """Jenkins-Mancini: chi_ij = 1/(1-phi) + (9/16) phi/(1-phi)^2 sigma_i sigma_j M1/(sigma_ij M2)."""
    mix = quaternary(dim=2, phi=0.4)
    chi = get("chi", "jenkins-mancini").chi(mix)
    x, s = mix.x, mix.diameters
    M1, M2 = sum(x * s), sum(x * s**2)
    for i, j in itertools.product(range(4), repeat=2):
        X = s[i] * s[j] * M1 / ((s[i] + s[j]) / 2 * M2)
        assert math.isclose(chi[i, j], 1 / 0.6 + 9 / 16 * 0.4 / 0.36 * X, rel_tol=1e-14)


# ------------------------------------------------------------------ GDH pieces
def test_off_diagonal_tau_is_the_binary_tau_12_of_each_pair():
    """Eq. (3.21): tau_ij involves species i and j only; the binary reference for the pair
    (its densities n_i, n_j, its contact values and temperatures) gives it."""
    mix = quaternary()
    state = zeroth_order(mix)
    tau = gdh.collision_matrix(state)
    v3 = math.pi / 6
    for i, j in itertools.permutations(range(4), 2):
        ni, nj = mix.densities[i], mix.densities[j]
        si, sj = mix.diameters[i], mix.diameters[j]
        a = mix.alpha_ij
        p = ref.Params(
            x1=ni / (ni + nj), m1=mix.masses[i], m2=mix.masses[j], sigma1=si, sigma2=sj,
            phi=v3 * (ni * si**3 + nj * sj**3), alpha11=a[i, i], alpha22=a[j, j], alpha12=a[i, j], dim=3,
        )  # fmt: skip
        chi = [[state.chi[i, i], state.chi[i, j]], [state.chi[j, i], state.chi[j, j]]]
        want = ref.collision_matrix(p, chi, [state.temperatures[i], state.temperatures[j]])[0][1]
        assert math.isclose(tau[i, j], want, rel_tol=1e-12), (i, j)


def test_binary_fast_paths_equal_the_general_linear_algebra():
    mix = random_binaries(500, seed=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicsWarning)
        state = zeroth_order(mix)
    B = gdh.shifted_matrix(state)
    A = gdh.kinetic_sources(state)
    Bm = np.moveaxis(B, (0, 1), (-2, -1))
    general = np.moveaxis(np.linalg.solve(Bm, np.moveaxis(A, 0, -1)[..., None])[..., 0], -1, 0)
    scale = np.max(np.abs(general), axis=0)
    assert np.all(np.abs(gdh.solve_species(B, A) - general) <= 1e-11 * scale)
    np.testing.assert_allclose(gdh.condition_number(B), np.linalg.cond(Bm, 2), rtol=1e-8)
    np.testing.assert_allclose(gdh.relative_determinant(B), _brute_relative_determinant(B), rtol=1e-10)


def _brute_relative_determinant(B):
    s = B.shape[0]
    det = np.zeros(B.shape[2:])
    perm = np.zeros(B.shape[2:])
    for order in itertools.permutations(range(s)):
        sign = np.linalg.det(np.eye(s)[list(order)])
        term = np.prod([B[i, order[i]] for i in range(s)], axis=0)
        det += sign * term
        perm += np.abs(term)
    return np.abs(det) / perm


@pytest.mark.parametrize("s", [3, 4])
def test_relative_determinant_by_ryser_equals_the_sum_over_permutations(s):
    rng = np.random.default_rng(s)
    B = rng.normal(size=(s, s, 50)) * 10 ** rng.uniform(-2, 2, (s, s, 50))
    np.testing.assert_allclose(gdh.relative_determinant(B), _brute_relative_determinant(B), rtol=1e-9)
    np.testing.assert_allclose(gdh.condition_number(B), np.linalg.cond(np.moveaxis(B, (0, 1), (-2, -1))), rtol=1e-12)


def test_near_singular_count_uses_the_exact_relative_determinant():
    rng = np.random.default_rng(1)
    B = rng.uniform(0.5, 1.5, (3, 3, 40))
    B[2, :, :10] = B[0, :, :10] + B[1, :, :10]  # singular rows
    B[2, :, 10:20] = B[0, :, 10:20] + B[1, :, 10:20]
    B[2, 0, 10:20] *= 1 + 1e-6  # near-singular, but above 1e-10
    exact = int(np.count_nonzero(_brute_relative_determinant(B) < gdh.SINGULAR_DET))
    assert gdh._near_singular_points(B) == exact == 10


def test_a_ternary_result_has_species_axes_of_length_three():
    mix = Mixture.from_species(
        [(0.2, 2.0, 1.3), (0.5, 0.5, 0.7), (0.3, 9.0, 2.1)], phi=np.array([0.1, 0.2]), alpha=0.85
    )
    for r in evaluate(mix, ["gdh", "sm", "maxwellian"]):
        assert np.shape(r.eta_k_species) == (3, 2) and np.shape(r.temperatures) == (3, 2)
        assert np.shape(r.eta) == np.shape(r.temperature_ratio) == (2,)
        np.testing.assert_allclose(r.eta, r.eta_k + r.eta_c, rtol=1e-14)
        np.testing.assert_allclose(r.eta_k, np.sum(r.eta_k_species, axis=0), rtol=1e-14)


def test_a_sweep_point_of_more_than_two_species_round_trips_and_keys_by_its_species():
    """A point of s > 2 species: its definition rebuilds it, and its store record holds the species table."""
    from kinmix.sweep.run import Point

    point = Point(mixture=quaternary(), config={"particles": 2000})
    again = Point.from_dict(json.loads(json.dumps(point.as_dict())))
    assert again == point and again.key == point.key
    np.testing.assert_array_equal(again.mixture.species.alpha, point.mixture.species.alpha)
    record = point.identity.store_record()["mixture"]
    assert len(record["species"]) == 4 and np.shape(record["alpha"]) == (4, 4)
    table = quaternary().species.relabelled([0, 1, 3, 2])
    swapped = Mixture.from_species(table.triples(), phi=0.3, alpha=table.alpha)
    assert Point(mixture=swapped, config={"particles": 2000}).key != point.key
