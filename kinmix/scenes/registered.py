"""The registered quantities (entry-point group ``kinmix.quantities``), by name."""

from __future__ import annotations

from typing import TYPE_CHECKING

from kinmix import registry
from kinmix.errors import ParameterError

if TYPE_CHECKING:
    from kinmix.scenes.quantity import Quantity


def names() -> list[str]:
    """The registered quantities."""
    return registry.names("quantity")


def get(name: str) -> Quantity:
    """The registered quantity ``name`` (an instance)."""
    return registry.get("quantity", name)


def loadable() -> list[Quantity]:
    """Every registered quantity that loads (one that does not is left out here, and refused when named)."""
    out = []
    for name in names():
        try:
            out.append(get(name))
        except ParameterError:
            continue
    return out


__all__ = ["names", "get", "loadable"]
