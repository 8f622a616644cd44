"""Every user-facing parameter, declared once: range, default, unit, command-line flag, scene key, help.

The mixture's parameters (:class:`~kinmix.Mixture`, ``Mixture.from_ratios``),
the run settings (:class:`~kinmix.esmc.RunConfig`, a scene's
``[simulation]`` table) and the thermostats' parameters (``Thermostat.configured``,
a scene's ``thermostat = { name = ..., ... }``) are each one :class:`Parameter` in
:data:`MIXTURE`, :data:`RUN` or :data:`THERMOSTAT`.  From these declarations come

* the library's checks (``Mixture``'s validators, ``RunConfig``'s converters),
* a scene's checks of ``[mixture]`` and ``[simulation]`` (:mod:`kinmix.scenes.scene`),
* the options of ``kinmix theory``, ``simulate`` and ``convergence``
  (:func:`add_options`, :func:`from_command_line`),
* the parameter tables of ``docs/scenes.md`` and ``docs/cli.md``
  (:mod:`kinmix.parameter_tables`; a test keeps the pages equal to them).

The library raises :class:`~kinmix.errors.ParameterError` with its own field
names (``mass_ratio``, ``shear_rates``); the command line and the scene loader
spell them for their users through :func:`spelled` with :func:`cli_field` or
:func:`scene_field`, so every layer names a parameter through this one table.

No numba and no numpy here: scenes and the command line's checks import it.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from typing import Any

import attrs

from kinmix import limits as L
from kinmix.errors import ParameterError

#: value types: a real number, an integer, one of ``choices``, true/false, a ``key=number`` record of
#: ``fields`` (``x=0.2,m=1,sigma=1``), a pair of 1-based indices with a number (``1,2=0.9``)
VALUE_TYPES = ("real", "integer", "choice", "boolean", "record", "pair")


def _g(x: float) -> str:
    return f"{x:g}"


@attrs.frozen(kw_only=True)
class Parameter:
    """One parameter: its name in the library, its range, and how users spell and read it.

    ``low``/``high`` are the inclusive bounds (exclusive with ``low_open``/``high_open``;
    ``None``: unbounded); ``allowed_text`` overrides the text that says so in messages.
    ``many``: a list of values in a scene (a grid axis, the shear rates).  ``fields``: the
    keys of a ``record``, in the order its value lists them.  ``flag`` is the
    command-line option (``None``: none; ``cli_list``: ``"append"`` a repeatable one,
    ``","`` comma-separated values), ``key`` the key of the scene table
    ``table`` (``None``: not in scenes).  ``default`` is the value taken when it
    is not given (``None``: none, or computed: ``default_text`` says how).
    """

    name: str
    value_type: str
    help: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple = ()
    fields: tuple[str, ...] = ()
    allowed_text: str | None = None
    many: bool = False
    default: Any = None
    default_text: str | None = None
    flag: str | None = None
    cli_list: str | None = None
    metavar: str = "X"
    key: str | None = None
    table: str = "simulation"

    # ------------------------------------------------------------ the range
    def allowed(self) -> str:
        """What a message says would be accepted (``in [1e-06, 1e+06]``, ``one of: ...``)."""
        if self.allowed_text is not None:
            return self.allowed_text
        if self.value_type == "boolean":
            return "true or false"
        if self.value_type == "choice":
            return "one of: " + ", ".join(str(c) for c in self.choices)
        if self.value_type == "integer":
            if self.high is None:
                return f"an integer >= {self.low}"
            return f"an integer in [{self.low}, {self.high}]"
        if self.high is None and self.low is not None:
            return f"a finite number {self.interval()}"
        return self.interval()

    def interval(self) -> str:
        """The range as an interval: ``[0.01, 1]``, ``(0, 0.5]``, ``>= 0``."""
        if self.high is None:
            return f"{'>' if self.low_open else '>='} {_g(self.low)}" if self.low is not None else "any finite number"
        lo = "(" if self.low_open else "["
        hi = ")" if self.high_open else "]"
        return f"in {lo}{_g(self.low if self.low is not None else -math.inf)}, {_g(self.high)}{hi}"

    def within(self, value):
        """``value`` (a number or a numpy array) within the bounds, elementwise; NaN is not."""
        ok = value == value  # False for NaN, elementwise for arrays
        if self.low is not None:
            ok = ok & ((value > self.low) if self.low_open else (value >= self.low))
        if self.high is not None:
            ok = ok & ((value < self.high) if self.high_open else (value <= self.high))
        return ok

    # ------------------------------------------------------------- checking
    def check(self, value, field: str | None = None):
        """``value`` as its value type (float, int, str, bool) if allowed, else a ParameterError on ``field``."""
        field = self.name if field is None else field
        if self.value_type == "boolean":
            if not isinstance(value, bool):
                raise ParameterError(field, value, self.allowed())
            return value
        if self.value_type == "choice":
            if isinstance(value, bool) or value not in self.choices:
                raise ParameterError(field, value, self.allowed())
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(field, value, self.allowed() if self.value_type == "integer" else "a number")
        if self.value_type == "integer":
            if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
                raise ParameterError(field, value, self.allowed())
            number: float | int = int(value)
        else:
            try:
                number = float(value)
            except OverflowError:  # an integer beyond the floats
                raise ParameterError(field, value, "a finite number") from None
            if not math.isfinite(number):
                raise ParameterError(field, value, "a finite number")
        if not self.within(number):
            raise ParameterError(field, value, self.allowed())
        return number

    def parse(self, text: str, field: str | None = None):
        """A command-line string as the parameter's value (checked)."""
        field = self.name if field is None else field
        value: Any
        if self.value_type == "record":
            return _record(field, text, self.fields, self.allowed())
        if self.value_type == "pair":
            return self._pair(field, text)
        if self.value_type == "choice":
            value = text if not isinstance(self.choices[0], int) else _whole(field, text, self.allowed())
        elif self.value_type == "integer":
            value = _whole(field, text, self.allowed())
        else:
            value = finite_number(field, text)
        try:
            return self.check(value, field)
        except ParameterError as exc:  # shown as it was typed
            raise ParameterError(
                field, text if isinstance(text, str) and self.value_type == "integer" else exc.value, exc.allowed
            ) from None

    def _pair(self, field: str, text) -> tuple[int, int, float]:
        """``I,J=A`` as ``(I, J, A)``: I and J integers >= 1, A within the bounds."""
        indices, sep, number = str(text).partition("=")
        parts = indices.split(",")
        if not sep or len(parts) != 2:
            raise ParameterError(field, text, self.allowed())
        i, j = (_whole(field, part, self.allowed()) for part in parts)
        value = finite_number(field, number)
        if min(i, j) < 1 or not self.within(value):
            raise ParameterError(field, text, self.allowed())
        return i, j, value

    # ------------------------------------------------------------------ docs
    def shown_default(self) -> str:
        """The default as the documentation shows it."""
        if self.default_text is not None:
            return self.default_text
        if self.default is None:
            return "none"
        if isinstance(self.default, bool):
            return "true" if self.default else "false"
        if isinstance(self.default, str):
            return f"`{self.default}`"
        if isinstance(self.default, tuple):
            return ", ".join(_g(v) for v in self.default)
        return _g(self.default)


def finite_number(field: str, text) -> float:
    """``text`` (a number or its text) as a float, or a :class:`ParameterError` naming ``field`` unless finite."""
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        try:
            value = float(str(text).strip())
        except ValueError:
            raise ParameterError(field, text, "a finite number") from None
    if not math.isfinite(value):
        raise ParameterError(field, text, "a finite number")
    return value


def _record(field: str, text, keys: tuple[str, ...], allowed: str) -> tuple[float, ...]:
    """``k1=v1,k2=v2,...`` as the numbers of ``keys`` in their order: each key once, each value finite."""
    values: dict[str, float] = {}
    for entry in str(text).split(","):
        key, sep, number = entry.partition("=")
        key = key.strip()
        if not sep or key not in keys or key in values:
            raise ParameterError(field, text, allowed)
        try:
            values[key] = finite_number(field, number)
        except ParameterError:
            raise ParameterError(field, entry.strip(), f"{key}=NUMBER with a finite number") from None
    if len(values) != len(keys):
        raise ParameterError(field, text, allowed)
    return tuple(values[key] for key in keys)


def _whole(field: str, text, allowed: str) -> int:
    try:
        value = finite_number(field, text)
    except ParameterError:
        raise ParameterError(field, text, allowed) from None
    if not value.is_integer():
        raise ParameterError(field, text, allowed)
    return int(value)


# --------------------------------------------------------------- the mixture
#: x1, phi and alpha end this close to 0 (below, reduced results underflow); the ratios' ranges are those
#: every theory is finite and tested over
X1_MIN = 1e-12
PHI_MIN = 1e-12
ALPHA_MIN = 1e-6
MASS_RATIO_RANGE = (1e-6, 1e6)
DIAMETER_RATIO_RANGE = (1e-3, 1e3)
# a mixture and its relabelling (species 1 <-> 2) must be equally valid: each range is [1/high, high]
assert all(math.isclose(lo * hi, 1.0) for lo, hi in (MASS_RATIO_RANGE, DIAMETER_RATIO_RANGE))


def _restitution(name: str, help: str) -> Parameter:
    return Parameter(
        name=name,
        value_type="real",
        help=help,
        low=ALPHA_MIN,
        high=1.0,
        allowed_text=f"in (0, 1], at least {ALPHA_MIN:g}",
        many=True,
        flag=f"--{name}",
        key=name,
        table="mixture",
    )


_MIXTURE = (
    Parameter(
        name="dim",
        value_type="choice",
        help="dimension",
        choices=(3, 2),
        allowed_text="2 (disks) or 3 (spheres)",
        default=3,
        flag="--dim",
        metavar="D",
        key="dim",
        table="mixture",
    ),
    Parameter(
        name="x1",
        value_type="real",
        help="mole fraction of species 1, n1/n",
        low=X1_MIN,
        high=1 - X1_MIN,
        allowed_text=f"in (0, 1), at least {X1_MIN:g} from either end",
        many=True,
        flag="--x1",
        key="x1",
        table="mixture",
    ),
    Parameter(
        name="mass_ratio",
        value_type="real",
        help="m1/m2 (species 2 is the unit of mass)",
        low=MASS_RATIO_RANGE[0],
        high=MASS_RATIO_RANGE[1],
        allowed_text=f"in [{MASS_RATIO_RANGE[0]:g}, {MASS_RATIO_RANGE[1]:g}] (the range kinmix is tested over)",
        many=True,
        flag="--mass-ratio",
        key="mass_ratio",
        table="mixture",
    ),
    Parameter(
        name="diameter_ratio",
        value_type="real",
        help="sigma1/sigma2 (species 2 is the unit of length)",
        low=DIAMETER_RATIO_RANGE[0],
        high=DIAMETER_RATIO_RANGE[1],
        allowed_text=f"in [{DIAMETER_RATIO_RANGE[0]:g}, {DIAMETER_RATIO_RANGE[1]:g}] (the range kinmix is tested over)",
        many=True,
        flag="--diameter-ratio",
        key="diameter_ratio",
        table="mixture",
    ),
    Parameter(
        name="phi",
        value_type="real",
        help="total solid volume fraction",
        low=PHI_MIN,
        high=1.0,
        high_open=True,
        allowed_text=f"in [{PHI_MIN:g}, 1) (and below the pair correlation's limit)",
        many=True,
        flag="--phi",
        key="phi",
        table="mixture",
    ),
    _restitution("alpha", "all three coefficients of normal restitution"),
    _restitution("alpha11", "one coefficient each, overriding alpha"),
    _restitution("alpha22", ""),
    _restitution("alpha12", ""),
    Parameter(
        name="species",
        value_type="record",
        help="one species, its mole fraction, mass and diameter; given once per species (at least 2), "
        "instead of --x1, --mass-ratio and --diameter-ratio",
        fields=("x", "m", "sigma"),
        allowed_text="x=X,m=M,sigma=S: x in (0, 1), the x summing to 1; m and sigma finite and > 0, "
        f"within factors {MASS_RATIO_RANGE[1]:g} and {DIAMETER_RATIO_RANGE[1]:g} of the other species'",
        flag="--species",
        cli_list="append",
        metavar="x=X,m=M,sigma=S",
        table="mixture",
    ),
    Parameter(
        name="alpha_pair",
        value_type="pair",
        help="with --species: alpha_ij of the species I and J (1-based, in the order given; alpha_ji the same), "
        "overriding --alpha; repeatable",
        low=ALPHA_MIN,
        high=1.0,
        allowed_text=f"I,J=A: I and J integers >= 1 (species numbers), A in (0, 1], at least {ALPHA_MIN:g}",
        flag="--alpha-pair",
        cli_list="append",
        metavar="I,J=A",
        key="alpha_pairs",
        table="mixture",
    ),
)

# ---------------------------------------------------------- a scene's species
#: the most species a scene's mixture may have (a [[species]] list, a size distribution's order)
MAX_SPECIES = 10

_SPECIES = (
    Parameter(
        name="x",
        value_type="real",
        help="mole fraction n_i/n (the x of all species summing to 1; along a list of one species' x the "
        "others keep their proportions, rescaled)",
        low=X1_MIN,
        high=1 - X1_MIN,
        allowed_text=f"in (0, 1), at least {X1_MIN:g} from either end",
        many=True,
        key="x",
        table="species",
    ),
    Parameter(
        name="m",
        value_type="real",
        help=f"mass (any unit; within a factor {MASS_RATIO_RANGE[1]:g} of every other species' mass)",
        low=0.0,
        low_open=True,
        many=True,
        key="m",
        table="species",
    ),
    Parameter(
        name="sigma",
        value_type="real",
        help="diameter (any unit of length; within a factor "
        f"{DIAMETER_RATIO_RANGE[1]:g} of every other species' diameter)",
        low=0.0,
        low_open=True,
        many=True,
        key="sigma",
        table="species",
    ),
)

#: the size distributions a scene may give, and the keys of [size_distribution]
DISTRIBUTIONS = ("lognormal", "gaussian")
_SIZE_DISTRIBUTION = (
    Parameter(
        name="kind",
        value_type="choice",
        help="lognormal: ln sigma is Gaussian; gaussian: sigma is",
        choices=DISTRIBUTIONS,
        key="kind",
        table="size_distribution",
    ),
    Parameter(
        name="mean",
        value_type="real",
        help="the number mean of sigma, <sigma>",
        low=0.0,
        low_open=True,
        key="mean",
        table="size_distribution",
    ),
    Parameter(
        name="sd",
        value_type="real",
        help="the number standard deviation of sigma (instead of sigma_g)",
        low=0.0,
        low_open=True,
        key="sd",
        table="size_distribution",
    ),
    Parameter(
        name="sigma_g",
        value_type="real",
        help="lognormal only: the geometric standard deviation exp(sd of ln sigma), instead of sd",
        low=1.0,
        low_open=True,
        key="sigma_g",
        table="size_distribution",
    ),
    Parameter(
        name="order",
        value_type="integer",
        help="the quadrature's order: the number of species s (a list is a grid axis)",
        low=2,
        high=MAX_SPECIES,
        many=True,
        key="order",
        table="size_distribution",
    ),
    Parameter(
        name="density",
        value_type="real",
        help="the mass of a species is density * sigma^d",
        low=0.0,
        low_open=True,
        default=1.0,
        key="density",
        table="size_distribution",
    ),
)

# ------------------------------------------------------------ the run settings
_RUN = (
    Parameter(
        name="enabled",
        value_type="boolean",
        help="false keeps the table but does not simulate",
        default=True,
        key="enabled",
    ),
    Parameter(
        name="protocol",
        value_type="choice",
        help="steady: a* held fixed at each shear rate, extrapolated in a*^2 -> 0; "
        "transient: the paper's, a* decays from its initial value",
        choices=L.PROTOCOLS,
        default=L.DEFAULT_PROTOCOL,
        flag="--protocol",
        metavar="P",
        key="protocol",
    ),
    Parameter(
        name="shear_rates",
        value_type="real",
        help="steady: the shear rates extrapolated linearly in a*^2 (two or more); transient: the "
        "initial a0* (in a scene several only for eta_ratio_vs_astar2, one curve each); 0 runs the unsheared state",
        unit="reduced, a* (eq. 5.1.2)",
        low=0.0,
        high=1.0,
        high_open=True,
        allowed_text="in [0, 1) (a reduced shear rate a*)",
        many=True,
        default_text="steady: designed from the Weissenberg numbers (three a*, a quadratic in a*^2; "
        f"docs/simulation.md, \"Shear rates\"); transient: {L.DEFAULT_TRANSIENT_SHEAR_RATE:g}",
        flag="--shear-rate",
        cli_list="append",
        metavar="A",
        key="shear_rates",
    ),
    Parameter(
        name="weissenberg",
        value_type="real",
        help="steady without shear rates: the Weissenberg numbers Wi = a* eta_k* of the designed shear rates "
        "(larger: smaller errors for the same run, a larger a*^6 bias)",
        low=0.0,
        high=1.0,
        low_open=True,
        high_open=True,
        many=True,
        default=L.DEFAULT_WEISSENBERG,
        flag="--weissenberg",
        cli_list=",",
        metavar="W1,W2,...",
        key="weissenberg",
    ),
    Parameter(
        name="particles",
        value_type="integer",
        help=f"N = N1 + N2 per replica; each species needs >= {L.MIN_PER_SPECIES} at every x1",
        low=2 * L.MIN_PER_SPECIES,
        high=L.MAX_PARTICLES,
        default=L.DEFAULT_PARTICLES,
        flag="--particles",
        metavar="N",
        key="particles",
    ),
    Parameter(
        name="replicas",
        value_type="integer",
        help="independent replicas per shear rate (their scatter gives the standard error)",
        low=1,
        high=L.MAX_REPLICAS,
        default=L.DEFAULT_REPLICAS,
        flag="--replicas",
        metavar="R",
        key="replicas",
    ),
    Parameter(
        name="reference_replicas",
        value_type="integer",
        help="replicas of the elastic reference runs of eta_c_ratio (each is shared by a whole curve)",
        low=1,
        high=L.MAX_REPLICAS,
        default_text="`replicas`",
        key="reference_replicas",
    ),
    Parameter(
        name="seed",
        value_type="integer",
        help="root seed; replica r at shear rate a uses SeedSequence(seed, spawn_key=(r, a)); in a scene "
        "each point's seed is derived from it and the point's parameters",
        low=0,
        default=L.DEFAULT_SEED,
        flag="--seed",
        metavar="S",
        key="seed",
    ),
    Parameter(
        name="collisions_per_particle",
        value_type="real",
        help="run length per replica and shear rate, on average over the shear rates (with target_error: "
        "the most a run may reach)",
        unit="collisions per particle",
        low=0.0,
        high=L.MAX_COLLISIONS_PER_PARTICLE,
        low_open=True,
        default=L.DEFAULT_COLLISIONS_PER_PARTICLE,
        default_text=f"{L.DEFAULT_COLLISIONS_PER_PARTICLE:g} ({L.MAX_TARGET_COLLISIONS_PER_PARTICLE:g} "
        "with target_error)",
        flag="--collisions-per-particle",
        metavar="C",
        key="collisions_per_particle",
    ),
    Parameter(
        name="warmup",
        value_type="real",
        help="steady: discarded at least at the start; beyond it the warm-up is detected from the data",
        unit="collisions per particle",
        low=0.0,
        high=L.MAX_COLLISIONS_PER_PARTICLE,
        default=0.0,
        flag="--warmup",
        metavar="C",
        key="warmup",
    ),
    Parameter(
        name="time_step",
        value_type="real",
        help="time step as a fraction of the shortest mean free time of any species pair",
        low=0.0,
        high=0.5,
        low_open=True,
        default=L.DEFAULT_TIME_STEP,
        flag="--time-step",
        metavar="F",
        key="time_step",
    ),
    Parameter(
        name="sample_every",
        value_type="real",
        help="between two recorded samples",
        unit="collisions per particle",
        low=L.MIN_SAMPLE_EVERY,
        high=L.MAX_COLLISIONS_PER_PARTICLE,
        default=L.DEFAULT_SAMPLE_EVERY,
        flag="--sample-every",
        metavar="C",
        key="sample_every",
    ),
    Parameter(
        name="bin_collisions",
        value_type="real",
        help="transient only: per plotted point of the time series",
        unit="collisions per particle",
        low=L.MIN_SAMPLE_EVERY,
        high=L.MAX_COLLISIONS_PER_PARTICLE,
        default_text="5",
        key="bin_collisions",
    ),
    Parameter(
        name="target_error",
        value_type="real",
        help="steady: run until the calibrated relative error of target_quantity is at most this (a target "
        "not met is reported as not converged, exit status 3)",
        low=0.0,
        high=1.0,
        low_open=True,
        high_open=True,
        allowed_text="a relative error in (0, 1), e.g. 0.01",
        flag="--target-error",
        metavar="E",
        key="target_error",
    ),
    Parameter(
        name="target_quantity",
        value_type="choice",
        help="the quantity of target_error",
        choices=L.TARGET_QUANTITIES,
        default=L.DEFAULT_TARGET_QUANTITY,
        flag="--quantity",
        metavar="Q",
        key="target_quantity",
    ),
    Parameter(
        name="max_time",
        value_type="real",
        help="with target_error: stop after this long (the result is then flagged not converged)",
        unit="seconds",
        low=0.0,
        low_open=True,
        flag="--max-time",
        metavar="SECONDS",
        key="max_time",
    ),
    Parameter(
        name="majorant",
        value_type="choice",
        help="the collision majorant of the ESMC kernel: pair, one bound per species pair (the chain of every "
        "pinned result); classes, a bound per pair of speed classes: about half the candidates per collision, "
        "but today 2-5x slower per collision (docs/kernel.md, \"Speed-class majorant\")",
        choices=L.MAJORANTS,
        default=L.DEFAULT_MAJORANT,
        flag="--majorant",
        metavar="M",
    ),
    Parameter(
        name="workers",
        value_type="integer",
        help="replicas run at once (threads; results do not depend on it)",
        low=1,
        default=1,
        default_text="1 (kinmix simulate: every core)",
        flag="--workers",
        metavar="N",
    ),
)

# ----------------------------------------------------------- the thermostats
#: the largest reduced friction accepted (far into the Brownian limit: eta_k* ~ 1/(2 gamma*))
FRICTION_MAX = 1e6
#: the largest bath temperature accepted (in the simulation's unit; reduced results do not depend on it)
BATH_TEMPERATURE_MAX = 1e6

_THERMOSTAT = (
    Parameter(
        name="friction",
        value_type="real",
        help="drag rate gamma_i of the stochastic bath (force -gamma_i m_i V), one for every species "
        "or one per species (comma-separated)",
        unit="nu(T_b), eq. (5.1.2) at the bath temperature",
        low=0.0,
        high=FRICTION_MAX,
        default=(1.0,),
        flag="--friction",
        cli_list=",",
        metavar="G",
        key="friction",
        table="thermostat",
    ),
    Parameter(
        name="bath_temperature",
        value_type="real",
        help="temperature T_b of the stochastic bath's noise (white, 2 gamma_i T_b/m_i per component)",
        unit="the simulation's unit of temperature; reduced results depend on friction only",
        low=0.0,
        low_open=True,
        high=BATH_TEMPERATURE_MAX,
        default=1.0,
        flag="--bath-temperature",
        metavar="T",
        key="bath_temperature",
        table="thermostat",
    ),
)

#: the mixture's parameters, by library name (``alpha`` sets alpha11, alpha22 and alpha12)
MIXTURE: dict[str, Parameter] = {p.name: p for p in _MIXTURE}
#: the run settings, by library name (RunConfig's fields; enabled, reference_replicas, bin_collisions:
#: scenes only)
RUN: dict[str, Parameter] = {p.name: p for p in _RUN}
#: the parameters of the thermostats, by library name (a thermostat names its own in ``Thermostat.parameters``)
THERMOSTAT: dict[str, Parameter] = {p.name: p for p in _THERMOSTAT}
ALL: dict[str, Parameter] = {**MIXTURE, **RUN, **THERMOSTAT}
#: the keys of a scene's [[species]] tables
SPECIES: dict[str, Parameter] = {p.name: p for p in _SPECIES}
#: the keys of a scene's [size_distribution] table
SIZE_DISTRIBUTION: dict[str, Parameter] = {p.name: p for p in _SIZE_DISTRIBUTION}

#: library fields that a parameter above stands for (Mixture's masses and diameters: the ratios)
ALIASES = {"m1": "mass_ratio", "m2": "mass_ratio", "sigma1": "diameter_ratio", "sigma2": "diameter_ratio"}


# ------------------------------------------------------------------- spelling
def cli_field(name: str) -> str:
    """How the command line names a library field in messages: its option without dashes (``mass-ratio``)."""
    param = ALL.get(ALIASES.get(name, name))
    if param is None or param.flag is None:
        return name
    return param.flag.lstrip("-")


def scene_field(name: str, index: int | None = None) -> str:
    """How a scene names a library field: its key path (``simulation.particles``, ``mixture.phi[1]``)."""
    param = ALL.get(ALIASES.get(name, name))
    if param is None or param.key is None:
        return name
    path = f"{param.table}.{param.key}"
    return path if index is None else f"{path}[{index}]"


@contextlib.contextmanager
def spelled(spelling: Callable[[str], str]) -> Iterator[None]:
    """Re-raise a :class:`ParameterError` of the block with its field as ``spelling(field)`` names it."""
    try:
        yield
    except ParameterError as exc:
        raise ParameterError(spelling(exc.field), exc.value, exc.allowed) from None


# --------------------------------------------------------------- command line
def add_options(group, names, *, required=(), defaults=None, helps=None) -> None:
    """argparse options for the parameters ``names`` (values kept as strings: see :func:`from_command_line`).

    ``defaults``/``helps`` override a parameter's default or help for one command (a default of ``None``:
    not given, the library decides).  A parameter whose default is computed (``default_text``) is not
    given either, unless the command sets one.
    """
    defaults = defaults or {}
    helps = helps or {}
    for name in names:
        p = ALL[name]
        if name in defaults:
            default = defaults[name]
            shown = None if default is None else _shown(default)
        else:
            default = None if p.default_text is not None else p.default
            shown = None if p.shown_default() == "none" else p.shown_default().replace("`", "")
        described = helps.get(name, p.help) + (f" ({p.unit})" if p.unit and name not in helps else "")
        text = "; ".join(part for part in (described, p.allowed()) if part)
        if shown is not None and name not in required:
            text += f" (default {shown})"
        kwargs: dict[str, Any] = dict(dest=name, metavar=p.metavar, help=text.replace("%", "%%"))
        if p.cli_list == "append":
            kwargs["action"] = "append"
        elif default is not None and not isinstance(default, tuple):
            kwargs["default"] = _shown(default)
        group.add_argument(p.flag, required=name in required, type=str, **kwargs)


def _shown(value) -> str:
    if isinstance(value, tuple):
        return ",".join(_shown(v) for v in value)
    return _g(value) if isinstance(value, float) else str(value)


def from_command_line(args, name: str):
    """The value of ``name`` in parsed ``args``, converted and checked; ``None`` where not given."""
    p = ALL[name]
    text = getattr(args, name)
    if text is None:
        return None
    if p.cli_list == "append":
        return tuple(p.parse(t) for t in text)
    if p.cli_list is not None:
        return tuple(p.parse(t) for t in str(text).split(p.cli_list))
    return p.parse(text)
