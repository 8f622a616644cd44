"""The compiled forms of :mod:`kinmix.theory.elementwise` (numba overloads); the kernels import this module."""

from __future__ import annotations

import math

from numba.extending import overload

from kinmix.theory import elementwise


@overload(elementwise.root, inline="always")
def _root(x):
    def impl(x):
        return math.sqrt(x)

    return impl


@overload(elementwise.power, inline="always")
def _power(x, k):
    """Products for ``k`` = 1, 2, 3, so that a loop over mixtures with a literal dimension
    stays free of calls."""

    def impl(x, k):
        if k == 1:
            return x
        if k == 2:
            return x * x
        if k == 3:
            return x * x * x
        return x**k

    return impl
