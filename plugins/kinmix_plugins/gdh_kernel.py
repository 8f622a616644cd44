"""The GDH shear viscosity compiled for ``s > 2`` species: eqs. (3.15)-(3.21) in one pass.

The terms are :mod:`kinmix_plugins.gdh_terms`'s elementwise functions (:func:`~kinmix_plugins.gdh_terms.pair_terms`,
:func:`~kinmix_plugins.gdh_terms.self_term`, :func:`~kinmix_plugins.gdh_terms.source_terms`,
:func:`~kinmix_plugins.gdh_terms.eta_c_terms`), compiled; for :data:`~kinmix.theory.cooling_kernel.LANES`
mixtures at a time it builds ``B = tau - lambda zeta`` and ``A``, solves ``B eta^k = A``
(partial pivoting, :func:`kinmix.theory.cooling_kernel.lane_solve`) and sums ``eta_c``, every loop over
the mixtures innermost.  Equal to the numpy route of :mod:`kinmix_plugins.gdh` to rounding (tested).

Importing this module imports numba; the GDH plugin imports it only for ``s > 2``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from kinmix.plugin import thermal_speed_of
from kinmix.plugin.compiled import BUILDING_BLOCKS, LANES, kernel, lane_solve
from kinmix_plugins import gdh_terms

#: njit with the cache keyed on the GDH terms and the kinmix building blocks compiled in
compiled = functools.partial(kernel, gdh_terms, *BUILDING_BLOCKS)

_pair_terms = compiled(inline="always", error_model="numpy")(gdh_terms.pair_terms)
_self_term = compiled(inline="always", error_model="numpy")(gdh_terms.self_term)
_source_terms = compiled(inline="always", error_model="numpy")(gdh_terms.source_terms)
_eta_c_terms = compiled(inline="always", error_model="numpy")(gdh_terms.eta_c_terms)
_speed = compiled(inline="always", error_model="numpy")(thermal_speed_of)


@compiled(inline="always", error_model="numpy")
def _block(src, k0, na, dst):
    """Mixtures ``k0 .. k0 + na`` of a flat ``(..., N)`` array into the lanes of ``dst``."""
    for i in range(src.shape[0]):
        for l in range(na):
            dst[i, l] = src[i, k0 + l]


@compiled(inline="always", error_model="numpy")
def _block_pairs(src, k0, na, dst):
    """:func:`_block` for a pair array ``(s, s, N)``."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            for l in range(na):
                dst[i, j, l] = src[i, j, k0 + l]


@compiled(inline="always", error_model="numpy")
def _system(d, na, s, n, m, sigma, T, v, sij, chi, mu, a, mred, shift, K, source_pref, B, A):
    """``B = tau - lambda zeta`` (eqs. 3.17, 3.20, 3.21) and ``A`` (eq. 3.19) for the lanes."""
    for i in range(s):
        for l in range(na):
            B[i, i, l] = _self_term(n[i, l], sigma[i, l], chi[i, i, l], a[i, i, l], T[i, l], m[i, l], d, K)
        for j in range(s):
            if j == i:
                continue
            for l in range(na):
                cross, tau = _pair_terms(
                    n[i, l], n[j, l], mu[i, j, l], mu[j, i, l], T[i, l], T[j, l],
                    v[i, j, l], sij[i, j, l], chi[i, j, l], a[i, j, l], d, K,
                )  # fmt: skip
                B[i, i, l] += cross
                B[i, j, l] = tau
        for l in range(na):
            B[i, i, l] -= shift[l]
        for l in range(na):
            A[i, l] = 0.0
        for j in range(s):
            for l in range(na):
                A[i, l] += _source_terms(
                    n[i, l], n[j, l], sij[i, j, l], mred[i, j, l], chi[i, j, l], a[i, j, l],
                    mu[j, i, l], T[i, l], T[j, l], m[i, l], m[j, l], d,
                )  # fmt: skip
        for l in range(na):
            A[i, l] = n[i, l] * T[i, l] + source_pref * A[i, l]


@compiled(inline="always", error_model="numpy")
def _eta_c(d, na, s, eta, n, m, T, sij, chi, mu, a, eta_c):
    """The sum of eq. (3.15)'s terms for the lanes, without its prefactor."""
    for l in range(na):
        eta_c[l] = 0.0
    for i in range(s):
        for j in range(s):
            for l in range(na):
                eta_c[l] += _eta_c_terms(
                    eta[j, l], n[i, l], n[j, l], m[i, l], m[j, l], T[i, l], T[j, l],
                    sij[i, j, l], chi[i, j, l], mu[i, j, l], a[i, j, l], d,
                )  # fmt: skip


@compiled(error_model="numpy")
def gdh_flat(n_, m_, sigma_, T_, sij_, chi_, mu_, a_, mred_, shift_, d, K, source_pref, eta_c_pref):
    """``(eta_k_species, eta_c, det_bound)`` for flat arrays of ``N`` mixtures of ``s`` species.

    ``n, m, sigma, T``: ``(s, N)`` densities, masses, diameters, ``T_i`` (at ``T = 1``);
    ``sij, chi, mu, a, mred``: ``(s, s, N)`` ``sigma_ij``, ``chi_ij``, ``mu_ij``, ``alpha_ij``,
    ``m_ij`` (whose ``v_ij = sqrt(2T/m_ij)``, :func:`kinmix.theory.units.thermal_speed_of`);
    ``shift``: ``lambda zeta`` (``(N,)``); the prefactors of eqs. (3.20), (3.19) and (3.15).
    Returns ``eta_i^k`` (``(s, N)``, NaN where the system has no usable pivot), ``eta_c`` and
    ``|det B|`` over the product of the row sums of ``|B|`` (a lower bound of the relative
    determinant, :func:`kinmix_plugins.gdh.relative_determinant`; 0 without a usable pivot).
    """
    s, N = n_.shape
    L = LANES
    eta_out = np.empty((s, N))
    eta_c_out = np.empty(N)
    det_bound = np.empty(N)
    rows = np.empty(L)
    n, m, sigma, T, eta = np.empty((s, L)), np.empty((s, L)), np.empty((s, L)), np.empty((s, L)), np.empty((s, L))
    v, sij, chi = np.empty((s, s, L)), np.empty((s, s, L)), np.empty((s, s, L))
    mu, a, mred = np.empty((s, s, L)), np.empty((s, s, L)), np.empty((s, s, L))
    shift = np.empty(L)
    eta_c = np.empty(L)
    B = np.empty((s, s, L))
    A = np.empty((s, L))
    ok = np.ones(L, dtype=np.bool_)
    scratch = np.empty((2, L))
    for k0 in range(0, N, L):
        na = min(L, N - k0)
        _block(n_, k0, na, n)
        _block(m_, k0, na, m)
        _block(sigma_, k0, na, sigma)
        _block(T_, k0, na, T)
        _block_pairs(sij_, k0, na, sij)
        _block_pairs(chi_, k0, na, chi)
        _block_pairs(mu_, k0, na, mu)
        _block_pairs(a_, k0, na, a)
        _block_pairs(mred_, k0, na, mred)
        for i in range(s):
            for j in range(i + 1):  # v_ij = v_ji (m_ij = m_ji bitwise)
                for l in range(na):
                    v[i, j, l] = _speed(mred[i, j, l], 1.0)
                    v[j, i, l] = v[i, j, l]
        for l in range(na):
            shift[l] = shift_[k0 + l]
        # a literal dimension, so that the powers sigma^(d-1), sigma^d fold to products
        if d == 3:
            _system(3, na, s, n, m, sigma, T, v, sij, chi, mu, a, mred, shift, K, source_pref, B, A)
        else:
            _system(2, na, s, n, m, sigma, T, v, sij, chi, mu, a, mred, shift, K, source_pref, B, A)
        for l in range(na):
            rows[l] = 1.0
        for i in range(s):
            for l in range(na):
                total = 0.0
                for j in range(s):
                    total += abs(B[i, j, l])
                rows[l] *= total
        ok[:na] = True
        lane_solve(na, B, A, s, ok, scratch)
        for l in range(na):
            det = 1.0
            for i in range(s):
                det *= abs(B[i, i, l])
            det_bound[k0 + l] = det / rows[l] if ok[l] else 0.0
            for i in range(s):
                eta[i, l] = A[i, l] if ok[l] else math.nan
        if d == 3:
            _eta_c(3, na, s, eta, n, m, T, sij, chi, mu, a, eta_c)
        else:
            _eta_c(2, na, s, eta, n, m, T, sij, chi, mu, a, eta_c)
        for l in range(na):
            eta_c_out[k0 + l] = eta_c_pref * eta_c[l]
            for i in range(s):
                eta_out[i, k0 + l] = eta[i, l]
    return eta_out, eta_c_out, det_bound
