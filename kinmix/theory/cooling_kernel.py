"""The compiled s-species temperature solve (``s > 2``) of :func:`kinmix.theory.cooling.solve_temperatures`.

The damped Newton iteration on, for each mixture, the unknowns ``v = (ln T_1, ..., ln T_s, w)``
and the equations

    H_i     = ln zeta_i^+ - ln(zeta_i^- + w scale)     (i = 1..s; eq. 3.5.0 with eq. 3.7)
    H_(s+1) = ln sum_i x_i T_i                           (eq. 3.12)

with ``zeta_i^+ = sum_j plus_ij S_ij``, ``zeta_i^- = sum_j minus_ij (T_j/T_i) S_ij``,
``S_ij = sqrt(2 T_i/m_i + 2 T_j/m_j)`` (the coefficients ``plus``, ``minus`` of eq. 3.7 are
:func:`kinmix.theory.cooling_terms.pair_rate_terms`, compiled).  Each species' equation is scaled by its
own gain and loss terms, so a dilute or very heavy species' temperature stays well
determined.  Each step is bounded in ``ln T`` and halved until the sum of the squared
equations decreases; the linear system is solved by Gaussian elimination with partial
pivoting (:func:`lane_solve`).

The mixtures are taken :data:`LANES` at a time, every loop over the lanes innermost so
that the compiler vectorises the arithmetic across mixtures.  A round evaluates every
lane's trial point once; a lane accepts it (and takes its next Newton step) or halves its
step, and a lane whose mixture has converged takes the next one, whose coefficients and
start were computed :data:`LANES` mixtures at a time (:func:`_stage`).  The lanes never
mix: a mixture's result does not depend on the batch it is solved in (tested, bitwise).

Importing this module imports numba; :mod:`kinmix.theory.cooling` imports it only for ``s > 2``,
so the binary theory path stays free of it.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from kinmix.theory import cooling_terms, elementwise, elementwise_compiled
from kinmix.theory.cooling_terms import pair_rate_terms
from kinmix.theory.kernel_cache import kernel

#: the outcome of one mixture's solve
SOLVED = 0  #: converged
NOT_CONVERGED = 1  #: no convergence within the iterations allowed
SINGULAR = 2  #: a Newton system without a usable pivot, or a non-finite step

#: mixtures solved together (a block's arrays stay in the core's cache)
LANES = 64

#: njit with the cache keyed on the formulas compiled in (elementwise_compiled registers root and power)
compiled = functools.partial(kernel, cooling_terms, elementwise, elementwise_compiled)

_rate_terms = compiled(inline="always", error_model="numpy")(pair_rate_terms)


_INV_LN2 = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01  # ln 2 in two parts, the first exact in 32 bits
_LN2_LO = 1.90821492927058770002e-10
_SQRT2 = 1.4142135623730951


@compiled(error_model="numpy")
def exp_into(x, out, bits):
    """``out = exp(x)`` elementwise (1-d arrays; ``bits``: int64 scratch of their size), written so
    that the loops vectorise: ``x = k ln 2 + r`` with ``|r| <= ln 2 / 2``, ``e^r`` by its Taylor
    series to ``r^13`` (remainder below 5e-18), ``2^k`` built in the exponent's bits.  Within 2 ulp
    of the library's ``exp`` (tested); ``inf`` above 709, 0 below -708, NaN for NaN."""
    scale = bits.view(np.float64)
    for l in range(x.size):
        xl = min(max(x[l], -708.0), 709.0)
        k = math.floor(xl * _INV_LN2 + 0.5)
        bits[l] = (np.int64(k) + 1023) << 52
        r = (xl - k * _LN2_HI) - k * _LN2_LO
        p = 1.0 / 6227020800.0
        for c in (479001600.0, 39916800.0, 3628800.0, 362880.0, 40320.0, 5040.0, 720.0, 120.0, 24.0, 6.0, 2.0):
            p = p * r + 1.0 / c
        out[l] = (p * r + 1.0) * r + 1.0
    for l in range(x.size):
        y = out[l] * scale[l]
        if x[l] > 709.0:
            y = math.inf
        elif x[l] < -708.0:
            y = 0.0
        out[l] = y if x[l] == x[l] else x[l]


@compiled(error_model="numpy")
def log_into(x, out, bits):
    """``out = ln(x)`` elementwise (as :func:`exp_into`; ``out`` is not ``x``): ``x = 2^e m`` with ``m`` in
    ``[1/sqrt 2, sqrt 2)``, ``ln m = 2 atanh((m - 1)/(m + 1))`` by its series to ``z^25``.
    Within 2 ulp of the library's ``log`` (tested); zero, negative, subnormal, infinite and NaN
    arguments take the library's value."""
    for l in range(x.size):
        out[l] = x[l]
    raw = out.view(np.int64)
    mantissa = bits.view(np.float64)
    for l in range(x.size):
        b = raw[l]
        bits[l] = (b & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000
        out[l] = float((b >> 52) - 1023)
    for l in range(x.size):
        m = mantissa[l]
        e = out[l]
        if m > _SQRT2:
            m = 0.5 * m
            e = e + 1.0
        z = (m - 1.0) / (m + 1.0)
        w = z * z
        p = 2.0 / 25.0
        for c in (23.0, 21.0, 19.0, 17.0, 15.0, 13.0, 11.0, 9.0, 7.0, 5.0, 3.0):
            p = p * w + 2.0 / c
        out[l] = e * _LN2_HI + (2.0 * z + (z * w * p + e * _LN2_LO))
    for l in range(x.size):
        if not (x[l] >= 2.2250738585072014e-308 and x[l] <= 1.7976931348623157e308):
            out[l] = math.log(x[l])


@compiled(error_model="numpy")
def _balance(na, v, c, s, work, H, J, merit):
    """The equations ``H`` (``(s + 1, L)``), their Jacobian ``J`` (``(s + 1, s + 1, L)``) and the
    sum of their squares ``merit`` (``(L,)``) at ``v`` for the first ``na`` lanes
    (``c``: the lanes' coefficients, :func:`_lanes`; ``work``: :func:`_work`)."""
    plus, minus, m, x, scale = c
    T, invT, u, rp, rm, acc, bits, arg = work
    total, P, M, PR, FR, inv_P, inv_den = acc[0], acc[1], acc[2], acc[3], acc[4], acc[5], acc[6]
    L = v.shape[1]
    n_eq = s + 1
    exp_into(v[:s].reshape(s * L), T.reshape(s * L), bits)  # every lane: the unused ones are harmless
    for l in range(na):
        total[l] = 0.0
    for i in range(s):
        for l in range(na):
            invT[i, l] = 1.0 / T[i, l]
            u[i, l] = T[i, l] / m[i, l]
            total[l] += x[i, l] * T[i, l]
    for i in range(s):
        for l in range(na):
            P[l] = 0.0
            M[l] = 0.0
            PR[l] = 0.0  # sum_j plus_ij / S_ij
            FR[l] = 0.0  # sum_j F_ij / S_ij, F_ij = minus_ij T_j/T_i
        for j in range(s):
            for l in range(na):
                S = math.sqrt(2.0 * (u[i, l] + u[j, l]))  # S_ij (computed twice: a stored copy costs more)
                R = 1.0 / S
                F = minus[i, j, l] * T[j, l] * invT[i, l]
                a = plus[i, j, l] * R
                b = F * R
                P[l] += plus[i, j, l] * S
                M[l] += F * S
                PR[l] += a
                FR[l] += b
                # dS_ij/dy_j = u_j/S_ij (j != i), d(T_j/T_i)/dy_j = T_j/T_i; the diagonal is added below
                rp[j, l] = a * u[j, l]
                rm[j, l] = F * S + b * u[j, l]
        for l in range(na):
            inv_P[l] = 1.0 / P[l]
            inv_den[l] = 1.0 / (M[l] + v[s, l] * scale[l])
        for j in range(s):
            for l in range(na):
                J[i, j, l] = rp[j, l] * inv_P[l] - rm[j, l] * inv_den[l]
        for l in range(na):
            J[i, i, l] += u[i, l] * PR[l] * inv_P[l] - (u[i, l] * FR[l] - M[l]) * inv_den[l]
            J[i, s, l] = -scale[l] * inv_den[l]
            J[s, i, l] = x[i, l] * T[i, l] / total[l]
        for l in range(na):
            arg[i, l] = P[l] * inv_den[l]
    for l in range(na):
        J[s, s, l] = 0.0
        arg[s, l] = total[l]
        merit[l] = 0.0
    log_into(arg.reshape(n_eq * L), H.reshape(n_eq * L), bits)
    for i in range(s + 1):
        for l in range(na):
            merit[l] += H[i, l] * H[i, l]


@compiled(error_model="numpy")
def _work(s, L):
    """Scratch arrays of :func:`_balance` for ``s`` species and ``L`` lanes."""
    return (
        np.empty((s, L)),
        np.empty((s, L)),
        np.empty((s, L)),
        np.empty((s, L)),
        np.empty((s, L)),
        np.empty((7, L)),
        np.empty((s + 1) * L, dtype=np.int64),
        np.ones((s + 1, L)),
    )


@compiled(error_model="numpy")
def lane_solve(na, A, b, n, ok, scratch):
    """``b <- A^{-1} b`` for the first ``na`` lanes of ``A`` (``(n, n, L)``) and ``b`` (``(n, L)``)
    by Gaussian elimination with partial pivoting (``A`` is overwritten); ``ok[l]`` becomes False
    where a pivot is zero or not finite (that lane's ``b`` is then meaningless).
    ``scratch``: a ``(2, L)`` array.

    Each column's largest entry is found for all lanes at once; only a lane whose
    pivot is off the diagonal (a few per cent of the columns of the Newton systems
    here) searches and swaps rows on its own.
    """
    big = scratch[0]
    f = scratch[1]
    for c in range(n):
        for l in range(na):
            big[l] = abs(A[c, c, l])
        for r in range(c + 1, n):
            for l in range(na):
                big[l] = max(big[l], abs(A[r, c, l]))
        for l in range(na):
            if abs(A[c, c, l]) == big[l] and big[l] > 0.0 and big[l] < math.inf:
                continue
            p = c
            top = abs(A[c, c, l])
            for r in range(c + 1, n):
                if abs(A[r, c, l]) > top:
                    top = abs(A[r, c, l])
                    p = r
            if not (top > 0.0 and top < math.inf):
                ok[l] = False
                for j in range(c, n):
                    A[c, j, l] = 1.0 if j == c else 0.0
                continue
            for j in range(c, n):
                A[c, j, l], A[p, j, l] = A[p, j, l], A[c, j, l]
            b[c, l], b[p, l] = b[p, l], b[c, l]
        for l in range(na):
            big[l] = 1.0 / A[c, c, l]
        for r in range(c + 1, n):
            for l in range(na):
                f[l] = A[r, c, l] * big[l]
            for j in range(c + 1, n):
                for l in range(na):
                    A[r, j, l] -= f[l] * A[c, j, l]
            for l in range(na):
                b[r, l] -= f[l] * b[c, l]
    for c in range(n - 1, -1, -1):
        for j in range(c + 1, n):
            for l in range(na):
                b[c, l] -= A[c, j, l] * b[j, l]
        for l in range(na):
            b[c, l] /= A[c, c, l]


@compiled(error_model="numpy")
def _lanes(s, L):
    """The lanes' coefficients: ``plus``, ``minus`` (``(s, s, L)``), ``m``, ``x`` (``(s, L)``), ``scale``."""
    return np.empty((s, s, L)), np.empty((s, s, L)), np.empty((s, L)), np.empty((s, L)), np.empty(L)


@compiled(error_model="numpy")
def _stage(k0, mixtures, stage, s):
    """The coefficients of eq. (3.7) (:func:`kinmix.theory.cooling_terms.pair_rate_terms`) and the start of
    mixtures ``k0, k0 + 1, ...`` (as many as ``stage`` holds, or are left) into ``stage``;
    returns how many.  The start: equal temperatures and the energy-weighted mean rate,
    ``w = sum_i x_i (zeta_i^+ - zeta_i^-) / scale`` with ``scale = sum_i x_i zeta_i^+``."""
    n, m, x, sij, chi, mu, a, d, C = mixtures
    pl, mi, mk, xk, scale, w, gain, loss = stage
    cnt = min(pl.shape[2], x.shape[1] - k0)
    for i in range(s):
        for l in range(cnt):
            mk[i, l] = m[i, k0 + l]
            xk[i, l] = x[i, k0 + l]
    for l in range(cnt):
        gain[l] = 0.0
        loss[l] = 0.0
    for i in range(s):
        for j in range(s):
            same = 1.0 if i == j else 0.0
            for l in range(cnt):
                k = k0 + l
                p, q = _rate_terms(
                    n[j, k], sij[i, j, k], chi[i, j, k], mu[j, i, k], a[i, j, k], mk[i, l], mk[j, l], same, d, C
                )
                pl[i, j, l] = p
                mi[i, j, l] = q
                S = math.sqrt(2.0 * (1.0 / mk[i, l] + 1.0 / mk[j, l]))
                gain[l] += xk[i, l] * (p * S)
                loss[l] += xk[i, l] * ((p - q) * S)
    for l in range(cnt):
        scale[l] = gain[l]
        w[l] = loss[l] / gain[l]
    return cnt


@compiled(inline="always", error_model="numpy")
def _copy_lane(src, a, dst, b, s):
    """Lane ``a``'s coefficients (:func:`_lanes`: ``plus, minus, m, x, scale``) of ``src`` to lane ``b`` of ``dst``."""
    for i in range(s):
        dst[2][i, b] = src[2][i, a]
        dst[3][i, b] = src[3][i, a]
        for j in range(s):
            dst[0][i, j, b] = src[0][i, j, a]
            dst[1][i, j, b] = src[1][i, j, a]
    dst[4][b] = src[4][a]


@compiled(inline="always", error_model="numpy")
def _load(l, slot, stage, c, s, v):
    """Staged mixture ``slot`` (:func:`_stage`) into lane ``l``, at its start."""
    _copy_lane(stage, slot, c, l, s)
    for i in range(s):
        v[i, l] = 0.0
    v[s, l] = stage[5][slot]


@compiled(error_model="numpy")
def solve_flat(densities, m, x, sij, chi, mu, a, d, C, max_newton, max_step, max_halvings, merit_floor):
    """``(T, zeta, iterations, status)`` for ``N`` flat mixtures: ``densities``, masses ``m`` and
    fractions ``x`` (``(s, N)``), ``sigma_ij``, ``chi_ij``, ``mu_ij``, ``alpha_ij`` (``(s, s, N)``), the
    dimension and :func:`~kinmix.theory.cooling_terms.cooling_prefactor`: ``T_i/T`` normalised by eq. (3.12), the
    cooling rate ``zeta_1`` there (eq. 3.7), the Newton steps taken and a status (:data:`SOLVED`, ...).

    Each round evaluates every lane's trial point once; a lane accepts it (then takes a
    Newton step from it) or halves its step, and a finished lane takes the next mixture.
    """
    mixtures = (densities, m, x, sij, chi, mu, a, d, C)
    s, N = x.shape
    n = s + 1
    L = LANES
    T_out = np.empty((s, N))
    zeta = np.empty(N)
    iterations = np.zeros(N, dtype=np.int64)
    status = np.zeros(N, dtype=np.int64)
    work = _work(s, L)
    c = _lanes(s, L)
    pl, mi, mk, xk, scale = c
    v = np.zeros((n, L))  # the accepted point
    trial = np.zeros((n, L))  # the point evaluated next
    step = np.zeros((n, L))
    rhs = np.empty((n, L))
    H = np.empty((n, L))
    J = np.empty((n, n, L))
    merit = np.empty(L)  # at the accepted point
    merit_trial = np.empty(L)
    t = np.ones(L)
    scratch = np.empty((2, L))
    ok = np.zeros(L, dtype=np.bool_)
    fresh = np.zeros(L, dtype=np.bool_)
    wants_step = np.zeros(L, dtype=np.bool_)
    accepted = np.zeros(L, dtype=np.bool_)
    halved = np.zeros(L, dtype=np.bool_)
    big, size, vmax, bound = np.zeros(L), np.zeros(L), np.ones(L), np.ones(L)
    outcome = np.zeros(L, dtype=np.int64)
    halvings = np.zeros(L, dtype=np.int64)
    steps = np.zeros(L, dtype=np.int64)
    index = np.zeros(L, dtype=np.int64)
    stage = _lanes(s, L) + (np.empty(L), np.empty(L), np.empty(L))
    staged = _stage(0, mixtures, stage, s)
    na = staged
    for l in range(na):
        index[l] = l
        _load(l, l, stage, c, s, trial)
        fresh[l] = True
    queued = na  # the next mixture to take a lane
    stage_start, staged = queued, _stage(queued, mixtures, stage, s)
    while na > 0:
        _balance(na, trial, c, s, work, H, J, merit_trial)
        for l in range(na):  # accept the trial point, or halve the step, or stop
            outcome[l] = -1
            wants_step[l] = False
            accepted[l] = fresh[l] or merit_trial[l] < merit[l]
            halved[l] = False
            if accepted[l]:
                fresh[l] = False
                merit[l] = merit_trial[l]
                if merit[l] == 0.0:
                    outcome[l] = SOLVED
                elif steps[l] >= max_newton:
                    outcome[l] = NOT_CONVERGED
                else:
                    wants_step[l] = True
            elif halvings[l] < max_halvings:
                halved[l] = True
                halvings[l] += 1
                t[l] *= 0.5
            else:  # no step lowers the residual: at its rounding floor, that is the solution
                outcome[l] = SOLVED if merit[l] <= merit_floor else NOT_CONVERGED
        for i in range(n):
            for l in range(na):
                if accepted[l]:
                    v[i, l] = trial[i, l]
                elif halved[l]:
                    trial[i, l] = v[i, l] + t[l] * step[i, l]
                rhs[i, l] = -H[i, l]
        ok[:na] = True
        lane_solve(na, J, rhs, n, ok, scratch)
        # the Newton steps: bounded in ln T, and finite
        for l in range(na):
            big[l] = 0.0
            size[l] = 0.0
            vmax[l] = 1.0
        for i in range(n):
            for l in range(na):
                r = abs(rhs[i, l])
                if not (r <= math.inf):  # NaN
                    ok[l] = False
                elif r == math.inf:
                    ok[l] = False
                elif i < s:
                    big[l] = max(big[l], r)
        for l in range(na):
            bound[l] = max_step / big[l] if big[l] > max_step else 1.0
        for i in range(n):
            for l in range(na):
                if wants_step[l]:
                    step[i, l] = rhs[i, l] * bound[l]
                    trial[i, l] = v[i, l] + step[i, l]
                    size[l] = max(size[l], abs(step[i, l]))
                    vmax[l] = max(vmax[l], abs(v[i, l]))
        for l in range(na):
            if not wants_step[l]:
                continue
            steps[l] += 1
            if not ok[l]:
                outcome[l] = SOLVED if merit[l] <= merit_floor else SINGULAR
            elif size[l] <= 1e-12 * vmax[l]:  # converged: the step is taken without evaluating its end
                for i in range(n):
                    v[i, l] = trial[i, l]
                outcome[l] = SOLVED
            else:
                t[l] = 1.0
                halvings[l] = 0
        l = 0
        while l < na:
            if outcome[l] < 0:
                l += 1
                continue
            _finish(l, index[l], steps[l], outcome[l], v, c, s, T_out, zeta, iterations, status)
            steps[l] = 0
            if queued < N:  # the next mixture takes the lane
                if queued == stage_start + staged:
                    stage_start, staged = queued, _stage(queued, mixtures, stage, s)
                index[l] = queued
                _load(l, queued - stage_start, stage, c, s, trial)
                fresh[l] = True
                queued += 1
                l += 1
                continue
            na -= 1
            if l < na:  # the last active lane takes this one's place
                e = na
                index[l], outcome[l], steps[l] = index[e], outcome[e], steps[e]
                merit[l], t[l], halvings[l] = merit[e], t[e], halvings[e]
                fresh[l] = fresh[e]
                for i in range(n):
                    v[i, l] = v[i, e]
                    trial[i, l] = trial[i, e]
                    step[i, l] = step[i, e]
                _copy_lane(c, e, c, l, s)
    return T_out, zeta, iterations, status


@compiled(inline="always", error_model="numpy")
def _finish(l, k, it, outcome, v, c, s, T_out, zeta, iterations, status):
    """Lane ``l``'s outcome as mixture ``k``'s: ``T_i/T`` with ``sum_i x_i T_i = 1`` (eq. 3.12) and
    ``zeta_1 = zeta_1^+ - zeta_1^-`` there (eq. 3.7)."""
    pl, mi, mk, xk, _ = c
    iterations[k] = it
    status[k] = outcome
    total = 0.0
    for i in range(s):
        total += xk[i, l] * math.exp(v[i, l])
    for i in range(s):
        T_out[i, k] = math.exp(v[i, l]) / total
    P = 0.0
    M = 0.0
    for j in range(s):
        S = math.sqrt(2.0 * (T_out[0, k] / mk[0, l] + T_out[j, k] / mk[j, l]))
        P += pl[0, j, l] * S
        M += mi[0, j, l] * (T_out[j, k] / T_out[0, k]) * S
    zeta[k] = P - M
