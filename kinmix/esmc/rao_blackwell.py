"""The Rao-Blackwellised collisional shear stress: each candidate's expected transfer.

The collisional transfer of the ESMC (eq. 5.9, errata item 6) sums, over the accepted
collisions, ``J sigma_ij s_x s_y`` with ``J = m_ij (1 + alpha_ij) g.s``. A candidate
pair with relative velocity ``w`` is accepted with direction ``s`` with density
``max(0, g.s) / W_max`` (``g.s = w.s - eps s_x s_y``, ``eps = a sigma_ij``; see
:mod:`kinmix.esmc.kernel`, step 3), so its expected contribution is

.. math::

    E[\\,\\cdot \\mid w] = \\frac{m_{ij}(1+\\alpha_{ij})\\sigma_{ij}}{W_{max}}
    \\int \\Theta(g\\cdot s)\\,(g\\cdot s)^2 s_x s_y\\, ds .

Adding this expectation for every candidate, instead of the sampled transfer of the
accepted ones, removes the noise of the acceptance and of the impact direction
(Rao-Blackwell). The integral is split in two:

* the closed form :func:`expected_shear_transfer`, the same integral over the
  hemisphere ``w.s > 0`` (exact for ``eps = 0``): with the hemisphere moments
  ``int_{w.s>0} (w.s)^2 s s^T = C_d (|w|^2 I + 2 w w^T)`` and
  ``int_{w.s>0} (w_hat.s) s_x^2 s_y^2 = beta_d (1 + w_x^2/|w|^2 + w_y^2/|w|^2
  - w_x^2 w_y^2/|w|^4)``, and ``int_{w.s>0} s_x^3 s_y^3 = 0``,

  .. math::

      \\tilde I_{xy}(w) = 2 C_d w_x w_y - 2 \\epsilon \\beta_d
      \\frac{|w|^4 + |w|^2 (w_x^2 + w_y^2) - w_x^2 w_y^2}{|w|^3},

  ``C_3 = 2 pi/15``, ``beta_3 = pi/24``; ``C_2 = pi/8``, ``beta_2 = 2/15``;
* the rest, ``int [Theta(g.s) - Theta(w.s)] (g.s)^2 s_x s_y ds``, nonzero only on
  the thin band where ``w.s`` and ``g.s`` differ in sign, estimated without bias from
  the direction the chain draws anyway for a candidate that passes stage 1 (density
  ``(max(0, w.s) + eps/2)/W``, passed with probability ``W/W_max``):
  :func:`band_correction` is that band's integrand over the proposal density.

Both use only what the chain computes (no random draw of their own), so the Markov
chain is bitwise the same with them.
"""

from __future__ import annotations

import math

from numba import njit

#: ``C_d``: ``int_{w.s > 0} (w_hat.s)^2 s s^T ds = C_d (I + 2 w_hat w_hat^T)``, d = 2 and 3
C_2 = math.pi / 8.0
C_3 = 2.0 * math.pi / 15.0
#: ``beta_d``: the isotropic coefficient of ``int_{n.s > 0} (n.s) s_a s_b s_c s_d ds`` (the
#: others are ``beta_d`` and ``-beta_d``), d = 2 and 3
BETA_2 = 2.0 / 15.0
BETA_3 = math.pi / 24.0


def hemisphere_coefficients(d: int) -> tuple[float, float]:
    """``(C_d, beta_d)`` of :func:`expected_shear_transfer` for dimension ``d`` (2 or 3)."""
    return (C_3, BETA_3) if d == 3 else (C_2, BETA_2)


@njit(inline="always")
def expected_shear_transfer(wx, wy, wsq, eps, c_d, beta_d):
    """``I~_xy(w) = int_{w.s > 0} (w.s - eps s_x s_y)^2 s_x s_y ds`` in closed form (module docstring).

    ``wsq = |w|^2`` (with ``w_z`` for d = 3); 0 at ``w = 0``.
    """
    q = wx * wx
    r = wy * wy
    # at w = 0 the numerator is 0: any non-zero denominator gives the limit (branch-free,
    # so that a loop over candidates vectorises)
    den = wsq if wsq > 0.0 else 1.0
    band = (wsq * wsq + wsq * (q + r) - q * r) / (den * math.sqrt(den))
    return 2.0 * c_d * wx * wy - 2.0 * eps * beta_d * band


@njit(inline="always")
def band_correction(sx, sy, ws, gs, half_eps):
    """``[Theta(g.s) - Theta(w.s)] (g.s)^2 s_x s_y / (max(0, w.s) + eps/2)`` (module docstring).

    The rest of the integral, sampled with the chain's proposal of ``s``; 0 where the
    signs agree (always for ``eps = 0``).
    """
    diff = (1.0 if gs > 0.0 else 0.0) - (1.0 if ws > 0.0 else 0.0)
    # branch-free (the kernel's stage-2 loop vectorises): the denominator is > 0 wherever
    # diff is not 0, and any non-zero one gives 0 elsewhere
    den = max(0.0, ws) + half_eps
    return diff * gs * gs * sx * sy / (den if den > 0.0 else 1.0)
