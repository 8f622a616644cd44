"""Evaluate kinetic theories for a mixture: the public entry point of the theory side.

Examples
--------
>>> from kinmix import Mixture, evaluate
>>> mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
>>> [round(float(r.eta), 4) for r in evaluate(mix, theories=["gdh", "sm"])]
[0.9273, 0.0724]
"""

from __future__ import annotations

from . import registry
from .cooling import homogeneous_state


def zeroth_order(mixture, chi=None, thermostat="gaussian"):
    """The shared :class:`~kinmix.cooling.HomogeneousState` (chi and thermostat by name or object)."""
    chi_plugin = registry.get("chi", chi if chi is not None else registry.default_chi(mixture.dim))
    thermostat_plugin = registry.get("thermostat", thermostat)
    return homogeneous_state(mixture, chi_plugin, thermostat_plugin)


def evaluate(mixture, theories=("gdh",), chi=None, thermostat="gaussian"):
    """Results of each theory (names or instances), sharing one zeroth-order solve."""
    plugins = [registry.get("theory", t) for t in theories]
    for plugin in plugins:
        plugin.check_dim(mixture.dim)
    state = zeroth_order(mixture, chi, thermostat)
    return [plugin.evaluate(state) for plugin in plugins]
