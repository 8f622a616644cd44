"""Enskog simulation Monte Carlo (ESMC) of the heated simple shear flow (paper Sec. V).

Importing this package compiles nothing; the numba kernels load on first run.
"""

from .config import RunConfig
from .simulator import SimulationResult, Simulator

__all__ = ["RunConfig", "Simulator", "SimulationResult"]
