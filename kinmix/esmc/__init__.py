"""Enskog simulation Monte Carlo (ESMC) of the heated simple shear flow (paper Sec. V).

Importing this package compiles nothing and imports no numba: :class:`RunConfig`
is plain attrs, and :class:`Simulator` and :class:`SimulationResult` (whose
module imports the numba kernels) load on first use.
"""

from typing import TYPE_CHECKING

from kinmix.esmc.config import RunConfig

if TYPE_CHECKING:
    from kinmix.esmc.simulator import SimulationResult, Simulator


def __getattr__(name: str):
    # the simulator imports numba: a sweep point (which holds a RunConfig) must not
    if name in ("Simulator", "SimulationResult"):
        from kinmix.esmc import simulator

        return getattr(simulator, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["RunConfig", "Simulator", "SimulationResult"]
