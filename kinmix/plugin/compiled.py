"""The building blocks of a plugin's numba kernel (importing this module imports numba).

Importing it registers the compiled forms of :func:`kinmix.plugin.root` and :func:`kinmix.plugin.power`, so an
elementwise formula written with them compiles as it runs on numpy arrays.  :data:`LANES` mixtures are solved
side by side, the loop over them innermost; :func:`lane_solve` is the pivoted elimination per lane.

Compile with :func:`kernel` (``numba.njit(cache=True)`` whose cache is keyed also on the modules named): name
the plugin's own formula modules and :data:`BUILDING_BLOCKS`, the kinmix modules whose code such a kernel
compiles in, so that a change to any of them compiles afresh instead of serving a stale cached kernel.

A thermostat's simulation step is a ``numba.cfunc`` of :data:`STEP_SIGNATURE` returning :data:`STATUS_OK`
(:mod:`kinmix.esmc.thermostat_step`); it draws its random numbers with :func:`xo_double` from the replica's
own stream.
"""

from kinmix.esmc.rng import xo_double
from kinmix.esmc.thermostat_step import STATUS_OK, STEP_SIGNATURE
from kinmix.theory import cooling_kernel, elementwise, elementwise_compiled, units
from kinmix.theory.cooling_kernel import LANES, lane_solve
from kinmix.theory.kernel_cache import kernel

#: the kinmix modules compiled into a kernel built from this API (root and power, thermal speeds, lane_solve)
BUILDING_BLOCKS = (elementwise, elementwise_compiled, units, cooling_kernel)

__all__ = ["BUILDING_BLOCKS", "LANES", "STATUS_OK", "STEP_SIGNATURE", "kernel", "lane_solve", "xo_double"]
