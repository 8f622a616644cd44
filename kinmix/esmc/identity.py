"""What identifies a simulation run: one object for checkpoints and the sweep store, and the records it writes.

A :class:`RunIdentity` is the mixture, the resolved plugin names, the run
settings and the reported theories.  Its records are views of one layout,
:meth:`RunIdentity.record` of a :class:`RecordView` -- the parts, in one order,
each view holding the ones it declares -- because each record identifies a
different thing:

* :data:`STORE` (:meth:`RunIdentity.store_record`) identifies a *result*: the
  reported theories and ``max_time`` change it; numbers are normalised and the
  version is kinmix's major.minor, so the same run spelled differently (or by a
  patch release) has the same :attr:`RunIdentity.key`, the name of its folder in
  the store;
* :data:`CHECKPOINT` (:meth:`RunIdentity.checkpoint_record`) identifies the
  replicas' *state*: no theories (reported, never simulated) and no ``max_time``
  (a time budget may change on resume), and the full version, since a checkpoint
  holds the kernel's arrays;
* :data:`DEFINITION` is a sweep point as given (:meth:`kinmix.sweep.run.Point.as_dict`,
  which :meth:`~kinmix.sweep.run.Point.from_dict` reads back): no version, the
  settings as they are.

Importing this module imports no numba.
"""

from __future__ import annotations

import hashlib

import attrs

from kinmix import __version__
from kinmix import limits as L
from kinmix.esmc.config import RunSettings
from kinmix.outputs import plain, record_text
from kinmix.theory.mixture import Mixture

#: the RunConfig fields read as integers and as floats in a normalised record
_INT_SETTINGS = ("particles", "replicas", "seed")
_FLOAT_SETTINGS = ("collisions_per_particle", "warmup", "time_step", "sample_every")
_TUPLE_SETTINGS = ("shear_rates", "lengths", "weissenberg")
#: settings added after results were stored: left out of a record at their default, so that the
#: keys and checkpoints of the runs that leave them there are those they always had
_OPTIONAL_SETTINGS = {"majorant": L.DEFAULT_MAJORANT}


def drop_default_settings(settings: dict) -> None:
    """Remove from a record's ``settings`` (in place) the optional ones left at their default."""
    for name, default in _OPTIONAL_SETTINGS.items():
        if settings.get(name) == default:
            settings.pop(name)


@attrs.frozen
class RecordView:
    """Which parts of a run a record holds, and how it spells them.

    The parts come in one order: the version (``version_key``; ``None``: none), the mixture, ``chi``,
    ``thermostat``, the settings (``config``) and the reported theories.
    """

    #: the version's key, and whether it is the full version or its major.minor
    version_key: str | None
    full_version: bool
    #: the mixture as :meth:`RunIdentity.mixture_record` (``"record"``) or ``Mixture.as_dict`` (``"as_dict"``)
    mixture: str
    #: the settings left out
    dropped: tuple[str, ...]
    #: the settings read as integers and floats (a key's spelling of a number does not count)
    normalised: bool
    theories: bool


#: a stored result's identity (``point.json``'s ``canonical``; the store key hashes it)
STORE = RecordView("kinmix", False, "record", ("workers",), True, True)
#: a checkpoint's metadata: the replicas' state
CHECKPOINT = RecordView("kinmix_version", True, "as_dict", ("workers", "max_time"), False, False)
#: a sweep point's definition (``point.json``'s ``point``)
DEFINITION = RecordView(None, False, "record", ("workers",), False, True)


@attrs.frozen(eq=False)
class RunIdentity:
    """The identity of one run.

    Parameters
    ----------
    mixture : Mixture
        A single mixture (scalar parameters).
    chi, thermostat : str
        The registered names of the pair correlation (resolved: never ``None``)
        and the thermostat.
    config : RunConfig or ResolvedRun
        The run settings as given (a store key) or resolved (a checkpoint); ``workers`` never counts.
    theories : tuple of str
        The theories reported beside the measurement.
    """

    mixture: Mixture
    chi: str
    thermostat: str
    config: RunSettings
    theories: tuple[str, ...] = ()

    def mixture_record(self) -> dict:
        """The mixture as plain JSON: the binary's fields, and for more than two species its species
        (``x, m, sigma`` each) and ``alpha_ij`` (a binary's record, and so its key, has neither)."""
        out: dict = {name: float(getattr(self.mixture, name)) for name in Mixture.parameter_names()}
        out["dim"] = int(self.mixture.dim)
        table = self.mixture.species
        if table is not None and table.n_species > 2:
            out["species"] = [{"x": float(x), "m": float(m), "sigma": float(s)} for x, m, s in table.triples()]
            out["alpha"] = [[float(a) for a in row] for row in table.alpha]
        return out

    def record(self, view: RecordView) -> dict:
        """The record ``view`` declares, as plain JSON."""
        out: dict = {}
        if view.version_key is not None:
            out[view.version_key] = __version__ if view.full_version else ".".join(__version__.split(".")[:2])
        out["mixture"] = self.mixture_record() if view.mixture == "record" else self.mixture.as_dict()
        out["chi"] = self.chi
        out["thermostat"] = self.thermostat
        out["config"] = self.settings(view)
        if view.theories:
            out["theories"] = list(self.theories)
        return out

    def settings(self, view: RecordView) -> dict:
        """The run settings as ``view`` spells them (its fields, less those it drops)."""
        settings = attrs.asdict(self.config)
        for name in view.dropped:
            settings.pop(name)
        drop_default_settings(settings)
        if view.normalised:
            for name in _TUPLE_SETTINGS:
                if settings[name] is not None:
                    settings[name] = [float(v) for v in settings[name]]
            for name in _INT_SETTINGS:
                settings[name] = int(settings[name])
            for name in _FLOAT_SETTINGS:
                settings[name] = float(settings[name])
        return plain(settings)

    def store_record(self) -> dict:
        """The result's identity as plain JSON (the point.json ``canonical`` entry): :data:`STORE`."""
        return self.record(STORE)

    @property
    def key(self) -> str:
        """The first 16 hex digits of the sha256 of :meth:`store_record` as sorted, compact JSON."""
        text = record_text(self.store_record(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def checkpoint_record(self) -> dict:
        """The replicas' identity as plain JSON (a checkpoint's metadata; ``config`` should be resolved):
        :data:`CHECKPOINT`."""
        return self.record(CHECKPOINT)
