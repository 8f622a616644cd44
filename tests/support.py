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


def random_species_mixtures(n, s, *, seed, dim=3, masses=(-2, 2), alpha=(0.05, 1.0), phi=(1e-4, 0.4), shape=None):
    """``n`` random mixtures of ``s`` species (``Mixture.from_species``): masses log-uniform over the
    decades ``masses``, diameters over one decade, fractions from weights in [0.05, 1], each
    ``alpha_ij`` and ``phi`` uniform in their ranges; in ``shape`` (default ``(n,)``)."""
    import numpy as np

    from kinmix import Mixture

    rng = np.random.default_rng(seed)
    shape = (n,) if shape is None else tuple(shape)
    w = rng.uniform(0.05, 1.0, (s, n))
    x = w / w.sum(axis=0)
    m = 10 ** rng.uniform(*masses, (s, n))
    sigma = 10 ** rng.uniform(-0.5, 0.5, (s, n))
    a = rng.uniform(*alpha, (s, s, n))
    a = np.triu(np.moveaxis(a, -1, 0)) + np.swapaxes(np.triu(np.moveaxis(a, -1, 0), 1), -1, -2)
    species = [(xi.reshape(shape), mi.reshape(shape), si.reshape(shape)) for xi, mi, si in zip(x, m, sigma)]
    return Mixture.from_species(
        species,
        phi=rng.uniform(*phi, n).reshape(shape),
        alpha=np.moveaxis(a, 0, -1).reshape((s, s) + shape),
        dim=dim,
    )
