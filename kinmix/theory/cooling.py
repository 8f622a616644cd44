"""Zeroth order: partial cooling rates and the partial temperatures, eqs. (3.5.0)-(3.7).

The homogeneous state (Gaussian-thermostatted or freely cooling, eq. 3.9) has
partial temperatures ``T_i`` fixed by ``zeta_1 = ... = zeta_s`` (eq. 3.5.0) and
``sum_i x_i T_i = T`` (eq. 3.12), with the partial cooling rates in the
Maxwellian approximation (eq. 3.7), for ``s`` species

    zeta_i = C sum_j n_j sigma_ij^(d-1) chi_ij mu_ji (1 + alpha_ij) sqrt(2 T_i/m_i + 2 T_j/m_j)
             [1 - (mu_ji/2)(1 + alpha_ij)(1 + m_i T_j/(m_j T_i))].

The temperatures are computed here once and shared by every theory.

Binary mixtures (``s = 2``): writing ``T1 = gamma T2``, each ``zeta_i`` is ``sqrt(T2) h_i(gamma)`` with

    h_1 = p11 sqrt(gamma) + p12 S [1 - q12 (1 + m1/(m2 gamma))]
    h_2 = p22             + p21 S [1 - q21 (1 + m2 gamma/m1)]
    S   = sqrt(2 gamma/m1 + 2/m2),

so ``h_1 - h_2`` is solved for ``y = ln gamma`` by a bracketed Newton iteration,
vectorised over every mixture in the array.  ``h_1 - h_2 -> -inf`` as
``gamma -> 0`` and ``+inf`` as ``gamma -> inf`` (whenever ``0 < x1 < 1``), so
the bracket ``[-_Y_BOUND, _Y_BOUND]`` always holds a root.

``s > 2``: the unknowns ``ln T_i`` and the common rate ``Z`` solve
``ln zeta_i^+ - ln(zeta_i^- + Z) = 0`` (``zeta_i^±`` the gain and loss terms of
species ``i``) together with ``ln sum_i x_i T_i = 0``, by a damped Newton iteration
with a step bound and backtracking on the residual's norm (:func:`solve_temperatures`,
compiled in :mod:`kinmix.theory.cooling_kernel`; it gives the binary solve's ``T_i`` to 1e-12
for ``s = 2``, tested).
"""

from __future__ import annotations

import functools
from typing import Any

import attrs
import numpy as np

from kinmix.errors import ConvergenceError
from kinmix.theory import units
from kinmix.theory.cooling_terms import cooling_prefactor, pair_rate_terms

_Y_BOUND = 300.0
_MAX_ITER = 200


def partial_cooling_rates(mixture, chi, temperatures):
    """Partial cooling rates ``zeta_i`` of eq. (3.7) for given ``T_i`` (shape ``(s, ...)``)."""
    plus, minus = _PairRates.of(mixture, chi).parts(np.asarray(temperatures, dtype=float))
    return plus - minus


@attrs.frozen(eq=False)
class _PairRates:
    """Eq. (3.7) as ``zeta_i = zeta_i^+ - zeta_i^-``, both sums of non-negative terms over ``j``:

    ``zeta_i^+ = sum_j A_ij c_ij S_ij``, ``zeta_i^- = sum_(j != i) A_ij q_ij S_ij m_i T_j/(m_j T_i)``,
    ``A_ij = C n_j sigma_ij^(d-1) chi_ij mu_ji (1 + alpha_ij)``, ``q_ij = mu_ji (1 + alpha_ij)/2``,
    ``c_ij = 1 - q_ij (1 + delta_ij)`` (the self term ``(1 - alpha_ii)/2 >= 0``),
    ``S_ij = sqrt(2 T_i/m_i + 2 T_j/m_j)``.
    Arrays are ``(s, s, N)`` (flat mixture axis last) or ``(s, s, ...)``.
    """

    plus: np.ndarray  # A c
    minus: np.ndarray  # A q m_i/m_j, zero on the diagonal
    m: np.ndarray

    @classmethod
    def of(cls, mixture, chi):
        d = mixture.dim
        s = mixture.n_species
        n, m = mixture.densities, mixture.masses
        eye = np.eye(s).reshape((s, s) + (1,) * (np.ndim(chi) - 2))
        plus, minus = pair_rate_terms(
            n[None, :],
            mixture.sigma_ij,
            chi,
            np.swapaxes(mixture.mu_ij, 0, 1),
            mixture.alpha_ij,
            m[:, None],
            m[None, :],
            eye,
            d,
            cooling_prefactor(d),
        )
        return cls(plus=plus, minus=minus, m=m)

    def parts(self, T):
        """``(zeta^+, zeta^-)`` at temperatures ``T`` (``(s, ...)``)."""
        u = T / self.m
        S = np.sqrt(2 * (u[:, None] + u[None, :]))
        r = T[None, :] / T[:, None]
        return np.sum(self.plus * S, axis=1), np.sum(self.minus * S * r, axis=1)

    def residual(self, y):
        """``G_i = ln(zeta_i^+ + zeta_s^-) - ln(zeta_i^- + zeta_s^+)`` (``i < s``) at ``T = (e^y, 1)``;
        ``y`` is ``(s - 1, ...)``.  Zero where ``zeta_i = zeta_s``."""
        P, M = self.parts(np.exp(np.concatenate([y, np.zeros((1,) + y.shape[1:])])))
        return np.log((P[:-1] + M[-1]) / (M[:-1] + P[-1]))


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
        raise ConvergenceError("temperature-ratio iteration did not converge for {count} mixture(s)", index.size)
    return np.exp(y_out).reshape(shape), iterations.reshape(shape)


#: iterations the s-species solve may take (the slowest extreme mixtures need ~60)
_MAX_NEWTON = 600
#: largest Newton step in any ``ln T_i`` (a trust region in log space) and the halvings tried per step
_MAX_STEP = 2.0
_MAX_HALVINGS = 60
#: the sum of the squared equations at which a point where no step helps any more counts as solved
_MERIT_FLOOR = 1e-24


def solve_temperatures(mixture, chi):
    """``(temperatures, iterations)``: ``T_i/T`` (``(s, ...)``) solving ``zeta_1 = ... = zeta_s`` with
    ``sum_i x_i T_i = T`` (eqs. 3.5.0, 3.7, 3.12), any ``s``.

    Damped Newton on the equations of :mod:`kinmix.theory.cooling_kernel` (unknowns ``ln T_i``
    and the common rate), started from equal temperatures and the energy-weighted mean
    rate; each step is bounded in ``ln T`` and halved until the sum of the squared
    equations decreases.  Compiled, one mixture per lane.
    """
    temperatures, _, iterations = _solve_species(mixture, chi)
    return temperatures, iterations


def flat_species(s, shape, values, axes):
    """``values`` (``(s,) * axes + shape``, or broadcastable) as a C-contiguous, writeable
    ``(s,) * axes + (N,)`` array of floats, ``N`` the number of mixtures: the layout of the
    compiled kernels (one array type, so one compilation)."""
    lead = (s,) * axes
    array = np.asarray(values, dtype=float)
    if array.shape != lead + tuple(shape):
        array = np.broadcast_to(array, lead + tuple(shape)).copy()
    return np.ascontiguousarray(array.reshape(lead + (int(np.prod(shape)),)))


def _solve_species(mixture, chi):
    """``(T_i/T, zeta_1 at those T_i, iterations)`` of the compiled s-species solve; a mixture it
    cannot solve is a :class:`~kinmix.errors.ConvergenceError` (an ``ArithmeticError``)."""
    from kinmix.theory import cooling_kernel  # numba: a binary never needs the compiled solve

    shape = tuple(mixture.shape)
    s = mixture.n_species
    flat = functools.partial(flat_species, s, shape)
    T, zeta, iterations, status = cooling_kernel.solve_flat(
        flat(mixture.densities, 1), flat(mixture.masses, 1), flat(mixture.x, 1),
        flat(mixture.sigma_ij, 2), flat(chi, 2), flat(mixture.mu_ij, 2), flat(mixture.alpha_ij, 2),
        mixture.dim, cooling_prefactor(mixture.dim), _MAX_NEWTON, _MAX_STEP, _MAX_HALVINGS, _MERIT_FLOOR,
    )  # fmt: skip
    failed = int(np.count_nonzero(status != cooling_kernel.SOLVED))
    if failed:
        raise ConvergenceError("temperature iteration did not converge for {count} mixture(s)", failed)
    return T.reshape((s,) + shape), zeta.reshape(shape), iterations.reshape(shape)


@attrs.frozen(eq=False)
class HomogeneousState:
    """The zeroth-order state every theory starts from (at ``T = 1``).

    Attributes
    ----------
    mixture, pair_correlation, thermostat
        What it was built from.
    chi : array (s, s, ...)
        Contact values ``chi_ij``.
    temperature_ratio : array
        ``gamma = T1/T2``, of species 1 and 2 (the pair of the reduced units) for any ``s``.
    temperatures : array (s, ...)
        ``T_i/T`` with ``sum_i x_i T_i = T`` (eq. 3.12).
    zeta : array
        Cooling rate ``zeta^(0)`` at ``T = 1`` (physical units, eq. 3.6.0).
    iterations : array of int
        Steps the temperature solve took.
    thermostat_temperature : array or None
        ``T`` in the thermostat's own unit of temperature (a bath's ``T/T_b``, :mod:`kinmix.theory.driven`);
        ``None`` for a scale-free thermostat (the Gaussian family).
    """

    mixture: Any
    pair_correlation: object
    thermostat: object
    chi: np.ndarray
    temperature_ratio: np.ndarray
    temperatures: np.ndarray
    zeta: np.ndarray
    iterations: np.ndarray
    thermostat_temperature: Any = None

    @property
    def nu(self):
        """Collision frequency ``nu`` of eq. (5.1.2) at ``T = 1``."""
        return units.collision_frequency(self.mixture)


def temperature_ratio_residual(state: HomogeneousState):
    """How well ``zeta_1 = ... = zeta_s`` (eq. 3.5.0) holds at the solved temperatures.

    ``zeta_i - zeta_s = (zeta_i^+ + zeta_s^-) - (zeta_i^- + zeta_s^+)``, the positive
    and the negative terms of eq. (3.7); the residual is ``ln`` of their ratio,
    ``|zeta_i - zeta_s|`` relative to the size of ``zeta``, for the ``i`` where it is
    largest (``s = 2``: the ``ln(P/Q)`` of the binary solve).  Zero up to rounding
    for a converged solve; the iterations it took are ``state.iterations``.
    """
    T = np.asarray(state.temperatures)
    if state.mixture.n_species == 2:  # the binary state's unknown is its T1/T2
        y = np.log(np.asarray(state.temperature_ratio, dtype=float))[None]
    else:
        y = np.log(T[:-1] / T[-1])
    G = _PairRates.of(state.mixture, state.chi).residual(y)
    worst = np.argmax(np.abs(G), axis=0)
    return np.take_along_axis(G, worst[None], axis=0)[0]


def scale_free_state(mixture, pair_correlation, thermostat, chi) -> HomogeneousState:
    """The zeroth-order state of a thermostat of the Gaussian family (``scale_free``): ``zeta_i = zeta^(0)``.

    ``s = 2`` takes the bracketed binary solve, ``s > 2`` :func:`solve_temperatures`; ``zeta^(0)`` is
    ``zeta_1`` at the solved ``T_i``.
    """
    if mixture.n_species == 2:
        coefficients = _coefficients(mixture, chi)
        gamma, iterations = _solve(coefficients, mixture.shape)
        x1 = mixture.x[0]
        T2 = 1.0 / (x1 * gamma + (1 - x1))
        temperatures = np.stack([gamma * T2, T2])
        zeta = np.sqrt(T2) * coefficients.rates(np.log(gamma))[0]  # zeta_1 = zeta_2, eq. (3.5.0)
    else:
        temperatures, zeta, iterations = _solve_species(mixture, chi)  # zeta_1 at the T_i
        gamma = temperatures[0] / temperatures[1]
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
