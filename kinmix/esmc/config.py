"""Run settings of an ESMC simulation, validated on construction.

Every length of run is given in collisions per particle (``2 x accepted
collisions / N``), never in seconds, so a result does not depend on the machine.
"""

from __future__ import annotations

import math

import attrs

from .. import limits as L
from ..errors import ParameterError
from ..limits import MAX_PARTICLES, MAX_REPLICAS, MEMORY_FRACTION, MIN_PER_SPECIES, available_memory_bytes

PROTOCOLS = ("transient", "steady")
TARGET_QUANTITIES = L.TARGET_QUANTITIES


def _int_at_least(minimum, allowed=None, maximum=None):
    def check(instance, attribute, value):
        if (
            isinstance(value, bool)
            or not isinstance(value, int)
            or value < minimum
            or (maximum is not None and value > maximum)
        ):
            default = f"an integer in [{minimum}, {maximum}]" if maximum is not None else f"an integer >= {minimum}"
            raise ParameterError(attribute.name, value, allowed or default)

    return check


def _finite_positive(instance, attribute, value):
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0):
        raise ParameterError(attribute.name, value, "a finite number > 0")


def _shear_rates(value):
    if value is None:
        return None
    values = (value,) if isinstance(value, (int, float)) else tuple(value)
    if not values:
        raise ParameterError("shear_rate", value, "at least one reduced shear rate a* >= 0")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ParameterError("shear_rate", v, "finite and >= 0 (reduced shear rate a*)")
        if v >= 1.0:
            raise ParameterError("shear_rate", v, "< 1 (a reduced shear rate a* far beyond Navier-Stokes)")
    return tuple(float(v) for v in values)


def _optional_tuple(value):
    return None if value is None else tuple(value)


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
    shear_rates : tuple of float or None
        Reduced shear rates a* (dimensionless, eq. 5.1.2 units). ``None`` (the
        default): for ``steady``, chosen from the Weissenberg numbers ``weissenberg``
        and a theory's eta_k* (:mod:`kinmix.esmc.design`, via
        :meth:`Simulator.resolve <kinmix.esmc.Simulator.resolve>`); for
        ``transient``, ``kinmix.limits.DEFAULT_TRANSIENT_SHEAR_RATE``.
    lengths : tuple of float or None
        Steady: the run length of each shear rate relative to
        ``collisions_per_particle`` (mean 1). ``None``: all 1 (the design sets them).
    fit_degree : int or None
        Steady: degree in ``a*^2`` of the least-squares polynomial extrapolated to
        ``a* = 0`` (1: a line; at most one less than the number of shear rates).
        ``None``: 1 for given shear rates (the design sets its own).
    weissenberg : tuple of float
        The design's Weissenberg numbers ``Wi = a* eta_k*`` (used when
        ``shear_rates`` is None).
    collisions_per_particle : float or None
        Length of each run (per replica and, for ``steady``, per shear rate, times its
        ``lengths`` entry). ``None``: ``kinmix.limits.DEFAULT_COLLISIONS_PER_PARTICLE``;
        with ``target_error``, the most the run may reach
        (``kinmix.limits.MAX_TARGET_COLLISIONS_PER_PARTICLE`` by default).
    target_error : float or None
        Run until the calibrated relative error of ``target_quantity`` is at most this
        (steady protocol): rounds from ``kinmix.limits.TARGET_PILOT_COLLISIONS`` on,
        each as long as the errors so far predict (:meth:`Simulator.run`).
    target_quantity : str
        The quantity ``target_error`` applies to (``eta``, ``eta_k``, ``eta_c``,
        ``temperature_ratio``, ``zeta``).
    max_time : float or None
        With ``target_error``: stop (flagged unconverged) after this many seconds.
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

    particles: int = attrs.field(
        default=L.DEFAULT_PARTICLES, validator=_int_at_least(2 * MIN_PER_SPECIES, maximum=MAX_PARTICLES)
    )
    replicas: int = attrs.field(default=L.DEFAULT_REPLICAS, validator=_int_at_least(1, maximum=MAX_REPLICAS))
    seed: int = attrs.field(default=L.DEFAULT_SEED, validator=_int_at_least(0, "an integer >= 0"))
    protocol: str = attrs.field(default=L.DEFAULT_PROTOCOL, validator=_protocol)
    shear_rates: tuple | None = attrs.field(default=None, converter=_shear_rates)
    lengths: tuple | None = attrs.field(default=None, converter=_optional_tuple)
    fit_degree: int | None = attrs.field(default=None)
    weissenberg: tuple = attrs.field(default=L.DEFAULT_WEISSENBERG, converter=tuple)
    collisions_per_particle: float | None = attrs.field(default=None)
    warmup: float = attrs.field(default=None)
    time_step: float = attrs.field(default=L.DEFAULT_TIME_STEP, validator=_finite_positive)
    sample_every: float = attrs.field(default=L.DEFAULT_SAMPLE_EVERY, validator=_finite_positive)
    workers: int = attrs.field(default=1, validator=_int_at_least(1))
    target_error: float | None = attrs.field(default=None)
    target_quantity: str = attrs.field(default=L.DEFAULT_TARGET_QUANTITY)
    max_time: float | None = attrs.field(default=None)

    def __attrs_post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        if self.warmup is None:
            put("warmup", 0.0)
        if self.target_error is not None:
            t = self.target_error
            if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or not 0 < t < 1:
                raise ParameterError("target_error", t, "a relative error in (0, 1), e.g. 0.01")
            if self.protocol != "steady":
                raise ParameterError("target_error", t, "only with the steady protocol")
            if self.target_quantity not in TARGET_QUANTITIES:
                raise ParameterError("target_quantity", self.target_quantity, "one of: " + ", ".join(TARGET_QUANTITIES))
        if self.max_time is not None:
            _finite_positive(self, attrs.fields(RunConfig).max_time, self.max_time)
            if self.target_error is None:
                raise ParameterError("max_time", self.max_time, "only with target_error")
        if self.collisions_per_particle is None:
            put(
                "collisions_per_particle",
                L.MAX_TARGET_COLLISIONS_PER_PARTICLE
                if self.target_error is not None
                else L.DEFAULT_COLLISIONS_PER_PARTICLE,
            )
        _finite_positive(self, attrs.fields(RunConfig).collisions_per_particle, self.collisions_per_particle)
        if self.shear_rates is None and self.protocol == "transient":
            put("shear_rates", (L.DEFAULT_TRANSIENT_SHEAR_RATE,))
        for wi in self.weissenberg:
            if isinstance(wi, bool) or not isinstance(wi, (int, float)) or not (math.isfinite(wi) and 0 < wi < 1):
                raise ParameterError("weissenberg", list(self.weissenberg), "numbers in (0, 1)")
        if len(set(self.weissenberg)) < 2:
            raise ParameterError("weissenberg", list(self.weissenberg), "at least two different Weissenberg numbers")
        n_rates = len(self.weissenberg) if self.shear_rates is None else len(self.shear_rates)
        if self.lengths is not None:
            ok = len(self.lengths) == n_rates and all(
                not isinstance(f, bool) and isinstance(f, (int, float)) and math.isfinite(f) and f > 0
                for f in self.lengths
            )
            if not ok or abs(sum(self.lengths) / len(self.lengths) - 1.0) > 1e-9:
                raise ParameterError(
                    "lengths",
                    list(self.lengths),
                    f"{n_rates} relative run lengths > 0 with mean 1 (one per shear rate)",
                )
            put("lengths", tuple(float(f) for f in self.lengths))
        if self.fit_degree is not None:
            d = self.fit_degree
            distinct = len(set(self.shear_rates)) if self.shear_rates is not None else n_rates
            if isinstance(d, bool) or not isinstance(d, int) or not 1 <= d <= max(1, distinct - 1):
                raise ParameterError(
                    "fit_degree",
                    d,
                    f"an integer in [1, {max(1, distinct - 1)}] (below the number of distinct shear rates)",
                )
        elif self.shear_rates is not None:
            put("fit_degree", 1)
        w = self.warmup
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or w < 0:
            raise ParameterError("warmup", w, "a finite number >= 0 (collisions per particle)")
        if self.protocol == "steady" and w >= self.collisions_per_particle:
            raise ParameterError("warmup", w, f"< collisions_per_particle ({self.collisions_per_particle})")
        if self.time_step > 0.5:
            raise ParameterError("time_step", self.time_step, "<= 0.5 (fraction of the shortest mean free time)")
        if self.protocol == "transient" and len(self.shear_rates) != 1:
            raise ParameterError("shear_rate", list(self.shear_rates), "a single initial a* for the transient protocol")

    @property
    def designed(self) -> bool:
        """True while the shear rates are still to be chosen (:meth:`Simulator.resolve`)."""
        return self.shear_rates is None

    @property
    def n_shear_rates(self) -> int:
        return len(self.weissenberg) if self.shear_rates is None else len(self.shear_rates)

    def run_lengths(self, collisions_per_particle: float | None = None) -> tuple:
        """Collisions per particle of each shear rate's replicas (``lengths`` times the mean length)."""
        cpp = self.collisions_per_particle if collisions_per_particle is None else collisions_per_particle
        return tuple(cpp * f for f in (self.lengths or (1.0,) * self.n_shear_rates))

    def memory_bytes(self, dim: int) -> int:
        """Memory of the run's velocity arrays: every (shear rate, replica) is held at once."""
        return 8 * dim * self.particles * (self.n_shear_rates * self.replicas + 1)

    def check_fits_in_memory(self, dim: int) -> None:
        """Refuse, before anything is allocated, a run whose arrays cannot fit in memory."""
        need = self.memory_bytes(dim)
        have = available_memory_bytes()
        if have is not None and need > MEMORY_FRACTION * have:
            raise ParameterError(
                "particles",
                self.particles,
                f"a run that fits in memory: {self.n_shear_rates} shear rate(s) x "
                f"{self.replicas} replicas x {self.particles} particles need about "
                f"{need / 1e9:.1f} GB, {have / 1e9:.1f} GB are available",
            )

    def species_counts(self, x1: float) -> tuple[int, int]:
        """``(N1, N2)`` with ``N1 = round(x1 N)``; both must reach 100."""
        n1 = int(round(x1 * self.particles))
        n2 = self.particles - n1
        if min(n1, n2) < MIN_PER_SPECIES:
            raise ParameterError(
                "particles",
                self.particles,
                f"enough for >= {MIN_PER_SPECIES} particles of each species at x1={x1} (got N1={n1}, N2={n2})",
            )
        return n1, n2
