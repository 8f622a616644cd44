"""No driving: the homogeneous cooling state."""

from kinmix.plugin import Thermostat


class FreeCooling(Thermostat):
    """``xi = 0``.  First order: ``(tau - zeta/2) eta^k = A`` (the undriven HCS result)."""

    name = "free-cooling"
    description = "no thermostat: homogeneous cooling state, (tau - zeta/2) at first order"
    reference = "V. Garzo and J. W. Dufty, Phys. Fluids 14, 1476 (2002)"

    def zeta_weight(self):
        return 0.5

    def energy_weights(self):
        return (0.0, 0.0)
