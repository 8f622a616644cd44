"""Two helpers of the formulas that numpy and the compiled kernels share.

A formula written elementwise (``kinmix.theory.cooling_terms.pair_rate_terms``, the GDH terms of
``kinmix_plugins.gdh``) runs on numpy arrays as it is, and compiled on numbers in the
kernels (:mod:`kinmix.theory.cooling_kernel`, ``kinmix_plugins.gdh_kernel``).  Compiled,
:func:`root` and :func:`power` become the processor's square root and products
(:mod:`kinmix.theory.elementwise_compiled`), so the kernels' loops over mixtures vectorise;
here they are numpy's.  Importing this module imports no numba.
"""

from __future__ import annotations

import numpy as np


def root(x):
    """``sqrt(x)``."""
    return np.sqrt(x)


def power(x, k):
    """``x**k`` for the small integer ``k`` (``d`` or ``d - 1``)."""
    return x**k
