"""The sweep store: a folder of finished tasks and results, and its one file format.

The layout::

    STORE/<key>/point.json      the point's definition and identity (written before any task runs)
    STORE/<key>/a<A>_r<R>.npz   a finished replica task (shear rate number A, replica R)
    STORE/<key>/run.npz         a finished whole-run task (a point with a target error)
    STORE/<key>/result.json     the point's SimulationResult.as_dict(), once all tasks are in

:class:`Store` alone knows these names.  Every file is written atomically
(temporary file, fsync, rename), so a sweep killed at any instant leaves only
whole files.  Arrays are kept as ``.npz`` through :func:`kinmix.outputs.write_arrays` and
:func:`kinmix.outputs.read_arrays`, which checkpoints use too.

Importing this module imports no numba.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import attrs

from kinmix.errors import ParameterError
from kinmix.outputs import atomic_write_bytes, read_arrays, record_text, write_arrays

if TYPE_CHECKING:
    from kinmix.sweep.tasks import Task, TaskOutput

#: the version of the point.json layout; a store of another version is refused
STORE_FORMAT = 1
POINT_FILE = "point.json"
RESULT_FILE = "result.json"
_REPLICA_GLOB = "a*_r*.npz"


def _write_json(path: Path, obj) -> str:
    text = record_text(obj, indent=1)
    atomic_write_bytes(path, (text + "\n").encode())
    return text


@attrs.frozen(eq=False)
class StoredResult(Mapping):
    """A point's stored result: typed accessors over its record (``SimulationResult.as_dict()``, JSON types).

    It reads like the record it holds (``result["collisions"]``), and the
    estimates through :meth:`estimate`.
    """

    record: dict

    def estimate(self, quantity: str) -> tuple[float | None, float | None]:
        """``(value, standard error)`` of ``quantity`` (``eta``, ``eta_c``, ...); ``None`` where there is none."""
        value, err = self.record.get(quantity), self.record.get(quantity + "_err")
        return (None if value is None else float(value)), (None if err is None else float(err))

    @property
    def converged(self) -> bool:
        """Whether every convergence check passed (:attr:`SimulationResult.converged`)."""
        return bool(self.record["converged"])

    @property
    def warnings(self) -> tuple[str, ...]:
        return tuple(self.record.get("warnings") or ())

    @property
    def wall_time_s(self) -> float:
        return float(self.record["wall_time_s"])

    def as_dict(self) -> dict:
        """A copy of the record."""
        return json.loads(json.dumps(self.record))

    def __getitem__(self, name: str):
        return self.record[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.record)

    def __len__(self) -> int:
        return len(self.record)


class Store:
    """A sweep store folder (created on the first write).

    Parameters
    ----------
    root : path
        The folder; a path that is a file is refused (:class:`~kinmix.errors.ParameterError`).
    """

    def __init__(self, root) -> None:
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():
            raise ParameterError("store", str(self.root), "a directory (it is a file)")

    def __repr__(self) -> str:
        return f"Store({str(self.root)!r})"

    def folder(self, key: str) -> Path:
        """The folder of the point ``key``."""
        return self.root / key

    # ------------------------------------------------------------ points
    def check_point(self, key: str, canonical: dict) -> None:
        """Refuse a stored point.json of ``key`` that does not hold this identity (:class:`ParameterError`)."""
        path = self.folder(key) / POINT_FILE
        if not path.exists():
            return
        try:
            saved = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ParameterError(
                "store",
                str(self.root),
                f"a sweep store whose {key}/{POINT_FILE} is readable ({type(exc).__name__}: {exc})",
            ) from None
        if isinstance(saved, dict) and saved.get("format", STORE_FORMAT) != STORE_FORMAT:
            raise ParameterError(
                "store",
                str(self.root),
                f"a sweep store of format {STORE_FORMAT} ({key}/{POINT_FILE} has format {saved.get('format')!r}); "
                "use a new store folder",
            )
        if not isinstance(saved, dict) or saved.get("canonical") != canonical or saved.get("key") != key:
            theirs = saved.get("canonical", {}) if isinstance(saved, dict) else {}
            differ = sorted(k for k in set(canonical) | set(theirs) if canonical.get(k) != theirs.get(k))
            raise ParameterError(
                "store",
                str(self.root),
                f"a sweep store whose {key}/{POINT_FILE} describes the "
                f"point asked for (differs: {', '.join(differ) or 'key'})",
            )

    def save_point(self, key: str, definition: dict, canonical: dict) -> None:
        """Write the point.json of ``key`` unless there is one (check it first with :meth:`check_point`)."""
        path = self.folder(key) / POINT_FILE
        if path.exists():
            return
        path.parent.mkdir(parents=True, exist_ok=True)
        _write_json(path, {"format": STORE_FORMAT, "key": key, "point": definition, "canonical": canonical})

    # ------------------------------------------------------------- tasks
    def save_outcome(self, key: str, output: TaskOutput) -> None:
        """Keep a finished task's output in its file."""
        write_arrays(self.folder(key) / output.task.file_name, output.as_arrays())

    def outcome(self, key: str, task: Task) -> TaskOutput | None:
        """The stored output of ``task``; ``None`` if it is not stored, or is damaged (with a warning)."""
        path = self.folder(key) / task.file_name
        if not path.is_file():
            return None
        try:
            return task.from_arrays(read_arrays(path))
        except Exception as exc:  # noqa: BLE001 - a damaged task file is recomputed, never trusted
            warnings.warn(f"{path}: unreadable ({exc}); running the task again", stacklevel=3)
            return None

    def outcomes(self, key: str, tasks: list) -> list:
        """The stored outputs of ``tasks`` (each ``None`` where :meth:`outcome` gives none)."""
        return [self.outcome(key, t) for t in tasks]

    # ----------------------------------------------------------- results
    def result(self, key: str) -> StoredResult | None:
        """The point's stored result; ``None`` if there is none, or one written before results
        carried their convergence flag (it is then estimated again from the stored tasks)."""
        path = self.folder(key) / RESULT_FILE
        if not path.is_file():
            return None
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            warnings.warn(f"{path}: unreadable ({exc}); estimating it again", stacklevel=3)
            return None
        if not (isinstance(record, dict) and "converged" in record):
            return None
        return StoredResult(record)

    def save_result(self, key: str, record: dict) -> StoredResult:
        """Keep a point's result (``SimulationResult.as_dict()`` in JSON types) and return it as read back."""
        return StoredResult(json.loads(_write_json(self.folder(key) / RESULT_FILE, record)))

    # ------------------------------------------------------------ counts
    def count(self) -> tuple[int, int]:
        """``(replica tasks, points)`` finished in the store."""
        if not self.root.is_dir():
            return 0, 0
        tasks = points = 0
        for d in self.root.iterdir():
            if d.is_dir():
                tasks += sum(1 for _ in d.glob(_REPLICA_GLOB))
                points += (d / RESULT_FILE).is_file()
        return tasks, points


__all__ = ["Store", "StoredResult", "STORE_FORMAT"]
