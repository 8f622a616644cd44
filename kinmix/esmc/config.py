"""Run settings of an ESMC simulation, validated on construction.

Every length of run is given in collisions per particle (``2 x accepted
collisions / N``), never in seconds, so a result does not depend on the machine.
"""

from __future__ import annotations

import math

import attrs

from ..errors import ParameterError
from .. import limits as L
from ..limits import MAX_PARTICLES, MAX_REPLICAS, MEMORY_FRACTION, MIN_PER_SPECIES, available_memory_bytes

PROTOCOLS = ("transient", "steady")


def _int_at_least(minimum, allowed=None, maximum=None):
    def check(instance, attribute, value):
        if (isinstance(value, bool) or not isinstance(value, int) or value < minimum
                or (maximum is not None and value > maximum)):
            default = f"an integer in [{minimum}, {maximum}]" if maximum is not None else f"an integer >= {minimum}"
            raise ParameterError(attribute.name, value, allowed or default)
    return check


def _finite_positive(instance, attribute, value):
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0):
        raise ParameterError(attribute.name, value, "a finite number > 0")


def _shear_rates(value):
    values = (value,) if isinstance(value, (int, float)) else tuple(value)
    if not values:
        raise ParameterError("shear_rate", value, "at least one reduced shear rate a* >= 0")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ParameterError("shear_rate", v, "finite and >= 0 (reduced shear rate a*)")
        if v >= 1.0:
            raise ParameterError("shear_rate", v, "< 1 (a reduced shear rate a* far beyond Navier-Stokes)")
    return tuple(float(v) for v in values)


def _protocol(instance, attribute, value):
    if value not in PROTOCOLS:
        raise ParameterError("protocol", value, "one of: " + ", ".join(PROTOCOLS))


@attrs.frozen
class RunConfig:
    """How to run a simulation.

    Parameters
    ----------
    particles : int
        Total number of simulated particles ``N = N1 + N2`` (``N1 = round(x1 N)``),
        at least 100 of each species, at most 5e6 (:mod:`kinmix.limits`).
    replicas : int
        Independent replicas (each with its own random stream).
    seed : int
        Root seed; replica ``r`` at shear rate ``a`` uses ``SeedSequence(seed, spawn_key=(r, a))``.
    protocol : str
        ``"transient"`` (the paper's: constant shear rate, T grows, a* decays from
        ``shear_rates[0]``) or ``"steady"`` (a* held fixed; several values are
        extrapolated in a*^2 -> 0).
    shear_rates : tuple of float
        Reduced shear rates a* (dimensionless, eq. 5.1.2 units).
    collisions_per_particle : float
        Length of each run (per replica and, for ``steady``, per shear rate).
    warmup : float
        Collisions per particle discarded at least at the start of a steady run;
        beyond it the warm-up is detected from the data, replica by replica
        (:mod:`kinmix.esmc.estimate`). Default 0.
    time_step : float
        Time step as a fraction of the shortest mean free time of any species pair.
    sample_every : float
        Collisions per particle between two recorded samples.
    workers : int
        Replicas run concurrently (threads; results do not depend on it).
    """

    particles: int = attrs.field(default=L.DEFAULT_PARTICLES, validator=_int_at_least(2 * MIN_PER_SPECIES, maximum=MAX_PARTICLES))
    replicas: int = attrs.field(default=L.DEFAULT_REPLICAS, validator=_int_at_least(1, maximum=MAX_REPLICAS))
    seed: int = attrs.field(default=L.DEFAULT_SEED, validator=_int_at_least(0, "an integer >= 0"))
    protocol: str = attrs.field(default=L.DEFAULT_PROTOCOL, validator=_protocol)
    shear_rates: tuple = attrs.field(default=L.DEFAULT_STEADY_SHEAR_RATES, converter=_shear_rates)
    collisions_per_particle: float = attrs.field(default=L.DEFAULT_COLLISIONS_PER_PARTICLE, validator=_finite_positive)
    warmup: float = attrs.field(default=None)
    time_step: float = attrs.field(default=L.DEFAULT_TIME_STEP, validator=_finite_positive)
    sample_every: float = attrs.field(default=L.DEFAULT_SAMPLE_EVERY, validator=_finite_positive)
    workers: int = attrs.field(default=1, validator=_int_at_least(1))

    def __attrs_post_init__(self):
        if self.warmup is None:
            object.__setattr__(self, "warmup", 0.0)
        w = self.warmup
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or w < 0:
            raise ParameterError("warmup", w, "a finite number >= 0 (collisions per particle)")
        if self.protocol == "steady" and w >= self.collisions_per_particle:
            raise ParameterError("warmup", w, f"< collisions_per_particle ({self.collisions_per_particle})")
        if self.time_step > 0.5:
            raise ParameterError("time_step", self.time_step, "<= 0.5 (fraction of the shortest mean free time)")
        if self.protocol == "transient" and len(self.shear_rates) != 1:
            raise ParameterError("shear_rate", list(self.shear_rates), "a single initial a* for the transient protocol")

    def memory_bytes(self, dim: int) -> int:
        """Memory of the run's velocity arrays: every (shear rate, replica) is held at once."""
        return 8 * dim * self.particles * (len(self.shear_rates) * self.replicas + 1)

    def check_fits_in_memory(self, dim: int) -> None:
        """Refuse, before anything is allocated, a run whose arrays cannot fit in memory."""
        need = self.memory_bytes(dim)
        have = available_memory_bytes()
        if have is not None and need > MEMORY_FRACTION * have:
            raise ParameterError("particles", self.particles,
                                 f"a run that fits in memory: {len(self.shear_rates)} shear rate(s) x "
                                 f"{self.replicas} replicas x {self.particles} particles need about "
                                 f"{need / 1e9:.1f} GB, {have / 1e9:.1f} GB are available")

    def species_counts(self, x1: float) -> tuple[int, int]:
        """``(N1, N2)`` with ``N1 = round(x1 N)``; both must reach 100."""
        n1 = int(round(x1 * self.particles))
        n2 = self.particles - n1
        if min(n1, n2) < MIN_PER_SPECIES:
            raise ParameterError("particles", self.particles,
                                 f"enough for >= {MIN_PER_SPECIES} particles of each species at x1={x1} "
                                 f"(got N1={n1}, N2={n2})")
        return n1, n2
