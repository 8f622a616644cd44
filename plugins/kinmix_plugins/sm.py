"""The Solsvik-Manger theory, eq. (3.3), d = 3 only."""

import math

from kinmix.plugin import KineticTheory, PlotStyle, ShearViscosity


def eta_c_sm(state):
    """``eta_c^SM`` of eq. (3.3), physical units at ``T = 1`` (spheres)."""
    mix = state.mixture
    n, m, T = mix.densities, mix.masses, state.temperatures
    Ti, Tj = T[:, None], T[None, :]
    terms = (
        n[:, None]
        * n[None, :]
        * mix.sigma_ij**4
        * state.chi
        * mix.reduced_mass_ij**2
        * (1 + mix.alpha_ij)
        * (Ti / m[:, None] + Tj / m[None, :]) ** 1.5
        * (1 / Ti + 1 / Tj)
    )
    return math.sqrt(2 * math.pi) / 15 * terms.sum(axis=(0, 1))


class SolsvikManger(KineticTheory):
    """Maxwellian distributions at different partial temperatures; ``eta_k = 0``."""

    name = "sm"
    description = "Solsvik-Manger collisional viscosity (eq. 3.3), d=3, eta_k = 0"
    reference = "J. Solsvik and E. Manger, Phys. Fluids 33, 043321 (2021); paper eq. (3.3)"
    dims = (3,)
    label = "SM"
    rank = 1
    style = PlotStyle(color="#d62728", dash="--")

    def evaluate(self, state):
        self.check_dim(state.mixture.dim)
        return ShearViscosity(eta_c=eta_c_sm(state))
