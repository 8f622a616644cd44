"""Reduced units of the paper, eqs. (5.1.1)-(5.1.2): the one place they are defined.

* thermal speed          ``v_th = sqrt(2 T / m_12)``, ``m_12 = m1 m2/(m1 + m2)``
* collision frequency    ``nu = sqrt(pi) n sigma_12^(d-1) v_th``            (5.1.2)
* reduced viscosity      ``eta* = nu eta / (n T)``                          (5.1.1)
* reduced shear rate     ``a* = a / nu``
* reduced cooling rate   ``zeta* = zeta / nu``
* reduced pressure       ``P* = P / (n T)``

With ``s`` species the units keep the paper's definition with species 1 and 2
of the list: ``sigma_12``, ``m_12`` are theirs, ``n`` is the total density.
Relabelling species ``3..s`` changes nothing; exchanging species 1 and 2 with
species ``k, l`` multiplies ``nu`` by ``(sigma_kl/sigma_12)^(d-1) sqrt(m_12/m_kl)``,
hence ``eta*`` by that factor and ``zeta*`` by its inverse.  Each pair's own
thermal speed (:func:`pair_thermal_speed`) is a physics quantity of the collision
integrals, not a unit.
"""

from __future__ import annotations

import math

import numpy as np

from kinmix.theory.elementwise import root


def pair_thermal_speed(mixture, temperature=1.0):
    """``v_ij = sqrt(2 T / m_ij)`` of every pair, shape ``(s, s, ...)`` (velocity units of the mixture)."""
    return thermal_speed_of(mixture.reduced_mass_ij, temperature)


def thermal_speed_of(reduced_mass, temperature):
    """``sqrt(2 T / m)`` elementwise (numpy arrays or, compiled, numbers; :mod:`kinmix.theory.elementwise`)."""
    return root(2.0 * temperature / reduced_mass)


def thermal_speed(mixture, temperature=1.0):
    """``v_th = sqrt(2 T / m_12)``, the pair (1, 2) of :func:`pair_thermal_speed` (the unit of velocity)."""
    return np.sqrt(2.0 * temperature / mixture.reduced_mass_ij[0, 1])


def collision_frequency(mixture, temperature=1.0):
    """Effective collision frequency ``nu(T)`` of eq. (5.1.2) (inverse time)."""
    d = mixture.dim
    return (
        math.sqrt(math.pi)
        * mixture.number_density
        * mixture.sigma_ij[0, 1] ** (d - 1)
        * thermal_speed(mixture, temperature)
    )


def reduced_viscosity(eta, mixture, temperature=1.0):
    """``eta* = nu eta / (n T)``, eq. (5.1.1)."""
    return collision_frequency(mixture, temperature) * eta / (mixture.number_density * temperature)


def reduced_rate(rate, mixture, temperature=1.0):
    """A rate (cooling rate, shear rate) in units of ``nu``: ``rate / nu``."""
    return rate / collision_frequency(mixture, temperature)


def shear_rate_from_reduced(a_star, mixture, temperature=1.0):
    """Physical shear rate ``a = a* nu(T)``."""
    return a_star * collision_frequency(mixture, temperature)
