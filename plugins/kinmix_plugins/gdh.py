"""The Garzo-Dufty-Hrenya theory: Chapman-Enskog, first Sonine, eqs. (3.13)-(3.21), any d."""

import functools
import warnings

import numpy as np

from kinmix.plugin import (
    Diagnostic,
    KineticTheory,
    PlotStyle,
    PointsWarning,
    ShearViscosity,
    flat_species,
    pair_thermal_speed,
)
from kinmix_plugins.gdh_terms import (
    collision_prefactor,
    eta_c_prefactor,
    eta_c_terms,
    pair_terms,
    self_term,
    source_prefactor,
    source_terms,
)

#: relative size of det(tau - lambda zeta) below which the s x s system counts as singular
SINGULAR_DET = 1e-10


def collision_matrix(state):
    """``tau_ij`` of eqs. (3.20)-(3.21) for ``s`` species, shape ``(s, s, ...)``, at ``T = 1``.

    ``tau_ii`` is the self term plus one cross term per other species ``j``
    (eq. 3.20 with 1 -> i, 2 -> j; errata item 1: it carries ``sigma_ij^(d-1)``),
    ``tau_ij`` is eq. (3.21); the terms are :func:`pair_terms` and :func:`self_term`.
    """
    mix = state.mixture
    d = mix.dim
    n, m, T = mix.densities, mix.masses, state.temperatures
    mu = mix.mu_ij
    K = collision_prefactor(d)
    cross, tau = pair_terms(
        n[:, None],
        n[None, :],
        mu,
        np.swapaxes(mu, 0, 1),
        T[:, None],
        T[None, :],
        pair_thermal_speed(mix),
        mix.sigma_ij,
        state.chi,
        mix.alpha_ij,
        d,
        K,
    )
    diagonal = self_term(n, mix.diameters, _diagonal(state.chi), _diagonal(mix.alpha_ij), T, m, d, K)
    idx = np.arange(tau.shape[0])
    cross[idx, idx] = 0.0  # tau_ii has a cross term for every j != i
    tau[idx, idx] = diagonal + np.sum(cross, axis=1)
    return tau


def compiled(state, shift=None):
    """``(eta_k_species, eta_c, det_bound)`` of :mod:`kinmix_plugins.gdh_kernel` (``s > 2``), in the
    mixture's shape: the quantities :func:`solve_species` and :func:`eta_c_gdh` give, and the lower
    bound of the relative determinant that :func:`_near_singular_points` starts from; ``shift`` the
    thermostat's rate ``D``, the same for every species (``None``: that of the state's thermostat)."""
    from . import gdh_kernel  # numba: a binary never needs the compiled kernel

    mix = state.mixture
    s, shape, d = mix.n_species, tuple(mix.shape), mix.dim
    if shift is None:
        shift = np.asarray(state.thermostat.kinetic_shift(state))[0]
    flat = functools.partial(flat_species, s, shape)
    eta_i, eta_c, det_bound = gdh_kernel.gdh_flat(
        flat(mix.densities, 1),
        flat(mix.masses, 1),
        flat(mix.diameters, 1),
        flat(state.temperatures, 1),
        flat(mix.sigma_ij, 2),
        flat(state.chi, 2),
        flat(mix.mu_ij, 2),
        flat(mix.alpha_ij, 2),
        flat(mix.reduced_mass_ij, 2),
        flat(shift, 0),
        d,
        collision_prefactor(d),
        source_prefactor(d),
        eta_c_prefactor(d),
    )
    return eta_i.reshape((s,) + shape), eta_c.reshape(shape), det_bound.reshape(shape)


def _diagonal(pairs):
    """The diagonal ``p_ii`` of a pair array ``(s, s, ...)`` as ``(s, ...)``."""
    return np.moveaxis(np.diagonal(pairs, axis1=0, axis2=1), -1, 0)


def _eye_like(pairs):
    s = pairs.shape[0]
    return np.eye(s).reshape((s, s) + (1,) * (pairs.ndim - 2))


def kinetic_sources(state):
    """``A_i`` of eq. (3.19), shape ``(s, ...)``, at ``T = 1``: ``n_i T_i`` plus :func:`source_terms`."""
    mix = state.mixture
    d = mix.dim
    n, m, T = mix.densities, mix.masses, state.temperatures
    terms = source_terms(
        n[:, None],
        n[None, :],
        mix.sigma_ij,
        mix.reduced_mass_ij,
        state.chi,
        mix.alpha_ij,
        np.swapaxes(mix.mu_ij, 0, 1),
        T[:, None],
        T[None, :],
        m[:, None],
        m[None, :],
        d,
    )
    return n * T + source_prefactor(d) * terms.sum(axis=1)


def shifted_matrix(state):
    """``B_ij = tau_ij - D_i delta_ij`` of eqs. (3.17)-(3.18), shape ``(s, s, ...)``: ``D_i`` the
    thermostat's :meth:`~kinmix.theory.interfaces.Thermostat.kinetic_shift` (``lambda zeta`` for the
    Gaussian family, ``-2 gamma_i`` for the stochastic bath)."""
    tau = collision_matrix(state)
    shift = np.asarray(state.thermostat.kinetic_shift(state))
    return tau - _eye_like(tau) * shift[:, None]


def kinetic_viscosities(state):
    """Per-species ``eta_i^k`` solving ``B eta^k = A`` (eqs. 3.17-3.18; physical units at ``T = 1``).

    The thermostat enters through ``lambda`` in ``tau_ii - lambda zeta``.
    Returns ``(eta_k_species, relative_determinant)``.
    """
    B = shifted_matrix(state)
    return solve_species(B, kinetic_sources(state)), relative_determinant(B)


def solve_species(B, A):
    """``B^{-1} A`` for stacked ``B`` ``(s, s, ...)`` and ``A`` ``(s, ...)``: Cramer's rule for
    ``s = 2`` (today's binary, bitwise), ``numpy.linalg.solve`` otherwise (equal to 1e-12, tested).
    A singular point gives ``inf``/NaN there, which the checks report."""
    if B.shape[0] == 2:
        det = B[0, 0] * B[1, 1] - B[0, 1] * B[1, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.stack([(B[1, 1] * A[0] - B[0, 1] * A[1]) / det, (B[0, 0] * A[1] - B[1, 0] * A[0]) / det])
    Bm = np.moveaxis(B, (0, 1), (-2, -1))
    Am = np.moveaxis(A, 0, -1)[..., None]
    try:
        x = np.linalg.solve(Bm, Am)[..., 0]
    except np.linalg.LinAlgError:
        x = np.full(Am.shape[:-1], np.nan)
        flat_B, flat_A = Bm.reshape((-1,) + Bm.shape[-2:]), Am.reshape((-1,) + Am.shape[-2:])
        flat_x = x.reshape(-1, Am.shape[-2])
        for k in range(flat_B.shape[0]):
            try:
                flat_x[k] = np.linalg.solve(flat_B[k], flat_A[k])[:, 0]
            except np.linalg.LinAlgError:
                pass
    return np.moveaxis(x, -1, 0)


def relative_determinant(B):
    """``|det B| / perm |B|`` (in [0, 1]; ``s = 2``: ``|b11 b22 - b12 b21| / (|b11 b22| + |b12 b21|)``).

    The permanent of ``|B|`` is the sum of the absolute values of the terms of
    ``det B``, so a small value means the terms cancel.  ``s > 2``: Ryser's formula.
    """
    absB = np.abs(B)
    if B.shape[0] == 2:
        det = B[0, 0] * B[1, 1] - B[0, 1] * B[1, 0]
        return np.abs(det) / (absB[0, 0] * absB[1, 1] + absB[0, 1] * absB[1, 0])
    det = np.linalg.det(np.moveaxis(B, (0, 1), (-2, -1)))
    return np.abs(det) / permanent(absB)


def permanent(M):
    """Permanent of stacked ``(s, s, ...)`` matrices by Ryser's formula with a Gray-code walk."""
    s = M.shape[0]
    row_sums = np.zeros(M.shape[:1] + M.shape[2:])
    total = np.zeros(M.shape[2:])
    in_set = np.zeros(s, dtype=bool)
    for k in range(1, 2**s):
        j = (k & -k).bit_length() - 1  # the column that the Gray code flips
        in_set[j] = not in_set[j]
        row_sums = row_sums + M[:, j] if in_set[j] else row_sums - M[:, j]
        size = int(np.count_nonzero(in_set))
        total = total + (-1) ** size * np.prod(row_sums, axis=0)
    return (-1) ** s * total


def eta_c_gdh(state, eta_k_species):
    """``eta_c`` of eq. (3.15) (physical units at ``T = 1``): the sum of :func:`eta_c_terms`."""
    mix = state.mixture
    n, m, T = mix.densities, mix.masses, state.temperatures
    terms = eta_c_terms(
        eta_k_species[None, :],
        n[:, None],
        n[None, :],
        m[:, None],
        m[None, :],
        T[:, None],
        T[None, :],
        mix.sigma_ij,
        state.chi,
        mix.mu_ij,
        mix.alpha_ij,
        mix.dim,
    )
    return eta_c_prefactor(mix.dim) * terms.sum(axis=(0, 1))


class GDH(KineticTheory):
    """Chapman-Enskog solution of the Enskog equation, leading Sonine approximation."""

    name = "gdh"
    description = "Garzo-Dufty-Hrenya Chapman-Enskog, first Sonine (eqs. 3.13-3.21), any d"
    reference = "V. Garzo, J. W. Dufty and C. M. Hrenya, Phys. Rev. E 76, 031303 (2007)"
    label = "GDH"
    rank = 0
    style = PlotStyle(color="black", dash="-")

    def evaluate(self, state):
        s = state.mixture.n_species
        # the compiled kernel (s > 2) takes one D for every species
        shift = np.asarray(state.thermostat.kinetic_shift(state)) if s > 2 else np.zeros(1)
        if s > 2 and np.all((shift == shift[0]) | (np.isnan(shift) & np.isnan(shift[0]))):
            eta_i, eta_c, det_bound = compiled(state, shift[0])
            singular = _singular_in_doubt(np.ravel(det_bound), lambda doubt: _stacked(shifted_matrix(state))[doubt])
            _warn_unphysical(eta_i.sum(axis=0), singular, s)
            return ShearViscosity(eta_k_species=eta_i, eta_c=eta_c)
        B = shifted_matrix(state)
        eta_i = solve_species(B, kinetic_sources(state))
        _warn_unphysical(eta_i.sum(axis=0), _near_singular_points(B), s)
        return ShearViscosity(eta_k_species=eta_i, eta_c=eta_c_gdh(state, eta_i))

    def diagnostics(self, state):
        """The conditioning of the s x s system ``(tau - lambda zeta) eta^k = A`` (eqs. 3.17-3.18):
        its relative determinant (below :data:`SINGULAR_DET` :meth:`evaluate` warns) and the
        2-norm condition number of the matrix, raw and with its rows scaled to unit size."""
        B = shifted_matrix(state)
        rows = np.max(np.abs(B), axis=1, keepdims=True)
        return (
            Diagnostic(
                "rel_det",
                relative_determinant(B),
                "rel.det",
                worst="low",
                threshold=SINGULAR_DET,
                flagged="near_singular_points",
            ),
            Diagnostic("cond2", condition_number(B), "cond2"),
            Diagnostic("cond2_scaled", condition_number(B / rows), "cond2 (rows scaled)"),
        )


def condition_number(B):
    """2-norm condition numbers of stacked matrices ``B`` (shape ``(s, s, ...)``): the ratio of the
    extreme singular values.  ``s = 2``: ``(F + sqrt(F^2 - 4 det^2)) / (2 |det|)`` with ``F`` the
    squared Frobenius norm (equal to ``numpy.linalg.cond``, tested)."""
    if B.shape[0] != 2:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.linalg.cond(np.moveaxis(B, (0, 1), (-2, -1)), 2)
    det = np.abs(B[0, 0] * B[1, 1] - B[0, 1] * B[1, 0])
    F = np.sum(B**2, axis=(0, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(F**2 - 4 * det**2, 0.0))
        return (F + disc) / (2 * det)


def _near_singular_points(B) -> int:
    """How many points have ``relative_determinant(B) < SINGULAR_DET``; the permanent is bounded
    above by the product of the row sums of ``|B|``, so only points that bound leaves in doubt
    pay for the exact value."""
    if B.shape[0] == 2:
        return int(np.count_nonzero(relative_determinant(B) < SINGULAR_DET))
    Bm = _stacked(B)
    bound = np.abs(np.linalg.det(Bm)) / np.prod(np.abs(Bm).sum(axis=-1), axis=-1)
    return _singular_in_doubt(bound, lambda doubt: Bm[doubt])


def _stacked(B):
    """``(s, s, ...)`` matrices as a flat stack ``(N, s, s)``."""
    return np.moveaxis(B, (0, 1), (-2, -1)).reshape((-1,) + B.shape[:2])


def _singular_in_doubt(bound, matrices) -> int:
    """The count of :func:`_near_singular_points` from the flat lower ``bound`` of the relative
    determinant; ``matrices(doubt)`` gives the stacked matrices where the bound is below
    :data:`SINGULAR_DET`, whose exact value decides."""
    doubt = ~(bound >= SINGULAR_DET)
    if not doubt.any():
        return 0
    exact = relative_determinant(np.moveaxis(matrices(doubt), (-2, -1), (0, 1)))
    return int(np.count_nonzero(~(exact >= SINGULAR_DET)))


def _warn_unphysical(eta_k, singular, s):
    negative = int(np.count_nonzero(eta_k < 0))
    if negative:
        warnings.warn(
            PointsWarning(
                "GDH first-Sonine eta_k is negative at {count} point(s): the truncation is unphysical there", negative
            ),
            stacklevel=3,
        )
    if singular:
        warnings.warn(
            PointsWarning(
                f"GDH {s}x{s} system (tau - lambda zeta) is near-singular at {{count}} point(s) "
                f"(relative determinant < {SINGULAR_DET:g})",
                singular,
            ),
            stacklevel=3,
        )
