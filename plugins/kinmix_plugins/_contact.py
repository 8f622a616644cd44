"""What the mixture contact-value models share."""

import numpy as np


def size_factor(mixture, k):
    """``X_ij = sigma_i sigma_j M_k / (sigma_ij M_{k+1})`` with ``M_s = sum_i x_i sigma_i^s``
    (``k = 2`` in the sphere form, eq. 6.1; ``k = 1`` in the disk form).  Equals 1 for one species."""
    x, s = mixture.x, mixture.diameters
    Mk = np.sum(x * s**k, axis=0)
    Mk1 = np.sum(x * s ** (k + 1), axis=0)
    X = s[:, None] * s[None, :]
    X *= Mk  # in place, as the products and quotient of one expression
    X /= mixture.sigma_ij * Mk1
    return X
