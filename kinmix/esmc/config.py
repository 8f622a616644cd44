"""Run settings of an ESMC simulation: as given (:class:`RunConfig`, validated on construction) and as run
(:class:`ResolvedRun`, what :meth:`Simulator.resolve <kinmix.esmc.Simulator.resolve>` makes of one).

Every length of run is given in collisions per particle (``2 x accepted
collisions / N``), never in seconds, so a result does not depend on the machine.
"""

from __future__ import annotations

import math

import attrs

from kinmix import limits as L
from kinmix.errors import ParameterError
from kinmix.parameters import RUN


def _declared(instance, attribute, value):
    """Validates the run setting named like the field as :mod:`kinmix.parameters` declares it; None passes."""
    if value is None:
        return
    param = RUN[attribute.name]
    param.check(value)
    if param.value_type == "integer" and not isinstance(value, int):
        raise ParameterError(attribute.name, value, param.allowed())


def _shear_rates(value):
    """The reduced shear rates as a tuple of floats, each as declared; None passes (designed)."""
    if value is None:
        return None
    param = RUN["shear_rates"]
    values = (value,) if isinstance(value, (int, float)) else tuple(value)
    if not values:
        raise ParameterError("shear_rates", value, f"at least one reduced shear rate a*, each {param.allowed()}")
    return tuple(float(param.check(v)) for v in values)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _optional_tuple(value):
    return None if value is None else tuple(value)


def check_weissenberg(values) -> None:
    """The designed shear rates' Weissenberg numbers: each as declared, and at least two different ones
    (shared by :class:`RunConfig` and a scene's ``[simulation] weissenberg``)."""
    wi = RUN["weissenberg"]
    if not all(_is_number(w) and wi.within(w) for w in values):
        raise ParameterError("weissenberg", list(values), "numbers " + wi.interval())
    if len(set(values)) < 2:
        raise ParameterError("weissenberg", list(values), "at least two different Weissenberg numbers")


def check_consistent(protocol, collisions_per_particle, warmup, target_error, max_time) -> None:
    """The rules that tie run settings together (each setting alone is checked as declared).

    Shared by :class:`RunConfig` and a scene's ``[simulation]`` table, which
    checks them before any run is planned.
    """
    if target_error is not None and protocol != "steady":
        raise ParameterError("target_error", target_error, "only with the steady protocol")
    if max_time is not None and target_error is None:
        raise ParameterError("max_time", max_time, "only with target_error")
    if protocol == "steady" and warmup >= collisions_per_particle:
        raise ParameterError("warmup", warmup, f"< collisions_per_particle ({collisions_per_particle:g})")


class _Sizes:
    """What the particle count, the replicas and the shear rates of either configuration decide."""

    particles: int
    replicas: int

    @property
    def n_shear_rates(self) -> int:
        raise NotImplementedError

    def memory_bytes(self, dim: int) -> int:
        """Memory of the run's velocity arrays: every (shear rate, replica) is held at once."""
        return L.run_memory_bytes(self.particles, dim, self.n_shear_rates * self.replicas)

    def check_fits_in_memory(self, dim: int) -> None:
        """Refuse, before anything is allocated, a run whose arrays cannot fit in memory."""
        L.check_fits_in_memory(
            self.particles,
            dim,
            self.n_shear_rates * self.replicas,
            f"{self.n_shear_rates} shear rate(s) x {self.replicas} replicas",
        )

    def species_counts(self, x1: float) -> tuple[int, int]:
        """``(N1, N2)`` with ``N1 = round(x1 N)``; both must reach :data:`kinmix.limits.MIN_PER_SPECIES`."""
        return L.species_counts(self.particles, x1)


@attrs.frozen
class RunConfig(_Sizes):
    """How to run a simulation, as given: what is left out is designed or defaulted by
    :meth:`Simulator.resolve <kinmix.esmc.Simulator.resolve>`, which makes a :class:`ResolvedRun` of it.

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
    collisions_per_particle : float
        Length of each run (per replica and, for ``steady``, per shear rate, times its
        ``lengths`` entry). Left out: ``kinmix.limits.DEFAULT_COLLISIONS_PER_PARTICLE``;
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
    majorant : str
        The kernel's collision majorant (``kinmix.limits.MAJORANTS``): ``"pair"`` (the
        default, the chain of every pinned result) or ``"classes"`` (speed classes,
        docs/kernel.md). A run at the default has the key and checkpoint it always had.
    """

    particles: int = attrs.field(default=RUN["particles"].default, validator=_declared)
    replicas: int = attrs.field(default=RUN["replicas"].default, validator=_declared)
    seed: int = attrs.field(default=RUN["seed"].default, validator=_declared)
    protocol: str = attrs.field(default=RUN["protocol"].default, validator=_declared)
    shear_rates: tuple | None = attrs.field(default=None, converter=_shear_rates)
    lengths: tuple | None = attrs.field(default=None, converter=_optional_tuple)
    fit_degree: int | None = attrs.field(default=None)
    weissenberg: tuple = attrs.field(default=RUN["weissenberg"].default, converter=tuple)
    collisions_per_particle: float = attrs.field(default=None, validator=_declared)  # None: filled in below
    warmup: float = attrs.field(default=None, validator=_declared)  # None: filled in below
    time_step: float = attrs.field(default=RUN["time_step"].default, validator=_declared)
    sample_every: float = attrs.field(default=RUN["sample_every"].default, validator=_declared)
    workers: int = attrs.field(default=RUN["workers"].default, validator=_declared)
    target_error: float | None = attrs.field(default=None, validator=_declared)
    target_quantity: str = attrs.field(default=RUN["target_quantity"].default, validator=_declared)
    max_time: float | None = attrs.field(default=None, validator=_declared)
    majorant: str = attrs.field(default=RUN["majorant"].default, validator=_declared)

    def __attrs_post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        if self.warmup is None:
            put("warmup", RUN["warmup"].default)
        if self.collisions_per_particle is None:
            put(
                "collisions_per_particle",
                L.MAX_TARGET_COLLISIONS_PER_PARTICLE
                if self.target_error is not None
                else RUN["collisions_per_particle"].default,
            )
        if self.shear_rates is None and self.protocol == "transient":
            put("shear_rates", (L.DEFAULT_TRANSIENT_SHEAR_RATE,))
        check_weissenberg(self.weissenberg)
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
        check_consistent(self.protocol, self.collisions_per_particle, self.warmup, self.target_error, self.max_time)
        if self.protocol == "transient" and len(self.shear_rates or ()) != 1:
            raise ParameterError(
                "shear_rates", list(self.shear_rates or ()), "a single initial a* for the transient protocol"
            )

    @property
    def designed(self) -> bool:
        """True while the shear rates are still to be chosen (:meth:`Simulator.resolve`)."""
        return self.shear_rates is None

    @property
    def n_shear_rates(self) -> int:
        return len(self.weissenberg) if self.shear_rates is None else len(self.shear_rates)


@attrs.frozen
class ResolvedRun(_Sizes):
    """A run configuration as it runs: a :class:`RunConfig` with its shear rates, and the fit's degree,
    given or designed (:meth:`Simulator.resolve <kinmix.esmc.Simulator.resolve>` makes it; nothing else
    should).  Its fields are :class:`RunConfig`'s, in the same order (so the records of a run,
    :class:`~kinmix.esmc.identity.RunIdentity`, read either alike), with none left open that resolving
    fills: ``lengths`` ``None`` means equal lengths, ``target_error`` and ``max_time`` ``None`` a run of
    fixed length.
    """

    particles: int
    replicas: int
    seed: int
    protocol: str
    shear_rates: tuple[float, ...]
    lengths: tuple[float, ...] | None
    fit_degree: int
    weissenberg: tuple
    collisions_per_particle: float
    warmup: float
    time_step: float
    sample_every: float
    workers: int
    target_error: float | None
    target_quantity: str
    max_time: float | None
    majorant: str

    @classmethod
    def of(cls, config: RunConfig) -> ResolvedRun:
        """The run of a configuration whose shear rates are given (an error for one still to be designed)."""
        if config.shear_rates is None or config.fit_degree is None:
            raise ValueError("the shear rates are not resolved yet: Simulator.resolve(config) designs them")
        return cls(**{f.name: getattr(config, f.name) for f in attrs.fields(RunConfig)})

    @property
    def n_shear_rates(self) -> int:
        return len(self.shear_rates)

    @property
    def target(self) -> float:
        """``target_error`` of a configuration that has one (an error to ask of one without)."""
        if self.target_error is None:
            raise ValueError("this configuration has no target_error")
        return self.target_error

    def run_lengths(self, collisions_per_particle: float | None = None) -> tuple:
        """Collisions per particle of each shear rate's replicas (``lengths`` times the mean length)."""
        cpp = self.collisions_per_particle if collisions_per_particle is None else collisions_per_particle
        return tuple(cpp * f for f in (self.lengths or (1.0,) * self.n_shear_rates))


#: what the simulator's entry points accept: a configuration as given, or one already resolved
RunSettings = RunConfig | ResolvedRun
