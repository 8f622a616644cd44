"""The checks of a scene's values, each refusal a one-line :class:`~kinmix.errors.ParameterError` on a key path.

Shared by the scene loader (:mod:`kinmix.scenes.scene`), its species tables (:mod:`kinmix.scenes.species`) and
the quantities' own checks (:func:`kinmix.scenes.quantity.refuse`).
"""

from __future__ import annotations

import math
from typing import NoReturn

from kinmix.errors import ParameterError

MAX_LIST = 200
MAX_TEXT = 2000


def shown(value):
    """The value as an error message shows it (long strings and containers shortened)."""
    if isinstance(value, str) and len(value) > 80:
        return value[:77] + "..."
    if isinstance(value, (dict, list)):
        text = repr(value)
        return text if len(text) <= 80 else text[:77] + "..."
    return value


class Missing:
    """Stands for a key that is not there (shown as ``(missing)`` in messages)."""

    def __repr__(self):
        return "(missing)"


MISSING = Missing()


def fail(path: str, value, allowed: str) -> NoReturn:
    raise ParameterError(path, shown(value), allowed)


def join(path: str, key) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


# ----------------------------------------------------------------- values
def is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def number(path, value, low=None, high=None, *, low_open=False, high_open=False, allowed=None) -> float:
    """A finite number within the bounds, as float."""
    if not is_number(value):
        fail(path, value, allowed or "a number")
    try:
        number = float(value)
    except OverflowError:
        fail(path, value, allowed or "a finite number")
    if not math.isfinite(number):
        fail(path, value, allowed or "a finite number")
    too_low = low is not None and (number <= low if low_open else number < low)
    too_high = high is not None and (number >= high if high_open else number > high)
    if too_low or too_high:
        lo = "(" if low_open else "["
        hi = ")" if high_open else "]"
        fail(path, value, allowed or f"in {lo}{g(low)}, {g(high)}{hi}")
    return number


def g(x) -> str:
    return "-inf" if x is None else f"{x:g}"


def integer(path, value, low, high) -> int:
    allowed = f"an integer in [{low}, {high}]"
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and math.isfinite(value) and value.is_integer() and low <= value <= high:
            return int(value)
        fail(path, value, allowed)
    if value < low or value > high:
        fail(path, value, allowed)
    return int(value)


def boolean(path, value) -> bool:
    if not isinstance(value, bool):
        fail(path, value, "true or false")
    return value


def text(path, value, max_len=MAX_TEXT, pattern=None, allowed=None) -> str:
    if not isinstance(value, str):
        fail(path, value, allowed or "a string")
    if "\x00" in value:
        fail(path, value, allowed or "a string without NUL characters")
    if len(value) > max_len:
        fail(path, value, allowed or f"a string of at most {max_len} characters")
    if pattern is not None and not pattern.fullmatch(value):
        fail(path, value, allowed)
    return value


def choice(path, value, choices) -> str:
    if not isinstance(value, str) or value not in choices:
        fail(path, value, "one of: " + ", ".join(choices))
    return value


def table(path, value, keys) -> dict:
    if not isinstance(value, dict):
        fail(path, value, "a table")
    for key in value:
        if key not in keys:
            fail(join(path, key), value[key], "a known key (one of: " + ", ".join(keys) + ")")
    return value


def values(path, value, check, max_len=MAX_LIST, distinct=True) -> list:
    """A number or a list of numbers, each passed through ``check(path, v)``; always a list."""
    if isinstance(value, list):
        if not value:
            fail(path, value, "a number or a non-empty list of numbers")
        if len(value) > max_len:
            fail(path, f"a list of {len(value)} values", f"at most {max_len} values")
        out = [check(join(path, i), v) for i, v in enumerate(value)]
        if distinct and len(set(out)) != len(out):
            fail(path, value, "distinct values")
        return out
    return [check(path, value)]
