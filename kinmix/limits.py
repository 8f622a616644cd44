"""Run defaults and bounds, declared once for the library, the command line and the scenes.

No numba here, so the theory-only paths (scenes, the CLI's argument checks) can
import it without loading the simulator.
"""

from __future__ import annotations

#: the run settings' defaults (``RunConfig``, ``kinmix simulate``, a scene's ``[simulation]``)
DEFAULT_PARTICLES = 20000
DEFAULT_REPLICAS = 4
DEFAULT_SEED = 0
DEFAULT_PROTOCOL = "steady"
#: steady: the Weissenberg numbers Wi = a* eta_k* of the designed shear rates (kinmix.esmc.design)
DEFAULT_WEISSENBERG = (0.1, 0.2, 0.3)
#: steady, before the design (kinmix 0.1): a* = 0.05 and 0.1, extrapolated linearly in a*^2
#: (kinmix convergence compares)
LEGACY_STEADY_SHEAR_RATES = (0.05, 0.1)
#: transient: the initial a*
DEFAULT_TRANSIENT_SHEAR_RATE = 0.2
DEFAULT_COLLISIONS_PER_PARTICLE = 500.0
DEFAULT_TIME_STEP = 0.02
DEFAULT_SAMPLE_EVERY = 0.5
#: the quantities a target error may be set on
TARGET_QUANTITIES = ("eta", "eta_k", "eta_c", "temperature_ratio", "zeta")
DEFAULT_TARGET_QUANTITY = "eta"
#: with a target error: the first round's length, and the most a run may reach by default
TARGET_PILOT_COLLISIONS = 100.0
MAX_TARGET_COLLISIONS_PER_PARTICLE = 1e5

#: each species has at least this many simulated particles
MIN_PER_SPECIES = 100
#: the largest number of particles of one replica
MAX_PARTICLES = 5_000_000
#: the largest number of replicas of one run
MAX_REPLICAS = 1000
#: a run whose estimated memory exceeds this fraction of the available memory is refused
MEMORY_FRACTION = 0.8


def available_memory_bytes() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo`` (Linux), else ``None`` (no check)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None
