"""Checkpoints of a running simulation: the full state, written atomically.

A checkpoint holds, for every replica, the stored velocities, the frame
scalars, the moments, the majorant scales and carries, the random-generator
state, the counters and the samples recorded so far; and, as JSON metadata, the
kinmix version, the mixture, the plugins and the run settings.  It is written
to a temporary file in the same folder, flushed and fsync'ed, then renamed over
the old one, so a kill at any instant leaves either the previous or the new
checkpoint, never a torn one.

Each replica's samples are kept as its :class:`~kinmix.esmc.replica.ReplicaOutcome`
arrays, the form a sweep store keeps a finished replica in.  The metadata are
:meth:`RunIdentity.checkpoint_record <kinmix.esmc.identity.RunIdentity.checkpoint_record>`.

Resuming from a checkpoint whose metadata differ from the requested run (other
parameters, another kinmix version) is refused, never silently mixed.
"""

from __future__ import annotations

import json

import numpy as np

from kinmix.errors import ParameterError
from kinmix.esmc import kernel as K
from kinmix.esmc import schema
from kinmix.esmc.replica import Replica, ReplicaOutcome, column_index, columns, outcome
from kinmix.outputs import record_text, write_arrays

#: the layout written; formats 1 (counters instead of each replica's outcome arrays) and 2 are still read.
#: Format 3's binary sample tables have 20 columns (``pk_xy_1, pk_xy_2`` appended); those of 1 and 2
#: have 18, and a replica resumed from them goes on recording its 18 (no ``eta_k_i``, every other
#: estimate bitwise as before); tables written before ``pc_xy_rb`` was appended (16 + 2 s columns)
#: likewise go on in their layout (``eta_c`` from the sampled transfer). The metadata's ``columns``
#: name a checkpoint's columns in every format.
FORMAT = 3
_READABLE = (1, 2, 3)
_ARRAYS = ("v", "frame", "moments", "kappa", "remainder", "rng")


def _prefix(k: int) -> str:
    return f"r{k}_"


def save(path, metadata: dict, replicas: list[Replica]) -> None:
    """Write every replica's state and ``metadata`` atomically to ``path`` (npz).

    Each replica is its :class:`~kinmix.esmc.replica.ReplicaOutcome` arrays (the
    form a sweep store keeps a finished replica in), its kernel state and its step
    count, all named after ``r<k>_``.
    """
    arrays = {}
    for k, rep in enumerate(replicas):
        arrays.update(outcome(rep).as_arrays(prefix=_prefix(k)))
        for name in _ARRAYS:
            arrays[_prefix(k) + name] = getattr(rep.state, name)
        arrays[_prefix(k) + "steps"] = np.array(rep.steps)
    names = schema.columns_of_width(replicas[0].ncols) if replicas else columns(2)
    meta = dict(metadata, format=FORMAT, replicas_saved=len(replicas), columns=list(names))
    arrays["metadata"] = np.frombuffer(record_text(meta, sort_keys=True).encode(), dtype=np.uint8)
    write_arrays(path, arrays)


def read_metadata(path) -> dict:
    try:
        with np.load(path, allow_pickle=False) as data:
            return json.loads(bytes(data["metadata"]).decode())
    except FileNotFoundError:
        raise ParameterError("resume", str(path), "an existing checkpoint file") from None
    except Exception as exc:
        raise ParameterError("resume", str(path), f"a kinmix checkpoint (could not read it: {exc})") from None


def _flatten(d: dict, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out


def check_compatible(saved: dict, wanted: dict, path) -> None:
    """Refuse a checkpoint whose identity differs from the run asked for."""
    s, w = _flatten(saved), _flatten(wanted)
    ignore = ("format", "replicas_saved", "columns")
    differ = sorted(k for k in set(s) | set(w) if k not in ignore and s.get(k) != w.get(k))
    if saved.get("format") not in _READABLE:
        differ.insert(0, "format")
    if differ:
        details = "; ".join(f"{k} {s.get(k)!r} in the checkpoint, {w.get(k)!r} asked for" for k in differ[:4])
        raise ParameterError("resume", str(path), f"a checkpoint of this very run (differs: {details})")


def load(path, wanted_metadata: dict, templates: list[Replica]) -> list[Replica]:
    """Restore the replicas saved in ``path`` into fresh ``templates`` (same order)."""
    saved = read_metadata(path)
    check_compatible(saved, wanted_metadata, path)
    with np.load(path, allow_pickle=False) as data:
        out = []
        for k, rep in enumerate(templates):
            p = _prefix(k)
            state = K.ReplicaState(*(np.ascontiguousarray(data[p + name]) for name in _ARRAYS))
            injection = None  # a checkpoint written before the thermostat's energy input was recorded has none
            if saved["format"] == 1:
                accepted, steps = data[p + "counters"]
                table = data[p + "samples"]
            else:
                done = ReplicaOutcome.from_arrays(data, prefix=p)
                accepted, steps, table = done.accepted, data[p + "steps"], done.samples
                if done.injection is not None and len(done.injection) == len(table):
                    injection = [row.copy() for row in done.injection]
            width = _saved_width(saved, table, rep.params.n_species, path)
            samples = [row.copy() for row in table]
            col = column_index(rep.params.n_species)
            cand = float(table[:, col["candidates"]].sum()) if len(table) else 0.0
            exceed = float(table[:, col["exceedances"]].sum()) if len(table) else 0.0
            out.append(
                Replica(
                    params=rep.params,
                    state=state,
                    shear_rate=rep.shear_rate,
                    weights=rep.weights,
                    thermostat=rep.thermostat,
                    majorant=rep.majorant,
                    astar=rep.astar,
                    index=rep.index,
                    accepted=float(accepted),
                    steps=int(steps),
                    samples=samples,
                    candidates=cand,
                    exceedances=exceed,
                    ncols=width,
                    injection=injection,
                )
            )
    return out


def _saved_width(saved: dict, table: np.ndarray, n_species: int, path) -> int:
    """The width of a checkpoint's sample tables: its metadata's ``columns``, which its tables must have.

    Formats 1 and 2 wrote a binary's 18 columns (:data:`~kinmix.esmc.schema.LEGACY_BINARY_COLUMNS`);
    format 3 also those of :func:`~kinmix.esmc.schema.columns_without_rb`.
    """
    names = tuple(saved.get("columns") or (schema.LEGACY_BINARY_COLUMNS if n_species == 2 else columns(n_species)))
    allowed: tuple = (columns(n_species), schema.columns_without_rb(n_species))
    allowed += (schema.LEGACY_BINARY_COLUMNS,) if n_species == 2 else ()
    if names not in allowed or np.shape(table)[1:] != (len(names),):
        raise ParameterError(
            "resume", str(path), f"a checkpoint whose sample tables have the columns of {n_species} species"
        )
    return len(names)
