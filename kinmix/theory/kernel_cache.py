"""numba's on-disk cache, keyed on every module whose code a kernel compiles in.

numba keys a cached kernel on its own source file only (its time stamp and size).  A kernel that inlines
a formula written elsewhere -- the eq. 3.7 coefficients of :mod:`kinmix.theory.cooling_terms` in the compiled
temperature solve, the GDH terms in its kernel -- would keep serving the old compiled formula after only
that other module changed.  :func:`kernel` adds a hash of the named modules' source to the key, so any
change to them compiles afresh.  Importing this module imports numba.
"""

from __future__ import annotations

import hashlib
import inspect
from pathlib import Path
from types import ModuleType

from numba import njit
from numba.core.caching import FunctionCache, IndexDataCacheFile


def source_digest(*modules: ModuleType) -> str:
    """The SHA-256 of the modules' source files, in the order given."""
    h = hashlib.sha256()
    for module in modules:
        h.update(Path(inspect.getfile(module)).read_bytes())
    return h.hexdigest()


def _keyed_cache(py_func, digest: str) -> FunctionCache:
    cache = FunctionCache(py_func)
    # numba's index holds one source stamp and discards every entry when it differs
    cache._cache_file = IndexDataCacheFile(
        cache_path=cache._cache_path,
        filename_base=cache._impl.filename_base,
        source_stamp=(cache._impl.locator.get_source_stamp(), digest),
    )
    return cache


def kernel(*inlined: ModuleType, **options):
    """``numba.njit(cache=True, **options)``, its cache keyed also on the source of the ``inlined`` modules.

    The kernel's own module is always part of the key, as in numba.
    """

    def compile_cached(py_func):
        dispatcher = njit(cache=False, **options)(py_func)
        own = inspect.getmodule(py_func)
        dispatcher._cache = _keyed_cache(py_func, source_digest(*(m for m in (own, *inlined) if m is not None)))
        return dispatcher

    return compile_cached


__all__ = ["kernel", "source_digest"]
