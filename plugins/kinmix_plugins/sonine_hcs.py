"""The fourth cumulants ``a_2,i`` of the homogeneous state, to first order in them (docs/theory.md).

Each species' zeroth-order distribution is taken as ``f_i = f_i,M [1 + a_i S(x_i^2)]`` with the
scalar Sonine polynomial ``S(u) = u^2/2 - (d + 2) u/2 + d (d + 2)/8`` (so that
``<V^4>_i = d (d + 2)/4 (2 T_i/m_i)^2 (1 + a_i)``), at the temperatures of the shared zeroth order.
The second and fourth moments of eq. (3.9) with ``(m_i V^2/2T_i)^k``, ``k = 1, 2``,

    -k zeta_i(a) n_i <x^2k>_M (1 + delta_k2 a_i) = sum_j P_ij <[x_i'^2k - x_i^2k] (1 + a_i S(x_i^2) + a_j S(x_j^2))>,

(``P_ij = chi_ij sigma_ij^(d-1) n_i n_j pi^(-d) B_ij^(-1/2)`` and the bracket of
:mod:`kinmix_plugins.sonine_integrals`), linearised in the ``a``'s: ``k = 1`` gives the partial
cooling rates ``zeta_i(a)``, ``k = 2`` the ``s x s`` linear system for the ``a_i``.  :func:`cumulants`
takes the temperatures of the Maxwellian closure (3.5.0); :func:`non_gaussian_state` makes the first
order consistent: the ``T_i`` at which the ``zeta_i(a)`` are equal, with the ``a_2,i`` there.  For one
species both are the classic first-order result (van Noije and Ernst, Granular Matter 1, 57 (1998):
``a_2`` and ``zeta (1 + 3 a_2/16)``), tested.  The viscosity of :mod:`kinmix_plugins.sonine` uses
them with ``zeroth_order = 1`` (temperatures, cooling rate and the ``a_2,i`` in its collision integrals);
with its default ``zeroth_order = 0`` they measure how far the Maxwellian zeroth order is from the
homogeneous state's (``benchmarks/sonine_non_gaussian.py``).
"""

from __future__ import annotations

import functools
import math
import warnings

import attrs
import numpy as np

from kinmix.plugin import PointsWarning

from .sonine_integrals import (
    flat_inputs,
    harmonics,
    pair_parameters,
    pair_prefactor,
    real_fourier,
    rule,
    scalar_sonine,
)


@functools.lru_cache(maxsize=None)
def _rule(d):
    return rule(d, 8)  # x'^4 S(x^2): degree 8


def direct_scalar_integrals(c, kappa, d):
    """``<[x_i'^2k - x_i^2k] w>`` for ``k = 1, 2`` and ``w = 1, S(x_i^2), S(x_j^2)`` at arrays ``(c, kappa)``
    by the quadrature (exact: degree 8), shape ``c.shape + (2, 3)``; a block of pairs at a time."""
    c = np.asarray(c, float)
    flat_c, flat_k = c.ravel(), np.broadcast_to(np.asarray(kappa, float), c.shape).ravel()
    w, G, g = _rule(d)
    out = np.zeros((flat_c.size, 2, 3))
    for lo in range(0, flat_c.size, 64):
        cb, kb = flat_c[lo : lo + 64], flat_k[lo : lo + 64]
        sb = np.sqrt(np.maximum(1 - cb**2, 0.0))
        for start in range(0, w.size, 2048):
            sl = slice(start, start + 2048)
            wk, Gk, gk = w[sl], G[sl], g[sl]
            xi = cb[:, None, None] * Gk + sb[:, None, None] * gk  # (K, P, d)
            xj = sb[:, None, None] * Gk - cb[:, None, None] * gk
            xp = xi.copy()
            xp[..., -1] -= kb[:, None] * gk[:, -1]
            xi2, xj2, xp2 = (np.sum(v * v, axis=-1) for v in (xi, xj, xp))
            weights = np.stack([np.ones_like(xi2), scalar_sonine(xi2, d), scalar_sonine(xj2, d)])  # (3, K, P)
            for k, (after, before) in enumerate(((xp2, xi2), (xp2**2, xi2**2))):
                out[lo : lo + 64, k, :] += np.einsum("wKP,KP,P->Kw", weights, after - before, wk)
    return out.reshape(c.shape + (2, 3))


#: the integrals' degrees: in kappa (x'^4) and in (c, s) (x'^4 S(x^2))
KAPPA_DEGREE, PHI_DEGREE = 4, 8


@functools.lru_cache(maxsize=None)
def _scalar_tables(d):
    """Coefficients ``(2 PHI_DEGREE + 1, KAPPA_DEGREE + 1, 2, 3)`` of harmonics in ``phi`` (``c = cos phi``)
    and powers of ``kappa``: exact samples at equal steps in ``phi`` and at ``kappa = 0 .. 4``
    (a 5 x 5 Vandermonde solve), as :func:`kinmix_plugins.sonine_integrals.build_tables`."""
    M = 2 * PHI_DEGREE + 1
    phis = 2 * math.pi * np.arange(M) / M
    nodes = np.arange(KAPPA_DEGREE + 1, dtype=float)
    samples = np.empty((M, nodes.size, 2, 3))
    for m, phi in enumerate(phis):  # over the whole circle: (c, s) with their signs
        samples[m] = _direct_cs(math.cos(phi), math.sin(phi), nodes, d)
    powers = np.linalg.solve(np.vander(nodes, increasing=True), samples.transpose(1, 0, 2, 3).reshape(nodes.size, -1))
    return real_fourier(powers.reshape(nodes.size, M, 2, 3).transpose(1, 0, 2, 3))


def _direct_cs(c, s, kappas, d):
    """:func:`direct_scalar_integrals` at one ``(c, s)`` (any signs) and several ``kappa``."""
    w, G, g = _rule(d)
    out = np.zeros((len(kappas), 2, 3))
    xi, xj = c * G + s * g, s * G - c * g
    xi2, xj2 = np.sum(xi * xi, axis=1), np.sum(xj * xj, axis=1)
    weights = np.stack([np.ones_like(xi2), scalar_sonine(xi2, d), scalar_sonine(xj2, d)]) * w
    for n, kappa in enumerate(kappas):
        xp = xi.copy()
        xp[:, -1] -= kappa * g[:, -1]
        xp2 = np.sum(xp * xp, axis=1)
        out[n, 0] = weights @ (xp2 - xi2)
        out[n, 1] = weights @ (xp2**2 - xi2**2)
    return out


def scalar_integrals(c, kappa, d):
    """:func:`direct_scalar_integrals` from the tables of :func:`_scalar_tables`, shape ``c.shape + (2, 3)``."""
    c = np.asarray(c, float)
    phi = np.arctan2(np.sqrt(np.maximum(1 - c * c, 0.0)), c)
    basis = harmonics(phi.ravel(), PHI_DEGREE)  # (H, K)
    powers = np.asarray(kappa, float).ravel()[None] ** np.arange(KAPPA_DEGREE + 1)[:, None]  # (P, K)
    coef = _scalar_tables(d)
    return np.einsum("hK,pK,hpab->Kab", basis, powers, coef).reshape(c.shape + (2, 3))


def moments(n, m, sig, T, chi, alpha, d):
    """``(a_2, zeta_M, Z)`` at temperatures ``T`` (arrays ``(s, K)``, ``(s, s, K)``): the fourth cumulants
    to first order, the Maxwellian partial cooling rates ``zeta_i`` and ``Z_ik`` of
    ``zeta_i(a) = zeta_i + sum_k Z_ik a_k`` (the second moment of eq. 3.9, linear in the ``a``'s)."""
    s, size = n.shape
    mi, mj, Ti, Tj = m[:, None], m[None, :], T[:, None], T[None, :]
    c, kappa, B, _ = pair_parameters(mi, mj, Ti, Tj, mj / (mi + mj), alpha)
    sij = (sig[:, None] + sig[None, :]) / 2
    P = pair_prefactor(chi, sij, n[:, None], n[None, :], B, d)  # (s, s, K)
    I = scalar_integrals(c, kappa, d)  # (s, s, K, 2, 3)
    x2, x4 = d / 2, d * (d + 2) / 4  # <x^2>_M, <x^4>_M
    # zeta_i(a) = zeta0_i + sum_k Z_ik a_k  from k = 1 (second moment)
    zeta0 = -np.einsum("ijK,ijK->iK", P, I[..., 0, 0]) / (x2 * n)
    Z = np.zeros((s, s, size))
    for i in range(s):
        Z[i, i] -= np.einsum("jK,jK->K", P[i], I[i, :, :, 0, 1]) / (x2 * n[i])
        Z[i] -= P[i] * I[i, :, :, 0, 2] / (x2 * n[i])
    # fourth moment: -2 n_i x4 [zeta0_i (1 + a_i) + sum_k Z_ik a_k] = sum_j P_ij [F0 + a_i F_i + a_j F_j]
    A = np.zeros((size, s, s))
    rhs = np.zeros((size, s))
    for i in range(s):
        A[:, i, :] += (2 * n[i] * x4)[:, None] * Z[i].T
        A[:, i, i] += 2 * n[i] * x4 * zeta0[i] + np.einsum("jK,jK->K", P[i], I[i, :, :, 1, 1])
        A[:, i, :] += (P[i] * I[i, :, :, 1, 2]).T
        rhs[:, i] = -2 * n[i] * x4 * zeta0[i] - np.einsum("jK,jK->K", P[i], I[i, :, :, 1, 0])
    a2 = np.linalg.solve(A, rhs[..., None])[..., 0].T
    return a2, zeta0, Z


def cumulants(state):
    """``(a_2, zeta_M)``: the fourth cumulants ``a_2,i`` (shape ``(s,) + shape``) of the homogeneous state to
    first order, and the Maxwellian partial cooling rates ``zeta_i`` (eq. 3.7 by this route, a check)."""
    mix = state.mixture
    s, shape = mix.n_species, tuple(mix.shape)
    n, m, sig, T, chi, alpha = flat_inputs(mix, state.chi, state.temperatures)
    a2, zeta0, _ = moments(n, m, sig, T, chi, alpha, mix.dim)
    return a2.reshape((s,) + shape), zeta0.reshape((s,) + shape)


#: the largest |a_2,i| for which :func:`non_gaussian_state` gives its numbers without a warning
A2_LIMIT = 0.5


@attrs.frozen
class NonGaussianState:
    """The homogeneous state to first order in the fourth cumulants (Gaussian family of thermostats).

    ``temperatures`` ``T_i/T`` (``sum_i x_i T_i = 1``) at which the partial cooling rates with the
    cumulants, ``zeta_i(a) = zeta_i + sum_k Z_ik a_k``, are equal (eq. 3.5.0 with the ``a``'s), the
    ``a_2`` there and the common ``zeta`` (physical units at ``T = 1``), each of shape ``(s,) + shape``
    (``zeta``: ``shape``); ``residual``: the largest ``|zeta_i(a) - zeta_s(a)|`` left, relative to
    ``sum_i x_i |zeta_i(a)|``.
    """

    temperatures: np.ndarray
    a2: np.ndarray
    zeta: np.ndarray
    residual: np.ndarray

    @property
    def temperature_ratio(self):
        """``T1/T2``."""
        return self.temperatures[0] / self.temperatures[1]


def non_gaussian_state(state, tol: float = 1e-13, max_iter: int = 40) -> NonGaussianState:
    """The temperatures, cumulants and cooling rate of the homogeneous state with the ``a_2,i`` in the
    cooling rates, from the Maxwellian ``state`` by a damped Newton iteration on ``u_i = ln(T_i/T_s)`` (the
    Jacobian by differences): the first Sonine (in the ``a``'s) zeroth order of mixtures (Garzo and Dufty,
    PRE 60, 5706 (1999)).  For one species it is the Maxwellian temperature with ``zeta (1 + 3 a_2/16)``."""
    mix = state.mixture
    d, s, shape = mix.dim, mix.n_species, tuple(mix.shape)
    n, m, sig, T, chi, alpha = flat_inputs(mix, state.chi, state.temperatures)
    x = n / n.sum(axis=0)

    def temps(u, idx):  # u: (s - 1, K) -> T (s, K) with sum x T = 1, at the mixtures idx
        e = np.exp(np.concatenate([u, np.zeros((1, u.shape[1]))]))
        return e / np.sum(x[:, idx] * e, axis=0)

    def residual(u, idx=slice(None)):
        """At the mixtures ``idx`` (each mixture's residual is its own: the iteration runs on those left)."""
        Ts = temps(u, idx)
        a2, zeta0, Z = moments(n[:, idx], m[:, idx], sig[:, idx], Ts, chi[..., idx], alpha[..., idx], d)
        zeta = zeta0 + np.einsum("ikK,kK->iK", Z, a2)
        mean = np.sum(x[:, idx] * np.abs(zeta), axis=0)
        r = np.divide(zeta[:-1] - zeta[-1], mean, out=np.zeros_like(zeta[:-1]), where=inelastic[idx])
        return r, Ts, a2, zeta

    inelastic = ~np.all(alpha == 1, axis=(0, 1))  # elastic collisions: the Maxwellian state is exact

    def size(r):
        with np.errstate(invalid="ignore"):
            return np.where(np.all(np.isfinite(r), axis=0), np.max(np.abs(r), axis=0), np.inf)

    u = np.log(T[:-1] / T[-1])
    r = residual(u)[0]
    for _ in range(max_iter):
        active = np.flatnonzero(~(size(r) <= tol))
        if active.size == 0:
            break
        ua, ra = u[:, active], r[:, active]
        h = 1e-6
        J = np.empty((active.size, s - 1, s - 1))
        for k in range(s - 1):
            du = np.zeros_like(ua)
            du[k] = h
            with np.errstate(invalid="ignore", divide="ignore"):
                J[:, :, k] = ((residual(ua + du, active)[0] - residual(ua - du, active)[0]) / (2 * h)).T
        J[~inelastic[active]] = np.eye(s - 1)
        with np.errstate(invalid="ignore"):
            step = np.linalg.solve(J, np.nan_to_num(ra).T[..., None])[..., 0].T
        # damped: halve the step where it does not shrink the residual (or leaves a zeta_i(a) <= 0)
        damping = np.ones(active.size)
        before, todo = size(ra), np.arange(active.size)
        for _ in range(30):
            trial = ua[:, todo] - damping[todo] * step[:, todo]
            with np.errstate(invalid="ignore", divide="ignore"):
                r_trial = residual(trial, active[todo])[0]
            worse = ~(size(r_trial) < before[todo])
            if not np.any(worse):
                break
            todo = todo[worse]
            damping[todo] /= 2
        u[:, active] = ua - damping * step
        with np.errstate(invalid="ignore", divide="ignore"):
            r[:, active] = residual(u[:, active], active)[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        r, Ts, a2, zeta = residual(u)
    # elastic collisions: the Maxwellian state exactly (a2 = 0, not the rounding of the linear solve)
    a2 = np.where(inelastic, a2, 0.0)
    zeta = np.where(inelastic, zeta, np.broadcast_to(np.asarray(state.zeta, float), shape).reshape(-1))
    left = size(r)
    failed = ~(left <= 1e-10)
    if np.any(failed):
        warnings.warn(
            PointsWarning(
                "no homogeneous state with the fourth cumulants (to first order in them) found at {count} "
                "point(s): the linearised a_2 system gives no equal positive cooling rates there; NaN",
                int(np.count_nonzero(failed)),
            ),
            stacklevel=2,
        )
        Ts, a2 = np.where(failed, np.nan, Ts), np.where(failed, np.nan, a2)
        zeta = np.where(failed, np.nan, zeta)
    large = int(np.count_nonzero(np.max(np.abs(np.nan_to_num(a2)), axis=0) > A2_LIMIT))
    if large:
        warnings.warn(
            PointsWarning(
                f"|a_2,i| above {A2_LIMIT:g} at {{count}} point(s): beyond the first order in the cumulants "
                "that these temperatures assume",
                large,
            ),
            stacklevel=2,
        )
    return NonGaussianState(
        temperatures=Ts.reshape((s,) + shape),
        a2=a2.reshape((s,) + shape),
        zeta=np.sum(x * zeta, axis=0).reshape(shape),
        residual=left.reshape(shape),
    )
