"""Collision integrals of the Sonine expansion of the Enskog shear-viscosity equations (docs/theory.md).

For one ordered pair ``(i, j)`` of Maxwellians at their own temperatures, the velocities are written
in the pair's reduced variables (the cross term of the two Gaussians removed)

    x_i = c G + s g,    x_j = s G - c g,    c^2 = a_i/(a_i + a_j),  s^2 = a_j/(a_i + a_j),

with ``a_i = m_i/(2 T_i)``, so that ``f_i f_j dV_i dV_j = n_i n_j pi^(-d) exp(-G^2 - g^2) dG dg`` and
the relative velocity is ``g/sqrt(B)``, ``B = a_i a_j/(a_i + a_j)``.  A collision takes
``x_i -> x_i - kappa (sigma.g) sigma``, ``kappa = mu_ji (1 + alpha_ij)/s``.  Every integral here is
then a polynomial in ``G``, ``g`` and ``sigma`` times ``Theta(sigma.g) (sigma.g) exp(-G^2 - g^2)``;
its value depends on the mixture through ``(c, kappa)`` alone.

The quadrature is exact to rounding for such integrands.  The contracted integrand is a rotation
invariant, so ``sigma`` is fixed along the last axis (the sphere contributes its area) and, for
``d = 3``, the part of ``G`` normal to ``sigma`` along the first axis (the circle contributes
``2 pi``).  The remaining coordinates are Gaussian (Gauss-Hermite), squared radii (Gauss-Laguerre),
an azimuth (the trapezoid rule, exact for trigonometric polynomials) and ``u = sigma.g > 0``, whose
half-line integral ``int_0^inf u F(u) exp(-u^2) du`` splits into the even part of ``F`` (Gauss-Laguerre
in ``u^2``) and the odd part (Gauss-Hermite on the whole line).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from kinmix.plugin import flat_species

#: largest number of quadrature points held at once (memory: a few arrays of this many doubles per order)
CHUNK = 8192


def sonine_index(d: int) -> float:
    """The Laguerre index ``d/2 + 1`` of the Sonine polynomials of the traceless-tensor channel."""
    return d / 2 + 1


def sonine_values(u, order: int, d: int) -> np.ndarray:
    """``S_p(u) = L_p^(d/2+1)(u)`` for ``p < order``, shape ``(order,) + u.shape`` (three-term recurrence)."""
    a = sonine_index(d)
    u = np.asarray(u, dtype=float)
    out = np.empty((order,) + u.shape)
    out[0] = 1.0
    if order > 1:
        out[1] = 1 + a - u
    for k in range(1, order - 1):
        out[k + 1] = ((2 * k + 1 + a - u) * out[k] - (k + a) * out[k - 1]) / (k + 1)
    return out


@functools.lru_cache(maxsize=None)
def sonine_norms(order: int, d: int) -> np.ndarray:
    """``<x^4 S_p(x^2)^2>`` over ``exp(-x^2)/pi^(d/2)`` in ``d`` dimensions: ``Gamma(p + d/2 + 2)/(p! Gamma(d/2))``."""
    return np.array(
        [math.exp(math.lgamma(p + d / 2 + 2) - math.lgamma(p + 1) - math.lgamma(d / 2)) for p in range(order)]
    )


def pair_parameters(m_i, m_j, T_i, T_j, mu_ji, alpha_ij):
    """``(c, kappa, B, a_j)`` of the reduced variables above for the ordered pair ``(i, j)`` (elementwise):
    ``a_i = m_i/(2 T_i)``, ``c^2 = a_i/(a_i + a_j)``, ``kappa = mu_ji (1 + alpha_ij)/s``,
    ``B = a_i a_j/(a_i + a_j)``."""
    a_i, a_j = m_i / (2 * T_i), m_j / (2 * T_j)
    c = np.sqrt(a_i / (a_i + a_j))
    s = np.sqrt(a_j / (a_i + a_j))
    return c, mu_ji * (1 + alpha_ij) / s, a_i * a_j / (a_i + a_j), a_j


def pair_prefactor(chi, sigma_ij, n_i, n_j, B, d: int):
    """``P_ij = chi_ij sigma_ij^(d-1) n_i n_j pi^(-d) B^(-1/2)``: the reduced integrals times it are the
    collision integrals of the pair (``f_i f_j dV_i dV_j = n_i n_j pi^(-d) exp(-G^2 - g^2) dG dg``,
    ``|g_ij| = |g|/sqrt(B)``, the contact factor ``chi_ij sigma_ij^(d-1)``)."""
    return chi * sigma_ij ** (d - 1) * n_i * n_j * math.pi ** (-d) / np.sqrt(B)


def flat_inputs(mixture, chi, temperatures):
    """``(n, m, sigma, T)`` of shape ``(s, K)`` and ``chi, alpha`` of shape ``(s, s, K)``, ``K`` the mixtures
    (:func:`kinmix.plugin.flat_species`)."""
    s, shape = mixture.n_species, tuple(mixture.shape)
    n, m, sig, T = (
        flat_species(s, shape, v, 1) for v in (mixture.densities, mixture.masses, mixture.diameters, temperatures)
    )
    return n, m, sig, T, flat_species(s, shape, chi, 2), flat_species(s, shape, mixture.alpha_ij, 2)


def real_fourier(samples) -> np.ndarray:
    """The coefficients ``(1, cos phi, sin phi, ..., cos D phi, sin D phi)`` of a trigonometric polynomial
    of degree ``D`` from its ``M = 2 D + 1`` samples at ``phi = 2 pi k/M`` (axis 0; a discrete Fourier
    transform, exact)."""
    M = samples.shape[0]
    F = np.fft.rfft(samples, axis=0) / M  # (D + 1, ...)
    coef = np.empty((M,) + F.shape[1:])
    coef[0] = F[0].real
    coef[1::2] = 2 * F[1:].real
    coef[2::2] = -2 * F[1:].imag
    return coef


def half_line_rule(n_laguerre: int, n_hermite: int):
    """Nodes ``u`` and weights ``w`` with ``sum w F(u) = int_0^inf u F(u) exp(-u^2) du`` for polynomial ``F``.

    Exact for the even part of ``F`` to degree ``4 n_laguerre - 2`` (Gauss-Laguerre in ``y = u^2``,
    taken at ``+-sqrt(y)``) and for its odd part to degree ``2 n_hermite - 2`` (``(1/2) int_R u F
    exp(-u^2)`` by Gauss-Hermite, whose symmetric nodes sum the even part of ``u F`` to zero).
    """
    y, wl = np.polynomial.laguerre.laggauss(n_laguerre)
    h, wh = np.polynomial.hermite.hermgauss(n_hermite)
    r = np.sqrt(y)
    return np.concatenate([r, -r, h]), np.concatenate([wl / 4, wl / 4, wh * h / 2])


@functools.lru_cache(maxsize=None)
def rule(d: int, degree: int):
    """``(weights, G, g)``: a rule for ``int dG dg exp(-G^2 - g^2) int dsigma Theta(sigma.g) (sigma.g) F``
    exact for rotation-invariant polynomial ``F`` of total degree ``<= degree`` in ``G`` and ``g``.

    ``G``, ``g``: shape ``(P, d)``; ``sigma`` is the unit vector of the last axis.
    """
    n_h = degree // 2 + 1  # Gauss-Hermite: exact to degree 2 n - 1
    n_l = degree // 4 + 1  # Gauss-Laguerre in a squared radius (degree / 2 in it)
    u, wu = half_line_rule(n_l, (degree + 1) // 2 + 1)
    gh, wgh = np.polynomial.hermite.hermgauss(n_h)
    sphere = 2 * math.pi ** (d / 2) / math.gamma(d / 2)
    if d == 2:
        Gx, Gz, gx, uu = np.meshgrid(gh, gh, gh, u, indexing="ij")
        w = np.einsum("a,b,c,e->abce", wgh, wgh, wgh, wu) * sphere
        G = np.stack([Gx.ravel(), Gz.ravel()], axis=1)
        g = np.stack([gx.ravel(), uu.ravel()], axis=1)
        return w.ravel(), G, g
    if d != 3:
        raise ValueError(f"d = {d}: the Sonine integrals are written for d = 2 and 3")
    t, wt = np.polynomial.laguerre.laggauss(n_l)
    n_theta = degree + 1
    theta = 2 * math.pi * np.arange(n_theta) / n_theta
    wtheta = np.full(n_theta, 2 * math.pi / n_theta)
    Gz, t1, t2, th, uu = np.meshgrid(gh, t, t, theta, u, indexing="ij")
    # d^2 G_perp = (1/2) dt1 dtheta1 (theta1 -> 2 pi), d^2 g_perp = (1/2) dt2 dtheta
    w = np.einsum("a,b,c,e,f->abcef", wgh, wt / 2 * 2 * math.pi, wt / 2, wtheta, wu) * sphere
    r1, r2 = np.sqrt(t1.ravel()), np.sqrt(t2.ravel())
    G = np.stack([r1, np.zeros_like(r1), Gz.ravel()], axis=1)
    g = np.stack([r2 * np.cos(th.ravel()), r2 * np.sin(th.ravel()), uu.ravel()], axis=1)
    return w.ravel(), G, g


def _traceless_contraction(x, y, x2, y2, d):
    """``(x x)_T : (y y)_T = (x.y)^2 - x^2 y^2/d`` along the last axis."""
    return np.einsum("...k,...k->...", x, y) ** 2 - x2 * y2 / d


def _collision_points(w, G, g, c, s, kappa):
    """The rule's points a block of :data:`CHUNK` at a time: ``(w, x_i, x_j, x_i', x_i^2, x_j^2, x_i'^2)`` with
    ``x_i = c G + s g``, ``x_j = s G - c g`` and ``x_i' = x_i - kappa (sigma.g) sigma`` (``sigma`` the last axis)."""
    for start in range(0, w.size, CHUNK):
        sl = slice(start, start + CHUNK)
        wk, Gk, gk = w[sl], G[sl], g[sl]
        xi = c * Gk + s * gk
        xj = s * Gk - c * gk
        xp = xi.copy()
        xp[:, -1] -= kappa * gk[:, -1]
        xi2, xj2, xp2 = (np.einsum("pk,pk->p", v, v) for v in (xi, xj, xp))
        yield wk, xi, xj, xp, xi2, xj2, xp2


def pair_integrals(c: float, kappa: float, order: int, d: int):
    """The reduced collision integrals of one ordered pair ``(i, j)`` at ``(c, kappa)``.

    Returns ``(self_, cross, source)``:

    - ``self_[q, p] = int [Psi_q(x_i') - Psi_q(x_i)] : Psi_p(x_i)``,
    - ``cross[q, p] = int [Psi_q(x_i') - Psi_q(x_i)] : Psi_p(x_j)``,
    - ``source[q] = int sigma . [Psi_q(x_i') - Psi_q(x_i)] . x_j``,

    each ``int`` being ``int dG dg exp(-G^2 - g^2) int dsigma Theta(sigma.g) (sigma.g)``, with
    ``Psi_p(x) = (x x - x^2 I/d) S_p(x^2)``.
    """
    s = math.sqrt(max(1.0 - c * c, 0.0))
    w, G, g = rule(d, 4 * order)
    self_ = np.zeros((order, order))
    cross = np.zeros((order, order))
    source = np.zeros(order)
    for wk, xi, xj, xp, xi2, xj2, xp2 in _collision_points(w, G, g, c, s, kappa):
        Si, Sj, Sp = sonine_values(xi2, order, d), sonine_values(xj2, order, d), sonine_values(xp2, order, d)
        # [Psi_q(x') - Psi_q(x)] : Psi_p(y) = S_q(x'^2) S_p(y^2) (x'x')_T:(yy)_T - S_q(x^2) S_p(y^2) (xx)_T:(yy)_T
        for y, y2, Sy, out in ((xi, xi2, Si, self_), (xj, xj2, Sj, cross)):
            after = wk * _traceless_contraction(xp, y, xp2, y2, d)
            before = wk * _traceless_contraction(xi, y, xi2, y2, d)
            out += (Sp * after) @ Sy.T - (Si * before) @ Sy.T
        # sigma . (x x)_T . y = x_z (x.y) - y_z x^2/d
        after = wk * (xp[:, -1] * np.einsum("pk,pk->p", xp, xj) - xj[:, -1] * xp2 / d)
        before = wk * (xi[:, -1] * np.einsum("pk,pk->p", xi, xj) - xj[:, -1] * xi2 / d)
        source += Sp @ after - Si @ before
    return self_, cross, source


def scalar_sonine(u, d):
    """``S(u) = L_2^(d/2-1)(u) = u^2/2 - (d + 2) u/2 + d (d + 2)/8``: the fourth-cumulant polynomial of the
    zeroth order ``f_i,M [1 + a_2,i S(x_i^2)]``."""
    return u * u / 2 - (d + 2) * u / 2 + d * (d + 2) / 8


def shifted_sonine(u, d):
    """``S(u) - S'(u) = L_2^(d/2)(u)``: ``-V_x^(-1) dF/dV_x`` of ``F = f_M (1 + a S)`` is
    ``2 a_i f_M [1 + a (S - S')]``, the weight of a shear-shifted non-Gaussian partner."""
    return u * u / 2 - (d + 4) * u / 2 + (d + 2) * (d + 4) / 8


def weighted_pair_integrals(c: float, kappa: float, order: int, d: int):
    """The first-order corrections in the fourth cumulants of one ordered pair ``(i, j)`` at ``(c, kappa)``.

    Returns ``(self_a, cross_a, source_i, source_j)``, the integrals of :func:`pair_integrals` with one more
    factor in the integrand: ``S(x_j^2)`` (``self_a``: the partner ``f_j^(0)`` of ``J[f_i^(1), f_j^(0)]``),
    ``S(x_i^2)`` (``cross_a``: ``f_i^(0)`` of ``J[f_i^(0), f_j^(1)]``; ``source_i``), and
    ``S(x_j^2) - S'(x_j^2)`` (``source_j``: the shifted partner).  The integrands have degree
    ``4 order + 4``, for which the rule is exact.
    """
    s = math.sqrt(max(1.0 - c * c, 0.0))
    w, G, g = rule(d, 4 * order + 4)
    self_a = np.zeros((order, order))
    cross_a = np.zeros((order, order))
    source_i = np.zeros(order)
    source_j = np.zeros(order)
    for wk, xi, xj, xp, xi2, xj2, xp2 in _collision_points(w, G, g, c, s, kappa):
        Si, Sj, Sp = sonine_values(xi2, order, d), sonine_values(xj2, order, d), sonine_values(xp2, order, d)
        wi, wj = wk * scalar_sonine(xi2, d), wk * scalar_sonine(xj2, d)
        for y, y2, Sy, weight, out in ((xi, xi2, Si, wj, self_a), (xj, xj2, Sj, wi, cross_a)):
            after = weight * _traceless_contraction(xp, y, xp2, y2, d)
            before = weight * _traceless_contraction(xi, y, xi2, y2, d)
            out += (Sp * after) @ Sy.T - (Si * before) @ Sy.T
        after = xp[:, -1] * np.einsum("pk,pk->p", xp, xj) - xj[:, -1] * xp2 / d
        before = xi[:, -1] * np.einsum("pk,pk->p", xi, xj) - xj[:, -1] * xi2 / d
        for weight, acc in ((wi, source_i), (wk * shifted_sonine(xj2, d), source_j)):
            acc += Sp @ (weight * after) - Si @ (weight * before)
    return self_a, cross_a, source_i, source_j


# ------------------------------------------------------------------ the integrals as functions of (c, kappa)
def _pmul(a, b):
    """Product of polynomials in ``kappa`` stored along axis ``-2`` (coefficients) over points (axis ``-1``)."""
    out = np.zeros(a.shape[:-2] + (a.shape[-2] + b.shape[-2] - 1, a.shape[-1]))
    for k in range(b.shape[-2]):
        out[..., k : k + a.shape[-2], :] += a * b[..., k : k + 1, :]
    return out


def _sonine_poly(U, order, d):
    """``S_p(U(kappa))`` for ``p < order`` as polynomials in ``kappa``, ``U`` given by its coefficients
    ``(3, P)``: shape ``(order, 2 order - 1, P)`` (the recurrence of :func:`sonine_values`)."""
    a = sonine_index(d)
    K = 2 * order - 1
    out = np.zeros((order, K, U.shape[-1]))
    out[0, 0] = 1.0
    if order > 1:
        out[1, :3] = -U
        out[1, 0] += 1 + a
    for k in range(1, order - 1):
        uS = _pmul(out[k, : 2 * k + 1], U)
        nxt = (2 * k + 1 + a) * out[k, : 2 * k + 3] - (k + a) * out[k - 1, : 2 * k + 3]
        nxt[: 2 * k + 3] -= uS
        out[k + 1, : 2 * k + 3] = nxt / (k + 1)
    return out


def kappa_polynomials(c: float, order: int, d: int):
    """The integrals of :func:`pair_integrals` as polynomials in ``kappa`` at ``c``: coefficient arrays
    ``self_[k, q, p]``, ``cross[k, q, p]``, ``source[k, q]`` of ``kappa^k``, ``k <= 2 order``.

    ``x_i' = x_i - kappa u sigma`` is expanded exactly: ``x_i'^2 = x_i^2 - 2 kappa u x_i.sigma + kappa^2 u^2``.
    """
    s = math.sqrt(max(1.0 - c * c, 0.0)) if abs(c) <= 1 else 0.0
    return _kappa_polynomials(c, s, order, d)


def _kappa_polynomials(c, s, order, d):
    w, G, g = rule(d, 4 * order)
    K = 2 * order + 1
    self_ = np.zeros((K, order, order))
    cross = np.zeros((K, order, order))
    source = np.zeros((K, order))
    for start in range(0, w.size, CHUNK):
        sl = slice(start, start + CHUNK)
        wk, Gk, gk = w[sl], G[sl], g[sl]
        xi = c * Gk + s * gk
        xj = s * Gk - c * gk
        u = gk[:, -1]
        xiz = xi[:, -1]
        xi2, xj2 = np.einsum("pk,pk->p", xi, xi), np.einsum("pk,pk->p", xj, xj)
        U = np.stack([xi2, -2 * u * xiz, u * u])
        Sp = _sonine_poly(U, order, d)  # (order, 2 order - 1, P)
        Si = sonine_values(xi2, order, d)
        for y, y2, out in ((xi, xi2, self_), (xj, xj2, cross)):
            Sy = sonine_values(y2, order, d)
            xy, yz = np.einsum("pk,pk->p", xi, y), y[:, -1]
            # (x'.y)^2 - x'^2 y^2/d, x'.y = x.y - kappa u y_z
            after = np.stack([xy * xy - xi2 * y2 / d, -2 * u * (xy * yz - xiz * y2 / d), u * u * (yz * yz - y2 / d)])
            term = _pmul(Sp, after * wk)  # (order, K, P)
            out += (term.reshape(-1, term.shape[-1]) @ Sy.T).reshape(order, K, order).transpose(1, 0, 2)
            out[0] -= (Si * (wk * (xy * xy - xi2 * y2 / d))) @ Sy.T
        # sigma.(x'x')_T.x_j = x'_z (x'.x_j) - x_jz x'^2/d, x'_z = x_z - kappa u
        xij, xjz = np.einsum("pk,pk->p", xi, xj), xj[:, -1]
        after = np.stack(
            [xiz * xij - xjz * xi2 / d, -u * xij - xiz * u * xjz + 2 * xjz * u * xiz / d, u * u * xjz - xjz * u * u / d]
        )
        source += _pmul(Sp, after * wk).sum(axis=-1).T
        source[0] -= Si @ (wk * (xiz * xij - xjz * xi2 / d))
    return self_, cross, source


def build_tables(order: int, d: int):
    """Fourier-in-``phi`` and power-in-``kappa`` coefficients of the integrals, ``c = cos phi``, ``s = sin phi``.

    Each integral is a polynomial in ``c``, ``s`` of degree ``<= 4 order`` (that of the integrand in the
    velocities), so a trigonometric polynomial in ``phi``: its ``M = 8 order + 1`` samples at equal
    steps give it exactly (a discrete Fourier transform).  Returns ``(self_, cross, source)`` with a
    leading harmonic axis ``(1, cos phi, sin phi, ..., cos D phi, sin D phi)``, ``D = 4 order``.
    """
    D = 4 * order
    M = 2 * D + 1
    phis = 2 * math.pi * np.arange(M) / M
    samples = [_kappa_polynomials(math.cos(p), math.sin(p), order, d) for p in phis]
    return tuple(real_fourier(np.stack([smp[part] for smp in samples])) for part in range(3))


def harmonics(phi, D):
    """``(1, cos phi, sin phi, ..., cos D phi, sin D phi)`` of an array ``phi``: shape ``(2 D + 1,) + phi.shape``."""
    n = np.arange(1, D + 1).reshape((-1,) + (1,) * np.ndim(phi))
    out = np.empty((2 * D + 1,) + np.shape(phi))
    out[0] = 1.0
    out[1::2] = np.cos(n * phi)
    out[2::2] = np.sin(n * phi)
    return out


def table_block(table, order: int) -> np.ndarray:
    """The part of one table of :func:`build_tables` (of any order ``>= order``) that the integrals of
    ``order`` terms use: harmonics up to ``D = 4 order``, powers of ``kappa`` up to ``2 order`` and the
    indices ``q, p < order``, shape ``(2 D + 1, 2 order + 1) + (order,) * (table.ndim - 2)``.

    The integral of ``(q, p)`` is a polynomial in ``c = cos phi``, ``s = sin phi`` of degree
    ``4 + 2 q + 2 p <= 4 order`` (that of its integrand in the velocities), so the harmonics above
    ``4 order`` of the block are zero but for the rounding of the transform (``1e-15`` of the largest
    coefficient in the shipped tables)."""
    D = min(4 * order, (table.shape[0] - 1) // 2)
    return table[: 2 * D + 1, : 2 * order + 1][(slice(None), slice(None)) + (slice(0, order),) * (table.ndim - 2)]


def evaluate_tables(tables, c, kappa, order):
    """The integrals of :func:`pair_integrals` at arrays ``c``, ``kappa`` (shape ``S``) from
    :func:`build_tables` (of any order ``>= order``): ``(self_, cross, source)`` of shapes
    ``S + (order, order)``, ``S + (order, order)``, ``S + (order,)``; the harmonics of :func:`table_block`."""
    blocks = [table_block(t, order) for t in tables]
    H, K = blocks[0].shape[:2]
    phi = np.arctan2(np.sqrt(np.maximum(1 - c * c, 0.0)), c)
    basis = harmonics(phi, (H - 1) // 2)  # (H,) + S
    powers = np.asarray(kappa)[None] ** np.arange(K).reshape((-1,) + (1,) * np.ndim(c))
    weights = basis[:, None] * powers[None]  # (H, K) + S
    flat_w = weights.reshape((H * K, -1)).T
    shape = np.shape(c)
    return tuple((flat_w @ b.reshape(H * K, -1)).reshape(shape + b.shape[2:]) for b in blocks)


#: highest order of the shipped tables (higher orders are built in memory on first use)
TABLE_ORDER = 6
TABLE_FILE = Path(__file__).with_name("sonine_tables.npz")


@functools.lru_cache(maxsize=1)
def _shipped() -> dict:
    """The arrays of ``sonine_tables.npz``, read once for both dimensions (``{}`` if it is missing)."""
    if not TABLE_FILE.exists():
        return {}
    with np.load(TABLE_FILE) as data:
        return {key: np.array(data[key]) for key in data.files}


@functools.lru_cache(maxsize=None)
def tables(order: int, d: int):
    """The tables of :func:`build_tables` for at least ``order``: the shipped ones (``sonine_tables.npz``,
    made by ``python -m kinmix_plugins.sonine_integrals``) up to :data:`TABLE_ORDER`, else built now."""
    data = _shipped()
    if order <= TABLE_ORDER and f"self_{d}" in data and data[f"self_{d}"].shape[2] >= order:
        return tuple(data[f"{part}_{d}"] for part in ("self", "cross", "source"))
    return build_tables(order, d)


def main() -> None:  # pragma: no cover - writes the shipped tables (~ minutes)
    arrays = {}
    for d in (2, 3):
        for part, values in zip(("self", "cross", "source"), build_tables(TABLE_ORDER, d)):
            arrays[f"{part}_{d}"] = values
    np.savez_compressed(TABLE_FILE, **arrays)


if __name__ == "__main__":
    main()
