"""Helpers shared by the command modules: exit codes, argument parsing, plugins, output.

Numbers are taken from the command line as strings and converted later, so
that a bad value (``abc``, ``nan``, ``inf``) is reported as a one-line
:class:`~kinmix.errors.ParameterError` that names the option, in the same
``FIELD: VALUE is not allowed; must be ALLOWED`` form the library uses: the
declared parameters and the others (``--budget``, ``--checkpoint-interval``) alike by
:mod:`kinmix.parameters` (:func:`~kinmix.parameters.finite_number`).
"""

from __future__ import annotations

import json
import math
import signal
import sys

from kinmix import registry
from kinmix.errors import KinmixError, ParameterError

#: exit statuses of every command
EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
#: the run finished and its results were written, but an ESMC result is not converged
#: (an observable still relaxing, or a production part too short for a trustworthy error)
EXIT_UNCONVERGED = 3
EXIT_INTERRUPTED = 130

PROG = "kinmix"


class UsageError(KinmixError):
    """A command line that cannot be run as given (exit status 2)."""


class CommandFailed(KinmixError):
    """The input was valid but the command could not produce a valid result (exit status 1)."""


# --------------------------------------------------------------------- lines
def one_line(text) -> str:
    """``text`` with every run of whitespace (newlines included) collapsed to one space."""
    return " ".join(str(text).split())


def error_line(message) -> str:
    return f"{PROG}: error: {one_line(message)}"


def warning_line(message) -> str:
    return f"{PROG}: warning: {one_line(message)}"


def write_warnings(messages, stream=None) -> int:
    """Write one ``kinmix: warning:`` line per message on stderr; return how many were written.

    For results that carry their own warnings (an unconverged ESMC run): they are
    part of the result, so they are written as they are, not through Python's
    warning filters, and the command's exit status says so (:data:`EXIT_UNCONVERGED`).
    """
    stream = stream if stream is not None else sys.stderr
    messages = list(messages)
    if stream is None or not messages:
        return 0
    try:
        sys.stdout.flush()  # the result first, then what is wrong with it
    except (OSError, ValueError, AttributeError):
        pass
    try:
        for message in messages:
            stream.write(warning_line(message) + "\n")
        stream.flush()
    except (OSError, ValueError):
        pass
    return len(messages)


def show_warning(message, category, filename, lineno, file=None, line=None):
    """Replacement for :func:`warnings.showwarning`: one ``kinmix: warning:`` line on stderr."""
    stream = file if file is not None else sys.stderr
    if stream is None:  # no console (pythonw and the like)
        return
    try:
        stream.write(warning_line(message) + "\n")
    except OSError:
        pass


# ------------------------------------------------------------------- numbers
def add_number(parser, flag: str, *, help: str, required: bool = False, default=None, metavar: str = "X"):
    """An option whose value is a finite number, converted later by :func:`kinmix.parameters.finite_number`."""
    parser.add_argument(flag, type=str, required=required, default=default, metavar=metavar, help=help)


# ------------------------------------------------------------------- plugins
def plugin(kind: str, name: str):
    """An instance of the plugin ``name`` of ``kind`` (``theory``, ``chi``, ``thermostat``).

    An unknown name is a :class:`~kinmix.errors.UnknownPluginError` that lists
    the names available; a registered plugin that fails to load says why.
    """
    try:
        return registry.get(kind, name)
    except ParameterError as exc:
        cause = exc.__cause__
        if cause is None:
            raise
        raise ParameterError(
            f"--{kind}", name, f"a plugin that loads (it failed: {type(cause).__name__}: {cause})"
        ) from None


def unique(names):
    """``names`` without repetitions, first occurrence kept."""
    return list(dict.fromkeys(names))


# -------------------------------------------------------------------- output
def require_finite(label: str, values: dict) -> None:
    """A :class:`CommandFailed` naming ``label`` and the key of the first non-finite number."""
    for key, value in values.items():
        for item in _numbers(value):
            if not math.isfinite(item):
                raise CommandFailed(f"{label}: {key} is not finite ({item!r}); no result for this input")


def _numbers(value):
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        yield float(value)
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from _numbers(item)


def emit_json(payload, stream=None) -> None:
    """Write ``payload`` as one JSON document; NaN and infinities are refused."""
    try:
        text = json.dumps(payload, allow_nan=False, indent=2)
    except ValueError as exc:
        raise CommandFailed(f"result not representable as JSON: {exc}") from None
    (stream or sys.stdout).write(text + "\n")


def fmt(value) -> str:
    """A number in 6 significant digits, anything else as ``str``."""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def table(headers, rows) -> str:
    """Columns padded to their widest cell; the first column left-aligned, the others right."""
    cells = [[str(h) for h in headers]] + [[fmt(v) for v in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(headers))]
    lines = []
    for row in cells:
        parts = [row[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(row[1:], widths[1:])]
        lines.append("  ".join(parts).rstrip())
    return "\n".join(lines)


# ------------------------------------------------------- long runs: stop, progress
class StopFlag:
    """Set by the given signals; long runs poll it between segments or tasks.

    ``install()`` returns the previous handlers, ``restore(previous)`` puts them back.
    """

    def __init__(self, signals=(signal.SIGINT, signal.SIGTERM)):
        self.signals = tuple(signals)
        self.raised = None

    def __call__(self):
        return self.raised is not None

    def install(self):
        previous = {}
        for sig in self.signals:
            try:
                previous[sig] = signal.signal(sig, self._handler)
            except (ValueError, OSError, AttributeError):  # not the main thread, or no such signal
                pass
        return previous

    @staticmethod
    def restore(previous):
        for sig, handler in previous.items():
            signal.signal(sig, handler)

    def _handler(self, signum, frame):
        self.raised = signum


def progress_bar(quiet: bool, **tqdm_options):
    """``(bar, update)``: a tqdm bar on stderr and its ``update(done, total)``; ``(None, None)``
    with ``quiet``, when stderr is not a terminal, or without tqdm."""
    if quiet or not getattr(sys.stderr, "isatty", lambda: False)():
        return None, None
    try:
        from tqdm import tqdm  # tqdm: only for a progress bar on a terminal
    except ImportError:
        return None, None
    bar = tqdm(file=sys.stderr, leave=False, dynamic_ncols=True, **tqdm_options)

    def update(done, total):
        bar.total = total
        bar.n = done
        bar.refresh()

    return bar, update
