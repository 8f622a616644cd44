"""Hypothesis strategies for kinmix mixtures (public: reuse them in any test).

Every strategy draws plain floats and builds a validated :class:`kinmix.Mixture`.
Defaults cover the full ranges kinmix promises to handle:

* mass ratio ``m1/m2`` in [1e-4, 1e4] and size ratio ``sigma1/sigma2`` in [0.1, 10], both log-uniform
  (the invariances hold to 1e-10 there; at the ends of the declared ranges, 1e-6..1e6 and 1e-3..1e3, the
  rounding grows with the temperature ratio to ~3e-9, and ``tests/theory/test_extremes.py`` checks those ends
  for finite, balanced results), with absolute scales ``m2``, ``sigma2`` other than 1 (so that
  ``sigma_12 != 1`` and a missing factor cannot hide);
* mole fraction ``x1`` in [1e-3, 1 - 1e-3];
* solid fraction ``phi`` from 1e-8 (log-uniform) to just below the default pair
  correlation's limit (0.64 for spheres, 0.82 for disks) -- above freezing a
  ``UserWarning`` is expected;
* each restitution coefficient in (0, 1], with 0.05 and 1 drawn often.

Example (inside this package: ``from .strategies import mixtures``)::

    @given(mixtures(dim=3, max_phi=0.4))
    def test_something(mix):
        ...
"""

from __future__ import annotations

import math

from hypothesis import strategies as st

from kinmix import Mixture
from kinmix.registry import default_chi, get

#: full ranges (inclusive) of the controls
MASS_RATIO = (1e-4, 1e4)
DIAMETER_RATIO = (0.1, 10.0)
MOLE_FRACTION = (1e-3, 1 - 1e-3)
MIN_PHI = 1e-8
MIN_ALPHA = 0.05


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats in [lo, hi], uniform in log (both ends included)."""
    a, b = math.log10(lo), math.log10(hi)
    return st.floats(a, b, allow_nan=False, allow_infinity=False).map(lambda e: min(max(10.0**e, lo), hi))


def dims() -> st.SearchStrategy[int]:
    """2 (disks) or 3 (spheres)."""
    return st.sampled_from([2, 3])


def phi_limit(dim: int) -> float:
    """Largest phi the default pair correlation accepts for ``dim`` (exclusive)."""
    return get("chi", default_chi(dim)).phi_max(dim)


def phi_freeze(dim: int) -> float:
    """The default pair correlation's freezing point (a warning is given above it)."""
    return get("chi", default_chi(dim)).phi_freeze(dim)


def volume_fractions(dim: int, min_phi: float = MIN_PHI, max_phi: float | None = None) -> st.SearchStrategy[float]:
    """phi in [min_phi, max_phi]; ``max_phi`` defaults to just below the pair correlation's limit."""
    top = phi_limit(dim) * (1 - 1e-9) if max_phi is None else max_phi
    return st.one_of(log_uniform(min_phi, top), st.floats(min(0.05, top), top), st.just(top))


def restitution(min_alpha: float = MIN_ALPHA, elastic: bool | None = None) -> st.SearchStrategy[float]:
    """alpha in [min_alpha, 1]: 1 and min_alpha are drawn often.  ``elastic=True`` gives 1 only."""
    if elastic:
        return st.just(1.0)
    return st.one_of(st.just(1.0), st.just(min_alpha), st.floats(min_alpha, 1.0))


def mole_fractions(lo: float = MOLE_FRACTION[0], hi: float = MOLE_FRACTION[1]) -> st.SearchStrategy[float]:
    return st.one_of(st.just(lo), st.just(hi), st.just(0.5), st.floats(lo, hi))


def mass_ratios(lo: float = MASS_RATIO[0], hi: float = MASS_RATIO[1]) -> st.SearchStrategy[float]:
    return st.one_of(st.just(lo), st.just(hi), log_uniform(lo, hi))


def diameter_ratios(lo: float = DIAMETER_RATIO[0], hi: float = DIAMETER_RATIO[1]) -> st.SearchStrategy[float]:
    return st.one_of(st.just(lo), st.just(hi), log_uniform(lo, hi))


@st.composite
def mixture_parameters(
    draw,
    dim: int | None = None,
    max_phi: float | None = None,
    min_phi: float = MIN_PHI,
    elastic: bool | None = None,
    common_alpha: bool = False,
    mass_ratio: tuple[float, float] = MASS_RATIO,
    diameter_ratio: tuple[float, float] = DIAMETER_RATIO,
) -> dict:
    """Keyword arguments of :class:`kinmix.Mixture` (plain floats and ``dim``)."""
    d = draw(dims()) if dim is None else dim
    m2 = draw(log_uniform(1e-3, 1e3))
    sigma2 = draw(log_uniform(1e-2, 1e2))
    alpha = restitution(elastic=elastic)
    if common_alpha:
        a = draw(alpha)
        a11 = a22 = a12 = a
    else:
        a11, a22, a12 = draw(alpha), draw(alpha), draw(alpha)
    return dict(
        x1=draw(mole_fractions()),
        m1=m2 * draw(mass_ratios(*mass_ratio)),
        m2=m2,
        sigma1=sigma2 * draw(diameter_ratios(*diameter_ratio)),
        sigma2=sigma2,
        phi=draw(volume_fractions(d, min_phi, max_phi)),
        alpha11=a11,
        alpha22=a22,
        alpha12=a12,
        dim=d,
    )


def mixtures(dim: int | None = None, **kwargs) -> st.SearchStrategy[Mixture]:
    """Single (scalar) mixtures; keyword arguments as :func:`mixture_parameters`."""
    return mixture_parameters(dim=dim, **kwargs).map(lambda p: Mixture(**p))


@st.composite
def identical_species(draw, dim: int | None = None, max_phi: float | None = None) -> Mixture:
    """One species in disguise: equal masses, sizes and restitution (none of them 1), any x1."""
    d = draw(dims()) if dim is None else dim
    m = draw(log_uniform(1e-3, 1e3).filter(lambda v: abs(v - 1) > 1e-3))
    sigma = draw(log_uniform(1e-2, 1e2).filter(lambda v: abs(v - 1) > 1e-3))
    a = draw(restitution())
    return Mixture(
        x1=draw(mole_fractions()),
        m1=m,
        m2=m,
        sigma1=sigma,
        sigma2=sigma,
        phi=draw(volume_fractions(d, 1e-6, phi_freeze(d) if max_phi is None else max_phi)),
        alpha11=a,
        alpha22=a,
        alpha12=a,
        dim=d,
    )


def scale_factors() -> st.SearchStrategy[float]:
    """Positive factors for unit changes, log-uniform in [1e-3, 1e3]."""
    return log_uniform(1e-3, 1e3)


@st.composite
def species_specs(
    draw,
    dim: int | None = None,
    min_species: int = 2,
    max_species: int = 6,
    max_phi: float | None = None,
    mass_spread: float = 1e2,
    diameter_spread: float = 3.0,
) -> dict:
    """Keyword arguments of :meth:`kinmix.Mixture.from_species` for 2..6 unequal species.

    Masses within a factor ``mass_spread`` of a random scale either way (so pair
    ratios up to ``mass_spread**2``), diameters within ``diameter_spread``, mole
    fractions from weights in [0.05, 1], a symmetric restitution matrix with each
    entry drawn by :func:`restitution`, ``phi`` from 1e-6 to freezing.
    """
    d = draw(dims()) if dim is None else dim
    s = draw(st.integers(min_species, max_species))
    m0 = draw(log_uniform(1e-3, 1e3))
    sigma0 = draw(log_uniform(1e-2, 1e2))
    weights = [draw(st.floats(0.05, 1.0)) for _ in range(s)]
    total = sum(weights)
    species = [
        (
            w / total,
            m0 * draw(log_uniform(1 / mass_spread, mass_spread)),
            sigma0 * draw(log_uniform(1 / diameter_spread, diameter_spread)),
        )
        for w in weights
    ]
    alpha = [[1.0] * s for _ in range(s)]
    for i in range(s):
        for j in range(i, s):
            alpha[i][j] = alpha[j][i] = draw(restitution())
    phi = draw(volume_fractions(d, 1e-6, phi_freeze(d) if max_phi is None else max_phi))
    return dict(species=species, alpha=alpha, phi=phi, dim=d)
