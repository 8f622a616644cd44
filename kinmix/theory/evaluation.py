"""Evaluate kinetic theories for a mixture: the public entry point of the theory side.

A theory computes its physics only (:class:`~kinmix.theory.interfaces.ShearViscosity`:
``eta_i^k`` and ``eta_c`` in the physical units of the homogeneous state); this
module checks what came back, reduces it (eq. 5.1.1, :mod:`kinmix.theory.units`) and
attaches the zeroth-order ``T1/T2``, ``T_i/T`` and ``zeta*`` every theory shares.
Mixtures of any number ``s`` of species take the same path.

Examples
--------
>>> from kinmix import Mixture, evaluate
>>> mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
>>> [round(float(r.eta), 4) for r in evaluate(mix, theories=["gdh", "sm"])]
[0.9273, 0.0724]
"""

from __future__ import annotations

import warnings

import attrs
import numpy as np

from kinmix import fields, registry
from kinmix.errors import ConvergenceError, ParameterError, PluginError, PointsWarning
from kinmix.theory import units
from kinmix.theory.cooling import HomogeneousState
from kinmix.theory.interfaces import Diagnostic, ShearViscosity, TheoryResult
from kinmix.theory.state import homogeneous_state

#: the fields of a TheoryResult, each checked for shape (and, on request, finiteness)
RESULT_FIELDS = fields.ALL
#: the fields with a leading species axis
SPECIES_FIELDS = fields.PER_SPECIES


def zeroth_order(mixture, chi=None, thermostat=registry.DEFAULT_THERMOSTAT) -> HomogeneousState:
    """The shared :class:`~kinmix.theory.cooling.HomogeneousState`.

    ``chi`` is the pair correlation (a plugin or its name; default
    :func:`kinmix.registry.default_chi`), ``thermostat`` a plugin or its name.
    """
    pair_correlation = registry.get("chi", chi if chi is not None else registry.default_chi(mixture.dim))
    return homogeneous_state(mixture, pair_correlation, registry.get("thermostat", thermostat))


def evaluate(
    mixture,
    theories=(registry.REFERENCE_THEORY,),
    chi=None,
    thermostat=registry.DEFAULT_THERMOSTAT,
    *,
    require_finite: bool = False,
) -> list[TheoryResult]:
    """Results of each theory (names or instances), sharing one zeroth-order solve.

    ``chi``: the pair correlation, a plugin or its name.  ``require_finite``: a
    non-finite number in a result is a :class:`~kinmix.errors.PluginError` (by
    default it is returned: a theory outside its domain may give NaN).
    """
    plugins = [registry.get("theory", t) for t in theories]
    for plugin in plugins:
        plugin.check_dim(mixture.dim)
    check_thermostat(plugins, registry.get("thermostat", thermostat))
    size = int(np.prod(mixture.shape))
    if mixture.n_species > 2 and size > BLOCK:
        return _in_blocks(mixture, plugins, chi, thermostat, require_finite)
    state = zeroth_order(mixture, chi, thermostat)
    return [checked_evaluate(plugin, state, require_finite=require_finite) for plugin in plugins]


def check_thermostat(plugins, thermostat) -> None:
    """A :class:`~kinmix.errors.ParameterError` on ``theory`` for a theory whose first order leaves
    ``thermostat`` out (``Thermostat.theories``: the ones that include it; ``None``: every one)."""
    if thermostat.theories is None:
        return
    for plugin in plugins:
        if plugin.name not in thermostat.theories:
            raise ParameterError(
                "theory",
                plugin.name,
                f"one that includes thermostat {thermostat.name!r}: {', '.join(thermostat.theories)}",
            )


#: mixtures of more than two species evaluated together: their ``(s, s, N)`` arrays stay in
#: the cache (at s = 10 and 1e5 mixtures one array is 80 MB, and the numpy part of a call
#: took as long as the compiled solve)
BLOCK = 2048


def _in_blocks(mixture, plugins, chi, thermostat, require_finite) -> list[TheoryResult]:
    """:func:`evaluate` of ``mixture`` (more than two species) :data:`BLOCK` flat mixtures at a time,
    the results joined in its shape.  The blocks' warnings come out once each, a
    :class:`~kinmix.errors.PointsWarning` with the counts of every block summed, and a mixture
    the temperature solve cannot solve is one :class:`~kinmix.errors.ConvergenceError` counting
    every block's."""
    size = int(np.prod(mixture.shape))
    parts, caught, failed, failure = [], [], 0, None
    for start in range(0, size, BLOCK):
        block = mixture.block(start, min(start + BLOCK, size))
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            try:
                state = zeroth_order(block, chi, thermostat)
            except ConvergenceError as exc:
                failed, failure = failed + exc.count, exc
                continue
            parts.append([checked_evaluate(plugin, state, require_finite=require_finite) for plugin in plugins])
        caught.extend(seen)
    if failure is not None:
        raise ConvergenceError(failure.template, failed)
    _warn_once(caught)
    return [_joined(results, mixture.shape) for results in zip(*parts)]


def _warn_once(caught) -> None:
    """Each distinct warning of ``caught`` once, the counts of a :class:`PointsWarning` template summed."""
    counts: dict = {}
    for w in caught:
        message = w.message
        key = (type(message), message.template) if isinstance(message, PointsWarning) else (w.category, str(message))
        if key in counts:
            counts[key][1] += getattr(message, "count", 0)
        else:
            counts[key] = [w, getattr(message, "count", 0)]
    for (_, text), (w, count) in counts.items():
        message = PointsWarning(text, count) if isinstance(w.message, PointsWarning) else w.message
        warnings.warn_explicit(message, w.category, w.filename, w.lineno)


def _joined(results, shape) -> TheoryResult:
    """One theory's block results as one result of the mixture's ``shape``."""
    first = results[0]
    fields = {}
    for field in RESULT_FIELDS:
        joined = np.concatenate([np.asarray(getattr(r, field), dtype=float) for r in results], axis=-1)
        lead = (joined.shape[0],) if field in SPECIES_FIELDS else ()
        fields[field] = joined.reshape(lead + tuple(shape))
    return attrs.evolve(first, **fields)


def _name(plugin) -> str:
    return getattr(plugin, "name", "") or type(plugin).__name__


def checked_evaluate(plugin, state, *, require_finite: bool = False):
    """``plugin.evaluate(state)`` checked and reduced: a :class:`~kinmix.theory.interfaces.TheoryResult`.

    A :class:`~kinmix.theory.interfaces.ShearViscosity` becomes ``eta* = nu eta / (n T)``
    (eq. 5.1.1) for ``eta = eta_k + eta_c``, ``eta_k = sum_i eta_i^k`` and
    each part, with ``T1/T2``, ``T_i/T`` and ``zeta* = zeta^(0)/nu`` of ``state``.
    A ``TheoryResult`` (the older contract) is taken as it is (its missing
    ``temperatures`` taken from ``state``).

    A plugin that returns something else, fields of another shape than the
    state's (``eta_k_species``: ``(s,) + shape``), builds a result from what is
    not a number, or (``require_finite``) gives a non-finite number, is one
    :class:`~kinmix.errors.PluginError` naming it.
    """
    name = _name(plugin)
    try:
        returned = plugin.evaluate(state)
    except TypeError as exc:  # a field that is not a number, or a wrong signature
        raise PluginError(f"theory plugin {name!r}: {exc}") from exc
    shape = tuple(state.mixture.shape)
    species = (state.mixture.n_species,)
    if isinstance(returned, ShearViscosity):
        _check_parts(name, returned, shape, species)
        result = _reduced(name, returned, state)
    elif isinstance(returned, TheoryResult):
        result = returned
        if result.temperatures is None:
            result = attrs.evolve(result, temperatures=state.temperatures)
    else:
        raise PluginError(f"theory plugin {name!r}: evaluate returned {type(returned).__name__}, not a ShearViscosity")
    values = getattr(plugin, "parameter_values", None)
    if callable(values) and values():
        result = attrs.evolve(result, parameters=dict(values()))
    for field in RESULT_FIELDS:
        want = species + shape if field in SPECIES_FIELDS else shape
        got = tuple(np.shape(getattr(result, field)))
        if got != want:
            raise PluginError(f"theory plugin {name!r}: {field} has shape {got}, the mixture needs {want}")
    if require_finite:
        for field in RESULT_FIELDS:
            bad = np.count_nonzero(~np.isfinite(np.asarray(getattr(result, field), dtype=float)))
            if bad:
                raise PluginError(f"theory plugin {name!r}: {field} is not finite at {bad} point(s)")
    return result


def _check_parts(name: str, parts, shape: tuple, species: tuple) -> None:
    got = tuple(np.shape(parts.eta_c))
    if got != shape:
        raise PluginError(f"theory plugin {name!r}: eta_c has shape {got}, the mixture needs {shape}")
    got = tuple(np.shape(parts.eta_k_species))
    if got not in ((), species + shape):
        raise PluginError(
            f"theory plugin {name!r}: eta_k_species has shape {got}, "
            f"the mixture needs {species + shape} (or one number)"
        )


def _reduced(name: str, parts, state) -> TheoryResult:
    """The reduced result of eq. (5.1.1), with the zeroth-order fields of ``state``."""
    mixture = state.mixture
    species_shape = (mixture.n_species,) + tuple(mixture.shape)
    eta_k_species = np.broadcast_to(np.asarray(parts.eta_k_species, dtype=float), species_shape)
    eta_k = eta_k_species.sum(axis=0)
    eta_c = parts.eta_c
    return TheoryResult(
        theory=name,
        eta=units.reduced_viscosity(eta_k + eta_c, mixture),
        eta_k=units.reduced_viscosity(eta_k, mixture),
        eta_c=units.reduced_viscosity(eta_c, mixture),
        eta_k_species=units.reduced_viscosity(eta_k_species, mixture),
        temperature_ratio=state.temperature_ratio,
        zeta=units.reduced_rate(state.zeta, mixture),
        temperatures=state.temperatures,
    )


def checked_diagnostics(plugin, state) -> tuple[Diagnostic, ...]:
    """``plugin.diagnostics(state)``, checked: :class:`~kinmix.theory.interfaces.Diagnostic` objects of
    the state's shape with distinct names, or one :class:`~kinmix.errors.PluginError` naming the plugin."""
    name = _name(plugin)
    try:
        found = tuple(plugin.diagnostics(state))
    except TypeError as exc:
        raise PluginError(f"theory plugin {name!r}: diagnostics: {exc}") from exc
    shape = tuple(state.mixture.shape)
    seen: set[str] = set()
    for d in found:
        if not isinstance(d, Diagnostic):
            raise PluginError(f"theory plugin {name!r}: diagnostics gave a {type(d).__name__}, not a Diagnostic")
        if d.name in seen:
            raise PluginError(f"theory plugin {name!r}: two diagnostics named {d.name!r}")
        seen.add(d.name)
        got = tuple(np.shape(np.asarray(d.values)))
        if got != shape:
            raise PluginError(f"theory plugin {name!r}: diagnostic {d.name} has shape {got}, the mixture needs {shape}")
    return found
