"""The GDH formulas, written elementwise: the pair and self terms of the collision matrix (eqs. 3.20-3.21),
the collisional transfer sources (eq. 3.19) and the pair terms of the collisional viscosity (eq. 3.15).

They run on numpy arrays (:mod:`kinmix_plugins.gdh`) and, compiled, on numbers
(:mod:`kinmix_plugins.gdh_kernel`): one formula, two routes.
"""

import math

from kinmix.plugin import power, root


def collision_prefactor(d):
    """``K = 2 pi^((d-1)/2) / (d (d+2) Gamma(d/2))`` of eqs. (3.20)-(3.21)."""
    return 2 * math.pi ** ((d - 1) / 2) / (d * (d + 2) * math.gamma(d / 2))


def pair_terms(n_i, n_j, mu_ij, mu_ji, T_i, T_j, v_ij, sigma_ij, chi_ij, alpha_ij, d, K):
    """The pair ``(i, j)``'s cross term in ``tau_ii`` (eq. 3.20) and ``tau_ij`` (eq. 3.21), at ``T = 1``.

    Written in the pair's own thermal speed ``v_ij = sqrt(2T/m_ij)``, with
    ``theta_i = m_i v_ij^2/(2 T_i) = T/(mu_ji T_i)`` (errata note);
    ``(2d(d+1) - 4) / (2(d-1))`` is written ``d + 2``.  Elementwise: numpy arrays
    (broadcast over the pairs and mixtures) or, compiled, numbers.
    """
    th_i = 1.0 / (mu_ji * T_i)
    th_j = 1.0 / (mu_ij * T_j)
    ts = th_i + th_j
    drift = (d + 3) * (mu_ij * th_j - mu_ji * th_i)
    inel = (3 + 2 * d - 3 * alpha_ij) / 2 * mu_ji
    # theta_i^(-1/2) theta_j^(-1/2) (theta_i + theta_j)^(-1/2), one square root
    pair = (2 * K) * v_ij * power(sigma_ij, d - 1) * chi_ij * (1 + alpha_ij) / root(th_i * th_j * ts)
    common = drift + inel * ts
    return pair * n_j * mu_ji * (common + (d + 2) * th_i), pair * n_i * mu_ij * (common - (d + 2) * th_j)


def self_term(n_i, sigma_i, chi_ii, alpha_ii, T_i, m_i, d, K):
    """The self-collision term of ``tau_ii`` (eq. 3.20), ``v_th (2 theta_i)^(-1/2) = sqrt(T_i/m_i)``;
    elementwise, as :func:`pair_terms`."""
    return K * n_i * power(sigma_i, d - 1) * chi_ii * (3 + 2 * d - 3 * alpha_ii) * (1 + alpha_ii) * root(T_i / m_i)


def source_prefactor(d):
    """``pi^(d/2) / (d (d+2) Gamma(d/2))`` of eq. (3.19)."""
    return math.pi ** (d / 2) / (d * (d + 2) * math.gamma(d / 2))


def source_terms(n_i, n_j, sigma_ij, m_ij, chi_ij, alpha_ij, mu_ji, T_i, T_j, m_i, m_j, d):
    """The pair ``(i, j)``'s collisional transfer term of ``A_i`` (eq. 3.19), without its prefactor;
    elementwise, as :func:`pair_terms`."""
    return (
        n_i
        * n_j
        * power(sigma_ij, d)
        * m_ij
        * chi_ij
        * (1 + alpha_ij)
        * (mu_ji * (3 * alpha_ij - 1) * (T_i / m_i + T_j / m_j) - 4 * (T_i - T_j) / (m_i + m_j))
    )


def eta_c_prefactor(d):
    """``2 pi^(d/2) / (d (d+2) Gamma(d/2))`` of eq. (3.15)."""
    return 2 * math.pi ** (d / 2) / (d * (d + 2) * math.gamma(d / 2))


def eta_c_terms(eta_j, n_i, n_j, m_i, m_j, T_i, T_j, sigma_ij, chi_ij, mu_ij, alpha_ij, d):
    """The pair ``(i, j)``'s term of ``eta_c`` (eq. 3.15), without its prefactor; elementwise,
    as :func:`pair_terms`."""
    bracket = eta_j + n_j * m_j * sigma_ij * root((m_i * T_j + m_j * T_i) / (2 * math.pi * m_i * m_j))
    return n_i * power(sigma_ij, d) * chi_ij * mu_ij * (1 + alpha_ij) * bracket
