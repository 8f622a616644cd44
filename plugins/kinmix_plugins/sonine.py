"""Enskog shear viscosity beyond the first Sonine approximation: ``N`` Sonine terms per species (docs/theory.md).

The first-order distribution of each species is expanded as

    f_i^(1) = -a f_i,M m_i V_x V_y sum_{p < N} c_ip S_p(m_i V^2 / 2 T_i),   S_p = L_p^(d/2+1),

and the Enskog equation for it is projected on ``m_i V_x V_y S_q`` (q < N).  ``N = 1`` is GDH's
eqs. (3.16)-(3.21); the zeroth order is the Maxwellian of each species at its temperature, as in GDH
(``zeroth_order = 0``), or ``f_i,M [1 + a_2,i S(x_i^2)]`` to first order in the fourth cumulants
(``zeroth_order = 1``): the temperatures, cooling rate and ``a_2,i`` of
:func:`kinmix_plugins.sonine_hcs.non_gaussian_state`, with the ``a_2,i`` in every place the zeroth order
enters the first-order equations (the partners of the linearised operator, the kinetic and collisional
sources, the ``f^(0) f^(0)`` part of ``eta_c``; :func:`cumulant_integrals`, :func:`collisional_viscosity`).
The collisional viscosity is eq. (3.15), which is exact in ``N``: the collisional transfer of
``f^(1)`` is a second moment of it, so only ``eta_i^k`` enters.
"""

from __future__ import annotations

import functools
import math
import warnings
import weakref

import attrs
import numpy as np

from kinmix.plugin import (
    Diagnostic,
    KineticTheory,
    Parameter,
    ParameterError,
    PlotStyle,
    PointsWarning,
    ShearViscosity,
    TheoryResult,
    collision_frequency,
    flat_species,
)

from . import gdh, sonine_hcs
from .sonine_integrals import (
    evaluate_tables,
    flat_inputs,
    pair_integrals,
    pair_parameters,
    pair_prefactor,
    sonine_index,
    sonine_norms,
    table_block,
    tables,
    weighted_pair_integrals,
)

#: Sonine terms per species by default: from here successive orders differ by < 1e-4 at alpha >= 0.9
#: and in most of the figure mixtures at alpha = 0.7 (docs/theory.md, "Convergence in the order");
#: at strong inelasticity the expansion stops converging whatever the order, and evaluate warns
DEFAULT_ORDER = 5
#: highest order accepted: tables up to TABLE_ORDER = 6 ship, orders 7 and 8 are built on first use
#: (minutes; the quadrature grows as order^5 and the samples as order)
MAX_ORDER = 8
#: the declared parameter ``order`` (the option ``--order`` of ``kinmix theory``, the key ``theory.order``)
ORDER = Parameter(
    name="order",
    value_type="integer",
    help="Sonine terms per species in each first-order distribution of the sonine theory (1: GDH)",
    low=1,
    high=MAX_ORDER,
    default=DEFAULT_ORDER,
    flag="--order",
    metavar="N",
    key="order",
    table="theory",
)
#: the declared parameter ``zeroth_order`` (``--zeroth-order``, ``theory.zeroth_order``)
ZEROTH_ORDER = Parameter(
    name="zeroth_order",
    value_type="integer",
    help="the sonine theory's zeroth order in the fourth cumulants a_2,i: 0 the shared Maxwellian state, "
    "1 the distributions f_i,M (1 + a_2,i S_2) to first order in the a_2,i: their temperatures and cooling rate, "
    "and the a_2,i in the viscosity's collision integrals, sources and collisional transfer",
    low=0,
    high=1,
    default=0,
    flag="--zeroth-order",
    metavar="K",
    key="zeroth_order",
    table="theory",
)
#: mixtures evaluated at once (the tables' weights are ``(2 D + 1)(2 N + 1)`` numbers per pair and mixture)
BLOCK = 2048
#: relative change of eta* from order N - 1 to N above which the expansion counts as not converged
CONVERGENCE_TOL = 1e-3


def gram_diagonal(n_i, T_i, order, d):
    """``N_i,pp = int f_i,M (m V V)_T : (m V V)_T S_p^2 = 4 n_i T_i^2 (1 - 1/d) <x^4 S_p^2>`` (full contraction)."""
    return 4 * n_i * T_i**2 * (1 - 1 / d) * sonine_norms(order, d)


@functools.lru_cache(maxsize=None)
def drift_matrix(order, d):
    """``E_qp / N_00`` of the thermostat term: ``<x^4 S_p 2 x^2 S_q'(x^2)>`` over ``<x^4>``, from
    ``u L_q' = q L_q - (q + d/2 + 1) L_{q-1}``."""
    h = sonine_norms(order, d)
    E = np.zeros((order, order))
    for q in range(order):
        E[q, q] = 2 * q * h[q]
        if q:
            E[q, q - 1] = -2 * (q + sonine_index(d)) * h[q - 1]
    E /= h[0]
    E.flags.writeable = False
    return E


def linear_system(n, m, sigma, T, chi, alpha, zeta_shift, zeta, order, d, integrals=None, a2=None):
    """The projected equations ``M c = R`` of ``K`` mixtures (``s`` species), unknowns ``c[i * order + p]``.

    Species arrays ``(s, K)``, pair arrays ``(s, s, K)``, ``zeta_shift = lambda zeta`` and ``zeta``
    ``(K,)``; returns ``M`` ``(K, s order, s order)`` and ``R`` ``(K, s order)``:
    ``M_{iq,jp} = delta_ij [-lambda zeta N_i - (zeta/2) E_i] - (collision integrals)``,
    ``R_iq = N_i,q0/T_i - (collisional transfer)`` (docs/theory.md).  ``integrals(c, kappa, order, d)``
    gives the reduced integrals at arrays ``(c, kappa)`` (default: the tables).  ``a2`` ``(s, K)``: the
    fourth cumulants of the zeroth order ``f_i,M [1 + a_2,i S(x_i^2)]``, to first order in them
    (:func:`weighted_integrals`; ``None``: Maxwellians).
    """
    if integrals is None:
        integrals = tabulated_integrals
    s, K = n.shape
    M = np.zeros((K, s * order, s * order))
    R = np.zeros((K, s * order))
    E = drift_matrix(order, d)
    norms = sonine_norms(order, d)
    # every ordered pair (i, j) at once: arrays (s, s, K)
    mi, mj, Ti, Tj = m[:, None], m[None, :], T[:, None], T[None, :]
    sij = (sigma[:, None] + sigma[None, :]) / 2
    c, kappa, B, a_j = pair_parameters(mi, mj, Ti, Tj, mj / (mi + mj), alpha)
    self_, cross, source = (v.reshape((s, s, K) + v.shape[1:]) for v in integrals(c.ravel(), kappa.ravel(), order, d))
    if a2 is not None:
        full = (s, s, K)
        p_mi, p_mj, p_Ti, p_Tj, p_alpha = (np.broadcast_to(v, full).ravel() for v in (mi, mj, Ti, Tj, alpha))
        self_a, cross_a, source_i, source_j = (
            v.reshape(full + v.shape[1:]) for v in cumulant_integrals(p_mi, p_mj, p_Ti, p_Tj, p_alpha, order, d)
        )
        ai, aj = a2[:, None, :, None], a2[None, :, :, None]
        self_ = self_ + aj[..., None] * self_a
        cross = cross + ai[..., None] * cross_a
        source = source + ai * source_i + aj * source_j
    pref = pair_prefactor(chi, sij, n[:, None], n[None, :], B, d)
    self_w, cross_w = pref * 4 * Ti**2, pref * 4 * Ti * Tj
    source_w = pref * sij * 4 * Ti * np.sqrt(a_j)
    for i in range(s):
        Ni = 4 * n[i] * T[i] ** 2 * (1 - 1 / d)  # N_i,00 / <x^4>
        blk = slice(i * order, (i + 1) * order)
        drift = (zeta / 2 * Ni * norms[0])[:, None, None] * E
        M[:, blk, blk] -= (zeta_shift * Ni)[:, None, None] * np.diag(norms) + drift
        M[:, blk, blk] -= np.einsum("jK,jKqp->Kqp", self_w[i], self_[i])
        R[:, i * order] += Ni * norms[0] / T[i]
        if a2 is not None:  # <x^4 S_q L_2^(d/2)(x^2)> = h_2 delta_q2 - h_1 delta_q1 (L_2^(d/2) = S_2 - S_1)
            for q, sign in ((1, -1.0), (2, 1.0)):
                if q < order:
                    R[:, i * order + q] += sign * Ni * norms[q] * a2[i] / T[i]
        R[:, blk] -= np.einsum("jK,jKq->Kq", source_w[i], source[i])
        for j in range(s):
            M[:, blk, j * order : (j + 1) * order] -= cross_w[i, j][:, None, None] * cross[i, j]
    return M, R


def tabulated_integrals(c, kappa, order, d):
    """The reduced integrals at arrays ``(c, kappa)`` from the tables (:func:`sonine_integrals.tables`)."""
    return evaluate_tables(tables(order, d), c, kappa, order)


def quadrature_cumulant_integrals(c, kappa, order, d):
    """The first-order corrections in the ``a_2,i`` (:func:`sonine_integrals.weighted_pair_integrals`) at
    arrays ``(c, kappa)``: ``(self_a, cross_a, source_i, source_j)``, by the direct quadrature one pair at
    a time (the slow reference of :func:`cumulant_integrals`)."""
    parts = [weighted_pair_integrals(float(ck), float(kk), order, d) for ck, kk in zip(np.ravel(c), np.ravel(kappa))]
    return tuple(np.stack([p[k] for p in parts]) for k in range(4))


#: pairs contracted with the tables at once in :func:`cumulant_integrals` (memory: ~ 3 x 600 x this doubles)
SERIES_CHUNK = 2048


def _mul(a, b):
    """Product of two series in ``t`` truncated after ``t^2`` (coefficients along axis 0)."""
    return np.stack([a[0] * b[0], a[0] * b[1] + a[1] * b[0], a[0] * b[2] + a[1] * b[1] + a[2] * b[0]])


def _inv(a):
    i0 = 1 / a[0]
    i1 = -i0 * a[1] / a[0]
    return np.stack([i0, i1, -(i1 * a[1] + i0 * a[2]) / a[0]])


def _sqrt(a):
    r0 = np.sqrt(a[0])
    r1 = a[1] / (2 * r0)
    return np.stack([r0, r1, (a[2] - r1 * r1) / (2 * r0)])


def rescaled_sonine(order, d):
    """``C[q, q']`` with ``S_q(lam u) = sum_q' C[q, q'] S_q'(u)`` (``S_q = L_q^(d/2+1)``, the multiplication
    theorem ``L_n^a(lam u) = sum_k binom(n + a, n - k) lam^k (1 - lam)^(n - k) L_k^a(u)``) at ``lam = 1 - t``,
    as a series in ``t`` to ``t^2``: shape ``(3, order, order)``."""
    a = sonine_index(d)
    C = np.zeros((3, order, order))
    for q in range(order):
        for k in range(q + 1):
            binom = math.exp(math.lgamma(q + a + 1) - math.lgamma(q - k + 1) - math.lgamma(k + a + 1))
            power = (1.0, -k, k * (k - 1) / 2)  # (1 - t)^k
            for m in range(3 - (q - k)):  # times t^(q - k)
                C[m + q - k, q, k] += binom * power[m]
    return C


def _series_weights(c, s, kappa, D, K):
    """The harmonics and powers of :func:`sonine_integrals.evaluate_tables` at series ``c(t), s(t), kappa(t)``
    (each ``(3, P)``): ``(3, H, P)`` and ``(3, K, P)``.  ``cos n phi + i sin n phi = (c + i s)^n`` holds
    coefficient by coefficient for real series, so the harmonics are the parts of powers of one complex series."""
    one = np.zeros_like(c)
    one[0] = 1.0
    z = c + 1j * s
    basis, zn = [one], one.astype(complex)
    for _ in range(D):
        zn = _mul(zn, z)
        basis += [zn.real, zn.imag]
    powers = [one]
    for _ in range(K - 1):
        powers.append(_mul(powers[-1], kappa))
    return np.stack(basis, axis=1), np.stack(powers, axis=1)


def _tabulated_series(table, weights, order):
    """A tabulated integral (one part of :func:`sonine_integrals.build_tables`) at the series ``weights`` of
    :func:`_series_weights`, as a series ``(3, P, X)``."""
    B, Pk = weights
    H, K, P = B.shape[1], Pk.shape[1], B.shape[2]
    block = table_block(table, order).reshape(H * K, -1)
    out = np.empty((3, P, block.shape[1]))
    for lo in range(0, P, SERIES_CHUNK):
        sl = slice(lo, lo + SERIES_CHUNK)
        for m in range(3):
            W = sum(B[a][:, None, sl] * Pk[m - a][None, :, sl] for a in range(m + 1))  # (H, K, P)
            out[m, sl] = W.reshape(H * K, -1).T @ block
    return out


def cumulant_integrals(m_i, m_j, T_i, T_j, alpha, order, d):
    """The reduced integrals of :func:`sonine_integrals.weighted_pair_integrals` for pair arrays (1-d) from
    the Maxwellian tables, without a new quadrature.

    ``S(x^2) f_M(T) = [t^2] f_M(T (1 - t))`` (the generating function of ``L_n^(d/2-1)``), so each weighted
    integral is the ``t^2`` coefficient of a Maxwellian one with one temperature scaled by ``1 - t``:
    ``T_j`` for ``self_a`` and ``source_j`` (``-dF/dV`` commutes with it), ``T_i`` for ``cross_a`` and
    ``source_i``, where the test function ``psi_q`` stays at ``T_i``: in the variables of ``T_i (1 - t)`` it
    is ``sum_q' C[q, q'](1 - t) psi_q'`` (:func:`rescaled_sonine`).  The tabulated integrals are polynomials
    in ``(c, s, kappa)``, so the coefficient follows exactly from series arithmetic in ``t`` to ``t^2``.
    """
    tabs = tables(order, d)
    mu = m_j / (m_i + m_j) * (1 + alpha)
    a_i0, a_j0 = m_i / (2 * T_i), m_j / (2 * T_j)
    zero = np.zeros_like(a_i0)
    B0 = a_i0 * a_j0 / (a_i0 + a_j0)
    scaled = (1.0, 1.0, 1.0)  # 1/(1 - t)

    def variables(a_i, a_j):
        total = _inv(a_i + a_j)
        c, s = _sqrt(_mul(a_i, total)), _sqrt(_mul(a_j, total))
        root = _sqrt(B0 * _inv(_mul(_mul(a_i, a_j), total)))  # sqrt(B0/B)
        D, K = (table_block(tabs[0], order).shape[0] - 1) // 2, 2 * order + 1
        return _series_weights(c, s, mu * _inv(s), D, K), root

    fixed_i, fixed_j = np.stack([a_i0, zero, zero]), np.stack([a_j0, zero, zero])
    # partner j at T_j (1 - t)
    weights, root = variables(fixed_i, np.stack([a_j0 * k for k in scaled]))
    self_ = _tabulated_series(tabs[0], weights, order)
    source = _tabulated_series(tabs[2], weights, order)
    half = np.array([1.0, 0.5, 0.375])[:, None] * np.ones_like(a_i0)  # (1 - t)^(-1/2)
    self_a = _mul(root[:, :, None], self_)[2]
    source_j = _mul(_mul(root, half)[:, :, None], source)[2]
    # species i at T_i (1 - t), psi_q kept at T_i
    weights, root = variables(np.stack([a_i0 * k for k in scaled]), fixed_j)
    cross = _tabulated_series(tabs[1], weights, order).reshape(3, -1, order, order)
    source = _tabulated_series(tabs[2], weights, order)
    weight = _mul(root, np.array([1.0, -1.0, 0.0])[:, None] * np.ones_like(a_i0))  # (1 - t) sqrt(B0/B)
    C = rescaled_sonine(order, d)
    rotated_cross = np.stack(
        [sum(np.einsum("qr,Prp->Pqp", C[a], cross[m - a]) for a in range(m + 1)) for m in range(3)]
    )
    rotated_source = np.stack([sum(source[m - a] @ C[a].T for a in range(m + 1)) for m in range(3)])
    cross_a = _mul(weight[:, :, None, None], rotated_cross)[2]
    source_i = _mul(weight[:, :, None], rotated_source)[2]
    return self_a.reshape(-1, order, order), cross_a, source_i, source_j


def quadrature_integrals(c, kappa, order, d):
    """The same by the direct quadrature, one pair at a time (the slow reference of the tables)."""
    parts = [pair_integrals(float(ck), float(kk), order, d) for ck, kk in zip(np.ravel(c), np.ravel(kappa))]
    return tuple(np.stack([p[k] for p in parts]) for k in range(3))


def kinetic_viscosities(M, R, n, T, order, d):
    """``eta_i^k`` (eq. 3.14) of the solutions of ``M c = R``: ``N_i,00 c_i0 / ((d - 1)(d + 2))``, shape ``(s, K)``;
    NaN where ``M`` is singular."""
    try:
        c = np.linalg.solve(M, R[..., None])[..., 0]
    except np.linalg.LinAlgError:
        c = np.full(R.shape, np.nan)
        for k in range(M.shape[0]):
            try:
                c[k] = np.linalg.solve(M[k], R[k])
            except np.linalg.LinAlgError:
                pass
    return gram_diagonal(n, T, 1, d) * c[:, ::order].T / ((d - 1) * (d + 2))


def truncated(M, R, s, order, keep) -> tuple[np.ndarray, np.ndarray]:
    """The equations of the first ``keep`` Sonine terms (the basis is nested: a sub-block)."""
    idx = np.array([i * order + p for i in range(s) for p in range(keep)])
    return M[:, idx[:, None], idx[None, :]], R[:, idx]


class Sonine(KineticTheory):
    """Chapman-Enskog solution of the Enskog equation with ``order`` Sonine terms per species."""

    name = "sonine"
    description = "Enskog Chapman-Enskog shear viscosity with N Sonine terms per species (N = 1: GDH), d = 2, 3"
    reference = "GDH (PRE 76, 031303 (2007)) extended to N Sonine terms; docs/theory.md"
    label = "Sonine"
    rank = 3
    dims = (2, 3)
    style = PlotStyle(color="tab:purple", dash="-.")
    parameters = (ORDER, ZEROTH_ORDER)

    def __init__(self, order: int = DEFAULT_ORDER, zeroth_order: int = 0, integrals=None):
        #: Sonine terms per species (:data:`ORDER`)
        self.order: int = ORDER.check(order)
        #: 0: the shared Maxwellian zeroth order; 1: the one with the fourth cumulants to first order
        #: (:data:`ZEROTH_ORDER`, :func:`kinmix_plugins.sonine_hcs.non_gaussian_state`)
        self.zeroth_order: int = ZEROTH_ORDER.check(zeroth_order)
        #: ``integrals(c, kappa, order, d)``: the reduced collision integrals (default: the tables)
        self.integrals = integrals or tabulated_integrals
        #: what :meth:`diagnostics` needs of the last :meth:`evaluate` (:meth:`_keep`)
        self._kept: tuple | None = None

    def __getstate__(self):
        """Pickled without what the last :meth:`evaluate` kept (a weak reference to its state)."""
        return {**self.__dict__, "_kept": None}

    def _solve_all(self, state, orders, a2=None):
        """``eta_i^k`` at each of ``orders`` (shape ``(len(orders), s) + shape``); ``a2`` (shape ``(s,) + shape``):
        the zeroth order's fourth cumulants (``None``: Maxwellians)."""
        mix = state.mixture
        d, s, shape = mix.dim, mix.n_species, tuple(mix.shape)
        size = int(np.prod(shape))
        n, m, sig, T, chi, alpha = flat_inputs(mix, state.chi, state.temperatures)
        zeta = flat_species(s, shape, state.zeta, 0)
        cumulants = None if a2 is None else flat_species(s, shape, a2, 1)
        lam = state.thermostat.zeta_weight()
        top = max(orders)
        out = np.empty((len(orders), s, size))
        for start in range(0, size, BLOCK):
            b = slice(start, start + BLOCK)
            M, R = linear_system(
                n[:, b], m[:, b], sig[:, b], T[:, b], chi[..., b], alpha[..., b], lam * zeta[b], zeta[b], top, d,
                self.integrals, None if cumulants is None else cumulants[:, b],
            )  # fmt: skip
            for o, N in enumerate(orders):
                out[o, :, b] = kinetic_viscosities(*truncated(M, R, s, top, N), n[:, b], T[:, b], N, d)
        return out.reshape((len(orders), s) + shape)

    def evaluate(self, state):
        if self.zeroth_order == 0:
            parts, change = self._solve(state)
            self._keep(state, change, None)
            return parts
        if not state.thermostat.scale_free:
            allowed = f"0 with thermostat {state.thermostat.name!r} (1: the Gaussian family)"
            raise ParameterError("zeroth_order", self.zeroth_order, allowed)
        shifted, moved = cumulant_state(state)
        parts, change = self._solve(shifted, moved.a2)
        self._keep(state, change, moved.a2)
        mix = state.mixture
        reduced = collision_frequency(mix) / mix.number_density  # nu/(n T) at T = 1, eq. (5.1.1)
        eta_k_species = np.asarray(parts.eta_k_species)
        eta_k = eta_k_species.sum(axis=0)
        return TheoryResult(
            theory=self.name,
            eta=reduced * (eta_k + parts.eta_c),
            eta_k=reduced * eta_k,
            eta_c=reduced * parts.eta_c,
            eta_k_species=reduced * eta_k_species,
            temperature_ratio=moved.temperature_ratio,
            zeta=moved.zeta / collision_frequency(mix),
            temperatures=moved.temperatures,
        )

    def _evaluate(self, state, a2=None):
        """The viscosity at ``order`` (a :class:`ShearViscosity`; ``a2``: the zeroth order's fourth cumulants)."""
        return self._solve(state, a2)[0]

    def _solve(self, state, a2=None, warn=True):
        """``(ShearViscosity, change)``: the viscosity at ``order`` and the relative change of ``eta`` from
        order ``N - 1`` to ``N`` (``None`` for ``N = 1``), both from one solve of the order-``N`` system
        (the basis is nested: order ``N - 1`` is its sub-block, :func:`truncated`)."""
        orders = (self.order - 1, self.order) if self.order > 1 else (1,)
        eta = self._solve_all(state, orders, a2)
        eta_i = eta[-1]
        eta_c = collisional_viscosity(state, eta_i, a2)
        total = eta_i.sum(axis=0) + eta_c
        change = None
        if self.order > 1:
            previous = eta[0].sum(axis=0) + collisional_viscosity(state, eta[0], a2)
            with np.errstate(divide="ignore", invalid="ignore"):
                change = np.abs(total / previous - 1)
            if warn:
                _warn_unconverged(change, self.order)
        if warn:
            _warn_unphysical(eta_i.sum(axis=0))
        return ShearViscosity(eta_k_species=eta_i, eta_c=eta_c), change

    def _keep(self, state, change, a2):
        """Keep what :meth:`diagnostics` needs of the last :meth:`evaluate`: the order change and the
        cumulants of the zeroth order, for ``state`` (the same object, by a weak reference) and a copy of
        every input they depend on (:func:`_inputs`)."""
        self._kept = (weakref.ref(state), _inputs(self, state), change, a2)

    def _kept_for(self, state):
        """``(change, a2)`` kept by :meth:`evaluate` for this very ``state`` with unchanged inputs, else ``None``."""
        kept = self._kept
        if kept is None or kept[0]() is not state or not _same_inputs(kept[1], _inputs(self, state)):
            return None
        return kept[2], kept[3]

    def diagnostics(self, state):
        """The relative change of ``eta`` from order ``N - 1`` to ``N`` (above :data:`CONVERGENCE_TOL`
        :meth:`evaluate` warns; with ``zeroth_order = 1`` that of its own zeroth order), and the largest
        ``|a_2,i|`` of the homogeneous state (:func:`kinmix_plugins.sonine_hcs.cumulants`; with
        ``zeroth_order = 1`` those it uses): how far the Maxwellian zeroth order is from it.

        After :meth:`evaluate` of the same ``state`` both come from that evaluation (no second solve);
        otherwise they are solved here, by the same code."""
        uses_cumulants = self.zeroth_order == 1 and state.thermostat.scale_free
        kept = self._kept_for(state)
        if kept is not None:
            change, cumulants = kept
        else:
            cumulants = None
            if uses_cumulants:
                state, moved = cumulant_state(state)
                cumulants = moved.a2
            change = self._solve(state, cumulants, warn=False)[1] if self.order > 1 else None
        a2 = cumulants if uses_cumulants else sonine_hcs.cumulants(state)[0]
        non_gaussian = Diagnostic("max_abs_a2", np.max(np.abs(a2), axis=0), "max |a2_i|", worst="high")
        if change is None:
            return (non_gaussian,)
        return (Diagnostic("order_change", change, "|eta_N/eta_(N-1) - 1|", worst="high"), non_gaussian)


def _inputs(theory, state):
    """Everything the solution of :meth:`Sonine.evaluate` depends on: the theory's settings and the
    state's thermostat (by identity) and arrays (copies)."""
    mix = state.mixture
    arrays = (
        state.temperatures, state.zeta, state.chi,
        mix.densities, mix.masses, mix.diameters, mix.alpha_ij,
    )  # fmt: skip
    settings = (theory.order, theory.zeroth_order, theory.integrals, state.thermostat, state.thermostat.zeta_weight())
    return settings, tuple(np.array(a, dtype=float, copy=True) for a in arrays)


def _same_inputs(a, b) -> bool:
    """Whether two :func:`_inputs` are the same: settings equal, arrays of one shape and bitwise equal."""
    (sa, xa), (sb, xb) = a, b
    return (
        len(sa) == len(sb)
        and all(u is v or u == v for u, v in zip(sa, sb))
        and all(u.shape == v.shape and u.tobytes() == v.tobytes() for u, v in zip(xa, xb))
    )


def cumulant_state(state):
    """``(shifted, moved)``: ``state`` at the temperatures and cooling rate of the homogeneous state with the
    fourth cumulants (``moved``, :func:`kinmix_plugins.sonine_hcs.non_gaussian_state`; Gaussian family)."""
    moved = sonine_hcs.non_gaussian_state(state)
    shifted = attrs.evolve(
        state, temperatures=moved.temperatures, temperature_ratio=moved.temperature_ratio, zeta=moved.zeta
    )
    return shifted, moved


def collisional_viscosity(state, eta_k_species, a2=None):
    """``eta_c`` of eq. (3.15) with the zeroth order ``f_i,M [1 + a_2,i S(x_i^2)]`` to first order in the
    ``a_2,i`` (``None``: GDH's :func:`kinmix_plugins.gdh.eta_c_gdh`).

    The ``eta_j^k`` term keeps its form (it takes the second moment of ``f_i^(0)``, which the cumulants
    leave alone).  The ``f^(0) f^(0)`` term is the mean relative speed ``<|g|>`` of the pair; with
    ``x_i = c G + s g``, ``<S(x_i^2) |g|> = s^4 <L_2^(d/2-1)(g^2) |g|> = -(s^4/8) <|g|>`` (Mehler), so the
    term of the pair ``(i, j)`` gains the factor ``1 - (s_ij^4 a_2,i + c_ij^4 a_2,j)/8`` with
    ``c_ij^2 = (m_i/T_i)/(m_i/T_i + m_j/T_j)`` (one species: ``1 - a_2/16``).
    """
    eta_c = gdh.eta_c_gdh(state, eta_k_species)
    if a2 is None:
        return eta_c
    mix = state.mixture
    n, m, T = mix.densities, mix.masses, state.temperatures
    s = mix.n_species
    terms = gdh.eta_c_terms(
        np.zeros((1, s) + np.shape(eta_k_species)[1:]),
        n[:, None], n[None, :], m[:, None], m[None, :], T[:, None], T[None, :],
        mix.sigma_ij, state.chi, mix.mu_ij, mix.alpha_ij, mix.dim,
    )  # fmt: skip
    wi, wj = m[:, None] / T[:, None], m[None, :] / T[None, :]
    c2 = wi / (wi + wj)
    a2 = np.asarray(a2, float)
    factor = -((1 - c2) ** 2 * a2[:, None] + c2**2 * a2[None, :]) / 8
    return eta_c + gdh.eta_c_prefactor(mix.dim) * (factor * terms).sum(axis=(0, 1))


def _warn_unconverged(change, order):
    bad = int(np.count_nonzero(~(change <= CONVERGENCE_TOL)))
    if bad:
        warnings.warn(
            PointsWarning(
                f"Sonine expansion not converged at {{count}} point(s): eta changes by more than "
                f"{CONVERGENCE_TOL:g} (relative) from order {order - 1} to {order}",
                bad,
            ),
            stacklevel=3,
        )


def _warn_unphysical(eta_k):
    negative = int(np.count_nonzero(eta_k < 0))
    if negative:
        warnings.warn(
            PointsWarning("Sonine eta_k is negative at {count} point(s): the truncation is unphysical there", negative),
            stacklevel=3,
        )
