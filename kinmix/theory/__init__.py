"""The theory layer: the mixture, its homogeneous state, and the evaluation of the kinetic theories.

numpy and attrs only (the compiled temperature solve of ``s > 2`` species loads numba when first needed).
The modules: :mod:`~kinmix.theory.mixture` (the control parameters), :mod:`~kinmix.theory.units`
(eqs. 5.1.1-5.1.2), :mod:`~kinmix.theory.cooling` (eq. 3.7 and the temperatures), :mod:`~kinmix.theory.pressure`
(eq. 3.11), :mod:`~kinmix.theory.interfaces` (the theory, pair-correlation and thermostat plugin bases) and
:mod:`~kinmix.theory.evaluation` (one zeroth-order solve, every theory).
"""

from kinmix.theory.cooling import HomogeneousState
from kinmix.theory.evaluation import checked_evaluate, evaluate, zeroth_order
from kinmix.theory.mixture import Mixture, Species

__all__ = ["HomogeneousState", "Mixture", "Species", "checked_evaluate", "evaluate", "zeroth_order"]
