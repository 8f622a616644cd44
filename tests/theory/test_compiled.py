"""The compiled s-species routes against numpy: the GDH kernel against the numpy route of the same
formulas, the temperature solve's lanes against themselves (a mixture's result does not depend on
the batch it is solved in), and the kernels' own exp, log and pivoted elimination against numpy.
Unequal masses and sizes throughout."""

from __future__ import annotations

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.registry import get
from kinmix.theory import cooling, zeroth_order
from kinmix.theory.cooling import solve_temperatures
from kinmix.theory.cooling_kernel import LANES
from kinmix_plugins import gdh
from support import random_species_mixtures


def random_mixtures(n, s, dim, seed):
    return random_species_mixtures(n, s, seed=seed, dim=dim)


@pytest.mark.parametrize("thermostat", ["gaussian", "free-cooling"])
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("s", [3, 4, 6])
def test_the_compiled_gdh_equals_the_numpy_route(s, dim, thermostat):
    state = zeroth_order(random_mixtures(300, s, dim, seed=10 * s + dim), thermostat=thermostat)
    B = gdh.shifted_matrix(state)
    eta_i = gdh.solve_species(B, gdh.kinetic_sources(state))
    got_i, got_c, bound = gdh.compiled(state)
    np.testing.assert_allclose(got_i, eta_i, rtol=1e-12)
    np.testing.assert_allclose(got_c, gdh.eta_c_gdh(state, eta_i), rtol=1e-12)
    Bm = np.moveaxis(B, (0, 1), (-2, -1))
    want = np.abs(np.linalg.det(Bm)) / np.prod(np.abs(Bm).sum(axis=-1), axis=-1)
    np.testing.assert_allclose(bound, want, rtol=1e-10)


def test_a_scalar_ternary_takes_the_compiled_route_with_its_shape():
    mix = Mixture.from_species([(0.2, 1.0, 1.0), (0.3, 4.0, 1.6), (0.5, 0.25, 0.6)], phi=0.25, alpha=0.8)
    state = zeroth_order(mix)
    eta_i, eta_c, bound = gdh.compiled(state)
    assert eta_i.shape == (3,) and np.shape(eta_c) == () and np.shape(bound) == ()
    B = gdh.shifted_matrix(state)
    np.testing.assert_allclose(eta_i, gdh.solve_species(B, gdh.kinetic_sources(state)), rtol=1e-12)


def test_a_mixture_solves_alike_alone_and_in_any_batch():
    """The lanes do not mix: more than two blocks of lanes of mixtures (lanes refilled and
    compacted as mixtures finish) give bitwise the results of a shuffled batch and of each alone."""
    size = 2 * LANES + 22
    mix = random_mixtures(size, 4, 3, seed=5)
    chi = get("chi", "grundke-henderson").chi(mix)
    T, iterations = solve_temperatures(mix, chi)
    order = np.random.default_rng(1).permutation(size)
    shuffled = Mixture.from_species(
        [(x[order], m[order], sig[order]) for x, m, sig in mix.species.triples()],
        phi=mix.phi[order],
        alpha=np.asarray(mix.alpha_ij)[..., order],
    )
    T_shuffled, it_shuffled = solve_temperatures(shuffled, chi[..., order])
    assert np.array_equal(T_shuffled, T[:, order]) and np.array_equal(it_shuffled, iterations[order])
    for k in (0, LANES - 1, LANES, size - 1):
        one = Mixture.from_species(
            [(x[k], m[k], sig[k]) for x, m, sig in mix.species.triples()], phi=mix.phi[k], alpha=mix.alpha_ij[..., k]
        )
        T_one, it_one = solve_temperatures(one, chi[..., k])
        assert np.array_equal(T_one, T[:, k]) and int(it_one) == iterations[k]


def test_a_mixture_the_iteration_cannot_solve_is_an_arithmetic_error(monkeypatch):
    monkeypatch.setattr(cooling, "_MAX_NEWTON", 1)
    mix = random_mixtures(10, 3, 3, seed=2)
    with pytest.raises(ArithmeticError, match="did not converge for 10 mixture"):
        solve_temperatures(mix, get("chi", "grundke-henderson").chi(mix))


def test_the_compiled_exp_and_log_are_within_two_ulp_of_numpy():
    from numba import njit

    from kinmix.theory.cooling_kernel import exp_into, log_into

    @njit
    def both(x, y):
        e, lg = np.empty_like(x), np.empty_like(y)
        exp_into(x, e, np.empty(x.size, np.int64))
        log_into(y, lg, np.empty(y.size, np.int64))
        return e, lg

    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-708, 708, 20000), rng.uniform(-1, 1, 20000), [0.0, -0.0, 1e-300]])
    y = np.concatenate([10 ** rng.uniform(-307, 307, 20000), 1 + rng.uniform(-1e-9, 1e-9, 2000), [1.0, 2.0, 0.5]])
    e, lg = both(x, y)
    ref_e, ref_lg = np.exp(x), np.log(y)
    assert np.max(np.abs(e - ref_e) / np.spacing(ref_e)) <= 2
    nonzero = ref_lg != 0
    assert np.max(np.abs(lg - ref_lg)[nonzero] / np.spacing(np.abs(ref_lg[nonzero]))) <= 2
    assert lg[~nonzero].tolist() == [0.0]
    special_x = np.array([710.0, -750.0, np.inf, -np.inf, np.nan])
    special_y = np.array([0.0, -1.0, np.inf, np.nan, 5e-324])
    with np.errstate(divide="ignore", invalid="ignore"):
        e, lg = both(special_x, special_y)
        want = np.log(special_y)
    assert e[:4].tolist() == [np.inf, 0.0, np.inf, 0.0] and np.isnan(e[4])
    np.testing.assert_array_equal(lg, want)


def test_lane_solve_pivots_as_numpy_and_flags_a_singular_lane():
    from numba import njit

    from kinmix.theory.cooling_kernel import lane_solve

    @njit
    def solve(A, b):
        ok = np.ones(b.shape[1], dtype=np.bool_)
        lane_solve(b.shape[1], A, b, A.shape[0], ok, np.empty((2, b.shape[1])))
        return ok

    rng = np.random.default_rng(4)
    n, lanes = 7, 64
    A = rng.normal(size=(n, n, lanes))
    A[0, 0, :8] = 0.0  # a zero diagonal: the first column must pivot
    A[:, :, 9] = 0.0
    A[:, 0, 9] = 1.0  # lane 9 is singular
    b = rng.normal(size=(n, lanes))
    want = np.stack([np.linalg.solve(A[:, :, k], b[:, k]) if k != 9 else np.zeros(n) for k in range(lanes)], axis=1)
    x = b.copy()
    ok = solve(A.copy(), x)
    assert not ok[9] and ok.sum() == lanes - 1
    keep = np.arange(lanes) != 9
    np.testing.assert_allclose(x[:, keep], want[:, keep], rtol=1e-10, atol=1e-12)
