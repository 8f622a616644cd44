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

import numpy as np

#: largest number of quadrature points held at once (memory: a few arrays of this many doubles per order)
CHUNK = 200_000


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


def sonine_norms(order: int, d: int) -> np.ndarray:
    """``<x^4 S_p(x^2)^2>`` over ``exp(-x^2)/pi^(d/2)`` in ``d`` dimensions: ``Gamma(p + d/2 + 2)/(p! Gamma(d/2))``."""
    return np.array(
        [math.exp(math.lgamma(p + d / 2 + 2) - math.lgamma(p + 1) - math.lgamma(d / 2)) for p in range(order)]
    )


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
    for start in range(0, w.size, CHUNK):
        sl = slice(start, start + CHUNK)
        wk, Gk, gk = w[sl], G[sl], g[sl]
        xi = c * Gk + s * gk
        xj = s * Gk - c * gk
        xp = xi.copy()
        xp[:, -1] -= kappa * gk[:, -1]
        xi2, xj2, xp2 = (np.einsum("pk,pk->p", v, v) for v in (xi, xj, xp))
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
