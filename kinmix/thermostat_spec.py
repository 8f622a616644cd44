"""A configured thermostat as one string, ``NAME(KEY=VALUE;...)``: how run identities, sweep points and
scenes carry a thermostat with its parameters (``bath(friction=0.3,2;bath_temperature=1)``).

:meth:`kinmix.theory.interfaces.Thermostat.spec` writes it, :func:`parse` reads it back; each value is checked
against the thermostat's declaration of it (:meth:`kinmix.theory.interfaces.Thermostat.declarations`: its
own, or the shared ones of :data:`kinmix.parameters.THERMOSTAT`; a list, comma-separated, where the
declaration takes one value per species).  No numpy, no numba.
"""

from __future__ import annotations

from collections.abc import Mapping

from kinmix.errors import ParameterError
from kinmix.parameters import THERMOSTAT, Parameter


def is_spec(text: str) -> bool:
    """``True`` for ``NAME(...)``, ``False`` for a plain name."""
    return text.endswith(")") and "(" in text


def name_of(text: str) -> str:
    """The thermostat's name in ``NAME(...)`` (or the plain name)."""
    return text.partition("(")[0].strip()


def parse(text: str, declarations: Mapping[str, Parameter] | None = None) -> tuple[str, dict]:
    """``(name, values)`` of ``NAME(KEY=VALUE;...)``, each ``KEY`` one of ``declarations`` (the
    thermostat's; default: :data:`kinmix.parameters.THERMOSTAT`).  A malformed entry is a ParameterError on
    ``thermostat``; a key the thermostat does not declare, or a value out of its range, one on that key."""
    declared = THERMOSTAT if declarations is None else declarations
    name, _, rest = text.partition("(")
    name = name.strip()
    body = rest[:-1]
    values: dict = {}
    for entry in filter(None, (e.strip() for e in body.split(";"))):
        key, sep, value = entry.partition("=")
        key = key.strip()
        if not sep or not key or key in values:
            raise ParameterError("thermostat", text, "NAME(KEY=VALUE;...) with each KEY once")
        if key not in declared:
            has = ", ".join(declared) if declared else "none"
            raise ParameterError(
                key, value.strip(), f"not given: thermostat {name!r} has no such parameter (its parameters: {has})"
            )
        parts = tuple(declared[key].parse(v, key) for v in value.split(","))
        if len(parts) > 1 and declared[key].cli_list is None:
            raise ParameterError(key, value.strip(), "one number")
        values[key] = parts if len(parts) > 1 or declared[key].cli_list is not None else parts[0]
    return name, values
