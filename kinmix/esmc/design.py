"""The steady protocol's shear rates, chosen from the Weissenberg number.

The noise on a steady viscosity falls like ``1/a*`` (the signal, the shear stress, is
``eta* a*``; the stress fluctuations are those of the unsheared state), so the cost
of a given error falls like ``1/a*^2``: the larger the shear rate the better, as
long as the extrapolation to ``a* -> 0`` stays exact. How far ``eta*(a*)`` is from
its Navier-Stokes value is set by the Weissenberg number ``Wi = a* eta_k*`` (the
shear rate times the relaxation time of the kinetic stress; in the paper's reduced
units ``p* = 1``): measured on six mixtures from m1/m2 = 4 to 50 and phi = 0.1 to
0.4, ``eta*(Wi)/eta*(0) = 1 - b Wi^2 + c Wi^4 - ...`` with ``b`` = 0.7-1.4 and
``c`` about twice ``b`` (docs/simulation.md, "Shear rates"), whatever the mixture.

So the design takes ``Wi_k`` = :data:`~kinmix.limits.DEFAULT_WEISSENBERG` (0.1, 0.2,
0.3), turns them into ``a*_k = Wi_k / eta_k*`` with a theory's ``eta_k*`` (GDH; only
the scale matters, a few per cent off changes nothing), and extrapolates with a
quadratic in ``a*^2`` through the three points (the ``a*^4`` term included: a
straight line through (0.05, 0.1) was measured 0.6 % low at m1/m2 = 10, where
``Wi`` reached 0.29). The points' run lengths follow the variance they carry into
the extrapolated value: a point with Lagrange weight ``L_k`` at ``a* = 0`` and
error ``~ 1/(a*_k sqrt(t_k))`` contributes least to the total error for a given
total length when ``t_k ~ |L_k| / a*_k`` (:func:`optimal_lengths`), floored at
:data:`MIN_LENGTH_FRACTION` of the total so that every point has enough samples for
its own error.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from kinmix import limits as L

#: no designed point runs for less than this fraction of the total length
MIN_LENGTH_FRACTION = 0.2
#: the largest designed a* (the design points are then at smaller Wi)
MAX_DESIGN_SHEAR_RATE = 0.6


@attrs.frozen
class ShearRateDesign:
    """Shear rates, their relative run lengths and the extrapolation's degree.

    ``lengths`` are the run lengths of the points relative to
    ``collisions_per_particle`` (their mean is 1, so the total is that of equal
    lengths); ``degree`` is the polynomial degree in ``a*^2`` of the extrapolation.
    """

    shear_rates: tuple
    lengths: tuple
    degree: int
    weissenberg: tuple = ()
    eta_k: float | None = None


def lagrange_at_zero(x) -> np.ndarray:
    """Weights ``L_k`` with ``p(0) = sum_k L_k y_k`` for the interpolating polynomial through ``(x_k, y_k)``."""
    x = np.asarray(x, dtype=float)
    out = np.ones_like(x)
    for k in range(len(x)):
        for j in range(len(x)):
            if j != k:
                out[k] *= x[j] / (x[j] - x[k])
    return out


def optimal_lengths(shear_rates, floor: float = MIN_LENGTH_FRACTION) -> tuple:
    """Relative run lengths (mean 1) minimising the error of the extrapolated value.

    With one point per degree of freedom the extrapolation is ``sum_k L_k y_k``
    (:func:`lagrange_at_zero` in ``x = a*^2``) and ``var y_k ~ 1/(a*_k^2 t_k)``;
    ``sum L_k^2/(a*_k^2 t_k)`` at fixed ``sum t_k`` is least for ``t_k ~ |L_k|/a*_k``.
    No point gets less than ``floor`` of the total.
    """
    a = np.asarray(shear_rates, dtype=float)
    w = np.abs(lagrange_at_zero(a * a)) / a
    w = w / w.sum()
    floored = np.zeros(len(w), dtype=bool)
    while True:
        low = (w < floor) & ~floored
        if not low.any():
            break
        floored |= low
        w[floored] = floor
        w[~floored] *= (1.0 - floor * floored.sum()) / w[~floored].sum()
    return tuple(float(f) for f in w * len(w))


def design(eta_k: float, weissenberg=L.DEFAULT_WEISSENBERG) -> ShearRateDesign:
    """The steady design for a mixture whose kinetic viscosity is about ``eta_k`` (reduced)."""
    if not (math.isfinite(eta_k) and eta_k > 0):
        raise ValueError(f"eta_k estimate {eta_k!r}: a finite number > 0")
    rates = tuple(
        round(min(float(w) / eta_k, MAX_DESIGN_SHEAR_RATE * float(w) / max(weissenberg)), 6) for w in weissenberg
    )
    return ShearRateDesign(
        shear_rates=rates,
        lengths=optimal_lengths(rates),
        degree=len(rates) - 1,
        weissenberg=tuple(float(w) for w in weissenberg),
        eta_k=float(eta_k),
    )
