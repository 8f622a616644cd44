"""Grundke-Henderson (BMCSL) contact values for hard-sphere mixtures, eq. (6.1), d = 3."""

import numpy as np

from kinmix.plugin import PairCorrelation

from ._contact import size_factor


class GrundkeHenderson(PairCorrelation):
    """``chi_ij = 1/(1-phi) + (3/2) phi/(1-phi)^2 X_ij + (1/2) phi^2/(1-phi)^3 X_ij^2``,
    ``X_ij = sigma_i sigma_j M2 / (sigma_ij M3)``, ``M_s = sum_i x_i sigma_i^s`` (eq. 6.1).

    Reduces to Carnahan-Starling ``(1 - phi/2)/(1 - phi)^3`` for one species.
    Valid for spheres only (errata item 5).
    """

    name = "grundke-henderson"
    description = "BMCSL contact values of hard-sphere mixtures (eq. 6.1), d=3"
    reference = "E. W. Grundke and D. Henderson, Mol. Phys. 24, 269 (1972); paper eq. (6.1)"
    dims = (3,)

    def phi_max(self, dim):
        return 0.64  # random close packing of spheres

    def phi_freeze(self, dim):
        return 0.494

    def contact_values(self, mixture):
        X = size_factor(mixture, 2)
        phi = np.asarray(mixture.phi)
        a = 1 / (1 - phi)
        b = 1.5 * phi * a * a
        c = 0.5 * (phi * a) ** 2 * a
        out = c * X  # a + X (b + c X), in place
        out += b
        out *= X
        out += a
        return out
