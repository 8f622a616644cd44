"""Kernel arrays for s species built directly (no Mixture): the tests' common mixtures."""

import numpy as np


def pair_matrix(values, s):
    """A symmetric (s, s) matrix from its upper triangle, row by row (11, 12, ..., 22, ...)."""
    out = np.empty((s, s))
    it = iter(values)
    for i in range(s):
        for j in range(i, s):
            out[i, j] = out[j, i] = next(it)
    return out


def species_params(d, counts, masses, sig, chi, alpha, n=0.1):
    """Kernel arrays for ``len(counts)`` species: ``chi``, ``alpha`` upper triangles."""
    s = len(counts)
    masses = np.array(masses, dtype=float)
    sig = np.asarray(sig, dtype=float)
    sigma = 0.5 * (sig[:, None] + sig[None, :])
    n_dens = np.asarray(counts, dtype=float) / sum(counts) * n
    return masses, sigma, n_dens, pair_matrix(chi, s), pair_matrix(alpha, s)


# a ternary: unequal masses, sizes, contact values and restitution coefficients
TERNARY = dict(
    masses=(1.0, 3.0, 0.4),
    sig=(1.0, 1.5, 0.7),
    chi=(1.3, 1.5, 1.2, 1.8, 1.4, 1.1),
    alpha=(0.8, 0.7, 0.9, 0.6, 0.75, 0.95),
)
