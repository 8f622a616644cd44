"""Subcommands of the ``kinmix`` command line.

Each subcommand is one module in this package, listed by name in
:data:`kinmix.cli.COMMANDS`.  A command module exposes

``NAME``
    the word typed after ``kinmix`` (``"theory"``);
``HELP``
    one line for ``kinmix --help``;
``add_arguments(parser)``
    adds its options to an :class:`argparse.ArgumentParser`;
``run(args) -> int``
    does the work and returns the exit status (0 on success).

Command modules are imported to build the parser, so at import time they may
import only the standard library and light parts of kinmix; numba, scipy and
matplotlib are imported inside ``run`` where a command needs them.  Errors are
reported by raising: :class:`~kinmix.errors.ParameterError` or
:class:`~kinmix.commands._common.UsageError` for bad input (exit 2), any other
:class:`~kinmix.errors.KinmixError` for a run that failed (exit 1).  Shared
helpers for parsing numbers, naming plugins and printing results live in
:mod:`kinmix.commands._common`.
"""
