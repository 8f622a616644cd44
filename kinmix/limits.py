"""Run defaults and size bounds: the numbers that :mod:`kinmix.parameters` declares the run settings with.

No numba here, so the theory-only paths (scenes, the CLI's argument checks) can
import it without loading the simulator.
"""

from __future__ import annotations

from kinmix import fields
from kinmix.errors import ParameterError

#: the run settings' defaults (``RunConfig``, ``kinmix simulate``, a scene's ``[simulation]``)
DEFAULT_PARTICLES = 20000
DEFAULT_REPLICAS = 4
DEFAULT_SEED = 0
#: the simulation protocols (docs/simulation.md)
PROTOCOLS = ("steady", "transient")
DEFAULT_PROTOCOL = "steady"
#: the collision majorants of the ESMC kernel (docs/kernel.md): per species pair, or per speed class
MAJORANTS = ("pair", "classes")
DEFAULT_MAJORANT = "pair"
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
#: the longest run, and the shortest sample: a replica's sample table grows as their ratio
MAX_COLLISIONS_PER_PARTICLE = 1e5
MIN_SAMPLE_EVERY = 0.01
#: the quantities a target error may be set on
TARGET_QUANTITIES = fields.SCALARS
DEFAULT_TARGET_QUANTITY = "eta"
#: with a target error: the first round's length, and the most a run may reach by default
TARGET_PILOT_COLLISIONS = 100.0
MAX_TARGET_COLLISIONS_PER_PARTICLE = MAX_COLLISIONS_PER_PARTICLE

#: each species has at least this many simulated particles
MIN_PER_SPECIES = 100
#: the largest number of particles of one replica
MAX_PARTICLES = 5_000_000
#: the largest number of replicas of one run
MAX_REPLICAS = 1000
#: a run whose estimated memory exceeds this fraction of the available memory is refused
MEMORY_FRACTION = 0.8


def available_memory_bytes() -> int | None:
    """The memory this process may still allocate: the least of ``MemAvailable`` (``/proc/meminfo``),
    the address-space limit (``ulimit -v``) less what is mapped, and the cgroup's ``memory.max`` less
    its ``memory.current``; ``None`` where none is known (no check)."""
    known = [m for m in (_meminfo_available(), _address_space_left(), _cgroup_left()) if m is not None]
    return min(known) if known else None


def _meminfo_available() -> int | None:
    value = _field("/proc/meminfo", "MemAvailable:")
    return None if value is None else value * 1024


def _address_space_left() -> int | None:
    try:
        import resource
    except ImportError:  # not POSIX
        return None
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY:
        return None
    mapped = _field("/proc/self/status", "VmSize:")
    return max(0, soft - (mapped or 0) * 1024)


def _cgroup_left() -> int | None:
    try:
        with open("/sys/fs/cgroup/memory.max") as fh:
            limit = fh.read().strip()
        with open("/sys/fs/cgroup/memory.current") as fh:
            current = int(fh.read().strip())
    except (OSError, ValueError):
        return None
    if limit == "max":
        return None
    try:
        return max(0, int(limit) - current)
    except ValueError:
        return None


def _field(path: str, name: str) -> int | None:
    """The first number on the line of ``path`` that starts with ``name``."""
    try:
        with open(path) as fh:
            for line in fh:
                if line.startswith(name):
                    return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return None


def run_memory_bytes(particles: int, dim: int, held: int) -> int:
    """Memory of the velocity arrays of ``held`` replicas of ``particles`` in ``dim`` dimensions, and one more."""
    return 8 * dim * particles * (held + 1)


def check_fits_in_memory(particles: int, dim: int, held: int, what: str) -> None:
    """A :class:`~kinmix.errors.ParameterError` on ``particles`` unless ``held`` replicas fit in memory.

    ``what`` says what is held at once (``"3 shear rate(s) x 4 replicas"``); called before anything is
    allocated.
    """
    need = run_memory_bytes(particles, dim, held)
    have = available_memory_bytes()
    if have is not None and need > MEMORY_FRACTION * have:
        raise ParameterError(
            "particles",
            particles,
            f"a run that fits in memory: {what} x {particles} particles need about "
            f"{need / 1e9:.1f} GB, {have / 1e9:.1f} GB are available",
        )


def species_counts(particles: int, x1: float) -> tuple[int, int]:
    """``(N1, N2)`` with ``N1 = round(x1 N)``; a ParameterError on ``particles`` unless both reach
    :data:`MIN_PER_SPECIES`."""
    n1 = int(round(x1 * particles))
    n2 = particles - n1
    if min(n1, n2) < MIN_PER_SPECIES:
        raise ParameterError(
            "particles",
            particles,
            f"enough for >= {MIN_PER_SPECIES} particles of each species at x1={x1:g} (got N1={n1}, N2={n2})",
        )
    return n1, n2


def counts_of(particles: int, x) -> tuple[int, ...]:
    """The particles of each species, ``N_i = round(x_i N)`` with the rounding remainder given to the species
    of the largest ``x_i``; a ParameterError on ``particles`` unless each reaches :data:`MIN_PER_SPECIES`."""
    x = [float(v) for v in x]
    counts = [int(round(v * particles)) for v in x]
    counts[x.index(max(x))] += particles - sum(counts)
    if min(counts) < MIN_PER_SPECIES:
        raise ParameterError(
            "particles",
            particles,
            f"enough for >= {MIN_PER_SPECIES} particles of each species (got {counts})",
        )
    return tuple(counts)
