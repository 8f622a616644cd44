"""One replica of the ESMC simulation: its kernel state and its recorded samples.

A replica of ``s`` species advances in *samples* of about ``sample_every``
collisions per particle; each sample is one row of :func:`columns` ``(s)`` (time
averages over the sample, reduced units of eq. 5.1.1; :data:`COLUMNS` for a
binary).  The time step is re-chosen at every sample from the current partial
temperatures, so it follows ``T(t)`` in the transient protocol.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from kinmix.errors import ParameterError, SimulationError
from kinmix.esmc import kernel as K
from kinmix.esmc.schema import SampleSchema, injection_columns

#: the columns of a binary's sample table
COLUMNS = K.SAMPLE_COLUMNS
#: the index of each column of a binary's sample table; the columns that every ``s`` shares
#: (all but ``t1 .. ts``, ``zeta`` and after) are at these indices for any ``s``, and in the
#: 18 columns of an old binary table (:data:`~kinmix.esmc.kernel.LEGACY_BINARY_COLUMNS`):
#: see :func:`table_columns`
COL = {name: i for i, name in enumerate(COLUMNS)}


def columns(n_species: int) -> tuple:
    """The sample table's columns for ``n_species`` species (:class:`~kinmix.esmc.schema.SampleSchema`)."""
    return SampleSchema.of_species(n_species).columns


def column_index(n_species: int) -> dict:
    """Column name -> index in the sample table of ``n_species`` species."""
    return SampleSchema.of_species(n_species).index


def table_species(table: np.ndarray) -> int:
    """The number of species of a sample table, from its width."""
    return SampleSchema.of_table(table).n_species


def table_columns(table: np.ndarray) -> tuple:
    """The columns of a sample table, from its width (an old binary table has 18, without ``pk_xy_1, pk_xy_2``)."""
    return SampleSchema.of_table(table).columns


def has_species_stresses(table: np.ndarray) -> bool:
    """Whether a sample table carries the per-species kinetic shear stresses ``pk_xy_i`` (all but old binary ones)."""
    return SampleSchema.of_table(table).has_species_stresses


def common_columns(tables: list) -> list:
    """The tables cut to the columns they all have (as they are when their widths agree).

    A sweep store or a resumed checkpoint may hold old 18-column binary tables beside
    new ones; estimated together, they give what the old tables alone gave: no
    ``eta_k_i``, every other quantity bitwise the same.
    """
    widths = {np.shape(t)[1] for t in tables}
    if len(widths) <= 1:
        return list(tables)
    narrow = min(widths)
    return [np.ascontiguousarray(t[:, :narrow]) for t in tables]


#: a majorant exceeded by more than this fraction of the run's candidates stops it ...
MAX_EXCEEDANCE_FRACTION = 1e-3
#: ... once more than this many exceedances have occurred in the run
MIN_EXCEEDANCES = 50
#: at most this many samples per call into the kernel
MAX_BATCH = 4096


@attrs.frozen(eq=False)
class KernelParams:
    """The mixture as the kernel sees it (simulation units: ``T0 = 1``)."""

    dim: int
    masses: np.ndarray  # (s,)
    sigma: np.ndarray  # (s, s) sigma_ij
    densities: np.ndarray  # (s,) n_j
    chi: np.ndarray  # (s, s)
    alpha: np.ndarray  # (s, s)
    nu_coef: float  # nu(T) = nu_coef sqrt(T), eq. (5.1.2)
    counts: np.ndarray = attrs.field(converter=lambda c: np.ascontiguousarray(c, dtype=np.int64))  # (s,) N_i

    def __attrs_post_init__(self):
        s = len(self.counts)
        for name in ("masses", "densities"):
            if np.shape(getattr(self, name)) != (s,):
                raise ParameterError(name, np.shape(getattr(self, name)), f"shape ({s},): one per species")
        for name in ("sigma", "chi", "alpha"):
            if np.shape(getattr(self, name)) != (s, s):
                raise ParameterError(name, np.shape(getattr(self, name)), f"shape ({s}, {s}): one per species pair")
        if s < 2 or np.any(self.counts < 2):
            raise ParameterError("counts", self.counts.tolist(), "at least 2 species of at least 2 particles each")
        for name in ("masses", "sigma", "densities", "chi"):
            value = getattr(self, name)
            if not np.all(np.isfinite(value) & (value > 0)):
                raise ParameterError(name, np.asarray(value).tolist(), "finite and > 0")
        if not np.all((self.alpha >= 0) & (self.alpha <= 1)):
            raise ParameterError("alpha", self.alpha.tolist(), "in [0, 1]")

    @classmethod
    def from_mixture(cls, mixture, chi, nu_coef, counts):
        """The kernel's view of ``mixture`` (its derived species and pair arrays) with ``counts`` particles."""

        def c(x):
            return np.ascontiguousarray(np.asarray(x, dtype=np.float64))

        return cls(
            dim=mixture.dim,
            masses=c(mixture.masses),
            sigma=c(mixture.sigma_ij),
            densities=c(mixture.x * mixture.number_density),
            chi=c(chi),
            alpha=c(mixture.alpha_ij),
            nu_coef=float(nu_coef),
            counts=counts,
        )

    @property
    def n_species(self) -> int:
        return len(self.counts)

    @property
    def particles(self) -> int:
        return int(self.counts.sum())

    @property
    def starts(self) -> np.ndarray:
        """The first row of each species in the velocity array."""
        return K.species_starts(self.counts)

    def pair_rates(self, temperatures):
        """Enskog collision frequency of one particle of ``i`` with species ``j`` (Maxwellian estimate)."""
        d = self.dim
        m = self.masses
        u = np.sqrt(temperatures[:, None] / m[:, None] + temperatures[None, :] / m[None, :])
        mean_speed = u * math.sqrt(2) * math.gamma((d + 1) / 2) / math.gamma(d / 2)
        return self.densities[None, :] * self.chi * self.sigma ** (d - 1) * K.hemisphere_flux(d) * mean_speed


@attrs.define(eq=False)
class Replica:
    """The evolving state of one replica and the samples it recorded."""

    params: KernelParams
    state: K.ReplicaState
    shear_rate: float  # physical a
    weights: tuple  # (w_loss, w_heat)
    #: ``(step, params)`` of :mod:`kinmix.esmc.thermostat_step`; ``None``: the rescaling of ``weights``
    thermostat: object = None
    astar: float = 0.0  # the reduced shear rate this replica was started with
    index: int = 0
    accepted: float = 0.0  # accepted collisions so far
    steps: int = 0
    samples: list = attrs.Factory(list)
    candidates: float = 0.0  # candidates so far
    exceedances: float = 0.0  # majorant exceedances so far
    majorant: str = "pair"  # the kernel's collision majorant (kinmix.limits.MAJORANTS)
    #: the width of the recorded rows: ``len(columns(s))``, or the 18 of an old binary
    #: table resumed from a checkpoint, which goes on in its own layout
    ncols: int = attrs.Factory(lambda self: len(columns(self.params.n_species)), takes_self=True)
    #: the thermostat's energy input per species, one row per sample (:data:`~kinmix.esmc.schema.INJECTION`),
    #: kept beside the sample table; ``None``: not recorded (a replica resumed from a checkpoint without it)
    injection: list | None = attrs.Factory(list)

    @property
    def collisions_per_particle(self) -> float:
        return 2.0 * self.accepted / self.params.particles

    def temperatures(self):
        """Partial temperatures ``T_s`` and the total ``T`` (simulation units)."""
        d = self.params.dim
        mom = K.physical_moments(self.state.moments, self.state.frame)
        tr = np.trace(mom, axis1=1, axis2=2)
        ts = tr / (d * self.params.counts)
        return ts, float(tr.sum() / (d * self.params.particles))

    def advance(self, target_cpp: float, time_step: float, sample_every: float, on_sample=None):
        """Run until ``target_cpp`` collisions per particle, recording a sample each ``sample_every``.

        The samples are run and recorded inside the kernel (:func:`kernel.run_samples`),
        in batches of rows; ``on_sample(self)``, if given, is called after each sample.
        """
        p, s = self.params, self.state
        counters = np.array([self.accepted, self.steps, self.candidates, self.exceedances], dtype=np.float64)
        while self.collisions_per_particle < target_cpp:
            if on_sample is not None:
                capacity = 1
            else:
                left = (target_cpp - self.collisions_per_particle) / sample_every
                capacity = int(min(MAX_BATCH, math.ceil(left) + 1))
            # the sample columns, then the thermostat's energy input per species (kept apart, in injection)
            width = len(columns(p.n_species))
            rows = np.empty((capacity, width + p.n_species))
            reason, status, step, nrows = K.run_samples(
                s.v,
                s.frame,
                s.moments,
                s.kappa,
                s.remainder,
                s.rng,
                p.masses,
                p.sigma,
                p.densities,
                p.chi,
                p.alpha,
                self.shear_rate,
                self.weights[0],
                self.weights[1],
                p.nu_coef,
                p.counts,
                time_step,
                sample_every,
                target_cpp,
                counters,
                rows,
                MIN_EXCEEDANCES,
                MAX_EXCEEDANCE_FRACTION,
                thermostat=self.thermostat,
                majorant=self.majorant,
            )
            self.accepted = float(counters[0])
            self.steps = int(counters[1])
            self.candidates = float(counters[2])
            self.exceedances = float(counters[3])
            self.samples.extend(rows[:nrows, : self.ncols].copy())
            if self.injection is not None:
                self.injection.extend(rows[:nrows, width:].copy())
            if reason == K.SAMPLES_STEP_FAILED:
                raise SimulationError(f"replica {self.index}: {K.STATUS_NAMES[status]} at step {self.steps + step}")
            if reason == K.SAMPLES_NON_FINITE:
                # the sample columns that are not finite (else the thermostat's energy input)
                names = columns(p.n_species) + injection_columns(p.n_species)
                bad = [names[i] for i in np.flatnonzero(~np.isfinite(rows[nrows]))]
                bad = [b for b in bad if b in names[:width]] or bad
                raise SimulationError(f"replica {self.index}: non-finite {', '.join(bad)} at step {self.steps}")
            if reason == K.SAMPLES_EXCEEDED:
                raise SimulationError(
                    f"replica {self.index}: collision majorant exceeded by "
                    f"{int(self.exceedances)} of {int(self.candidates)} candidates "
                    f"(> {MAX_EXCEEDANCE_FRACTION:g}) by step {self.steps}"
                )
            if on_sample is not None and nrows:
                on_sample(self)

    def sample_table(self) -> np.ndarray:
        return np.array(self.samples).reshape(-1, self.ncols)

    def injection_table(self) -> np.ndarray | None:
        """The thermostat's energy input per species, a row per sample (``None`` where not recorded)."""
        if self.injection is None:
            return None
        return np.array(self.injection).reshape(-1, self.params.n_species)


@attrs.frozen(eq=False)
class ReplicaOutcome:
    """What :meth:`Simulator.estimate` needs of a finished replica (picklable, no kernel state)."""

    astar: float
    index: int
    accepted: float
    samples: np.ndarray
    #: the thermostat's energy input per species, a row per sample (``None``: not recorded)
    injection: np.ndarray | None = None

    def sample_table(self) -> np.ndarray:
        return self.samples

    def injection_table(self) -> np.ndarray | None:
        return self.injection

    def as_arrays(self, prefix: str = "") -> dict:
        """The outcome as named arrays (one ``.npz``): ``astar, index, accepted, samples`` (and ``injection``
        where recorded), each after ``prefix``.

        The one stored form of a finished replica: a sweep store's task files
        (``prefix=""``) and a checkpoint's replicas (``prefix="r<k>_"``) alike.
        """
        out = {
            prefix + "astar": np.array(self.astar),
            prefix + "index": np.array(self.index),
            prefix + "accepted": np.array(self.accepted),
            prefix + "samples": self.samples,
        }
        if self.injection is not None:
            out[prefix + "injection"] = self.injection
        return out

    @classmethod
    def from_arrays(cls, arrays, prefix: str = "") -> "ReplicaOutcome":
        """The outcome :meth:`as_arrays` wrote (``arrays``: a mapping, such as an open ``.npz``)."""
        return cls(
            astar=float(arrays[prefix + "astar"]),
            index=int(arrays[prefix + "index"]),
            accepted=float(arrays[prefix + "accepted"]),
            samples=np.asarray(arrays[prefix + "samples"], dtype=float),
            injection=np.asarray(arrays[prefix + "injection"], dtype=float) if prefix + "injection" in arrays else None,
        )


def outcome(replica: Replica) -> ReplicaOutcome:
    """The picklable result of a finished replica."""
    return ReplicaOutcome(
        astar=replica.astar,
        index=replica.index,
        accepted=replica.accepted,
        samples=replica.sample_table(),
        injection=replica.injection_table(),
    )
