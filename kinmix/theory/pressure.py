"""Hydrostatic pressure of the homogeneous state, eq. (3.11) (errata item 3: ``p = ...``), s species.

``p = sum_i n_i T_i + pi^{d/2}/(d Gamma(d/2)) sum_ij sigma_ij^d chi_ij n_i n_j mu_ji (1 + alpha_ij) T_i``
"""

from __future__ import annotations

import math

import numpy as np


def pressure_parts(state):
    """Reduced kinetic and collisional pressures ``(p_k/(nT), p_c/(nT))`` at ``T = 1``."""
    mix = state.mixture
    d = mix.dim
    n, T = mix.densities, state.temperatures
    mu_ji = np.swapaxes(mix.mu_ij, 0, 1)
    kinetic = np.sum(n * T, axis=0)
    pref = math.pi ** (d / 2) / (d * math.gamma(d / 2))
    collisional = pref * np.sum(
        mix.sigma_ij**d * state.chi * n[:, None] * n[None, :] * mu_ji * (1 + mix.alpha_ij) * T[:, None], axis=(0, 1)
    )
    total_n = mix.number_density
    return kinetic / total_n, collisional / total_n
