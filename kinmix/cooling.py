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
    """Partial cooling rates ``(zeta_1, zeta_2)`` of eq. (3.7) for given ``T_i`` (shape ``(2, ...)``)."""
    T = np.asarray(temperatures, dtype=float)
    c = _coefficients(mixture, chi)
    h1, h2 = c.rates(np.log(T[0] / T[1]))
    return np.sqrt(T[1]) * np.stack([h1, h2])


@attrs.frozen(eq=False)
class _Coefficients:
    """Eq. (3.7) at ``T2 = 1``, ``T1 = gamma``, regrouped by powers of ``gamma``:

    ``h_1 = p11 sqrt(gamma) + (a12 - c12 r1) S``, ``h_2 = p22 + (e21 - b21 r2) S``,
    ``r2 = k gamma = 1/r1``, ``k = m2/m1``, ``S = sqrt(s1 gamma + s2)``,
    ``s1 = 2/m1``, ``s2 = 2/m2``.
    """

    p11: np.ndarray
    p22: np.ndarray
    a12: np.ndarray
    c12: np.ndarray
    b21: np.ndarray
    e21: np.ndarray
    k: np.ndarray
    s1: np.ndarray
    s2: np.ndarray

    def rates(self, y):
        """``(h_1, h_2)``: the partial cooling rates (3.7) at ``T1 = e^y``, ``T2 = 1``."""
        g = np.exp(y)
        S = np.sqrt(self.s1 * g + self.s2)
        r2 = self.k * g
        h1 = self.p11 * np.sqrt(g) + (self.a12 - self.c12 / r2) * S
        h2 = self.p22 + (self.e21 - self.b21 * r2) * S
        return h1, h2

    def residual(self, y):
        """``ln P - ln Q`` at ``gamma = e^y`` and its derivative in ``y``.

        ``h_1 - h_2 = P - Q`` with ``P, Q > 0`` collecting the positive and the
        negative terms; the log-difference is nearly linear in ``y`` at both
        ends, which keeps Newton's method global.
        """
        sg = np.exp(0.5 * y)
        g = sg * sg
        S = np.sqrt(self.s1 * g + self.s2)
        r2 = self.k * g
        r1 = 1 / r2
        P1 = self.a12 + self.b21 * r2
        Q1 = self.c12 * r1 + self.e21
        P = self.p11 * sg + P1 * S
        Q = self.p22 + Q1 * S
        # gamma d/dgamma of each part; gamma dS/dgamma = s1 gamma / (2 S)
        gdS = 0.5 * self.s1 * g / S
        gdP = 0.5 * self.p11 * sg + P1 * gdS + self.b21 * r2 * S
        gdQ = Q1 * gdS - self.c12 * r1 * S
        return np.log(P / Q), gdP / P - gdQ / Q

    def take(self, index):
        """The coefficients of a subset of the mixtures (flat index or mask)."""
        return _Coefficients(
            **{
                k: np.broadcast_to(v, self.p11.shape).ravel()[index]
                for k, v in attrs.asdict(self, recurse=False).items()
            }
        )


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
    q12 = mu[1, 0] * (1 + a[0, 1]) / 2
    q21 = mu[0, 1] * (1 + a[0, 1]) / 2
    return _Coefficients(
        p11=p11,
        p22=p22,
        a12=p12 * (1 - q12),
        c12=p12 * q12,
        b21=p21 * q21,
        e21=p21 * (1 - q21),
        k=m[1] / m[0],
        s1=2 / m[0],
        s2=2 / m[1],
    )


def solve_temperature_ratio(mixture, chi):
    """``(gamma, iterations)``: ``gamma = T1/T2`` solving ``zeta_1 = zeta_2`` (eqs. 3.5.0, 3.7).

    ``iterations`` is the number of Newton/bisection steps each point needed.
    Converged points leave the working set, so the cost follows the slowest
    points only where they are.
    """
    return _solve(_coefficients(mixture, chi), mixture.shape)


def _solve(coefficients, shape):
    size = int(np.prod(shape))
    c = coefficients.take(slice(None))
    y_out = np.zeros(size)
    iterations = np.zeros(size, dtype=int)
    index = np.arange(size)
    y = np.zeros(size)
    lo = np.full(size, -_Y_BOUND)
    hi = np.full(size, _Y_BOUND)
    last_step = np.full(size, 2 * _Y_BOUND)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for it in range(1, _MAX_ITER + 1):
            f, df = c.residual(y)
            lo = np.where(f < 0, y, lo)
            hi = np.where(f > 0, y, hi)
            step = f / df
            newton = y - step
            # Newton converges quadratically: after a step below 1e-7 the error is ~1e-14
            tiny_step = np.abs(step) <= 1e-7 * np.maximum(1.0, np.abs(y))
            # Newton where it stays in the bracket and at least halves the step (rtsafe); else bisect
            good = np.isfinite(newton) & (newton > lo) & (newton < hi) & (np.abs(2 * step) <= np.abs(last_step))
            use_newton = good | (tiny_step & np.isfinite(newton))
            y_new = np.where(use_newton, newton, 0.5 * (lo + hi))
            last_step = y_new - y
            converged = (f == 0) | (use_newton & tiny_step) | (hi - lo <= 1e-12 * np.maximum(1.0, np.abs(y)))
            y = y_new
            n_done = np.count_nonzero(converged)
            if n_done and (n_done * 4 >= index.size or n_done == index.size or it % 8 == 0):
                done = index[converged]
                y_out[done] = y[converged]
                iterations[done] = it
                keep = ~converged
                index, y, lo, hi, last_step = index[keep], y[keep], lo[keep], hi[keep], last_step[keep]
                c = c.take(keep)
            if index.size == 0:
                break
    if index.size:
        raise ArithmeticError(f"temperature-ratio iteration did not converge for {index.size} mixture(s)")
    return np.exp(y_out).reshape(shape), iterations.reshape(shape)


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


def temperature_ratio_residual(state: HomogeneousState):
    """``ln(P/Q)`` at the solved ``gamma = T1/T2``: how well ``zeta_1 = zeta_2`` (eq. 3.5.0) holds.

    ``zeta_1 - zeta_2 = sqrt(T2) (P - Q)`` with ``P, Q > 0`` the positive and the
    negative terms of eq. (3.7), so ``|ln(P/Q)|`` is ``|zeta_1 - zeta_2|`` relative
    to the size of ``zeta``; zero up to rounding for a converged solve.  The
    iterations the solve took are ``state.iterations``.
    """
    coefficients = _coefficients(state.mixture, state.chi)
    return coefficients.residual(np.log(state.temperature_ratio))[0]


def homogeneous_state(mixture, pair_correlation, thermostat) -> HomogeneousState:
    """Solve the zeroth-order problem for ``mixture`` (pair correlation and thermostat as objects)."""
    chi = pair_correlation.chi(mixture)
    coefficients = _coefficients(mixture, chi)
    gamma, iterations = _solve(coefficients, mixture.shape)
    x1 = mixture.x[0]
    T2 = 1.0 / (x1 * gamma + (1 - x1))
    temperatures = np.stack([gamma * T2, T2])
    zeta = np.sqrt(T2) * coefficients.rates(np.log(gamma))[0]  # zeta_1 = zeta_2, eq. (3.5.0)
    return HomogeneousState(
        mixture=mixture,
        pair_correlation=pair_correlation,
        thermostat=thermostat,
        chi=chi,
        temperature_ratio=gamma,
        temperatures=temperatures,
        zeta=zeta,
        iterations=iterations,
    )
