"""Zeroth order: partial cooling rates and the temperature ratio, eqs. (3.5.0)-(3.7).

The homogeneous state (Gaussian-thermostatted or freely cooling, eq. 3.9) has
partial temperatures ``T_i`` fixed by ``zeta_1 = zeta_2`` (eq. 3.5.0), with the
partial cooling rates in the Maxwellian approximation (eq. 3.7).  The ratio
``gamma = T1/T2`` is computed here once and shared by every theory.

Writing ``T1 = gamma T2``, each ``zeta_i`` is ``sqrt(T2) h_i(gamma)`` with

    h_1 = p11 sqrt(gamma) + p12 S [1 - q12 (1 + m1/(m2 gamma))]
    h_2 = p22             + p21 S [1 - q21 (1 + m2 gamma/m1)]
    S   = sqrt(2 gamma/m1 + 2/m2),

so ``h_1 - h_2`` is solved for ``y = ln gamma`` by a bracketed Newton iteration,
vectorised over every mixture in the array.  ``h_1 - h_2 -> -inf`` as
``gamma -> 0`` and ``+inf`` as ``gamma -> inf`` (whenever ``0 < x1 < 1``), so
the bracket ``[-_Y_BOUND, _Y_BOUND]`` always holds a root.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from . import units

_Y_BOUND = 300.0
_MAX_ITER = 200


def cooling_prefactor(dim: int) -> float:
    """``4 pi^{(d-1)/2} / (d Gamma(d/2))``, the prefactor of eq. (3.7)."""
    return 4.0 * math.pi ** ((dim - 1) / 2) / (dim * math.gamma(dim / 2))


def partial_cooling_rates(mixture, chi, temperatures):
    """Partial cooling rates ``zeta_i`` of eq. (3.7) for given ``T_i`` (shape ``(2, ...)``)."""
    d = mixture.dim
    n, m, mu = mixture.densities, mixture.masses, mixture.mu_ij
    s, a = mixture.sigma_ij, mixture.alpha_ij
    T = np.asarray(temperatures)
    mu_ji = np.swapaxes(mu, 0, 1)
    speed = np.sqrt(2 * T[:, None] / m[:, None] + 2 * T[None, :] / m[None, :])
    bracket = 1 - 0.5 * mu_ji * (1 + a) * (1 + m[:, None] * T[None, :] / (m[None, :] * T[:, None]))
    terms = n[None, :] * mu_ji * s ** (d - 1) * chi * speed * (1 + a) * bracket
    return cooling_prefactor(d) * terms.sum(axis=1)


@attrs.frozen(eq=False)
class _Coefficients:
    p11: np.ndarray
    p12: np.ndarray
    q12: np.ndarray
    p22: np.ndarray
    p21: np.ndarray
    q21: np.ndarray
    m1: np.ndarray
    m2: np.ndarray

    def residual(self, y):
        """``ln P - ln Q`` at ``gamma = e^y`` and its derivative in ``y``.

        ``h_1 - h_2 = P - Q`` with ``P, Q > 0`` collecting the positive and the
        negative terms; the log-difference is nearly linear in ``y`` at both
        ends, which keeps Newton's method global.
        """
        g = np.exp(y)
        m1, m2 = self.m1, self.m2
        S = np.sqrt(2 * g / m1 + 2 / m2)
        dS = 1 / (m1 * S)  # dS/dgamma
        r1 = m1 / (m2 * g)
        r2 = m2 * g / m1
        sg = np.sqrt(g)
        P = self.p11 * sg + self.p12 * (1 - self.q12) * S + self.p21 * self.q21 * S * r2
        Q = self.p22 + self.p12 * self.q12 * S * r1 + self.p21 * (1 - self.q21) * S
        dP = self.p11 / (2 * sg) + self.p12 * (1 - self.q12) * dS + self.p21 * self.q21 * (dS * r2 + S * r2 / g)
        dQ = self.p12 * self.q12 * (dS * r1 - S * r1 / g) + self.p21 * (1 - self.q21) * dS
        return np.log(P) - np.log(Q), g * (dP / P - dQ / Q)


def _coefficients(mixture, chi) -> _Coefficients:
    d = mixture.dim
    C = cooling_prefactor(d)
    n = mixture.densities
    m = mixture.masses
    s, a, mu = mixture.sigma_ij, mixture.alpha_ij, mixture.mu_ij
    p11 = C * n[0] * s[0, 0] ** (d - 1) * chi[0, 0] * (1 - a[0, 0] ** 2) / (2 * np.sqrt(m[0]))
    p22 = C * n[1] * s[1, 1] ** (d - 1) * chi[1, 1] * (1 - a[1, 1] ** 2) / (2 * np.sqrt(m[1]))
    p12 = C * n[1] * mu[1, 0] * s[0, 1] ** (d - 1) * chi[0, 1] * (1 + a[0, 1])
    p21 = C * n[0] * mu[0, 1] * s[0, 1] ** (d - 1) * chi[0, 1] * (1 + a[0, 1])
    return _Coefficients(p11=p11, p12=p12, q12=mu[1, 0] * (1 + a[0, 1]) / 2, p22=p22, p21=p21,
                         q21=mu[0, 1] * (1 + a[0, 1]) / 2, m1=m[0], m2=m[1])


def solve_temperature_ratio(mixture, chi):
    """``(gamma, iterations)``: ``gamma = T1/T2`` solving ``zeta_1 = zeta_2`` (eqs. 3.5.0, 3.7).

    ``iterations`` is the number of Newton/bisection steps each point needed.
    """
    c = _coefficients(mixture, chi)
    shape = mixture.shape
    y = np.zeros(shape)
    lo = np.full(shape, -_Y_BOUND)
    hi = np.full(shape, _Y_BOUND)
    iterations = np.zeros(shape, dtype=int)
    active = np.ones(shape, dtype=bool)
    last_step = np.full(shape, 2 * _Y_BOUND)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for _ in range(_MAX_ITER):
            f, df = c.residual(y)
            lo = np.where(f < 0, y, lo)
            hi = np.where(f > 0, y, hi)
            step = f / df
            newton = y - step
            tiny_step = np.abs(step) <= 1e-12 * np.maximum(1.0, np.abs(y))
            # Newton where it stays in the bracket and halves the step (rtsafe); else bisect
            good = np.isfinite(newton) & (newton > lo) & (newton < hi) & (np.abs(2 * step) <= np.abs(last_step))
            use_newton = good | (tiny_step & np.isfinite(newton))
            y_new = np.where(use_newton, newton, 0.5 * (lo + hi))
            last_step = np.where(active, y_new - y, last_step)
            converged = (f == 0) | (use_newton & tiny_step) | (hi - lo <= 1e-12 * np.maximum(1.0, np.abs(y)))
            iterations = iterations + active
            y = np.where(active, y_new, y)
            active = active & ~converged
            if not np.any(active):
                break
    if np.any(active):
        raise ArithmeticError("temperature-ratio iteration did not converge for "
                              f"{int(np.count_nonzero(active))} mixture(s)")
    return np.exp(y), iterations


@attrs.frozen(eq=False)
class HomogeneousState:
    """The zeroth-order state every theory starts from (at ``T = 1``).

    Attributes
    ----------
    mixture, pair_correlation, thermostat
        What it was built from.
    chi : array (2, 2, ...)
        Contact values ``chi_ij``.
    temperature_ratio : array
        ``gamma = T1/T2``.
    temperatures : array (2, ...)
        ``T_i/T`` with ``x1 T1 + x2 T2 = T`` (eq. 3.12).
    zeta : array
        Cooling rate ``zeta^(0)`` at ``T = 1`` (physical units, eq. 3.6.0).
    iterations : array of int
        Steps the temperature-ratio solve took.
    """

    mixture: object
    pair_correlation: object
    thermostat: object
    chi: np.ndarray
    temperature_ratio: np.ndarray
    temperatures: np.ndarray
    zeta: np.ndarray
    iterations: np.ndarray

    @property
    def nu(self):
        """Collision frequency ``nu`` of eq. (5.1.2) at ``T = 1``."""
        return units.collision_frequency(self.mixture)


def homogeneous_state(mixture, pair_correlation, thermostat) -> HomogeneousState:
    """Solve the zeroth-order problem for ``mixture`` (pair correlation and thermostat as objects)."""
    chi = pair_correlation.chi(mixture)
    gamma, iterations = solve_temperature_ratio(mixture, chi)
    x1 = mixture.x[0]
    T2 = 1.0 / (x1 * gamma + (1 - x1))
    temperatures = np.stack([gamma * T2, T2])
    zeta = partial_cooling_rates(mixture, chi, temperatures)
    return HomogeneousState(mixture=mixture, pair_correlation=pair_correlation, thermostat=thermostat,
                            chi=chi, temperature_ratio=gamma, temperatures=temperatures,
                            zeta=zeta[0], iterations=iterations)
