"""The Gaussian thermostat of the paper: restores the inelastic energy loss."""

from kinmix.plugin import Thermostat


class Gaussian(Thermostat):
    """Force ``(1/2) m xi V`` with ``xi = zeta`` (eq. 5.0): the collisional cooling is
    compensated, viscous heating is not, so ``T`` grows under shear.

    First order: ``(tau - zeta) eta^k = A`` (eqs. 3.17-3.18).  In the simulator the
    thermostat restores exactly the step's inelastic loss (errata item 7).
    """

    name = "gaussian"
    description = "Gaussian thermostat xi = zeta, compensates collisional cooling (eq. 5.0)"
    reference = "V. Garzo and J. M. Montanero, Physica A 313, 336 (2002); paper Sec. V"

    def legend(self):
        return "Gaussian thermostat"

    def zeta_weight(self):
        return 1.0

    def energy_weights(self):
        return (1.0, 0.0)
