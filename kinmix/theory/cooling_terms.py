"""The coefficients of the partial cooling rates (eq. 3.7), written elementwise: on numpy arrays
(:mod:`kinmix.theory.cooling`) and, compiled, on numbers (:mod:`kinmix.theory.cooling_kernel`).
"""

import math

from kinmix.theory.elementwise import power


def cooling_prefactor(dim: int) -> float:
    """``4 pi^{(d-1)/2} / (d Gamma(d/2))``, the prefactor of eq. (3.7)."""
    return 4.0 * math.pi ** ((dim - 1) / 2) / (dim * math.gamma(dim / 2))


def pair_rate_terms(n_j, sigma_ij, chi_ij, mu_ji, alpha_ij, m_i, m_j, same, d, C):
    """The pair ``(i, j)``'s coefficients ``(A_ij c_ij, A_ij q_ij (1 - delta_ij) m_i/m_j)`` of
    :class:`_PairRates` (eq. 3.7), ``same = delta_ij``, ``C`` = :func:`cooling_prefactor`.
    Elementwise: numpy arrays or, compiled (:mod:`kinmix.theory.cooling_kernel`), numbers."""
    A = C * n_j * power(sigma_ij, d - 1) * chi_ij * mu_ji * (1 + alpha_ij)
    q = mu_ji * (1 + alpha_ij) / 2
    return A * (1 - q * (1 + same)), A * q * (1 - same) * m_i / m_j
