"""kinmix: kinetic theory and Enskog simulation of granular binary mixtures.

The theory side (``Mixture``, ``evaluate``) imports only numpy and attrs; the
simulator (``kinmix.esmc``) and its numba kernels load only when asked for.
"""

__version__ = "0.2.0.dev0"  # first: the modules imported below may read it

from kinmix.errors import ConvergenceError, ParameterError, PhysicsWarning, PointsWarning, SimulationError
from kinmix.theory import units
from kinmix.theory.evaluation import evaluate, zeroth_order
from kinmix.theory.mixture import Mixture

__all__ = [
    "Mixture",
    "evaluate",
    "zeroth_order",
    "units",
    "ParameterError",
    "PhysicsWarning",
    "PointsWarning",
    "ConvergenceError",
    "SimulationError",
    "__version__",
]
