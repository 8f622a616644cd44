"""kinmix's public plugin API: everything a plugin may import, and nothing else.

A plugin -- built in (``kinmix_plugins``) or a third party's -- imports kinmix through this package only
(``lint-imports`` checks the built-ins).  Three modules, by what the plugin needs:

- ``kinmix.plugin`` (this module): the plugin bases and what they receive and return -- theories, pair
  correlations, thermostats -- with the elementwise helpers and the errors a plugin raises or warns with;
  numpy and attrs only.
- :mod:`kinmix.plugin.quantity`: what a plotted quantity uses to check a scene, plan its runs, tabulate its
  rows and draw its figure.
- :mod:`kinmix.plugin.compiled`: the building blocks of a numba kernel (imports numba).
"""

from kinmix.errors import ParameterError, PhysicsWarning, PluginError, PointsWarning
from kinmix.parameters import THERMOSTAT, Parameter
from kinmix.registry import REFERENCE_THEORY, PlotStyle, Plugin, theory_style
from kinmix.theory.cooling import HomogeneousState, flat_species
from kinmix.theory.elementwise import power, root
from kinmix.theory.interfaces import (
    Diagnostic,
    KineticTheory,
    PairCorrelation,
    ShearViscosity,
    TheoryResult,
    Thermostat,
)
from kinmix.theory.mixture import Mixture, Species
from kinmix.theory.units import collision_frequency, pair_thermal_speed, thermal_speed_of

__all__ = [
    "REFERENCE_THEORY",
    "THERMOSTAT",
    "Diagnostic",
    "HomogeneousState",
    "KineticTheory",
    "Mixture",
    "PairCorrelation",
    "Parameter",
    "ParameterError",
    "PhysicsWarning",
    "PlotStyle",
    "Plugin",
    "PluginError",
    "PointsWarning",
    "ShearViscosity",
    "Species",
    "TheoryResult",
    "Thermostat",
    "collision_frequency",
    "flat_species",
    "pair_thermal_speed",
    "power",
    "root",
    "theory_style",
    "thermal_speed_of",
]
