"""The theory side's plugin bases: kinetic theories, pair correlations, thermostats, and what they return.

Each is an abstract base class; a subclass that misses an abstract method
fails at construction (``TypeError``), not at first use.  Implementations are
registered by name through entry points (see :mod:`kinmix.registry`); the
built-ins in ``plugins/kinmix_plugins`` use the same mechanism as a
third-party package would.

Words: ``pair_correlation`` is a :class:`PairCorrelation` plugin, ``chi`` the
array of its contact values ``chi_ij`` (shape ``(s, s, ...)`` for ``s`` species).  The public
keyword ``chi=`` of :func:`kinmix.evaluate` (like the CLI's ``--chi``) takes the
pair correlation, as a plugin or its registered name.
"""

from __future__ import annotations

import abc
import copy
import warnings
from collections.abc import Mapping
from typing import Any, ClassVar, Self

import attrs
import numpy as np

from kinmix.errors import ParameterError, PhysicsWarning, PluginError
from kinmix.parameters import THERMOSTAT, Parameter
from kinmix.registry import PlotStyle, Plugin


def _shown(value) -> str:
    """A value as a parameter error shows it: a list comma-separated (numbers with ``g``)."""
    return ",".join(f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v) for v in value)


class DeclaredParameters(Plugin):
    """What a plugin that declares its own parameters (a theory, a thermostat) has of them in one place:
    the declarations by name (:meth:`declarations`), the check of given values against them
    (:meth:`checked_parameters`, :meth:`undeclared`), the values by name (:meth:`parameter_values`,
    :meth:`value`) and :meth:`configured`.

    What differs by kind stays with the kind: where the values are kept (:meth:`_parameter_value`,
    :meth:`_with_parameters`: a theory takes them as keywords of its constructor, a thermostat keeps
    them on a copy), the shared declarations a name may stand for, and the value types allowed.
    """

    #: its parameters: :class:`kinmix.parameters.Parameter` declarations, or names of :attr:`_shared_parameters`
    parameters: ClassVar[tuple[str | Parameter, ...]] = ()
    #: what the kind is called in messages (``"theory"``, ``"thermostat"``)
    _kind: ClassVar[str] = "plugin"
    #: the shared declarations a parameter may name (a thermostat's: :data:`kinmix.parameters.THERMOSTAT`)
    _shared_parameters: ClassVar[Mapping[str, Parameter]] = {}
    #: the value types a declaration may have (``None``: any)
    _value_types: ClassVar[tuple[str, ...] | None] = None

    @classmethod
    def declarations(cls) -> dict[str, Parameter]:
        """Its parameters' declarations by name (:attr:`parameters`, a name looked up in the shared ones);
        a plugin's bad declaration is a :class:`~kinmix.errors.PluginError` naming it."""
        out: dict[str, Parameter] = {}
        for p in cls.parameters:
            declared = cls._shared_parameters.get(p) if isinstance(p, str) else p
            if not isinstance(declared, Parameter) or (
                cls._value_types is not None and declared.value_type not in cls._value_types
            ):
                raise PluginError(cls._bad_declaration(p))
            out[declared.name] = declared
        return out

    @classmethod
    def _bad_declaration(cls, p) -> str:
        return f"{cls._kind} {cls.name!r}: parameter {p!r} is not a Parameter"

    def checked_parameters(self, values: Mapping[str, Any]) -> dict:
        """``values`` by name, each checked against its declaration (a list where the declaration takes one
        value per species, a list of one where it takes one); a name it has not (checked first, for every
        name), or a value out of range, is a :class:`~kinmix.errors.ParameterError` on that field."""
        declared = self.declarations()
        for field, value in values.items():
            if field not in declared:
                raise self.undeclared(field, value)
        checked = {}
        for field, value in values.items():
            p = declared[field]
            many = isinstance(value, (tuple, list))
            if many and p.cli_list is None and len(value) != 1:
                raise ParameterError(field, _shown(value), "one number")
            items = tuple(p.check(v, field) for v in (value if many else (value,)))
            checked[field] = items if p.cli_list is not None else items[0]
        return checked

    def undeclared(self, field: str, value) -> ParameterError:
        """The error of a parameter ``field`` that this plugin does not declare."""
        names = list(self.declarations())
        has = ", ".join(names) if names else "none"
        shown = value
        if isinstance(value, (tuple, list)):
            shown = value[0] if len(value) == 1 else _shown(value)
        return ParameterError(
            field, shown, f"not given: {self._kind} {self.name!r} has no such parameter (its parameters: {has})"
        )

    def parameter_values(self) -> dict:
        """The values of its :attr:`parameters`, by name (empty for a plugin without parameters)."""
        return {name: self._parameter_value(name, p) for name, p in self.declarations().items()}

    def _parameter_value(self, name: str, declaration: Parameter):
        """Where the kind keeps the value of the parameter ``name``."""
        raise NotImplementedError

    def value(self, name: str):
        """The value of the parameter ``name`` (:meth:`parameter_values`)."""
        return self.parameter_values()[name]

    def configured(self, **values) -> Self:
        """This plugin with the parameters ``values`` set (:meth:`checked_parameters`); what is made of it
        depends on the kind (:meth:`_with_parameters`)."""
        return self._with_parameters(self.checked_parameters(values))

    def _with_parameters(self, checked: dict) -> Self:
        """The plugin with the checked values ``checked`` set."""
        raise NotImplementedError


class PairCorrelation(Plugin):
    """Contact values ``chi_ij`` of the equilibrium pair correlation function."""

    @abc.abstractmethod
    def phi_max(self, dim: int) -> float:
        """Largest solid fraction the model accepts (exclusive)."""

    @abc.abstractmethod
    def phi_freeze(self, dim: int) -> float:
        """Solid fraction past which a warning is given (fluid-solid transition)."""

    @abc.abstractmethod
    def contact_values(self, mixture) -> np.ndarray:
        """``chi_ij`` as an array of shape ``(s, s, *mixture.shape)``; no validation."""

    def check_phi(self, phi, dim: int) -> None:
        """A ParameterError on ``phi`` unless every solid fraction is below :meth:`phi_max`."""
        phi = np.asarray(phi)
        limit = self.phi_max(dim)
        if np.any(phi >= limit):
            bad = float(np.ravel(phi[phi >= limit])[0]) if phi.ndim else float(phi)
            raise ParameterError("phi", bad, f"< {limit} for pair correlation {self.name!r} (d={dim})")

    def chi(self, mixture) -> np.ndarray:
        """Validated contact values: checks the dimension and the range of ``phi``."""
        self.check_dim(mixture.dim)
        self.check_phi(mixture.phi, mixture.dim)
        phi = np.asarray(mixture.phi)
        freeze = self.phi_freeze(mixture.dim)
        if np.any(phi > freeze):
            warnings.warn(
                f"phi above {freeze} (freezing, d={mixture.dim}): the fluid may be metastable "
                f"and {self.name!r} is an extrapolation there",
                PhysicsWarning,
                stacklevel=2,
            )
        return self.contact_values(mixture)


class Thermostat(DeclaredParameters):
    """An external driving, declared once for the theory and the simulator.

    What a thermostat contributes, method by method:

    * zeroth order, :meth:`energy_input`: its heating of each species in the homogeneous
      state, which the temperature solve balances against the collisional cooling
      (:func:`kinmix.theory.state.homogeneous_state`); ``scale_free`` thermostats (the Gaussian
      family, ``dT_i/dt = xi T_i`` with one ``xi``) leave it to the solve of eq. (3.5.0);
    * first order, :meth:`kinetic_shift`: the rates ``D_i`` of ``(tau_ij - D_i delta_ij) eta_j^k = A_i``
      (eqs. 3.17-3.18; ``D_i = lambda zeta`` for the Gaussian family);
    * simulation, :meth:`simulation_step`: the compiled velocity update the ESMC kernel calls in each
      time step (:mod:`kinmix.esmc.thermostat_step`);
    * parameters, :attr:`parameters`: its declarations (:class:`kinmix.parameters.Parameter`: range,
      default, unit, help, scene key), its own or, by name, the shared ones of
      :data:`kinmix.parameters.THERMOSTAT`; set through :meth:`configured`, read with :meth:`value`.

    The Gaussian family (eq. 5.0), a force ``(1/2) m xi V`` that scales every peculiar
    velocity by the same factor, needs only :meth:`zeta_weight` and :meth:`energy_weights`.
    """

    #: the Gaussian family: the thermostat fixes no temperature scale (``energy_input`` unused)
    scale_free: ClassVar[bool] = True
    #: its parameters: its own declarations (``Parameter(name=..., ...)``), or the names of the shared ones
    #: in :data:`kinmix.parameters.THERMOSTAT` (``"friction"``, ``"bath_temperature"``)
    parameters: ClassVar[tuple[str | Parameter, ...]] = ()
    _kind: ClassVar[str] = "thermostat"
    _shared_parameters: ClassVar[Mapping[str, Parameter]] = THERMOSTAT
    _value_types: ClassVar[tuple[str, ...] | None] = ("real", "integer")
    #: the theories whose first order includes it (``None``: every theory)
    theories: ClassVar[tuple[str, ...] | None] = None
    #: ``False``: theory only, the simulator refuses it
    simulates: ClassVar[bool] = True
    #: the thermostat's unit of temperature in simulation units (a bath's ``T_b``; 1 for the scale-free)
    temperature_scale: float = 1.0
    #: the values :meth:`configured` set (by the base's copy; a thermostat may keep its own instead)
    _parameter_values: dict = {}  # noqa: RUF012 - replaced, never mutated: configured sets a new dict on a copy

    def __new__(cls, *args, **kwargs):
        # what the abstract methods would say, for the two ways of declaring each order
        base = Thermostat
        if cls.zeta_weight is base.zeta_weight and cls.kinetic_shift is base.kinetic_shift:
            raise TypeError(f"thermostat class {cls.__name__} declares neither zeta_weight nor kinetic_shift")
        if not cls.scale_free and cls.energy_input is base.energy_input:
            raise TypeError(f"thermostat class {cls.__name__} is not scale free but declares no energy_input")
        return super().__new__(cls)

    def zeta_weight(self) -> float:
        """``lambda`` in the first-order equations: ``(tau_ij - lambda zeta delta_ij) eta_j = A_i``.

        The Gaussian thermostat of the paper gives ``lambda = 1`` (eqs. 3.17-3.18);
        the undriven homogeneous cooling state gives ``lambda = 1/2``.
        """
        raise NotImplementedError(f"thermostat {self.name!r} declares neither zeta_weight nor kinetic_shift")

    def energy_weights(self) -> tuple[float, float]:
        """``(w_loss, w_heat)``: the fractions of the step's inelastic loss the simulator
        restores and of the rest of its energy change (viscous heating) it removes."""
        raise NotImplementedError(f"thermostat {self.name!r} declares neither energy_weights nor simulation_step")

    def energy_input(self, mixture, temperatures):
        """``(gain_i, loss_i)``, both ``>= 0``, shape ``(s, ...)``: the thermostat's ``dT_i/dt = gain_i -
        loss_i`` at the partial temperatures ``T_i`` (in the thermostat's unit of temperature, the
        mixture's units of mass, length and density).  Only for ``scale_free = False``."""
        raise NotImplementedError(f"thermostat {self.name!r} is scale free: it has no energy input of its own")

    def kinetic_shift(self, state):
        """``D_i`` of ``(tau_ij - D_i delta_ij) eta_j^k = A_i`` at ``T = 1``, shape ``(s, ...)``:
        ``lambda zeta`` of :meth:`zeta_weight` for every species (eqs. 3.17-3.18)."""
        s = state.mixture.n_species
        shift = self.zeta_weight() * state.zeta
        return np.broadcast_to(shift, (s,) + np.shape(shift))

    def simulation_step(self, mixture, protocol: str):
        """``(step, params)``: the compiled update of :mod:`kinmix.esmc.thermostat_step` and its
        parameters in simulation units (temperature unit: the one of the mixture, initial ``T = 1``
        for the scale-free); ``None``: the Gaussian family's rescaling with :meth:`energy_weights`."""
        return None

    @classmethod
    def _bad_declaration(cls, p) -> str:
        return f"thermostat {cls.name!r}: parameter {p!r} is neither a numeric Parameter nor one of " + ", ".join(
            THERMOSTAT
        )

    def _parameter_value(self, name: str, declaration: Parameter):
        """The value :meth:`configured` set, else the declared default."""
        return self._parameter_values.get(name, declaration.default)

    def spec(self) -> str:
        """What identifies the configured thermostat in run identities, checkpoints and outputs:
        its name, with its parameter values after it (``bath(friction=0.5;bath_temperature=1)``)."""
        values = self.parameter_values()
        if not values:
            return self.name

        def number(x) -> str:
            # every digit: the spec identifies a run, so two values must never print alike ("1.0" as "1")
            text = repr(float(x))
            return text[:-2] if text.endswith(".0") else text

        def shown(v):
            return ",".join(number(x) for x in v) if isinstance(v, (tuple, list)) else number(v)

        return f"{self.name}(" + ";".join(f"{k}={shown(v)}" for k, v in values.items()) + ")"

    def legend(self) -> str:
        """How a figure's legend names the configured thermostat (matplotlib mathtext): its label (or name),
        with its parameter values after it (``bath (friction = 0.5, bath_temperature = 1)``)."""
        values = self.parameter_values()
        base = self.label or self.name
        if not values:
            return base

        def shown(v):
            return ", ".join(f"{x:g}" for x in v) if isinstance(v, (tuple, list)) else f"{v:g}"

        return f"{base} (" + ", ".join(f"{k} = {shown(v)}" for k, v in values.items()) + ")"

    def configured(self, **values) -> Self:
        """This thermostat with its parameters set (the names of :attr:`parameters`, each value checked
        against its declaration; a list where the declaration takes one value per species); a name it has
        not, or a value out of range, is a :class:`~kinmix.errors.ParameterError` on that field.

        The base keeps the values on a copy (read with :meth:`value`); a thermostat that keeps its own
        (the bath) overrides this, calling it first for the checks."""
        return super().configured(**values)

    def _with_parameters(self, checked: dict) -> Self:
        out = copy.copy(self)
        out._parameter_values = {**self._parameter_values, **checked}
        return out


def _numbers(instance, attribute, value, species=False, scalar_species=False) -> None:
    """A number or an array of numbers (real, not bool or str); ``species``: a leading species axis
    of length ``s >= 2`` (``scalar_species``: or a single number, the same for every species; the
    length ``s`` of the mixture is checked by :func:`kinmix.theory.evaluation.checked_evaluate`).

    NaN is allowed here (a theory outside its domain says so with a warning, and
    the commands refuse to print it); a string, ``None`` or a complex number is a
    plugin's bug, refused where it is made.
    """
    try:
        arr = np.asarray(value)
        ok = arr.dtype.kind in "fiu" and arr.dtype != bool
    except Exception:  # noqa: BLE001 - anything numpy cannot take is not a number
        ok = False
    if ok and species:
        ok = (arr.ndim >= 1 and arr.shape[0] >= 2) or (scalar_species and arr.ndim == 0)
    if not ok:
        what = "an array of shape (s, ...) of real numbers" if species else "a real number or an array of them"
        if scalar_species:
            what = "a real number or " + what
        raise TypeError(f"{type(instance).__name__}.{attribute.name} = {value!r:.60}: must be {what}")


def _optional_species(instance, attribute, value) -> None:
    if value is not None:
        _numbers(instance, attribute, value, species=True)


@attrs.frozen(eq=False)
class ShearViscosity:
    """What a :class:`KineticTheory` computes: the Navier-Stokes shear viscosity of the mixture, in parts.

    Units: the physical units of the :class:`~kinmix.theory.cooling.HomogeneousState` it
    was computed from, that is the mixture's own densities ``n_i``, masses ``m_i``
    and diameters ``sigma_i`` at the temperature ``T = 1`` (the state's ``T_i`` are
    ``T_i/T``).  The formulas of the paper give exactly this; kinmix reduces it to
    ``eta* = nu eta / (n T)`` (eq. 5.1.1) and adds ``T1/T2`` and ``zeta*``.

    Every field is a float (single mixture) or an array of the mixture's shape.
    """

    #: collisional viscosity ``eta_c`` (e.g. eq. 3.15)
    eta_c: object = attrs.field(validator=lambda i, a, v: _numbers(i, a, v))
    #: kinetic parts ``eta_i^k`` of the species, shape ``(s, ...)`` (eqs. 3.17-3.18);
    #: a single number is the same for all (``0.0``, the default: a theory without kinetic part)
    eta_k_species: object = attrs.field(
        default=0.0, validator=lambda i, a, v: _numbers(i, a, v, species=True, scalar_species=True)
    )


@attrs.frozen(eq=False)
class Diagnostic:
    """A per-point number telling how far a theory's evaluation can be trusted (a determinant,
    a condition number), from :meth:`KineticTheory.diagnostics`; the stability map summarises it.

    The summary columns depend on ``worst``: ``"low"`` (small values are bad) gives
    ``{name}_min``, ``{name}_q001`` (0.1% quantile) and ``{name}_median``, and with a
    ``threshold`` the count of points below it in the column ``flagged``; ``"high"``
    (large values are bad) gives ``log10_{name}_max``.
    """

    #: key, e.g. ``"rel_det"``: letters, digits and ``_``
    name: str = attrs.field(validator=attrs.validators.matches_re(r"[a-z][a-z0-9_]*"))
    #: the values, of the mixture's shape
    values: object = attrs.field(validator=lambda i, a, v: _numbers(i, a, v))
    #: short text for table headers, e.g. ``"rel.det"``
    label: str = attrs.field(validator=attrs.validators.instance_of(str))
    worst: str = attrs.field(default="high", validator=attrs.validators.in_(("low", "high")))
    #: ``worst="low"`` only: below it the theory calls the point unreliable (and warns)
    threshold: float | None = None
    #: the column counting the points below ``threshold``; ``""``: ``{name}_below_threshold_points``
    flagged: str = ""


@attrs.frozen(eq=False)
class TheoryResult:
    """Reduced Navier-Stokes shear viscosity and its companions, in the units of eq. (5.1.1).

    What users get from :func:`kinmix.evaluate`: made by
    :func:`kinmix.theory.evaluation.checked_evaluate` from a theory's :class:`ShearViscosity`,
    with ``T1/T2``, ``T_i/T`` and ``zeta*`` of the shared homogeneous state.
    Every field is a float (single mixture) or an array of the mixture's shape,
    the per-species ones with a leading axis of the ``s`` species.
    """

    theory: str = attrs.field(validator=attrs.validators.instance_of(str))
    eta: object = attrs.field(validator=lambda i, a, v: _numbers(i, a, v))
    eta_k: object = attrs.field(validator=lambda i, a, v: _numbers(i, a, v))
    eta_c: object = attrs.field(validator=lambda i, a, v: _numbers(i, a, v))
    #: kinetic parts of the species, shape ``(s, ...)``
    eta_k_species: object = attrs.field(validator=lambda i, a, v: _numbers(i, a, v, species=True))
    #: ``T1/T2`` of species 1 and 2 (the pair of the reduced units), for any ``s``
    temperature_ratio: object = attrs.field(validator=lambda i, a, v: _numbers(i, a, v))
    zeta: object = attrs.field(validator=lambda i, a, v: _numbers(i, a, v))
    #: partial temperatures ``T_i/T``, shape ``(s, ...)``; ``None`` (a plugin's own result):
    #: :func:`kinmix.theory.evaluation.checked_evaluate` fills in the state's
    temperatures: object = attrs.field(default=None, validator=lambda i, a, v: _optional_species(i, a, v))
    #: the values of the theory's declared parameters it was evaluated with (``{"order": 5}``;
    #: :attr:`KineticTheory.parameters`), empty for a theory without any
    parameters: dict = attrs.field(factory=dict)

    def as_dict(self) -> dict:
        def plain(v):
            v = np.asarray(v)
            return float(v) if v.ndim == 0 else v.tolist()

        return {
            "theory": self.theory,
            "eta": plain(self.eta),
            "eta_k": plain(self.eta_k),
            "eta_c": plain(self.eta_c),
            "eta_k_species": plain(self.eta_k_species),
            "temperatures": None if self.temperatures is None else plain(self.temperatures),
            "temperature_ratio": plain(self.temperature_ratio),
            "zeta": plain(self.zeta),
            "parameters": dict(self.parameters),
        }


class KineticTheory(DeclaredParameters):
    """A theory of the Navier-Stokes shear viscosity of the driven mixture.

    :meth:`evaluate` returns the theory's physics only, a :class:`ShearViscosity`
    in the state's physical units; :func:`kinmix.theory.evaluation.checked_evaluate` checks it,
    reduces it (eq. 5.1.1) and attaches ``T1/T2`` and ``zeta*`` of the state, giving
    the :class:`TheoryResult` users see.
    """

    #: how figures draw it; ``None``: a colour and dash derived from the name
    style: ClassVar[PlotStyle | None] = None
    #: its parameters, each declared once (range, default, help, the option of ``kinmix theory`` and the
    #: key of a scene's ``[theory]`` table); an instance holds each value as the attribute of its name,
    #: and the class takes each as a keyword argument of that name
    parameters: ClassVar[tuple[Parameter, ...]] = ()
    _kind: ClassVar[str] = "theory"

    def _parameter_value(self, name: str, declaration: Parameter):
        """The attribute of that name."""
        return getattr(self, name)

    def configured(self, **values) -> Self:
        """This theory with the parameters ``values`` set: each checked against its declaration, a name
        it has not a :class:`~kinmix.errors.ParameterError` on that field; a new instance of its class
        (the values not given kept), or itself when nothing is given."""
        return super().configured(**values)

    def _with_parameters(self, checked: dict) -> Self:
        if not checked:
            return self
        return type(self)(**{**self.parameter_values(), **checked})

    @abc.abstractmethod
    def evaluate(self, state) -> ShearViscosity | TheoryResult:
        """``eta_i^k`` and ``eta_c`` for a :class:`kinmix.theory.cooling.HomogeneousState` (chi, T_i, zeta^(0)).

        A complete :class:`TheoryResult` in reduced units (the contract before
        :class:`ShearViscosity`) is accepted too and passed on as it is.
        """

    def diagnostics(self, state) -> tuple[Diagnostic, ...]:
        """Per-point numbers on how well the evaluation at ``state`` is conditioned (default: none)."""
        return ()
