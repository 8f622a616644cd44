"""Output files of a scene run: atomic writes, the overwrite policy, preflight checks.

* Every file is written atomically: to a temporary file in the same folder,
  flushed and fsync'ed, then renamed over the target (:func:`atomic_write_bytes`),
  so an interrupted run leaves either the old file or the new one, never a torn
  one.  (This module has its own writer so that theory-only runs never import
  the simulator.)
* An existing output is not overwritten unless asked (:func:`check_overwrite`,
  :func:`write_output`).
* One CSV writer (:func:`csv_text`) serves scenes, convergence studies and
  stability maps; one JSON rule (:func:`json_ready`) every JSON a user reads:
  non-finite numbers are ``null`` (empty cells in CSV).  kinmix's own records
  (the sweep store, checkpoints, store keys) are the one exception
  (:func:`record_text`): they keep NaN as written.
* :func:`preflight` makes sure, before any simulation time is spent, that the
  output folder (and the simulation store) can be created and written and has
  room for the run.

Every problem is an :class:`OutputError` (a :class:`~kinmix.errors.ParameterError`,
exit status 2) with a one-line message that names the file or folder.
"""

from __future__ import annotations

import csv
import errno
import io
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from kinmix.errors import ParameterError

#: file suffix of each output kind, in the order they are written
SUFFIXES = {"csv": ".csv", "json": ".json", "png": ".png", "pdf": ".pdf"}
#: bytes reserved for the output files themselves (figures, CSV, JSON)
OUTPUT_ALLOWANCE = 8 * 2**20
PROBE_BYTES = 64 * 1024


class OutputError(ParameterError):
    """An output that cannot be written (or may not be overwritten); ``str()`` is the one-line message."""

    def __init__(self, path, message: str):
        super().__init__("out", str(path), "a writable output")
        self.path = str(path)
        self.args = (message,)

    def __str__(self):
        return self.args[0]


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


# ------------------------------------------------------------------ writing
def _file_mode(path: Path) -> int:
    """The permissions a new file gets (``0o666`` less the umask), or those of the file replaced."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        pass
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, fsync and rename."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    mode = _file_mode(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            try:
                os.fchmod(fh.fileno(), mode)
            except (OSError, AttributeError):
                pass
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:  # make the rename itself durable
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dfd)
    except OSError:
        pass
    finally:
        os.close(dfd)


def write_file(path, data: bytes) -> None:
    """:func:`atomic_write_bytes`, with an OS error turned into an :class:`OutputError`."""
    try:
        atomic_write_bytes(path, data)
    except OSError as exc:
        raise OutputError(path, f"cannot write {path}: {_reason(exc)}") from None


def write_arrays(path, arrays: dict) -> None:
    """Write named arrays to ``path`` as one ``.npz``, atomically."""
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    atomic_write_bytes(path, buffer.getvalue())


def read_arrays(path) -> dict:
    """Every array of the ``.npz`` at ``path`` (no pickles)."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def plain(value):
    """numpy scalars and arrays (also inside dicts, lists and tuples) as Python numbers and lists, every value
    as it is (NaN stays NaN); dict keys as strings, tuples as lists."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    return value


def json_ready(value):
    """:func:`plain`, with every non-finite number (NaN, infinities) as ``None``: the one rule of every JSON a
    user reads (files and standard output).  Why a value is missing is said where it is made (a result's
    ``warnings`` and ``converged``), not by the number."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_text(payload, indent: int = 1) -> str:
    """``payload`` as indented JSON by the user rule (:func:`json_ready`: non-finite numbers are ``null``)."""
    return json.dumps(json_ready(payload), indent=indent, allow_nan=False)


def json_bytes(payload, indent: int = 1) -> bytes:
    """:func:`json_text` and a newline, as UTF-8 bytes."""
    return (json_text(payload, indent) + "\n").encode()


def record_text(record, *, indent: int | None = None, sort_keys: bool = False, separators=None) -> str:
    """The one exception to :func:`json_ready`: a record of kinmix's own formats, the sweep store's
    ``point.json``/``result.json`` and a stored whole run, a checkpoint's metadata, the text a store key hashes
    (:attr:`kinmix.esmc.identity.RunIdentity.key`).  These are read back only by kinmix, so their numbers are
    kept as they are (:func:`plain`): a NaN is written as JSON's ``NaN`` and reads back as NaN, and the keys and
    checkpoints stay bitwise what they have been."""
    return json.dumps(plain(record), indent=indent, sort_keys=sort_keys, separators=separators)


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def csv_text(rows, columns) -> str:
    """Tidy CSV: a header of ``columns``, one line per row (a dict); missing, ``None`` and non-finite values are
    empty, booleans ``true``/``false``, floats as ``repr`` writes them (every digit kept)."""
    buffer = io.StringIO(newline="")
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return buffer.getvalue()


def csv_bytes(rows, columns) -> bytes:
    """:func:`csv_text` as UTF-8 bytes."""
    return csv_text(rows, columns).encode()


def figure_bytes(fig, fmt: str, tight: bool = True, dpi: int = 150) -> bytes:
    """A matplotlib figure rendered to ``fmt`` (``png``, ``pdf`` ...) in memory."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, dpi=dpi, bbox_inches="tight" if tight else None)
    return buffer.getvalue()


def write_output(path, data, force: bool = False) -> Path:
    """Write ``data`` (bytes or str) to ``path`` atomically (:func:`write_file`), creating its folder;
    an existing ``path`` is replaced only with ``force`` (:func:`check_overwrite`)."""
    path = Path(path)
    if isinstance(data, str):
        data = data.encode("utf-8")
    check_overwrite([path], force)
    (path.parent if str(path.parent) else Path(".")).mkdir(parents=True, exist_ok=True)
    write_file(path, data)
    return path


# ----------------------------------------------------------------- planning
def planned(out_dir, name: str, formats) -> dict:
    """``{format: path}`` of the outputs ``<out_dir>/<name>.<suffix>`` for the enabled formats."""
    out_dir = Path(out_dir)
    return {k: out_dir / f"{name}{SUFFIXES[k]}" for k in SUFFIXES if k in formats}


def check_overwrite(paths, force: bool) -> None:
    """Refuse to replace an existing output unless ``force``; a directory in the way is refused always."""
    for path in paths:
        path = Path(path)
        if path.is_dir():
            raise OutputError(path, f"{path} is a directory; choose another --out")
        if path.exists() and not force:
            raise OutputError(path, f"{path} exists; use --force to overwrite it")


def check_outputs(directory, names, force: bool = False) -> list[Path]:
    """The paths ``directory / name``; an :class:`OutputError` if ``directory`` is a file, or an output
    exists and not ``force`` -- to be checked before any work."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise OutputError(directory, f"{directory} is not a directory; choose another --out")
    paths = [directory / n for n in names]
    check_overwrite(paths, force)
    return paths


def _make_dir(path: Path, what: str) -> None:
    if path.exists() and not path.is_dir():
        raise OutputError(path, f"{what} {path} is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(path, f"cannot create {what} {path}: {_reason(exc)}") from None


def probe(directory: Path, size: int = PROBE_BYTES) -> None:
    """Write, fsync and remove a small file in ``directory``; an :class:`OSError` if that fails."""
    fd, tmp = tempfile.mkstemp(prefix=".kinmix-probe.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(b"\0" * size)
            fh.flush()
            os.fsync(fh.fileno())
    finally:
        try:
            os.unlink(tmp)
        except OSError:
            pass


def free_bytes(directory: Path) -> int:
    return shutil.disk_usage(directory).free


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"


def preflight(out_dir, store=None, needed_bytes: int = 0) -> None:
    """Fail now, with one line, unless the outputs (and the store) can be written and fit.

    Creates ``out_dir`` (and ``store``), writes and removes a probe file in each,
    and checks the free space against ``needed_bytes`` plus :data:`OUTPUT_ALLOWANCE`.
    """
    out_dir = Path(out_dir)
    folders = [(out_dir, "output directory")]
    if store is not None:
        folders.append((Path(store), "simulation store"))
    for folder, what in folders:
        _make_dir(folder, what)
        try:
            probe(folder)
        except OSError as exc:
            if exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise OutputError(folder, f"no space left in {what} {folder}: {_reason(exc)}") from None
            raise OutputError(folder, f"cannot write in {what} {folder}: {_reason(exc)}") from None
    try:
        free = free_bytes(out_dir)
    except OSError as exc:
        raise OutputError(out_dir, f"cannot read the free space of {out_dir}: {_reason(exc)}") from None
    need = int(needed_bytes) + OUTPUT_ALLOWANCE
    if free < need:
        raise OutputError(out_dir, f"not enough free space in {out_dir}: {_mib(free)} free, about {_mib(need)} needed")


__all__ = [
    "OutputError",
    "atomic_write_bytes",
    "write_file",
    "write_output",
    "csv_text",
    "csv_bytes",
    "json_bytes",
    "json_ready",
    "json_text",
    "plain",
    "record_text",
    "figure_bytes",
    "planned",
    "check_overwrite",
    "check_outputs",
    "preflight",
]
