"""Collisional viscosity with Maxwellian distributions, eq. (3.4), any d."""

import math

import numpy as np

from kinmix.plugin import KineticTheory, PlotStyle, ShearViscosity


def eta_c_maxwellian(state):
    """``eta_c^M`` of eq. (3.4), physical units at ``T = 1``."""
    mix = state.mixture
    d = mix.dim
    n, m, T = mix.densities, mix.masses, state.temperatures
    pref = math.sqrt(2) * math.pi ** ((d - 1) / 2) / (d * (d + 2) * math.gamma(d / 2))
    terms = (
        n[:, None]
        * n[None, :]
        * mix.sigma_ij ** (d + 1)
        * state.chi
        * mix.reduced_mass_ij
        * (1 + mix.alpha_ij)
        * np.sqrt(T[:, None] / m[:, None] + T[None, :] / m[None, :])
    )
    return pref * terms.sum(axis=(0, 1))


class Maxwellian(KineticTheory):
    """Eq. (2.10) evaluated with Maxwellians at the partial temperatures, linear in ``a``;
    ``eta_k = 0``."""

    name = "maxwellian"
    description = "Maxwellian collisional viscosity eta_c^M (eq. 3.4), eta_k = 0"
    reference = "M. Garcia Chamorro and V. Garzo, eq. (3.4)"
    label = "Maxwellian"
    rank = 2
    style = PlotStyle(color="#1f77b4", dash=":")

    def evaluate(self, state):
        return ShearViscosity(eta_c=eta_c_maxwellian(state))
