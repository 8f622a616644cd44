"""Scenes: small TOML files that name what a study needs, validated strictly.

A scene names a mixture (or a grid of mixtures: any parameter may be a list),
the kinetic theories to evaluate (optionally along a dense curve over one
parameter), whether and how to simulate with ESMC, the quantity to plot, and
which output files to write.  ``[quick]`` holds overrides applied by
``--quick``.  The format, key by key, is in ``docs/scenes.md``; the figures of
the paper ship as built-in scenes (``kinmix/scenes/fig1.toml`` ...).

Every problem with a scene file is a :class:`~kinmix.errors.ParameterError`
whose field is the key path (``simulation.particles``, ``mixture.alpha[2]``,
``quick.simulation.replicas``), so the command line reports it in one line::

    simulation.particles: -5 is not allowed; must be an integer in [200, 5000000]

Loading a scene imports only the standard library and the plugin registry
(to check names): never numba, scipy or matplotlib.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import itertools
import math
import re
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import attrs

from kinmix import limits as L
from kinmix import registry, thermostat_spec
from kinmix.errors import ParameterError
from kinmix.esmc.config import check_consistent, check_weissenberg
from kinmix.parameters import MIXTURE, RUN, SPECIES, scene_field, spelled
from kinmix.scenes import keys, registered
from kinmix.scenes import species as scene_species
from kinmix.scenes.draft import Draft
from kinmix.scenes.keys import MISSING
from kinmix.scenes.point import ALPHAS, AXES, THERMOSTAT_AXIS, GridPoint
from kinmix.scenes.section import Section, section
from kinmix.scenes.species import (
    ORDER_AXIS,
    SceneSpecies,
    check_curve_end,
    drop_alternatives,
    is_species_axis,
    parse_pairs,
    validate_quick,
)

#: a scene name becomes file names: letters, digits, '_' and '-' only
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-]{1,64}")

#: the most thermostats a scene may list
MAX_THERMOSTATS = 10

#: the quantity of a scene without a [plot] table (one that writes no figure)
DEFAULT_QUANTITY = "eta"
SCALES = ("linear", "log")
LEGEND_LOCATIONS = (
    "best",
    "upper left",
    "upper right",
    "lower left",
    "lower right",
    "upper center",
    "lower center",
    "center left",
    "center right",
    "none",
)
OUTPUTS = ("csv", "json", "png", "pdf")

MAX_THEORY_POINTS = 20000
MAX_SIMULATION_POINTS = 500

#: the [simulation] keys filled in with their declared defaults (kinmix.parameters) when a scene simulates
SIMULATION_DEFAULTS = {
    key: RUN[key].default for key in ("enabled", "protocol", "particles", "replicas", "seed", "collisions_per_particle")
}
#: the most shear rates a scene may list
MAX_SHEAR_RATES = 10

TOP_KEYS = (
    "name",
    "title",
    "description",
    "chi",
    "thermostat",
    "mixture",
    "species",
    "size_distribution",
    "theory",
    "simulation",
    "plot",
    "outputs",
    "quick",
)
MIXTURE_KEYS = ("dim",) + AXES + ("alpha_pairs",)
#: the [mixture] keys of a scene with [[species]] or [size_distribution]
SPECIES_MIXTURE_KEYS = ("dim", "phi", "alpha", "alpha_pairs")
THEORY_KEYS = ("names", "curve")
CURVE_KEYS = ("parameter", "start", "stop", "points", "scale")
#: the [simulation] keys: the run settings declared with a scene key, in declaration order
SIMULATION_KEYS = tuple(p.key for p in RUN.values() if p.key is not None)
PLOT_KEYS = (
    "quantity",
    "x",
    "reference",
    "xscale",
    "yscale",
    "xlim",
    "ylim",
    "xlabel",
    "ylabel",
    "legend",
    "style",
    "markers",
)
#: how curves are told apart: "auto" (one theory: series by line style; several: theories by line style),
#: "theory_dash" (theories by line style, series by colour) or "series_dash" (series by line style, theories
#: by colour)
STYLES = ("auto", "theory_dash", "series_dash")
MARKERS = ("s", "^", "o", "D", "v", "p", "h", "<", ">")
QUICK_KEYS = ("mixture", "species", "size_distribution", "theory", "simulation", "plot", "outputs")


# ------------------------------------------------------------ the tables
@section(SIMULATION_KEYS)
class SimulationTable(Section):
    """The validated ``[simulation]`` table of a scene that simulates: one field per run setting declared with a
    scene key (:data:`kinmix.parameters.RUN`), ``None`` where neither given nor filled in.

    ``enabled``, ``protocol``, ``particles``, ``replicas``, ``seed`` and ``collisions_per_particle`` are always
    set (their declared defaults), and ``shear_rates`` for the transient protocol.
    """


@section(PLOT_KEYS)
class PlotTable(Section):
    """The validated ``[plot]`` table (:data:`PLOT_KEYS`); ``quantity``, ``xscale``, ``yscale``, ``legend`` and
    ``style`` are always set, ``x`` wherever the plotted quantity has an x axis that the scene names."""


@section(CURVE_KEYS)
class CurveTable(Section):
    """The validated ``[theory.curve]`` table (:data:`CURVE_KEYS`), every key set: the grid axis ``parameter``
    the dense curve runs along, from ``start`` to ``stop`` in ``points`` points spaced by ``scale``."""


@section(OUTPUTS)
class OutputsTable(Section):
    """The validated ``[outputs]`` table (:data:`OUTPUTS`), every key set: whether the scene writes its rows as
    ``csv``, its result as ``json`` and its figure as ``png`` and ``pdf`` (each ``true`` unless given)."""

    @property
    def written(self) -> tuple[str, ...]:
        """The formats the scene writes, in the order of :data:`OUTPUTS`."""
        return tuple(k for k in OUTPUTS if getattr(self, k))


def _plugin_name(path, value, kind) -> str:

    name = keys.text(path, value, max_len=100)
    available = registry.names(kind)
    if name not in available:
        keys.fail(path, name, "one of: " + ", ".join(available))
    return name


# ------------------------------------------------------------------ parsing
def parse_bytes(data: bytes, source: str) -> dict:
    """The TOML document in ``data`` (UTF-8), or a one-line :class:`ParameterError` on ``scene``."""
    if not data.strip():
        keys.fail("scene", source, "a non-empty TOML document")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        keys.fail("scene", source, f"UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start} is not)")
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\x00" in text:
        keys.fail("scene", source, "a TOML document without NUL characters")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        keys.fail("scene", source, f"valid TOML ({' '.join(str(exc).split())})")
    except RecursionError:
        keys.fail("scene", source, "valid TOML (nested too deeply)")
    if not doc:
        keys.fail("scene", source, "a TOML document with at least a name and a [mixture] table")
    return doc


def _merge(base: dict, overrides: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


# --------------------------------------------------------------- the scene
@attrs.frozen(eq=False)
class Scene:
    """A validated scene (plain Python values; lists for every grid axis).

    ``mixture`` maps each given axis of :data:`AXES` to a tuple of values
    (``alpha`` expanded into ``alpha11, alpha22, alpha12`` where those are not
    given); ``simulation`` (:class:`SimulationTable`) is ``None`` when the scene
    does not simulate, ``curve`` (:class:`CurveTable`) when it has no dense
    theory curve; ``plot`` is a :class:`PlotTable`, ``outputs`` an :class:`OutputsTable`.  A
    scene with ``[[species]]`` or ``[size_distribution]`` has them in
    ``species`` (:class:`~kinmix.scenes.species.SceneSpecies`), and ``mixture``
    holds its axes: the varied species property (``m_3``) or ``n_species``, then
    ``phi`` and ``alpha``.
    """

    name: str
    title: str
    description: str
    dim: int
    chi: str
    thermostat: str
    mixture: dict
    theories: tuple
    curve: CurveTable | None
    simulation: SimulationTable | None
    plot: PlotTable
    outputs: OutputsTable
    quick: bool
    source: str
    sha256: str
    document: dict
    species: SceneSpecies | None = None
    #: the thermostats of a scene whose ``thermostat`` is a list (spec strings, a grid axis); ``()``: one
    #: thermostat, ``thermostat``, and no axis (``thermostat`` is then the first of the list)
    thermostats: tuple[str, ...] = ()
    #: the values of the theories' declared parameters given in [theory] (``order = 3``), by name
    theory_parameters: dict = attrs.field(factory=dict)

    # ------------------------------------------------------------- sections
    @property
    def simulation_table(self) -> SimulationTable:
        """``simulation`` of a scene that simulates (an error to ask of one that does not)."""
        if self.simulation is None:
            raise ValueError(f"scene {self.name!r} does not simulate")
        return self.simulation

    @property
    def curve_table(self) -> CurveTable:
        """``curve`` of a scene with a dense theory curve (an error to ask of one without)."""
        if self.curve is None:
            raise ValueError(f"scene {self.name!r} has no theory curve")
        return self.curve

    # ------------------------------------------------------------- grid
    @property
    def axes(self) -> tuple:
        """Grid axes in grid order: the mixture parameters that were given, as they were named."""
        return tuple(self.mixture)

    @property
    def varied(self) -> tuple:
        """Axes with more than one value."""
        return tuple(a for a in self.axes if len(self.mixture[a]) > 1)

    @property
    def series_axes(self) -> tuple:
        """The varied axes other than the plotted one: each combination is one curve (the thermostat
        first, for a scene that lists several)."""
        first = (THERMOSTAT_AXIS,) if len(self.thermostats) > 1 else ()
        return first + tuple(a for a in self.varied if a != self.plot.x)

    def grid(self) -> list[GridPoint]:
        """Every grid point (:class:`~kinmix.scenes.point.GridPoint`; its keys all axes, in the order of
        :data:`AXES`, a species scene's its species columns, ``phi`` and ``alpha``); a scene that lists
        thermostats has each point once per thermostat (outermost), its spec under :data:`THERMOSTAT_AXIS`
        (the first key)."""
        axes = self.axes
        points = [dict(zip(axes, combo)) for combo in itertools.product(*(self.mixture[a] for a in axes))]
        if self.species is not None:
            points = [self.species.expand(p) for p in points]
        if self.thermostats:
            points = [{THERMOSTAT_AXIS: t, **p} for t in self.thermostats for p in points]
        return [GridPoint.of(p) for p in points]

    def thermostat_of(self, point: Mapping) -> str:
        """The thermostat (spec string) of a grid point or of its parameter columns (or of a row, a dict)."""
        thermostat = point.thermostat if isinstance(point, GridPoint) else point.get(THERMOSTAT_AXIS)
        return self.thermostat if thermostat is None else thermostat

    def along(self, point: GridPoint, axis: str, value: float) -> GridPoint:
        """The grid point ``point`` (of :meth:`grid`) moved to ``value`` along ``axis``: a dense curve's point.

        Along a species axis the species are made again at that value (along ``x_k`` the others rescaled).
        """
        if self.species is None or axis in ("phi", "alpha"):
            return point.moved(axis, value)
        moved = self.species.expand({axis: value, "phi": point.phi, "alpha": point.alpha})
        return GridPoint.of(moved if point.thermostat is None else {THERMOSTAT_AXIS: point.thermostat, **moved})

    @staticmethod
    def ratios(point: Mapping) -> dict:
        """``Mixture.from_ratios`` keyword arguments of a grid point (``alpha`` expanded; of a dict with its
        keys, such as a row, too)."""
        if isinstance(point, GridPoint):
            return point.ratios()
        out = {k: point[k] for k in ("x1", "mass_ratio", "diameter_ratio", "phi")}
        out.update({name: point[name] if name in point else point["alpha"] for name in ALPHAS})
        return out

    def theory_plugins(self) -> list:
        """The scene's theories as plugins, each with the [theory] parameters it declares."""
        out = []
        for name in self.theories:
            theory = registry.get("theory", name)
            own = {p.name for p in theory.parameters}
            out.append(theory.configured(**{k: v for k, v in self.theory_parameters.items() if k in own}))
        return out

    @property
    def quantity(self):
        """The plotted quantity (:class:`kinmix.scenes.quantity.Quantity`) that ``plot.quantity`` names."""
        return registered.get(self.plot.quantity)

    @property
    def writes_figure(self) -> bool:
        """Whether the scene writes a figure (png or pdf)."""
        return "png" in self.outputs.written or "pdf" in self.outputs.written

    @property
    def simulates(self) -> bool:
        return self.simulation is not None and bool(self.simulation.enabled)

    def as_dict(self) -> dict:
        """The scene as loaded (after ``[quick]`` overrides): plain JSON types."""
        species = {} if self.species is None else self.species.as_dict()
        return {
            **species,
            "name": self.name,
            "title": self.title,
            "description": self.description,
            "dim": self.dim,
            "chi": self.chi,
            "thermostat": list(self.thermostats) if self.thermostats else self.thermostat,
            "mixture": {k: list(v) for k, v in self.mixture.items()},
            "theory": {
                "names": list(self.theories),
                "curve": None if self.curve is None else self.curve.as_dict(),
                **self.theory_parameters,
            },
            "simulation": None if self.simulation is None else self.simulation.as_dict(),
            "plot": self.plot.as_dict(),
            "outputs": self.outputs.as_dict(),
            "quick": self.quick,
            "source": self.source,
            "sha256": self.sha256,
        }


# ------------------------------------------------------------- validation
def _validate_mixture(path, table, partial=False, species=False) -> dict:
    keys.table(path, table, SPECIES_MIXTURE_KEYS if species else MIXTURE_KEYS)
    out: dict[str, Any] = {}
    if "dim" in table:
        out["dim"] = int(MIXTURE["dim"].check(table["dim"], keys.join(path, "dim")))
    for axis in AXES:
        if axis in table:
            out[axis] = keys.values(keys.join(path, axis), table[axis], lambda p, v, a=axis: MIXTURE[a].check(v, p))
    if "alpha_pairs" in table:
        out["alpha_pairs"] = parse_pairs(keys.join(path, "alpha_pairs"), table["alpha_pairs"])
    if partial:
        return out
    if species:
        for axis in ("phi", "alpha"):
            if axis not in out:
                keys.fail(keys.join(path, axis), MISSING, "given (a number or a list of numbers)")
        return out
    if "alpha_pairs" in out:
        keys.fail(keys.join(path, "alpha_pairs"), table["alpha_pairs"], "left out unless the scene has [[species]]")
    for axis in ("x1", "mass_ratio", "diameter_ratio", "phi"):
        if axis not in out:
            keys.fail(keys.join(path, axis), MISSING, "given (a number or a list of numbers)")
    missing = [a for a in ALPHAS if a not in out]
    if "alpha" not in out and missing:
        keys.fail(keys.join(path, "alpha"), MISSING, "given (or all of alpha11, alpha22, alpha12)")
    if "alpha" in out and not missing:
        keys.fail(keys.join(path, "alpha"), out["alpha"], "left out when alpha11, alpha22 and alpha12 are all given")
    return out


def _validate_curve(path, table, partial=False) -> dict:
    keys.table(path, table, CURVE_KEYS)
    out: dict[str, Any] = {}
    if "parameter" in table:
        out["parameter"] = _axis(keys.join(path, "parameter"), table["parameter"])
    for key in ("start", "stop"):
        if key in table:
            out[key] = keys.number(keys.join(path, key), table[key])
    if "points" in table:
        out["points"] = keys.integer(keys.join(path, "points"), table["points"], 2, 5000)
    if "scale" in table:
        out["scale"] = keys.choice(keys.join(path, "scale"), table["scale"], SCALES)
    if not partial:
        for key in ("start", "stop"):
            if key not in out:
                keys.fail(keys.join(path, key), MISSING, "given (a number)")
        out.setdefault("points", 101)
        out.setdefault("scale", "linear")
    return out


def _theory_parameters() -> dict:
    """The [theory] keys the registered theories declare: ``{key: (declaration, theories)}``."""
    return {
        p.key: (p, owners)
        for p, owners in registry.theory_parameters().values()
        if p.key is not None and p.table == "theory" and p.key not in THEORY_KEYS
    }


def _validate_theory(path, table, partial=False) -> dict:
    declared = _theory_parameters()
    keys.table(path, table, THEORY_KEYS + tuple(declared))
    out: dict[str, Any] = {}
    for key, (p, _) in declared.items():
        if key in table:
            out.setdefault("parameters", {})[p.name] = p.check(table[key], keys.join(path, key))
    if "names" in table:
        names = table["names"]
        if not isinstance(names, list):
            keys.fail(keys.join(path, "names"), names, "a list of registered theory names")
        if len(names) > 10:
            keys.fail(keys.join(path, "names"), names, "at most 10 theory names")
        out["names"] = [_plugin_name(keys.join(keys.join(path, "names"), i), n, "theory") for i, n in enumerate(names)]
        if len(set(out["names"])) != len(out["names"]):
            keys.fail(keys.join(path, "names"), names, "distinct theory names")
    if "curve" in table:
        out["curve"] = _validate_curve(keys.join(path, "curve"), table["curve"], partial)
    return out


def _validate_simulation(path, table, partial=False) -> dict:
    """The [simulation] table: each key checked as declared (kinmix.parameters); unless ``partial``,
    the defaults filled in and the keys checked against each other."""
    keys.table(path, table, SIMULATION_KEYS)
    out: dict[str, Any] = {}
    j = lambda key: keys.join(path, key)  # noqa: E731
    for param in RUN.values():
        key = param.key
        if key is None or key not in table:
            continue
        if param.many:
            out[key] = keys.values(j(key), table[key], lambda p, v, c=param.check: c(v, p), max_len=MAX_SHEAR_RATES)
        else:
            out[key] = param.check(table[key], j(key))
    if partial:
        return out
    if "target_error" in out and "collisions_per_particle" not in out:
        out["collisions_per_particle"] = L.MAX_TARGET_COLLISIONS_PER_PARTICLE  # the most a run may reach
    for key, value in SIMULATION_DEFAULTS.items():
        out.setdefault(key, copy.deepcopy(value))
    if out["protocol"] == "transient":
        out.setdefault("shear_rates", [L.DEFAULT_TRANSIENT_SHEAR_RATE])

    cpp = out["collisions_per_particle"]
    sample_every = out.get("sample_every", RUN["sample_every"].default)
    with spelled(j):
        check_consistent(
            out["protocol"], cpp, out.get("warmup", RUN["warmup"].default), out.get("target_error"), out.get("max_time")
        )
    if sample_every > cpp:  # a scene's runs each need samples; the library leaves this to the run's own checks
        keys.fail(j("sample_every"), sample_every, f"<= collisions_per_particle ({cpp:g})")
    if "warmup" in out and out["protocol"] == "transient" and out["warmup"] != 0:
        keys.fail(j("warmup"), out["warmup"], "0 or left out for the transient protocol")
    if "weissenberg" in out:
        if out["protocol"] != "steady" or "shear_rates" in out:
            keys.fail(
                j("weissenberg"), out["weissenberg"], "left out unless steady shear rates are designed (no shear_rates)"
            )
        with spelled(j):
            check_weissenberg(out["weissenberg"])
    if "target_quantity" in out and "target_error" not in out:
        keys.fail(j("target_quantity"), out["target_quantity"], "left out unless target_error is given")
    if "bin_collisions" in out:
        if out["protocol"] != "transient":
            keys.fail(
                j("bin_collisions"),
                out["bin_collisions"],
                "left out for the steady protocol (it bins the transient time series)",
            )
        if not sample_every <= out["bin_collisions"] <= cpp:
            keys.fail(
                j("bin_collisions"),
                out["bin_collisions"],
                f"between sample_every ({sample_every:g}) and collisions_per_particle ({cpp:g})",
            )
    return out


def _validate_plot(path, table, partial=False) -> dict:
    keys.table(path, table, PLOT_KEYS)
    out: dict[str, Any] = {}
    j = lambda key: keys.join(path, key)  # noqa: E731
    if "quantity" in table:
        out["quantity"] = keys.choice(j("quantity"), table["quantity"], _quantity_names())
    if "x" in table:
        out["x"] = _axis(j("x"), table["x"])
    if "reference" in table:
        out["reference"] = keys.text(j("reference"), table["reference"], max_len=100)
    for key in ("xscale", "yscale"):
        if key in table:
            out[key] = keys.choice(j(key), table[key], SCALES)
    for key in ("xlim", "ylim"):
        if key in table:
            value = table[key]
            if not isinstance(value, list) or len(value) != 2:
                keys.fail(j(key), value, "a list [low, high] of two numbers")
            lo, hi = (keys.number(keys.join(j(key), i), v) for i, v in enumerate(value))
            if not lo < hi:
                keys.fail(j(key), value, "[low, high] with low < high")
            out[key] = [lo, hi]
    for key in ("xlabel", "ylabel"):
        if key in table:
            out[key] = keys.text(j(key), table[key], max_len=200)
    if "legend" in table:
        out["legend"] = keys.choice(j("legend"), table["legend"], LEGEND_LOCATIONS)
    if "style" in table:
        out["style"] = keys.choice(j("style"), table["style"], STYLES)
    if "markers" in table:
        value = table["markers"]
        if not isinstance(value, list) or not 1 <= len(value) <= 20:
            keys.fail(j("markers"), value, "a list of 1 to 20 marker names (" + ", ".join(MARKERS) + ")")
        out["markers"] = [keys.choice(keys.join(j("markers"), i), m, MARKERS) for i, m in enumerate(value)]
    if not partial:
        if "quantity" not in out:
            keys.fail(j("quantity"), MISSING, "given (one of: " + ", ".join(_quantity_names()) + ")")
        out.setdefault("xscale", "linear")
        out.setdefault("yscale", "linear")
        out.setdefault("legend", "best")
        out.setdefault("style", "auto")
    return out


def _axis(path, value) -> str:
    """A grid axis's name: one of :data:`AXES`, or a species scene's (``m_3``, ``sigma_1``, ``n_species``)."""
    if isinstance(value, str) and is_species_axis(value):
        return value
    return keys.choice(path, value, AXES)


def _quantity_names() -> tuple:

    return tuple(registered.names())


def _validate_outputs(path, table, partial=False) -> dict:
    keys.table(path, table, OUTPUTS)
    out = {k: keys.boolean(keys.join(path, k), table[k]) for k in OUTPUTS if k in table}
    if not partial:
        for k in OUTPUTS:
            out.setdefault(k, True)
        if not any(out.values()):
            keys.fail(path, table, "a table that keeps at least one of: " + ", ".join(OUTPUTS))
    return out


_SECTIONS = {
    "mixture": _validate_mixture,
    "theory": _validate_theory,
    "simulation": _validate_simulation,
    "plot": _validate_plot,
    "outputs": _validate_outputs,
}


def _validate_quick(table, doc: dict) -> dict:
    """The ``[quick]`` table, each override checked key by key on its own path (``quick.simulation.replicas``)."""
    keys.table("quick", table, QUICK_KEYS)
    for key, value in table.items():
        if key in _SECTIONS:
            _SECTIONS[key](keys.join("quick", key), value, partial=True)
    validate_quick(table, doc)
    return table


def _check_plugins(doc, dim) -> tuple[str, tuple[str, ...]]:
    """The pair correlation's name and the thermostats (spec strings; one unless ``thermostat`` is a list)."""
    chi = _plugin_name("chi", doc["chi"], "chi") if "chi" in doc else registry.default_chi(dim)
    if "thermostat" not in doc:
        return chi, (registry.DEFAULT_THERMOSTAT,)
    value = doc["thermostat"]
    if not isinstance(value, list):
        return chi, (_thermostat("thermostat", value),)
    if not 1 <= len(value) <= MAX_THERMOSTATS:
        keys.fail("thermostat", value, f"a list of 1 to {MAX_THERMOSTATS} thermostats")
    thermostats = tuple(_thermostat(f"thermostat[{i}]", v) for i, v in enumerate(value))
    for i, spec in enumerate(thermostats):
        if spec in thermostats[:i]:
            keys.fail(f"thermostat[{i}]", spec, "a thermostat not listed before (each once)")
    return chi, thermostats


def _thermostat(path: str, value) -> str:
    """One thermostat of a scene: a registered name, a spec string ``NAME(KEY=VALUE;...)``, or a table
    ``{ name = "bath", friction = 0.5, ... }`` with the parameters the thermostat declares
    (:meth:`~kinmix.theory.interfaces.Thermostat.declarations`); as its spec string
    (``bath(friction=0.5;bath_temperature=1)``, :mod:`kinmix.thermostat_spec`; a plain name stays a name).
    A problem is a ParameterError on ``path`` (``thermostat``, ``thermostat[1]``) or on its key
    (``thermostat[1].friction``)."""
    if isinstance(value, str) and thermostat_spec.is_spec(value):
        _plugin_name(path, thermostat_spec.name_of(value), "thermostat")
        try:
            return registry.get("thermostat", value).spec()
        except ParameterError as exc:  # the spec's form (thermostat), or one of its parameters
            if exc.field == "thermostat":
                raise ParameterError(path, value, exc.allowed) from None
            raise ParameterError(f"{path}.{exc.field}", exc.value, exc.allowed) from None
    if not isinstance(value, dict):
        return _plugin_name(path, value, "thermostat")
    name = _plugin_name(f"{path}.name", value.get("name"), "thermostat")
    thermostat = registry.get("thermostat", name)
    declared = thermostat.declarations()
    values = {}
    for key, given in value.items():
        if key == "name":
            continue
        if key not in declared:
            keys.fail(f"{path}.{key}", given, "a key of: name" + "".join(f", {k}" for k in declared))
        items = given if isinstance(given, list) else [given]
        values[key] = tuple(declared[key].check(v, f"{path}.{key}") for v in items)
        if not isinstance(given, list):
            values[key] = values[key][0]
    try:
        return thermostat.configured(**values).spec()
    except ParameterError as exc:
        raise ParameterError(f"{path}.{exc.field}", exc.value, exc.allowed) from None


def _claimed(attribute: str) -> dict:
    """``{key: (quantities that accept it, why)}`` for the keys the registered quantities declare in ``attribute``."""
    out: dict = {}
    for q in registered.loadable():
        for key, why in getattr(q, attribute).items():
            names, _ = out.get(key, ((), why))
            out[key] = (names + (q.name,), why)
    return out


def _refuse_unclaimed(table: dict, section: str, attribute: str, plotted) -> None:
    """Refuse a key of ``table`` that only other quantities than ``plotted`` accept."""
    for key, (names, why) in _claimed(attribute).items():
        if key in table and key not in getattr(plotted, attribute):
            because = f" ({why})" if why else ""
            keys.fail(
                f"{section}.{key}", table[key], "left out unless plot.quantity is " + " or ".join(names) + because
            )


def _check_plotted(draft, theory: dict, figure: bool) -> None:
    """What the plotted quantity needs of the scene: its own checks, the x axis, the keys only it accepts."""
    plot, mixture, simulation = draft.plot, draft.mixture, draft.simulation
    try:
        plotted = registered.get(plot["quantity"])
    except ParameterError as exc:  # registered, but it does not load
        keys.fail("plot.quantity", plot["quantity"], exc.allowed)
    _refuse_unclaimed(plot, "plot", "plot_keys", plotted)
    if draft.species is not None and not plotted.takes_species:
        keys.fail("plot.quantity", plot["quantity"], "a quantity for a scene of x1, mass_ratio and diameter_ratio")
    plotted.validate(draft)
    if plotted.uses_x:
        varied = draft.varied
        if "x" not in plot:
            if len(varied) == 1:
                plot["x"] = varied[0]
            elif "curve" in theory and "parameter" in theory["curve"]:
                plot["x"] = theory["curve"]["parameter"]
            elif figure:
                keys.fail(
                    "plot.x",
                    MISSING,
                    "given: the parameter on the x axis (the scene varies "
                    + (", ".join(varied) if varied else "no parameter")
                    + ")",
                )
        if "x" in plot and plot["x"] not in mixture:
            keys.fail(
                "plot.x",
                plot["x"],
                "a parameter of the grid (" + ", ".join(mixture) + ")",
            )
    several = [q.name for q in registered.loadable() if q.several_shear_rates]
    if (
        not plotted.several_shear_rates
        and simulation is not None
        and simulation["protocol"] == "transient"
        and len(simulation["shear_rates"]) != 1
    ):
        keys.fail(
            "simulation.shear_rates",
            simulation["shear_rates"],
            "a single initial a* for the transient protocol (several only for " + " or ".join(several) + ")",
        )
    if simulation is not None:
        _refuse_unclaimed(simulation, "simulation", "simulation_keys", plotted)


def validate(doc: dict, *, quick: bool = False, source: str = "<scene>", sha256: str = "") -> Scene:
    """A :class:`Scene` from a parsed TOML document (``quick``: apply its ``[quick]`` table)."""
    keys.table("", doc, TOP_KEYS)
    if "name" not in doc:
        keys.fail("name", MISSING, "given: letters, digits, '_' or '-' (1 to 64 characters)")
    name = keys.text(
        "name",
        doc["name"],
        max_len=64,
        pattern=NAME_PATTERN,
        allowed="letters, digits, '_' or '-' (1 to 64 characters; it names the output files)",
    )
    title = keys.text("title", doc["title"], max_len=200) if "title" in doc else name
    description = keys.text("description", doc["description"]) if "description" in doc else ""
    overrides = _validate_quick(doc["quick"], doc) if "quick" in doc else {}
    for key in ("mixture", "theory", "simulation", "plot", "outputs"):
        if key in doc and not isinstance(doc[key], dict):
            keys.fail(key, doc[key], "a table")
    if "mixture" not in doc:
        keys.fail("mixture", MISSING, "given (a [mixture] table)")
    effective = {k: v for k, v in doc.items() if k != "quick"}
    if quick and overrides:
        effective = _merge(effective, overrides)
        drop_alternatives(effective, overrides)
    outputs = _validate_outputs("outputs", effective.get("outputs", {}))
    figure = outputs["png"] or outputs["pdf"]
    if "plot" not in effective and figure:
        keys.fail(
            "plot", MISSING, "given (a [plot] table with at least quantity) when a figure (png or pdf) is written"
        )

    has_species = "species" in effective or "size_distribution" in effective
    mixture = _validate_mixture("mixture", effective["mixture"], species=has_species)
    dim = mixture.pop("dim", 3)
    species = None
    if has_species:
        species = scene_species.validate(effective, mixture.pop("alpha_pairs", ()), dim)
        values = species.axis_values()
        for k, v in enumerate(values or (None,)):
            point = {species.axis: v, "alpha": mixture["alpha"][0]}
            scene_species.check_point(species, point, k if len(values) > 1 else None)
        if species.axis is not None:
            mixture = {species.axis: list(species.axis_values()), **mixture}
    chi, thermostats = _check_plugins(effective, dim)
    thermostat = thermostats[0]
    chi_plugin = registry.get("chi", chi)
    if dim not in chi_plugin.dims:
        keys.fail("chi", chi, f"a pair correlation for d={dim}")
    phi_max = chi_plugin.phi_max(dim)
    for i, phi in enumerate(mixture["phi"]):
        with spelled(functools.partial(scene_field, index=i if len(mixture["phi"]) > 1 else None)):
            chi_plugin.check_phi(phi, dim)

    theory = _validate_theory("theory", effective.get("theory", {}))
    # the theories whose first order has each thermostat (None: every theory)
    included = [(t, registry.get("thermostat", t).theories) for t in thermostats]
    defaults = [t for t in registry.default_theories(dim) if all(inc is None or t in inc for _, inc in included)]
    theories = tuple(theory["names"] if "names" in theory else defaults)
    for i, t in enumerate(theories):
        if dim not in registry.get_class("theory", t).dims:
            keys.fail(f"theory.names[{i}]", t, f"a theory that exists for d={dim}")
        for spec, includes in included:
            if includes is not None and t not in includes:
                keys.fail(f"theory.names[{i}]", t, f"a theory that includes thermostat {spec!r}: {', '.join(includes)}")
    theory_parameters = theory.get("parameters", {})
    for name, value in theory_parameters.items():
        p, owners = registry.theory_parameters()[name]
        if not any(name in {q.name for q in registry.get_class("theory", t).parameters} for t in theories):
            keys.fail(f"theory.{p.key}", value, f"given with a theory that has it ({', '.join(owners)})")
    plot = _validate_plot("plot", effective.get("plot", {"quantity": DEFAULT_QUANTITY}))
    simulation = None
    if "simulation" in effective:
        # a disabled table is checked key by key only: nothing is demanded of what is not simulated
        given = _validate_simulation("simulation", effective["simulation"], partial=True)
        if given.get("enabled", SIMULATION_DEFAULTS["enabled"]):
            simulation = _validate_simulation("simulation", effective["simulation"])

    _check_plotted(
        Draft(
            dim=dim,
            mixture=mixture,
            theories=theories,
            curve=theory.get("curve"),
            simulation=simulation,
            plot=plot,
            species=species,
        ),
        theory,
        figure,
    )

    curve = theory.get("curve")
    if curve is not None:
        curve = _check_curve(dict(curve), plot, mixture, species, phi_max)

    # expand alpha into the individual coefficients that were not given
    grid_size = math.prod(len(v) for v in mixture.values())
    if grid_size > MAX_THEORY_POINTS:
        keys.fail("mixture", f"a grid of {grid_size} points", f"at most {MAX_THEORY_POINTS} points")
    if curve is not None:
        others = grid_size // len(mixture[curve["parameter"]])
        if others * curve["points"] > MAX_THEORY_POINTS:
            keys.fail(
                "theory.curve.points",
                curve["points"],
                f"at most {MAX_THEORY_POINTS // max(others, 1)} for {others} curves",
            )
    if simulation is not None:
        n_sim = grid_size * (len(simulation["shear_rates"]) if simulation["protocol"] == "transient" else 1)
        if n_sim > MAX_SIMULATION_POINTS:
            keys.fail("mixture", f"a grid of {n_sim} simulations", f"at most {MAX_SIMULATION_POINTS} simulated points")
        with spelled(scene_field):
            if species is None:
                for x1 in mixture["x1"]:
                    L.species_counts(simulation["particles"], x1)
            elif quantity_of(plot).every_point_simulated:
                for point in _species_points(species, mixture):
                    L.counts_of(simulation["particles"], [t[0] for t in species.species(point)])
            _check_task_memory(simulation, dim)
    return Scene(
        name=name,
        title=title,
        description=description,
        dim=dim,
        chi=chi,
        thermostat=thermostat,
        mixture={k: tuple(v) for k, v in mixture.items()},
        theories=theories,
        curve=None if curve is None else CurveTable.of(curve),
        simulation=None if simulation is None else SimulationTable.of(simulation),
        plot=PlotTable.of(plot),
        outputs=OutputsTable.of(outputs),
        quick=bool(quick),
        source=source,
        sha256=sha256,
        document=doc,
        species=species,
        thermostats=thermostats if isinstance(effective.get("thermostat"), list) else (),
        theory_parameters=theory_parameters,
    )


def _curve_parameter(parameter: str, species: SceneSpecies | None):
    """The declared parameter whose range bounds a dense curve along ``parameter`` (a grid axis)."""
    if parameter in MIXTURE:
        return MIXTURE[parameter]
    if species is not None and parameter != ORDER_AXIS:
        return SPECIES[parameter.rsplit("_", 1)[0]]
    keys.fail("theory.curve.parameter", parameter, "phi, alpha or a species' x, m or sigma (not the number of species)")


def _check_curve(curve: dict, plot: dict, mixture: dict, species: SceneSpecies | None, phi_max: float) -> dict:
    """``[theory.curve]`` against the scene: along the plotted grid axis, its ends within that axis's range."""
    parameter = curve.setdefault("parameter", plot.get("x"))
    if parameter is None:
        keys.fail("theory.curve.parameter", MISSING, "given (the parameter the curve runs along)")
    if parameter != plot.get("x"):
        keys.fail("theory.curve.parameter", parameter, f"the plotted parameter plot.x ({plot.get('x')})")
    if parameter not in mixture:
        keys.fail("theory.curve.parameter", parameter, "a parameter given in [mixture]")
    declared = _curve_parameter(parameter, species)
    if parameter in MIXTURE:
        interval = declared.interval().removeprefix("in ")
        if parameter == "phi":
            interval = f"[{declared.low:g}, {phi_max:g})"
    else:
        interval = declared.allowed().removeprefix("in ")
    for key in ("start", "stop"):
        value = curve[key]
        if not declared.within(value) or (parameter == "phi" and value >= phi_max):
            keys.fail(f"theory.curve.{key}", value, f"within the range of {parameter} ({interval})")
        if species is not None and parameter == species.axis:
            check_curve_end(species, {parameter: value, "alpha": mixture["alpha"][0]}, key)
    if not curve["start"] < curve["stop"]:
        keys.fail("theory.curve.stop", curve["stop"], f"> theory.curve.start ({curve['start']:g})")
    if curve["scale"] == "log" and curve["start"] <= 0:
        keys.fail("theory.curve.start", curve["start"], "> 0 for a log-spaced curve")
    return curve


def quantity_of(plot: dict):

    return registered.get(plot["quantity"])


def _species_points(species: SceneSpecies, mixture: dict) -> list[dict]:
    """One point per value of the species axis (the species do not depend on phi or alpha)."""
    values = species.axis_values() or (None,)
    return [{species.axis: v, "alpha": 1.0} for v in values]


def _check_task_memory(simulation: dict, dim: int) -> None:
    """Refuse a scene whose largest task cannot fit in memory: one replica, or with ``target_error`` a
    whole point (every shear rate and replica at once)."""
    if "target_error" in simulation:
        rates = len(simulation.get("shear_rates") or L.DEFAULT_WEISSENBERG)
        replicas = max(simulation["replicas"], simulation.get("reference_replicas", 0))
        held, what = rates * replicas, f"{rates} shear rate(s) x {replicas} replicas (one target_error point)"
    else:
        held, what = 1, "one replica"
    L.check_fits_in_memory(simulation["particles"], dim, held, what)


# ----------------------------------------------------------------- loading
def loads(data: bytes | str, *, quick: bool = False, source: str = "<scene>") -> Scene:
    """A :class:`Scene` from the bytes (or text) of a TOML document."""
    if isinstance(data, str):
        data = data.encode("utf-8", errors="surrogatepass")
    doc = parse_bytes(data, source)
    return validate(doc, quick=quick, source=source, sha256=hashlib.sha256(data).hexdigest())


def load(path, *, quick: bool = False) -> Scene:
    """A :class:`Scene` from a TOML file; any problem is a one-line :class:`ParameterError`."""
    shown = str(path)
    try:
        p = Path(path)
        if p.is_dir():
            keys.fail("scene", shown, "a TOML file, not a directory")
        data = p.read_bytes()
    except ParameterError:
        raise
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        keys.fail("scene", shown, f"a readable file ({reason})")
    return loads(data, quick=quick, source=shown)


def builtin_names() -> list[str]:
    """Names of the scenes shipped with kinmix (``fig1`` ... ``fig5``)."""
    folder = resources.files("kinmix") / "scenes"
    return sorted(f.name[:-5] for f in folder.iterdir() if f.name.endswith(".toml"))


def load_builtin(name: str, *, quick: bool = False) -> Scene:
    """The shipped scene ``name`` (see :func:`builtin_names`)."""
    names = builtin_names()
    if name not in names:
        keys.fail("scene", name, "one of: " + ", ".join(names))
    data = (resources.files("kinmix") / "scenes" / f"{name}.toml").read_bytes()
    return loads(data, quick=quick, source=f"kinmix:scenes/{name}.toml")


__all__ = [
    "Scene",
    "SimulationTable",
    "PlotTable",
    "CurveTable",
    "OutputsTable",
    "GridPoint",
    "ALPHAS",
    "load",
    "loads",
    "load_builtin",
    "builtin_names",
    "validate",
    "AXES",
    "DEFAULT_QUANTITY",
    "THERMOSTAT_AXIS",
]
