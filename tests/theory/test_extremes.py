"""The corners of the parameter space: finite results, no floating-point warnings, a
converged temperature ratio that balances the partial cooling rates.

Ranges: m1/m2 and sigma1/sigma2 up to the ends of their declared ranges (1e-6..1e6, 1e-3..1e3), x1 in [1e-3, 1 - 1e-3],
phi from 1e-8 to just below the pair correlation's limit, each alpha_ij in {0.05, 0.5, 1}.
"""

import itertools
import math
import warnings

import numpy as np
import pytest

from kinmix import Mixture, PhysicsWarning, evaluate, zeroth_order
from kinmix.parameters import DIAMETER_RATIO_RANGE, MASS_RATIO_RANGE
from kinmix.registry import default_chi, get
from kinmix.theory.cooling import partial_cooling_rates, solve_temperature_ratio

MASS_RATIOS = [MASS_RATIO_RANGE[0], 1e-4, 1e-2, 1.0, 1e2, 1e4, MASS_RATIO_RANGE[1]]
SIZE_RATIOS = [DIAMETER_RATIO_RANGE[0], 0.1, 1.0, 10.0, DIAMETER_RATIO_RANGE[1]]
MOLE_FRACTIONS = [1e-3, 0.5, 1 - 1e-3]
ALPHAS = [0.05, 0.5, 1.0]


def phi_values(dim):
    chi = get("chi", default_chi(dim))
    top = chi.phi_max(dim)
    return [1e-8, 1e-3, 0.2, chi.phi_freeze(dim), top * (1 - 1e-6)]


def corner_mixture(dim):
    rows = list(itertools.product(MOLE_FRACTIONS, MASS_RATIOS, SIZE_RATIOS, phi_values(dim), ALPHAS, ALPHAS, ALPHAS))
    x1, mr, sr, phi, a11, a22, a12 = (np.array(c) for c in zip(*rows))
    # absolute scales other than 1, so that sigma_12 != 1 and m_12 != 1/2
    return Mixture(
        x1=x1,
        m1=2.7 * mr,
        m2=2.7,
        sigma1=0.35 * sr,
        sigma2=0.35,
        phi=phi,
        alpha11=a11,
        alpha22=a22,
        alpha12=a12,
        dim=dim,
    )


def _quiet_call(fn, *args, **kwargs):
    """Run fn with RuntimeWarning as an error; the freezing warning and PhysicsWarning allowed."""
    with warnings.catch_warnings(), np.errstate(divide="warn", over="warn", invalid="warn", under="ignore"):
        warnings.simplefilter("error", RuntimeWarning)
        warnings.filterwarnings("ignore", message=r"phi above .* \(freezing", category=UserWarning)
        warnings.filterwarnings("ignore", category=PhysicsWarning)
        return fn(*args, **kwargs)


@pytest.fixture(scope="module", params=[2, 3], ids=["d2", "d3"])
def corners(request):
    return corner_mixture(request.param)


@pytest.mark.parametrize("thermostat", ["gaussian", "free-cooling"])
def test_corners_are_finite_without_numpy_warnings(corners, thermostat):
    theories = ["gdh", "maxwellian"] + (["sm"] if corners.dim == 3 else [])
    results = _quiet_call(evaluate, corners, theories, thermostat=thermostat)
    for r in results:
        for field in ("eta", "eta_k", "eta_c", "eta_k_species", "temperature_ratio", "zeta"):
            value = np.asarray(getattr(r, field))
            assert np.all(np.isfinite(value)), (r.theory, field)
        assert np.all(r.temperature_ratio > 0)
        assert np.all(r.zeta >= -1e-12)
        if r.theory != "gdh":  # GDH's eta_c contains eta_k, which can be negative
            assert np.all(r.eta_c > 0)


def test_freezing_warning_is_the_only_user_warning(corners):
    """Above freezing a UserWarning is given; below it, nothing but (possibly) PhysicsWarning."""
    below = corners.phi < get("chi", default_chi(corners.dim)).phi_freeze(corners.dim)
    sub = Mixture(
        **{f: np.broadcast_to(getattr(corners, f), corners.shape)[below] for f in corners.parameter_names()},
        dim=corners.dim,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", category=PhysicsWarning)
        evaluate(sub, ["gdh"])
    with pytest.warns(UserWarning, match="freezing"):
        zeroth_order(corners)


def test_temperature_ratio_converges(corners):
    chi = _quiet_call(get("chi", default_chi(corners.dim)).chi, corners)
    gamma, iterations = _quiet_call(solve_temperature_ratio, corners, chi)
    assert gamma.shape == corners.shape and iterations.shape == corners.shape
    assert np.all(np.isfinite(gamma)) and np.all(gamma > 0)
    assert np.all(iterations >= 1)
    assert iterations.max() <= 60
    # alpha_ij = 1 for every pair is equipartition, whatever the masses and sizes
    elastic = (corners.alpha11 == 1) & (corners.alpha22 == 1) & (corners.alpha12 == 1)
    np.testing.assert_allclose(gamma[elastic], 1.0, rtol=1e-10)


def _cooling_scale(mix, chi, T):
    """Sum of |terms| of eq. (3.7) with the bracket expanded, per species."""
    d = mix.dim
    pref = 4 * math.pi ** ((d - 1) / 2) / (d * math.gamma(d / 2))
    n, m = mix.densities, mix.masses
    a, s = mix.alpha_ij, mix.sigma_ij
    mu_ji = np.swapaxes(mix.mu_ij, 0, 1)
    Ti, Tj, mi, mj = T[:, None], T[None, :], m[:, None], m[None, :]
    speed = np.sqrt(2 * Ti / mi + 2 * Tj / mj)
    bracket = 1 + mu_ji / 2 * (1 + a) * (1 + mi * Tj / (mj * Ti))
    return pref * np.sum(n[None, :] * mu_ji * s ** (d - 1) * chi * speed * (1 + a) * bracket, axis=1)


def test_temperature_ratio_balances_cooling_rates(corners):
    """zeta_1 = zeta_2 at the computed ratio.

    Each zeta_i is a sum of terms of both signs; where they nearly cancel (e.g. a rare
    species colliding elastically with the other) zeta_1 - zeta_2 cannot be evaluated more
    accurately than ~1e-16 of the terms' size, whatever the root (the slow reference's
    bisection root, exact to the last bit, does no better).  So the balance is checked
    relative to that size everywhere, and to rtol 1e-10 of zeta itself where zeta is not
    smaller than 1e-3 of it.
    """
    state = _quiet_call(zeroth_order, corners)
    z1, z2 = _quiet_call(partial_cooling_rates, corners, state.chi, state.temperatures)
    scale = _cooling_scale(corners, state.chi, state.temperatures).max(axis=0)
    assert np.all(np.abs(z1 - z2) <= 1e-13 * scale)
    conditioned = np.abs(z1) > 1e-3 * scale
    # a guard that the rtol check below is not vacuous: 48 % of the corners out to the ends of the declared
    # ratio ranges are conditioned (more than half of those within 1e-4..1e4 and 0.1..10)
    assert conditioned.mean() > 0.45
    np.testing.assert_allclose(z1[conditioned], z2[conditioned], rtol=1e-10)
    # zeta^(0) reported by the state is the common value (eq. 3.6.0)
    x1 = corners.x1
    T1, T2 = state.temperatures
    zeta0 = x1 * T1 * z1 + (1 - x1) * T2 * z2
    np.testing.assert_allclose(state.zeta[conditioned], zeta0[conditioned], rtol=1e-10)
