"""A slow, obvious, scalar reference implementation of the kinetic theories.

Written from the paper (sections II-IV, eqs. 3.3-3.21, 5.1.1-5.1.2, 6.1) and
the errata, not from kinmix: only the ``math`` module, plain Python floats and
explicit loops over the species indices ``i, j`` (0 is species 1, 1 is
species 2).  Everything is evaluated at ``T = 1`` with the constraint (3.12)
``x1 T1 + x2 T2 = 1``; the public results are in the reduced units of eq. (5.1.1).

The point is to be easy to check line by line against the paper, not to be
fast: the vectorised kinmix is tested against it point by point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

T = 1.0  # the global granular temperature


@dataclass(frozen=True)
class Params:
    """One binary mixture, all plain floats."""

    x1: float
    m1: float
    m2: float
    sigma1: float
    sigma2: float
    phi: float
    alpha11: float
    alpha22: float
    alpha12: float
    dim: int = 3

    # --- per-species / per-pair lookups (index 0 = species 1) ---------------
    def x(self, i):
        return self.x1 if i == 0 else 1.0 - self.x1

    def m(self, i):
        return self.m1 if i == 0 else self.m2

    def sigma(self, i):
        return self.sigma1 if i == 0 else self.sigma2

    def alpha(self, i, j):
        if i != j:
            return self.alpha12
        return self.alpha11 if i == 0 else self.alpha22

    def sigma_ij(self, i, j):
        return 0.5 * (self.sigma(i) + self.sigma(j))

    def mu(self, i, j):
        """mu_ij = m_i / (m_i + m_j)."""
        return self.m(i) / (self.m(i) + self.m(j))

    def m_red(self, i, j):
        """m_ij = m_i m_j / (m_i + m_j)."""
        return self.m(i) * self.m(j) / (self.m(i) + self.m(j))

    def swapped(self):
        """The same mixture with the labels 1 and 2 exchanged."""
        return replace(
            self,
            x1=1.0 - self.x1,
            m1=self.m2,
            m2=self.m1,
            sigma1=self.sigma2,
            sigma2=self.sigma1,
            alpha11=self.alpha22,
            alpha22=self.alpha11,
        )


# ----------------------------------------------------------------- densities
def unit_ball_volume(d):
    """Volume of a d-ball of diameter 1: pi^{d/2} / (2^d Gamma(d/2 + 1))."""
    return math.pi ** (d / 2) / (2**d * math.gamma(d / 2 + 1))


def total_density(p):
    """n from phi = sum_i n_i pi^{d/2} sigma_i^d / (2^d Gamma(d/2+1))."""
    covered = 0.0
    for i in range(2):
        covered += p.x(i) * unit_ball_volume(p.dim) * p.sigma(i) ** p.dim
    return p.phi / covered


def density(p, i):
    return p.x(i) * total_density(p)


# ------------------------------------------------------------ contact values
def moment(p, s):
    """M_s = sum_i x_i sigma_i^s."""
    total = 0.0
    for i in range(2):
        total += p.x(i) * p.sigma(i) ** s
    return total


def contact_values(p):
    """chi_ij: eq. (6.1) for spheres, the Jenkins-Mancini/Henderson form for disks (errata 5)."""
    phi = p.phi
    chi = [[0.0, 0.0], [0.0, 0.0]]
    for i in range(2):
        for j in range(2):
            if p.dim == 3:
                X = p.sigma(i) * p.sigma(j) * moment(p, 2) / (p.sigma_ij(i, j) * moment(p, 3))
                chi[i][j] = 1 / (1 - phi) + 1.5 * phi / (1 - phi) ** 2 * X + 0.5 * phi**2 / (1 - phi) ** 3 * X**2
            elif p.dim == 2:
                X = p.sigma(i) * p.sigma(j) * moment(p, 1) / (p.sigma_ij(i, j) * moment(p, 2))
                chi[i][j] = 1 / (1 - phi) + 9 / 16 * phi / (1 - phi) ** 2 * X
            else:
                raise ValueError(p.dim)
    return chi


# ------------------------------------------------------------- cooling rates
def partial_cooling_rates(p, chi, temps):
    """zeta_i^(0) of eq. (3.7) for partial temperatures ``temps = [T1, T2]``."""
    d = p.dim
    pref = 4 * math.pi ** ((d - 1) / 2) / (d * math.gamma(d / 2))
    rates = [0.0, 0.0]
    for i in range(2):
        total = 0.0
        for j in range(2):
            a = p.alpha(i, j)
            mu_ji = p.mu(j, i)
            speed = math.sqrt(2 * temps[i] / p.m(i) + 2 * temps[j] / p.m(j))
            bracket = 1 - mu_ji / 2 * (1 + a) * (1 + p.m(i) * temps[j] / (p.m(j) * temps[i]))
            total += density(p, j) * mu_ji * p.sigma_ij(i, j) ** (d - 1) * chi[i][j] * speed * (1 + a) * bracket
        rates[i] = pref * total
    return rates


def cooling_rate_scale(p, chi, temps):
    """The size of the terms of eq. (3.7) (absolute values, bracket expanded): a scale for
    judging how well ``zeta_1 = zeta_2`` is satisfied when each ``zeta_i`` nearly cancels."""
    d = p.dim
    pref = 4 * math.pi ** ((d - 1) / 2) / (d * math.gamma(d / 2))
    scale = 0.0
    for i in range(2):
        for j in range(2):
            a = p.alpha(i, j)
            mu_ji = p.mu(j, i)
            speed = math.sqrt(2 * temps[i] / p.m(i) + 2 * temps[j] / p.m(j))
            bracket = 1 + mu_ji / 2 * (1 + a) * (1 + p.m(i) * temps[j] / (p.m(j) * temps[i]))
            scale += pref * density(p, j) * mu_ji * p.sigma_ij(i, j) ** (d - 1) * chi[i][j] * speed * (1 + a) * bracket
    return scale


def temperatures_from_ratio(p, gamma):
    """T1, T2 from gamma = T1/T2 and x1 T1 + x2 T2 = T (eq. 3.12)."""
    T2 = T / (p.x(0) * gamma + p.x(1))
    return [gamma * T2, T2]


def _cooling_difference(p, chi, y):
    temps = temperatures_from_ratio(p, math.exp(y))
    z = partial_cooling_rates(p, chi, temps)
    return z[0] - z[1]


def temperature_ratio(p, chi=None):
    """gamma = T1/T2 with zeta_1 = zeta_2 (eq. 3.5.0), by plain bisection in y = ln gamma.

    zeta_1 - zeta_2 < 0 for gamma -> 0 and > 0 for gamma -> infinity; the bracket is
    widened until the sign changes, then halved until it cannot shrink any further.
    """
    if chi is None:
        chi = contact_values(p)
    lo, hi = -1.0, 1.0
    while _cooling_difference(p, chi, lo) > 0:
        lo *= 2
    while _cooling_difference(p, chi, hi) < 0:
        hi *= 2
    for _ in range(400):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        f = _cooling_difference(p, chi, mid)
        if f == 0:
            lo = hi = mid
            break
        if f < 0:
            lo = mid
        else:
            hi = mid
    return math.exp(0.5 * (lo + hi))


# --------------------------------------------------------- reduced units
def thermal_speed(p):
    """v_th = sqrt(2 T / m_12)."""
    return math.sqrt(2 * T / p.m_red(0, 1))


def collision_frequency(p):
    """nu = sqrt(pi) n sigma_12^(d-1) v_th, eq. (5.1.2)."""
    return math.sqrt(math.pi) * total_density(p) * p.sigma_ij(0, 1) ** (p.dim - 1) * thermal_speed(p)


def reduced(p, eta):
    """eta* = nu eta / (n T), eq. (5.1.1)."""
    return collision_frequency(p) * eta / (total_density(p) * T)


# ---------------------------------------------------------- GDH, first order
def sources(p, chi, temps):
    """A_i of eq. (3.19)."""
    d = p.dim
    pref = math.pi ** (d / 2) / (d * (d + 2) * math.gamma(d / 2))
    A = [0.0, 0.0]
    for i in range(2):
        total = 0.0
        for j in range(2):
            a = p.alpha(i, j)
            inner = p.mu(j, i) * (3 * a - 1) * (temps[i] / p.m(i) + temps[j] / p.m(j)) - 4 * (temps[i] - temps[j]) / (
                p.m(i) + p.m(j)
            )
            total += density(p, i) * density(p, j) * p.sigma_ij(i, j) ** d * p.m_red(i, j) * chi[i][j] * (1 + a) * inner
        A[i] = density(p, i) * temps[i] + pref * total
    return A


def _tau_first_row(p, chi, temps, tau11_sigma12_factor=True):
    """tau_11 and tau_12 of eqs. (3.20)-(3.21), as printed, with errata item 1.

    ``tau11_sigma12_factor=False`` gives the paper's transcription without the
    factor sigma_12^(d-1) in the cross term of tau_11 (used to show it is wrong).
    """
    d = p.dim
    th1 = T / (p.mu(1, 0) * temps[0])  # theta_1 = T / (mu_21 T_1)
    th2 = T / (p.mu(0, 1) * temps[1])  # theta_2 = T / (mu_12 T_2)
    mu12, mu21 = p.mu(0, 1), p.mu(1, 0)
    a11, a12 = p.alpha(0, 0), p.alpha(0, 1)
    n1, n2 = density(p, 0), density(p, 1)
    s1, s12 = p.sigma(0), p.sigma_ij(0, 1)
    chi11, chi12 = chi[0][0], chi[0][1]
    vth = thermal_speed(p)
    ratio = (2 * d * (d + 1) - 4) / (2 * (d - 1))
    K = 2 * math.pi ** ((d - 1) / 2) / (d * (d + 2) * math.gamma(d / 2))

    self_part = n1 * s1 ** (d - 1) * chi11 * (2 * th1) ** -0.5 * (3 + 2 * d - 3 * a11) * (1 + a11)
    cross_factor = s12 ** (d - 1) if tau11_sigma12_factor else 1.0
    cross_part = (
        2
        * n2
        * cross_factor
        * chi12
        * mu21
        * (1 + a12)
        * th1**1.5
        * th2**-0.5
        * (
            (d + 3) * (mu12 * th2 - mu21 * th1) * th1**-2 * (th1 + th2) ** -0.5
            + (3 + 2 * d - 3 * a12) / 2 * mu21 * th1**-2 * (th1 + th2) ** 0.5
            + ratio * th1**-1 * (th1 + th2) ** -0.5
        )
    )
    tau11 = K * vth * (self_part + cross_part)

    tau12 = (
        2
        * K
        * vth
        * n1
        * s12 ** (d - 1)
        * chi12
        * mu12
        * th1**-0.5
        * th2**1.5
        * (1 + a12)
        * (
            (d + 3) * (mu12 * th2 - mu21 * th1) * th2**-2 * (th1 + th2) ** -0.5
            + (3 + 2 * d - 3 * a12) / 2 * mu21 * th2**-2 * (th1 + th2) ** 0.5
            - ratio * th2**-1 * (th1 + th2) ** -0.5
        )
    )
    return tau11, tau12


def collision_matrix(p, chi, temps, tau11_sigma12_factor=True):
    """[[tau_11, tau_12], [tau_21, tau_22]]; the second row by relabelling 1 <-> 2."""
    tau11, tau12 = _tau_first_row(p, chi, temps, tau11_sigma12_factor)
    chi_swapped = [[chi[1][1], chi[1][0]], [chi[0][1], chi[0][0]]]
    tau22, tau21 = _tau_first_row(p.swapped(), chi_swapped, [temps[1], temps[0]], tau11_sigma12_factor)
    return [[tau11, tau12], [tau21, tau22]]


def kinetic_viscosities(p, chi, temps, zeta, lam=1.0, tau11_sigma12_factor=True):
    """eta_1^k, eta_2^k of eqs. (3.17)-(3.18), with ``lambda zeta`` in place of ``zeta``
    (lambda = 1: Gaussian thermostat; lambda = 1/2: free cooling)."""
    tau = collision_matrix(p, chi, temps, tau11_sigma12_factor)
    A = sources(p, chi, temps)
    z = lam * zeta
    den = z * z - z * (tau[0][0] + tau[1][1]) + tau[0][0] * tau[1][1] - tau[0][1] * tau[1][0]
    eta1 = ((tau[1][1] - z) * A[0] - tau[0][1] * A[1]) / den
    eta2 = ((tau[0][0] - z) * A[1] - tau[1][0] * A[0]) / den
    return [eta1, eta2]


# ---------------------------------------------------- collisional viscosities
def eta_c_gdh(p, chi, temps, eta_k):
    """eta_c^GDH of eq. (3.15)."""
    d = p.dim
    pref = 2 * math.pi ** (d / 2) / (d * (d + 2) * math.gamma(d / 2))
    total = 0.0
    for i in range(2):
        for j in range(2):
            mi, mj = p.m(i), p.m(j)
            sij = p.sigma_ij(i, j)
            total += (
                density(p, i)
                * sij**d
                * chi[i][j]
                * p.mu(i, j)
                * (1 + p.alpha(i, j))
                * (
                    eta_k[j]
                    + density(p, j) * mj * sij * math.sqrt((mi * temps[j] + mj * temps[i]) / (2 * math.pi * mi * mj))
                )
            )
    return pref * total


def eta_c_sm(p, chi, temps):
    """eta_c^SM of eq. (3.3) (d = 3)."""
    total = 0.0
    for i in range(2):
        for j in range(2):
            total += (
                density(p, i)
                * density(p, j)
                * p.sigma_ij(i, j) ** 4
                * chi[i][j]
                * p.m_red(i, j) ** 2
                * (1 + p.alpha(i, j))
                * (temps[i] / p.m(i) + temps[j] / p.m(j)) ** 1.5
                * (1 / temps[i] + 1 / temps[j])
            )
    return math.sqrt(2 * math.pi) / 15 * total


def eta_c_maxwellian(p, chi, temps):
    """eta_c^M of eq. (3.4)."""
    d = p.dim
    pref = math.sqrt(2) * math.pi ** ((d - 1) / 2) / (d * (d + 2) * math.gamma(d / 2))
    total = 0.0
    for i in range(2):
        for j in range(2):
            total += (
                density(p, i)
                * density(p, j)
                * p.sigma_ij(i, j) ** (d + 1)
                * chi[i][j]
                * p.m_red(i, j)
                * (1 + p.alpha(i, j))
                * math.sqrt(temps[i] / p.m(i) + temps[j] / p.m(j))
            )
    return pref * total


# ------------------------------------------------------------- everything
def evaluate(p, lam=1.0, tau11_sigma12_factor=True):
    """All reduced outputs for one mixture, as a dict of floats.

    Keys: ``gamma``, ``zeta`` (reduced, zeta/nu), ``chi`` (2x2), ``eta_k_species``
    (reduced, 2), ``gdh`` / ``sm`` / ``maxwellian`` (dicts with ``eta``, ``eta_k``,
    ``eta_c``), ``pressure`` (``(p_k, p_c)`` over ``nT``, eq. 3.11).
    """
    chi = contact_values(p)
    gamma = temperature_ratio(p, chi)
    temps = temperatures_from_ratio(p, gamma)
    zeta = partial_cooling_rates(p, chi, temps)
    # zeta^(0) = sum_i n_i T_i zeta_i / (nT) (eq. 3.6.0); both rates are equal at the root
    n = total_density(p)
    zeta0 = (density(p, 0) * temps[0] * zeta[0] + density(p, 1) * temps[1] * zeta[1]) / (n * T)
    eta_k = kinetic_viscosities(p, chi, temps, zeta0, lam, tau11_sigma12_factor)
    etak_sum = eta_k[0] + eta_k[1]
    out = {
        "gamma": gamma,
        "chi": chi,
        "temperatures": temps,
        "zeta": zeta0 / collision_frequency(p),
        "eta_k_species": [reduced(p, e) for e in eta_k],
    }
    gdh_c = eta_c_gdh(p, chi, temps, eta_k)
    out["gdh"] = {"eta": reduced(p, etak_sum + gdh_c), "eta_k": reduced(p, etak_sum), "eta_c": reduced(p, gdh_c)}
    mx = reduced(p, eta_c_maxwellian(p, chi, temps))
    out["maxwellian"] = {"eta": mx, "eta_k": 0.0, "eta_c": mx}
    if p.dim == 3:
        sm = reduced(p, eta_c_sm(p, chi, temps))
        out["sm"] = {"eta": sm, "eta_k": 0.0, "eta_c": sm}
    out["pressure"] = pressure(p, chi, temps)
    return out


def pressure(p, chi, temps):
    """(p_k/(nT), p_c/(nT)) of eq. (3.11): p = sum_i n_i T_i + collisional part (errata 3)."""
    d = p.dim
    n = total_density(p)
    kinetic = 0.0
    for i in range(2):
        kinetic += density(p, i) * temps[i]
    pref = math.pi ** (d / 2) / (d * math.gamma(d / 2))
    coll = 0.0
    for i in range(2):
        for j in range(2):
            coll += (
                p.sigma_ij(i, j) ** d
                * chi[i][j]
                * density(p, i)
                * density(p, j)
                * p.mu(j, i)
                * (1 + p.alpha(i, j))
                * temps[i]
            )
    return kinetic / (n * T), pref * coll / (n * T)


# ---------------------------------------------------------------- single species
def single_species_eta_k(d, n, sigma, m, alpha, chi, lam=1.0):
    """Physical eta_k of a one-component granular gas (T = 1), first Sonine:

    n T [1 - 2^(d-2)/(d+2) (1+alpha)(1-3alpha) phi chi] / (nu_eta - lambda zeta),
    nu_eta = 3/(4d) chi (1 - alpha + 2d/3)(1 + alpha) nu0,
    zeta = (d+2)/(4d) (1 - alpha^2) chi nu0,
    nu0 = n sigma^(d-1) sqrt(T/m) 8 pi^((d-1)/2) / ((d+2) Gamma(d/2)).
    """
    phi = n * unit_ball_volume(d) * sigma**d
    nu0 = n * sigma ** (d - 1) * math.sqrt(T / m) * 8 * math.pi ** ((d - 1) / 2) / ((d + 2) * math.gamma(d / 2))
    nu_eta = 3 / (4 * d) * chi * (1 - alpha + 2 * d / 3) * (1 + alpha) * nu0
    zeta = (d + 2) / (4 * d) * (1 - alpha**2) * chi * nu0
    return n * T * (1 - 2 ** (d - 2) / (d + 2) * (1 + alpha) * (1 - 3 * alpha) * phi * chi) / (nu_eta - lam * zeta)


def chapman_cowling_dilute(x1, m1, m2, sigma1, sigma2, temperature=T):
    """First Chapman-Cowling approximation to the viscosity of a dilute binary mixture of
    elastic hard spheres (Hirschfelder, Curtiss & Bird, eq. 8.2-22, A* = 1)."""
    x2 = 1 - x1
    s12 = 0.5 * (sigma1 + sigma2)
    eta1 = 5 / (16 * sigma1**2) * math.sqrt(m1 * temperature / math.pi)
    eta2 = 5 / (16 * sigma2**2) * math.sqrt(m2 * temperature / math.pi)
    eta12 = 5 / (16 * s12**2) * math.sqrt(2 * m1 * m2 * temperature / (math.pi * (m1 + m2)))
    M = m1 * m2 / (m1 + m2) ** 2
    A_star = 1.0
    H11 = x1**2 / eta1 + 2 * x1 * x2 / eta12 * M * (5 / (3 * A_star) + m2 / m1)
    H22 = x2**2 / eta2 + 2 * x1 * x2 / eta12 * M * (5 / (3 * A_star) + m1 / m2)
    H12 = -2 * x1 * x2 / eta12 * M * (5 / (3 * A_star) - 1)
    return (x1**2 * H22 - 2 * x1 * x2 * H12 + x2**2 * H11) / (H11 * H22 - H12**2)
