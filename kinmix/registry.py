"""What every plugin declares (:class:`Plugin`, :class:`PlotStyle`), its lookup by name through entry points, and the
default plugins, declared once here.

Groups: ``kinmix.theories``, ``kinmix.pair_correlations``, ``kinmix.thermostats``.
Entry points are read once and cached.  A plugin that fails to load, or a name
registered twice, is a warning, not a crash; an unknown name raises
:class:`~kinmix.errors.UnknownPluginError`, which lists the names that exist.

Default theory lists are not written anywhere: :func:`default_theories` gives
every registered theory of a dimension, so a third party's theory shows in
``kinmix theory``, scenes, figures and the stability map once it is installed.
"""

from __future__ import annotations

import abc
import functools
import warnings
import zlib
from importlib.metadata import entry_points
from typing import ClassVar, NamedTuple

import attrs

from kinmix.errors import ParameterError, UnknownPluginError
from kinmix.thermostat_spec import is_spec, name_of, parse

#: the pair correlation of each dimension when none is named
DEFAULT_CHI = {3: "grundke-henderson", 2: "jenkins-mancini"}
#: the thermostat when none is named
DEFAULT_THERMOSTAT = "gaussian"
#: the theory the ESMC design takes eta_k* from, and what eta_ratio_vs_astar2 divides by by default
REFERENCE_THEORY = "gdh"

#: where a theory that declares no style takes its colour and dash from (by a hash of its name)
DERIVED_COLORS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#ff7f0e")
DERIVED_DASHES = ("-.", (0, (5, 1, 1, 1)), (0, (1, 1)), (0, (5, 2, 1, 2, 1, 2)), (0, (8, 2)))

GROUPS = {
    "theory": "kinmix.theories",
    "chi": "kinmix.pair_correlations",
    "thermostat": "kinmix.thermostats",
    "quantity": "kinmix.quantities",
}


class Plugin(abc.ABC):  # noqa: B024 - an ABC without abstract methods of its own: the base of the three kinds
    """What every plugin tells about itself."""

    #: registry name, e.g. ``"gdh"``
    name: ClassVar[str] = ""
    #: one line for ``kinmix plugins``
    description: ClassVar[str] = ""
    #: literature reference
    reference: ClassVar[str] = ""
    #: dimensions the plugin supports
    dims: ClassVar[tuple[int, ...]] = (2, 3)
    #: the name figure legends and the stability map show, e.g. ``"GDH"``; ``""``: the registry name
    label: ClassVar[str] = ""
    #: where the plugin comes in the default lists (lower first; equal ranks by name)
    rank: ClassVar[int] = 100

    def check_dim(self, dim: int) -> None:
        if dim not in self.dims:
            allowed = " or ".join(f"d={d}" for d in self.dims)
            raise ParameterError("dim", dim, f"{allowed} for {self.name!r}")


@attrs.frozen
class PlotStyle:
    """How figures draw a theory's line: a matplotlib colour and line style (dash)."""

    color: str = attrs.field(validator=attrs.validators.instance_of(str))
    dash: object = attrs.field(validator=attrs.validators.instance_of((str, tuple)))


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
    """An instance: a registered name is looked up, an instance is passed through; a thermostat may be
    named with its parameters, ``bath(friction=0.5;bath_temperature=1)`` (:mod:`kinmix.thermostat_spec`)."""
    if not isinstance(name_or_instance, str):
        return name_or_instance
    if kind == "thermostat":
        if is_spec(name_or_instance):  # a thermostat with its parameters, NAME(KEY=VALUE;...)
            cls = get_class(kind, name_of(name_or_instance))
            _, values = parse(name_or_instance, cls.declarations())
            return cls().configured(**values)
    return get_class(kind, name_or_instance)()


def catalogue() -> list[dict]:
    """Every loadable plugin: kind, name, description, reference, dims, label."""
    rows = []
    for kind in GROUPS:
        for cls in _usable(kind):
            name = cls.name
            rows.append(
                {
                    "kind": kind,
                    "name": name,
                    "description": cls.description,
                    "reference": cls.reference,
                    "dims": list(cls.dims),
                    "label": cls.label or name,
                }
            )
    return rows


def clear_cache() -> None:
    """Forget the entry points read so far (for tests that install plugins)."""
    _entry_points.cache_clear()
    _load.cache_clear()


def default_chi(dim: int) -> str:
    """The default pair correlation for a dimension (:data:`DEFAULT_CHI`)."""
    return DEFAULT_CHI[3] if dim == 3 else DEFAULT_CHI[2]


def _usable(kind: str) -> list:
    """The classes of ``kind`` that load; one that does not is a warning and left out."""
    found = []
    for name in names(kind):
        try:
            found.append(get_class(kind, name))
        except ParameterError as exc:
            warnings.warn(f"plugin {name!r} in {GROUPS[kind]} is unusable: {exc.allowed}", stacklevel=3)
    return found


def theory_parameters() -> dict[str, tuple]:
    """``{name: (declaration, theories)}``: every parameter the loadable theories declare
    (``KineticTheory.parameters``), the first declaration of each name, and the theories that declare
    it; what ``kinmix theory``'s options and a scene's ``[theory]`` keys are made from.  A theory that
    does not load is left out silently here (the listings warn about it)."""
    found: dict[str, tuple] = {}
    for name in names("theory"):
        try:
            cls = get_class("theory", name)
        except ParameterError:
            continue
        for p in getattr(cls, "parameters", ()):
            declaration, owners = found.get(p.name, (p, ()))
            found[p.name] = (declaration, owners + (name,))
    return found


def default_theories(dim: int) -> list[str]:
    """Every registered theory that supports ``dim``, by ``rank`` then name (built-ins: gdh, sm, maxwellian).

    What ``kinmix theory``, a scene without ``[theory] names`` and the stability map evaluate.
    """
    usable = [cls for cls in _usable("theory") if dim in cls.dims]
    return [cls.name for cls in sorted(usable, key=lambda cls: (cls.rank, cls.name))]


class TheoryStyle(NamedTuple):
    """How tables and figures show a theory: its label, line colour and dash."""

    label: str
    color: str
    dash: object


def theory_style(name: str) -> TheoryStyle:
    """The label and plot style a theory declares (``label``, ``style``), or ones derived from its name.

    A theory that declares none is labelled by its name and drawn in a colour and
    dash picked by a hash of the name, so two third-party theories differ.  An
    unknown name gets the derived style too (figures do not fail on a label).
    """
    try:
        cls = get_class("theory", name)
    except ParameterError:
        cls = None
    label = (getattr(cls, "label", "") if cls is not None else "") or name
    style = getattr(cls, "style", None) if cls is not None else None
    if not isinstance(style, PlotStyle):
        h = zlib.crc32(name.encode())
        style = PlotStyle(color=DERIVED_COLORS[h % len(DERIVED_COLORS)], dash=DERIVED_DASHES[h % len(DERIVED_DASHES)])
    return TheoryStyle(label, style.color, style.dash)
