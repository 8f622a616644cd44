"""Plugin lookup by name through entry points.

Groups: ``kinmix.theories``, ``kinmix.pair_correlations``, ``kinmix.thermostats``.
Entry points are read once and cached.  A plugin that fails to load, or a name
registered twice, is a warning, not a crash; an unknown name raises
:class:`~kinmix.errors.UnknownPluginError`, which lists the names that exist.
"""

from __future__ import annotations

import functools
import warnings
from importlib.metadata import entry_points

from .errors import ParameterError, UnknownPluginError
from .interfaces import Plugin

GROUPS = {
    "theory": "kinmix.theories",
    "chi": "kinmix.pair_correlations",
    "thermostat": "kinmix.thermostats",
    "quantity": "kinmix.quantities",
}


@functools.cache
def _entry_points(group: str) -> dict:
    found: dict = {}
    for ep in entry_points(group=group):
        if ep.name in found and found[ep.name].value != ep.value:
            warnings.warn(
                f"plugin {ep.name!r} in {group} is registered twice "
                f"({found[ep.name].value} and {ep.value}); using the first",
                stacklevel=3,
            )
            continue
        found.setdefault(ep.name, ep)
    return found


@functools.cache
def _load(group: str, name: str):
    ep = _entry_points(group)[name]
    return ep.load()


def names(kind: str) -> list[str]:
    """Registered names for ``kind`` in ``("theory", "chi", "thermostat")``."""
    return sorted(_entry_points(GROUPS[kind]))


def get_class(kind: str, name: str):
    """The plugin class registered as ``name``.

    An unknown name, or a registered plugin that fails to load, is a
    :class:`~kinmix.errors.ParameterError` naming the field ``--KIND``.
    """
    group = GROUPS[kind]
    available = _entry_points(group)
    field = f"--{kind}"
    if name not in available:
        raise UnknownPluginError(field, name, available)
    try:
        cls = _load(group, name)
    except Exception as exc:  # a broken third-party plugin must not take kinmix down
        raise ParameterError(field, name, f"a plugin that loads (it failed: {type(exc).__name__}: {exc})") from exc
    if not (isinstance(cls, type) and issubclass(cls, Plugin)):
        raise ParameterError(field, name, f"registered to a kinmix Plugin subclass (it points to {cls!r})")
    if getattr(cls, "name", None) != name:
        # results, labels and stores carry the class's name: two names for one plugin would split them
        raise ParameterError(
            field,
            name,
            f"registered under its own name (the entry point points to {cls.__name__}, named "
            f"{getattr(cls, 'name', None)!r})",
        )
    return cls


def get(kind: str, name_or_instance):
    """An instance: a registered name is looked up, an instance is passed through."""
    if not isinstance(name_or_instance, str):
        return name_or_instance
    return get_class(kind, name_or_instance)()


def catalogue() -> list[dict]:
    """Every loadable plugin: kind, name, description, reference."""
    rows = []
    for kind, group in GROUPS.items():
        for name in names(kind):
            try:
                cls = get_class(kind, name)
            except ParameterError as exc:
                warnings.warn(f"plugin {name!r} in {group} is unusable: {exc.allowed}", stacklevel=2)
                continue
            rows.append(
                {
                    "kind": kind,
                    "name": name,
                    "description": cls.description,
                    "reference": cls.reference,
                    "dims": list(cls.dims),
                }
            )
    return rows


def clear_cache() -> None:
    """Forget the entry points read so far (for tests that install plugins)."""
    _entry_points.cache_clear()
    _load.cache_clear()


def default_chi(dim: int) -> str:
    """The default pair correlation for a dimension."""
    return "grundke-henderson" if dim == 3 else "jenkins-mancini"
