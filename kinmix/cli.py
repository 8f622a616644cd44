"""The ``kinmix`` command line.

Every subcommand is a module of :mod:`kinmix.commands` named in
:data:`COMMANDS`; adding a command is adding a module and one entry here.

Exit status: 0 success, 1 a run that failed, 2 bad input (a
:class:`~kinmix.errors.ParameterError` or a malformed command line),
3 a simulation that finished but is not converged (its results are still
printed or written, flagged), 130 interrupted.  Every error is one ``kinmix: error: ...`` line on stderr
and every warning one ``kinmix: warning: ...`` line; no tracebacks
(set ``KINMIX_TRACEBACK=1`` to see one for an unexpected internal error).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from kinmix import __version__
from kinmix.commands import _common
from kinmix.commands._common import UsageError
from kinmix.errors import KinmixError, ParameterError, PhysicsWarning

#: command modules in :mod:`kinmix.commands`, in the order ``kinmix --help`` lists them
COMMANDS = ["theory", "simulate", "reproduce", "run", "convergence", "stability", "plugins"]


class _Parser(argparse.ArgumentParser):
    """An argument parser that raises :class:`UsageError` instead of printing usage and exiting."""

    def error(self, message):
        raise UsageError(message)


def load_command(name: str):
    """The command module ``kinmix.commands.<name>``."""
    return importlib.import_module(f"{__package__}.commands.{name}")


def build_parser() -> argparse.ArgumentParser:

    parser = _Parser(
        prog=_common.PROG,
        allow_abbrev=False,
        description="Shear viscosity of moderately dense granular binary mixtures.",
        epilog="Run 'kinmix COMMAND --help' for the options of a command.",
    )
    parser.add_argument("--version", action="version", version=f"{_common.PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        module = load_command(name)
        command = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP, allow_abbrev=False)
        module.add_arguments(command)
        command.set_defaults(_command_module=name)
    return parser


def _report(message, status: int) -> int:
    try:
        sys.stderr.write(_common.error_line(message) + "\n")
        sys.stderr.flush()
    except (OSError, AttributeError):
        pass
    return status


def _run(argv) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help and --version print and "exit"
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else _common.EXIT_USAGE)
    status = load_command(args._command_module).run(args)
    sys.stdout.flush()
    return _common.EXIT_OK if status is None else int(status)


def main(argv=None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``) and return the exit status."""
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    with warnings.catch_warnings():
        warnings.showwarning = _common.show_warning
        try:
            return _run(argv)
        except (ParameterError, UsageError) as exc:
            return _report(exc, _common.EXIT_USAGE)
        except KinmixError as exc:
            return _report(exc, _common.EXIT_FAILED)
        except KeyboardInterrupt:
            return _report("interrupted", _common.EXIT_INTERRUPTED)
        except BrokenPipeError:
            # the reader went away (kinmix ... | head); stop quietly
            try:
                sys.stdout = open(os.devnull, "w")
            except OSError:
                pass
            return _common.EXIT_FAILED
        except Warning as exc:  # a warning turned into an error by a -W / PYTHONWARNINGS filter
            # the category users filter on: a PointsWarning is a PhysicsWarning that carries its count
            name = "PhysicsWarning" if isinstance(exc, PhysicsWarning) else type(exc).__name__
            return _report(f"{name}: {exc}", _common.EXIT_FAILED)
        except Exception as exc:
            if os.environ.get("KINMIX_TRACEBACK"):
                raise
            return _report(
                f"internal error: {type(exc).__name__}: {exc} (set KINMIX_TRACEBACK=1 to see the traceback)",
                _common.EXIT_FAILED,
            )


if __name__ == "__main__":
    sys.exit(main())
