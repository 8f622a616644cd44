"""A validated table of a scene (``[simulation]``, ``[plot]``, ``[theory.curve]``) as a frozen attrs class whose
fields are the table's keys, taken from their one declaration (:data:`kinmix.parameters.RUN` for
``[simulation]``, the key tuples of :mod:`kinmix.scenes.scene` for the others).

A key the scene neither gave nor had filled in with a default is ``None``.  Lists are held as tuples;
:meth:`Section.as_dict` gives them back as lists, with the keys in the order the validated table held them
(the keys given, in declaration order, then those filled in), so what a scene writes of itself does not
depend on the class.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

import attrs

S = TypeVar("S", bound="Section")


def _frozen(value):
    return tuple(_frozen(v) for v in value) if isinstance(value, list) else value


def _thawed(value):
    return [_thawed(v) for v in value] if isinstance(value, tuple) else value


class Section:
    """The base of the typed scene tables: the fields come from :func:`section`."""

    #: the table's keys, in declaration order (set by :func:`section`)
    KEYS: ClassVar[tuple[str, ...]] = ()
    #: the keys that are set, in the order the validated table held them
    order: tuple[str, ...]

    if TYPE_CHECKING:  # the fields are made from the declarations when the class is: typed here as any value

        def __getattr__(self, name: str) -> Any: ...

        def __init__(self, *, order: tuple[str, ...], **values: Any) -> None: ...

    @classmethod
    def of(cls: type[S], table: dict) -> S:
        """The section of a validated table ``{key: value}`` (lists become tuples; the order is kept)."""
        unknown = [k for k in table if k not in cls.KEYS]
        if unknown:
            raise ValueError(f"{cls.__name__} has no key {unknown[0]!r}")
        return cls(order=tuple(table), **{k: _frozen(v) for k, v in table.items()})

    def as_dict(self) -> dict:
        """The table as validated: the keys that are set, in their order, lists as lists (JSON types)."""
        return {k: _thawed(getattr(self, k)) for k in self.order}


def section(keys: tuple[str, ...]) -> Callable[[type[S]], type[S]]:
    """A class decorator: the frozen attrs class of the :class:`Section` subclass, one field per key of ``keys``
    (default ``None``: not set), keyword-only, with the subclass's methods and docstring."""

    def make(cls: type[S]) -> type[S]:
        fields: dict[str, Any] = {"order": attrs.field(kw_only=True, converter=tuple)}
        fields.update({k: attrs.field(default=None, kw_only=True) for k in keys})
        made: type[S] = attrs.make_class(cls.__name__, fields, bases=(cls,), frozen=True, slots=True)
        made.KEYS = tuple(keys)
        made.__doc__ = cls.__doc__
        made.__module__ = cls.__module__
        made.__qualname__ = cls.__qualname__
        return made

    return make


__all__ = ["Section", "section"]
