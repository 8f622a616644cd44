"""The homogeneous zeroth-order state of a mixture under any thermostat (eqs. 3.5-3.7).

A thermostat of the Gaussian family (``scale_free``) leaves the temperatures where the partial cooling rates
are equal (:func:`kinmix.theory.cooling.scale_free_state`); one with an energy input of its own balances it
against each species' collisional cooling (:func:`kinmix.theory.driven.driven_state`).
"""

from __future__ import annotations

from kinmix.theory.cooling import HomogeneousState, scale_free_state
from kinmix.theory.driven import driven_state


def homogeneous_state(mixture, pair_correlation, thermostat) -> HomogeneousState:
    """Solve the zeroth-order problem for ``mixture`` (pair correlation and thermostat as objects)."""
    chi = pair_correlation.chi(mixture)
    if getattr(thermostat, "scale_free", True):
        return scale_free_state(mixture, pair_correlation, thermostat, chi)
    return driven_state(mixture, pair_correlation, thermostat, chi)


__all__ = ["homogeneous_state"]
