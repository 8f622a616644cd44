"""Contact values for binary hard-disk mixtures (d = 2)."""

import numpy as np

from kinmix.plugin import PairCorrelation

from ._contact import size_factor


class JenkinsMancini(PairCorrelation):
    """``chi_ij = 1/(1-phi) + (9/16) phi/(1-phi)^2 X_ij``, ``X_ij = sigma_i sigma_j M1/(sigma_ij M2)``,
    ``M_s = sum_i x_i sigma_i^s``.

    The disk counterpart of eq. (6.1) (errata item 5): for one species it is
    Henderson's ``(1 - 7 phi/16)/(1 - phi)^2``.
    """

    name = "jenkins-mancini"
    description = "Henderson-type contact values of hard-disk mixtures, d=2"
    reference = "J. T. Jenkins and F. Mancini, J. Appl. Mech. 54, 27 (1987); D. Henderson, Mol. Phys. 30, 971 (1975)"
    dims = (2,)

    def phi_max(self, dim):
        return 0.82  # random close packing of disks

    def phi_freeze(self, dim):
        return 0.70

    def contact_values(self, mixture):
        X = size_factor(mixture, 1)
        phi = np.asarray(mixture.phi)
        a = 1 / (1 - phi)
        return a + ((9 / 16) * phi * a * a) * X
