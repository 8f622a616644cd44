"""Evaluate kinetic theories for a mixture: the public entry point of the theory side.

Examples
--------
>>> from kinmix import Mixture, evaluate
>>> mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
>>> [round(float(r.eta), 4) for r in evaluate(mix, theories=["gdh", "sm"])]
[0.9273, 0.0724]
"""

from __future__ import annotations

import numpy as np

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
    return [checked_evaluate(plugin, state) for plugin in plugins]


def checked_evaluate(plugin, state):
    """``plugin.evaluate(state)``, checked: a :class:`~kinmix.interfaces.TheoryResult` of the state's shape.

    A plugin that returns something else, fields of another shape, or builds a
    ``TheoryResult`` from what is not a number, is one
    :class:`~kinmix.errors.PluginError` naming it.
    """
    from .errors import PluginError
    from .interfaces import TheoryResult

    name = getattr(plugin, "name", type(plugin).__name__)
    try:
        result = plugin.evaluate(state)
    except TypeError as exc:  # a TheoryResult field that is not a number, or a wrong signature
        raise PluginError(f"theory plugin {name!r}: {exc}") from exc
    if not isinstance(result, TheoryResult):
        raise PluginError(f"theory plugin {name!r}: evaluate returned {type(result).__name__}, not a TheoryResult")
    shape = tuple(state.mixture.shape)
    for field in ("eta", "eta_k", "eta_c", "temperature_ratio", "zeta", "eta_k_species"):
        want = (2,) + shape if field == "eta_k_species" else shape
        got = tuple(np.shape(getattr(result, field)))
        if got != want:
            raise PluginError(f"theory plugin {name!r}: {field} has shape {got}, the mixture needs {want}")
    return result
