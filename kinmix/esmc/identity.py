"""What identifies a simulation run: one object for checkpoints and the sweep store.

A :class:`RunIdentity` is the mixture, the resolved plugin names, the run
settings and the reported theories.  It has two views, because a checkpoint and
a stored result identify different things:

* :meth:`RunIdentity.store_record` identifies a *result*: the reported theories
  and ``max_time`` change it; numbers are normalised and the version is kinmix's
  major.minor, so the same run spelled differently (or by a patch release) has
  the same :attr:`RunIdentity.key`, the name of its folder in the store;
* :meth:`RunIdentity.checkpoint_record` identifies the replicas' *state*: no
  theories (reported, never simulated) and no ``max_time`` (a time budget may
  change on resume), and the full version, since a checkpoint holds the kernel's
  arrays.

Importing this module imports no numba.
"""

from __future__ import annotations

import hashlib

import attrs

from kinmix import __version__
from kinmix.esmc.config import RunSettings
from kinmix.outputs import record_text
from kinmix.theory.mixture import Mixture

#: the RunConfig fields read as integers and as floats in a store record
_INT_SETTINGS = ("particles", "replicas", "seed")
_FLOAT_SETTINGS = ("collisions_per_particle", "warmup", "time_step", "sample_every")
_TUPLE_SETTINGS = ("shear_rates", "lengths", "weissenberg")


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

    def store_record(self) -> dict:
        """The result's identity as plain JSON (the point.json ``canonical`` entry)."""
        settings = attrs.asdict(self.config)
        settings.pop("workers")
        for name in _TUPLE_SETTINGS:
            if settings[name] is not None:
                settings[name] = [float(v) for v in settings[name]]
        for name in _INT_SETTINGS:
            settings[name] = int(settings[name])
        for name in _FLOAT_SETTINGS:
            settings[name] = float(settings[name])
        return {
            "kinmix": ".".join(__version__.split(".")[:2]),
            "mixture": self.mixture_record(),
            "chi": self.chi,
            "thermostat": self.thermostat,
            "config": settings,
            "theories": list(self.theories),
        }

    @property
    def key(self) -> str:
        """The first 16 hex digits of the sha256 of :meth:`store_record` as sorted, compact JSON."""
        text = record_text(self.store_record(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def checkpoint_record(self) -> dict:
        """The replicas' identity as plain JSON (a checkpoint's metadata); ``config`` should be resolved."""
        settings = attrs.asdict(self.config)
        settings.pop("workers")
        settings.pop("max_time")
        for name in _TUPLE_SETTINGS:
            if settings[name] is not None:
                settings[name] = list(settings[name])
        return {
            "kinmix_version": __version__,
            "mixture": self.mixture.as_dict(),
            "chi": self.chi,
            "thermostat": self.thermostat,
            "config": settings,
        }
