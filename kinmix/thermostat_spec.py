"""A configured thermostat as one string, ``NAME(KEY=VALUE;...)``: how run identities, sweep points and
scenes carry a thermostat with its parameters (``bath(friction=0.3,2;bath_temperature=1)``).

:meth:`kinmix.theory.interfaces.Thermostat.spec` writes it, :func:`parse` reads it back; each value is checked
against its declaration in :data:`kinmix.parameters.THERMOSTAT` (a list, comma-separated, where the
thermostat takes one value per species).  No numpy, no numba.
"""

from __future__ import annotations

from kinmix.errors import ParameterError
from kinmix.parameters import THERMOSTAT


def is_spec(text: str) -> bool:
    """``True`` for ``NAME(...)``, ``False`` for a plain name."""
    return text.endswith(")") and "(" in text


def parse(text: str) -> tuple[str, dict]:
    """``(name, values)`` of ``NAME(KEY=VALUE;...)``; a malformed entry is a ParameterError on ``thermostat``."""
    name, _, rest = text.partition("(")
    body = rest[:-1]
    values: dict = {}
    for entry in filter(None, (e.strip() for e in body.split(";"))):
        key, sep, value = entry.partition("=")
        key = key.strip()
        if not sep or key not in THERMOSTAT or key in values:
            allowed = ", ".join(THERMOSTAT)
            raise ParameterError("thermostat", text, f"NAME(KEY=VALUE;...) with each KEY once, one of: {allowed}")
        parts = tuple(THERMOSTAT[key].parse(v, key) for v in value.split(","))
        values[key] = parts if len(parts) > 1 or THERMOSTAT[key].cli_list is not None else parts[0]
    return name.strip(), values
