"""The Garzo-Dufty-Hrenya theory: Chapman-Enskog, first Sonine, eqs. (3.13)-(3.21), any d."""

import math
import warnings

import numpy as np

from kinmix.errors import PhysicsWarning
from kinmix.interfaces import Diagnostic, KineticTheory, PlotStyle, ShearViscosity
from kinmix.units import thermal_speed

#: relative size of det(tau - lambda zeta) below which the 2x2 system counts as singular
SINGULAR_DET = 1e-10


def _tau_row(d, vth, n_i, n_j, sigma_i, sigma_ij, chi_ii, chi_ij, mu_ij, mu_ji, alpha_ii, alpha_ij, theta_i, theta_j):
    """``(tau_ii, tau_ij)`` of eqs. (3.20)-(3.21) with species ``i`` in the role of 1.

    Errata item 1: the cross term of ``tau_ii`` carries ``sigma_ij^(d-1)``.
    ``(2d(d+1) - 4) / (2(d-1))`` is written ``d + 2``.
    """
    K = 2 * math.pi ** ((d - 1) / 2) / (d * (d + 2) * math.gamma(d / 2))
    ts = theta_i + theta_j
    drift = (d + 3) * (mu_ij * theta_j - mu_ji * theta_i)
    inel = (3 + 2 * d - 3 * alpha_ij) / 2 * mu_ji
    self_term = n_i * sigma_i ** (d - 1) * chi_ii * (2 * theta_i) ** -0.5 * (3 + 2 * d - 3 * alpha_ii) * (1 + alpha_ii)
    cross = (
        2
        * n_j
        * sigma_ij ** (d - 1)
        * chi_ij
        * mu_ji
        * (1 + alpha_ij)
        * theta_i**1.5
        * theta_j**-0.5
        * (drift * theta_i**-2 * ts**-0.5 + inel * theta_i**-2 * ts**0.5 + (d + 2) / theta_i * ts**-0.5)
    )
    tau_ii = K * vth * (self_term + cross)
    tau_ij = (
        2
        * K
        * vth
        * n_i
        * sigma_ij ** (d - 1)
        * chi_ij
        * mu_ij
        * theta_i**-0.5
        * theta_j**1.5
        * (1 + alpha_ij)
        * (drift * theta_j**-2 * ts**-0.5 + inel * theta_j**-2 * ts**0.5 - (d + 2) / theta_j * ts**-0.5)
    )
    return tau_ii, tau_ij


def collision_matrix(state):
    """``tau_ij`` (eqs. 3.20-3.21, and 1<->2), shape ``(2, 2, ...)``, at ``T = 1``."""
    mix = state.mixture
    d = mix.dim
    n, s, sij = mix.densities, mix.diameters, mix.sigma_ij
    chi, mu, a = state.chi, mix.mu_ij, mix.alpha_ij
    T = state.temperatures
    theta1 = 1.0 / (mu[1, 0] * T[0])
    theta2 = 1.0 / (mu[0, 1] * T[1])
    vth = thermal_speed(mix)
    t11, t12 = _tau_row(
        d, vth, n[0], n[1], s[0], sij[0, 1], chi[0, 0], chi[0, 1], mu[0, 1], mu[1, 0], a[0, 0], a[0, 1], theta1, theta2
    )
    t22, t21 = _tau_row(
        d, vth, n[1], n[0], s[1], sij[0, 1], chi[1, 1], chi[0, 1], mu[1, 0], mu[0, 1], a[1, 1], a[0, 1], theta2, theta1
    )
    return np.stack([np.stack([t11, t12]), np.stack([t21, t22])])


def kinetic_sources(state):
    """``A_i`` of eq. (3.19), shape ``(2, ...)``, at ``T = 1``."""
    mix = state.mixture
    d = mix.dim
    n, m, T = mix.densities, mix.masses, state.temperatures
    mu_ji = np.swapaxes(mix.mu_ij, 0, 1)
    a = mix.alpha_ij
    pref = math.pi ** (d / 2) / (d * (d + 2) * math.gamma(d / 2))
    Ti, Tj = T[:, None], T[None, :]
    mi, mj = m[:, None], m[None, :]
    terms = (
        n[:, None]
        * n[None, :]
        * mix.sigma_ij**d
        * mix.reduced_mass_ij
        * state.chi
        * (1 + a)
        * (mu_ji * (3 * a - 1) * (Ti / mi + Tj / mj) - 4 * (Ti - Tj) / (mi + mj))
    )
    return n * T + pref * terms.sum(axis=1)


def kinetic_viscosities(state):
    """Per-species ``eta_i^k`` from eqs. (3.17)-(3.18) (physical units at ``T = 1``).

    The thermostat enters through ``lambda`` in ``tau_ii - lambda zeta``.
    Returns ``(eta_k_species, relative_determinant)``.
    """
    tau = collision_matrix(state)
    A = kinetic_sources(state)
    shift = state.thermostat.zeta_weight() * state.zeta
    b11 = tau[0, 0] - shift
    b22 = tau[1, 1] - shift
    det = b11 * b22 - tau[0, 1] * tau[1, 0]
    scale = np.abs(b11 * b22) + np.abs(tau[0, 1] * tau[1, 0])
    eta1 = (b22 * A[0] - tau[0, 1] * A[1]) / det
    eta2 = (b11 * A[1] - tau[1, 0] * A[0]) / det
    return np.stack([eta1, eta2]), np.abs(det) / scale


def eta_c_gdh(state, eta_k_species):
    """``eta_c`` of eq. (3.15) (physical units at ``T = 1``)."""
    mix = state.mixture
    d = mix.dim
    n, m, T = mix.densities, mix.masses, state.temperatures
    mi, mj = m[:, None], m[None, :]
    pref = 2 * math.pi ** (d / 2) / (d * (d + 2) * math.gamma(d / 2))
    bracket = eta_k_species[None, :] + n[None, :] * mj * mix.sigma_ij * np.sqrt(
        (mi * T[None, :] + mj * T[:, None]) / (2 * math.pi * mi * mj)
    )
    terms = n[:, None] * mix.sigma_ij**d * state.chi * mix.mu_ij * (1 + mix.alpha_ij) * bracket
    return pref * terms.sum(axis=(0, 1))


class GDH(KineticTheory):
    """Chapman-Enskog solution of the Enskog equation, leading Sonine approximation."""

    name = "gdh"
    description = "Garzo-Dufty-Hrenya Chapman-Enskog, first Sonine (eqs. 3.13-3.21), any d"
    reference = "V. Garzo, J. W. Dufty and C. M. Hrenya, Phys. Rev. E 76, 031303 (2007)"
    label = "GDH"
    rank = 0
    style = PlotStyle(color="black", dash="-")

    def evaluate(self, state):
        eta_i, rel_det = kinetic_viscosities(state)
        _warn_unphysical(eta_i.sum(axis=0), rel_det)
        return ShearViscosity(eta_k_species=eta_i, eta_c=eta_c_gdh(state, eta_i))

    def diagnostics(self, state):
        """The conditioning of the 2x2 system ``(tau - lambda zeta) eta^k = A`` (eqs. 3.17-3.18):
        its relative determinant (below :data:`SINGULAR_DET` :meth:`evaluate` warns) and the
        2-norm condition number of the matrix, raw and with its rows scaled to unit size."""
        _, rel_det = kinetic_viscosities(state)
        B = collision_matrix(state)
        shift = state.thermostat.zeta_weight() * state.zeta
        B[0, 0] = B[0, 0] - shift
        B[1, 1] = B[1, 1] - shift
        rows = np.max(np.abs(B), axis=1, keepdims=True)
        return (
            Diagnostic(
                "rel_det", rel_det, "rel.det", worst="low", threshold=SINGULAR_DET, flagged="near_singular_points"
            ),
            Diagnostic("cond2", condition_number(B), "cond2"),
            Diagnostic("cond2_scaled", condition_number(B / rows), "cond2 (rows scaled)"),
        )


def condition_number(B):
    """2-norm condition numbers of 2x2 matrices ``B`` (shape ``(2, 2, ...)``): the ratio of the
    singular values, ``(F + sqrt(F^2 - 4 det^2)) / (2 |det|)`` with ``F`` the squared Frobenius norm."""
    det = np.abs(B[0, 0] * B[1, 1] - B[0, 1] * B[1, 0])
    F = np.sum(B**2, axis=(0, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(F**2 - 4 * det**2, 0.0))
        return (F + disc) / (2 * det)


def _warn_unphysical(eta_k, rel_det):
    negative = np.count_nonzero(eta_k < 0)
    if negative:
        warnings.warn(
            f"GDH first-Sonine eta_k is negative at {negative} point(s): the truncation is unphysical there",
            PhysicsWarning,
            stacklevel=3,
        )
    singular = np.count_nonzero(rel_det < SINGULAR_DET)
    if singular:
        warnings.warn(
            f"GDH 2x2 system (tau - lambda zeta) is near-singular at {singular} point(s) "
            f"(relative determinant < {SINGULAR_DET:g})",
            PhysicsWarning,
            stacklevel=3,
        )
