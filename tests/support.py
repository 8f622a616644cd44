"""Helpers shared by the test modules (``tests/`` is on ``sys.path`` through its conftest)."""

import contextlib
import io
import math

from kinmix.cli import main


def invoke(*args):
    """Run the ``kinmix`` command line in-process: ``(status, stdout, stderr)``."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()


def same_json(a, b) -> bool:
    """Exact equality of JSON-like values (NaN equals NaN; tuples equal lists; numpy scalars equal floats)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_json(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_json(x, y) for x, y in zip(a, b))
    if a is None or b is None or isinstance(a, str) or isinstance(b, str):
        return a == b
    a, b = float(a), float(b)
    return a == b or (math.isnan(a) and math.isnan(b))
