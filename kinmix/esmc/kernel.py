"""Optimised ESMC kernel for a granular mixture of s >= 2 species in simple shear flow.

The lazy linear frame, the symmetric (Strang) time step, the two-stage acceptance, the thermostat's compiled
step, the Rao-Blackwellised accumulator and the reduced accumulators are described step by step in
``docs/kernel.md``, which numbers the steps this module's comments refer to.  :mod:`kinmix.esmc.reference` is
a plain, eager implementation of exactly the same operations and random draws, used to test this kernel.
All jitted functions take arrays and scalars only and mutate only the arrays of the replica passed in; with
``nogil=True`` several replicas can run in parallel threads.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from llvmlite import binding as llvm_binding
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from kinmix import limits as L
from kinmix.esmc import rao_blackwell, rng, schema, thermostat_step
from kinmix.esmc.rao_blackwell import BETA_2, BETA_3, C_2, C_3, band_correction, expected_shear_transfer
from kinmix.esmc.rng import seed_states, xo_double
from kinmix.esmc.schema import (
    LEGACY_BINARY_COLUMNS,
    columns_of_width,
    columns_without_rb,
    sample_columns,
    species_of_columns,
)

# STATUS_OK, STATUS_BAD_TARGET, STATUS_BAD_FRAME: declared with the thermostat step, which returns them
from kinmix.esmc.thermostat_step import STATUS_BAD_FRAME, STATUS_BAD_TARGET, STATUS_OK, rescaling, rescaling_step
from kinmix.theory.kernel_cache import kernel

#: njit with the on-disk cache keyed also on the modules compiled in (the random stream, the
#: Rao-Blackwellised transfer, the thermostat step and the sample layout)
compiled = functools.partial(kernel, rng, rao_blackwell, thermostat_step, schema)

__all__ = [
    "ACC_TIME",
    "ACC_STEPS",
    "ACC_PK",
    "ACC_PC",
    "ACC_ZETA",
    "ACC_ASTAR",
    "ACC_LOSS",
    "ACC_INT_T",
    "ACC_FOLDS",
    "ACC_HEAD",
    "AccSlots",
    "acc_slots",
    "STATUS_OK",
    "STATUS_BAD_ENERGY",
    "STATUS_BAD_TARGET",
    "STATUS_BAD_FRAME",
    "STATUS_BAD_CANDIDATES",
    "STATUS_NAMES",
    "EXACT_EVERY",
    "MAJORANTS",
    "CLASSES",
    "SAMPLE_COLUMNS",
    "sample_columns",
    "LEGACY_BINARY_COLUMNS",
    "columns_without_rb",
    "species_of_columns",
    "columns_of_width",
    "SAMPLES_DONE",
    "SAMPLES_FULL",
    "SAMPLES_STEP_FAILED",
    "SAMPLES_NON_FINITE",
    "SAMPLES_EXCEEDED",
    "sphere_area",
    "hemisphere_flux",
    "sincos2pi",
    "BLOCK",
    "new_accumulators",
    "run_steps",
    "run_samples",
    "physical_velocities",
    "exact_moments",
    "physical_moments",
    "fold",
    "init_state",
    "species_starts",
    "ReplicaState",
]

# ---------------------------------------------------------------------------
# accumulator slots (one float64 array of length acc_slots(s).size; zero it per chunk)
# tensors are stored row-major as 3x3 (9 slots); for d = 2 only [xx, xy, yx, yy]
# (slots +0, +1, +3, +4) are non-zero. A fixed head, then the per-species and per-pair
# blocks (see AccSlots); pair (i, j) is slot i s + j of a pair block.
# ---------------------------------------------------------------------------
ACC_TIME = 0  #: sum of dt
ACC_STEPS = 1  #: number of completed steps
ACC_PK = 2  #: 9 slots: sum dt * <sum_all m V V^T>_step / (N <T>_step)
ACC_PC = 11  #: 9 slots: sum over accepted collisions J sigma s s^T / (N T_c);
#                        time average P^c/(nT) = acc[ACC_PC:+9] / acc[ACC_TIME]
ACC_ZETA = 20  #: sum loss / ((d/2) N T_c nu(T_c)); time average zeta* = this / time
ACC_ASTAR = 21  #: sum dt * a / nu(T_c)
ACC_LOSS = 22  #: sum of the raw inelastic energy loss (simulation units)
ACC_INT_T = 23  #: sum dt * <T>_step
ACC_FOLDS = 24  #: number of frame folds
ACC_HEAD = 25  #: the slots above; the species and pair blocks follow


@njit(inline="always")
def _slot_ts(s):
    return ACC_HEAD


@njit(inline="always")
def _slot_pk_species(s):
    return ACC_HEAD + s


@njit(inline="always")
def _slot_accepted(s):
    return ACC_HEAD + 10 * s


@njit(inline="always")
def _slot_candidates(s):
    return ACC_HEAD + 10 * s + s * s


@njit(inline="always")
def _slot_exceedances(s):
    return ACC_HEAD + 10 * s + 2 * s * s


@njit(inline="always")
def _slot_pc_rb(s):
    return ACC_HEAD + 10 * s + 3 * s * s


@njit(inline="always")
def _slot_injected(s):
    return ACC_HEAD + 10 * s + 3 * s * s + 1


@njit(inline="always")
def _acc_size(s):
    return ACC_HEAD + 10 * s + 3 * s * s + 1 + s


class AccSlots(NamedTuple):
    """The first slot of each block of the accumulators of ``s`` species (:func:`acc_slots`)."""

    ts: int  #: s slots: sum dt * <T_i>_step / <T>_step
    pk_species: int  #: 9 s slots: sum dt * <sum_{k in i} m V V^T>_step / (N <T>_step), species i at +9 i
    accepted: int  #: s^2 slots: accepted collisions per ordered pair
    candidates: int  #: s^2 slots: candidates per ordered pair
    exceedances: int  #: s^2 slots: majorant exceedances per ordered pair
    pc_rb: int  #: 1 slot: the Rao-Blackwellised ``P^c_xy`` (:mod:`kinmix.esmc.rao_blackwell`), reduced as ``ACC_PC``
    injected: int  #: s slots: the thermostat's energy input to species i, sum dE_i / ((d/2) N T_c nu(T_c))
    size: int  #: the length of the accumulator array


def acc_slots(s: int) -> AccSlots:
    """The accumulator layout for ``s`` species: ``ACC_HEAD`` fixed slots, then the blocks of :class:`AccSlots`."""
    s = int(s)
    return AccSlots(
        _slot_ts(s),
        _slot_pk_species(s),
        _slot_accepted(s),
        _slot_candidates(s),
        _slot_exceedances(s),
        _slot_pc_rb(s),
        _slot_injected(s),
        _acc_size(s),
    )


# status codes returned by run_steps (with the index of the failing step)
STATUS_BAD_ENERGY = 1  #: kinetic energy non-finite or <= 0 (start of step or after collisions)
STATUS_BAD_CANDIDATES = 4  #: candidate count non-finite or absurdly large (>= 1e15)
STATUS_NAMES = {
    STATUS_OK: "ok",
    STATUS_BAD_ENERGY: "non-finite or non-positive kinetic energy",
    STATUS_BAD_TARGET: "non-finite or non-positive thermostat target energy",
    STATUS_BAD_FRAME: "non-finite frame scalar (c or b)",
    STATUS_BAD_CANDIDATES: "non-finite or overflowing candidate count",
}

# the sample table's layout is kinmix.esmc.schema's (one row per sample, the columns named by the width)
SAMPLE_COLUMNS = sample_columns(2)

# why run_samples returned
SAMPLES_DONE = 0  #: the target collisions per particle were reached
SAMPLES_FULL = 1  #: the row buffer is full (call again to go on)
SAMPLES_STEP_FAILED = 2  #: a time step failed: see the run_steps status and step
SAMPLES_NON_FINITE = 3  #: the next row (written, not counted) has a non-finite entry
SAMPLES_EXCEEDED = 4  #: the majorant exceedance limit was passed (the row counted)

EXACT_EVERY = 1 << 20  #: exact moment recomputation period (accepted collisions, per call)
_MAX_CAND = 1e15
BLOCK = 64  #: candidates whose pairs are drawn (and prefetched) together


# opaque pointers from LLVM 15 on: the intrinsic is mangled on the pointer type
_PREFETCH_NAME = "llvm.prefetch.p0" if llvm_binding.llvm_version_info >= (15,) else "llvm.prefetch.p0i8"


@intrinsic
def prefetch(typingctx, arr, i, j):
    """``prefetch(arr, i, j)``: hint the CPU to fetch the cache line of ``arr[i, j]``.

    A non-blocking ``prefetcht0`` (``llvm.prefetch``, read, high locality); no bounds
    check, no effect on program state. For 2-D arrays with integer indices only.
    """
    if not (
        isinstance(arr, types.Array) and arr.ndim == 2 and isinstance(i, types.Integer) and isinstance(j, types.Integer)
    ):
        return None
    sig = types.void(arr, i, j)

    def codegen(context, builder, signature, args):
        aryty, ity, jty = signature.args
        ary = context.make_array(aryty)(context, builder, args[0])
        ii = context.cast(builder, args[1], ity, types.intp)
        jj = context.cast(builder, args[2], jty, types.intp)
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [ii, jj], wraparound=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, _PREFETCH_NAME)
        builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return sig, codegen


_PI_2 = math.pi / 2
# Taylor coefficients of sin and cos; on |theta| <= pi/4 the first omitted terms are
# below 1e-18 relative, so the result is correct to a few ulp.
_S3, _S5, _S7, _S9, _S11, _S13, _S15, _S17 = [(-1) ** k / math.factorial(2 * k + 1) for k in range(1, 9)]
_C2, _C4, _C6, _C8, _C10, _C12, _C14, _C16 = [(-1) ** k / math.factorial(2 * k) for k in range(1, 9)]


@njit(inline="always")
def sincos2pi(u):
    """``(cos(2 pi u), sin(2 pi u))`` for ``u`` in [0, 1), inline and branch-free.

    Exact reduction to a quadrant (``4u - round(4u)`` is exact), then Taylor
    polynomials on ``|theta| <= pi/4``; absolute error below 1e-15 (libm's ``sincos``
    is an out-of-line call that forces the whole register file to be spilled).
    """
    x = 4.0 * u
    q = math.floor(x + 0.5)
    th = (x - q) * _PI_2
    z = th * th
    sp = th + th * z * (_S3 + z * (_S5 + z * (_S7 + z * (_S9 + z * (_S11 + z * (_S13 + z * (_S15 + z * _S17)))))))
    cp = 1.0 + z * (_C2 + z * (_C4 + z * (_C6 + z * (_C8 + z * (_C10 + z * (_C12 + z * (_C14 + z * _C16)))))))
    qi = int(q) & 3
    # quadrants: (cos, sin) = (cp, sp), (-sp, cp), (-cp, -sp), (sp, -cp)
    swap = (qi & 1) == 1
    c0 = sp if swap else cp
    s0 = cp if swap else sp
    sign_c = 1.0 - 2.0 * (((qi + 1) >> 1) & 1)
    sign_s = 1.0 - 2.0 * ((qi >> 1) & 1)
    return sign_c * c0, sign_s * s0


def sphere_area(d: int) -> float:
    """S_d = 2 pi^(d/2) / Gamma(d/2): 2 pi for d = 2, 4 pi for d = 3."""
    return 2.0 * math.pi if d == 2 else 4.0 * math.pi


def hemisphere_flux(d: int) -> float:
    """B_d = integral over the unit sphere of max(0, e.s) = pi^((d-1)/2)/Gamma((d+1)/2).

    2 for d = 2, pi for d = 3.
    """
    return 2.0 if d == 2 else math.pi


def new_accumulators(s: int = 2) -> np.ndarray:
    """A zeroed accumulator array for ``s`` species (float64, length ``acc_slots(s).size``)."""
    return np.zeros(acc_slots(s).size, dtype=np.float64)


def species_starts(counts) -> np.ndarray:
    """The first row of each species in the velocity array: species ``i`` holds rows
    ``[starts[i], starts[i] + counts[i])`` (int64, shape (s,))."""
    counts = np.asarray(counts, dtype=np.int64)
    return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)


def _counts_array(counts) -> np.ndarray:
    """``counts`` as the C-contiguous int64 array the jitted functions take."""
    return np.require(np.asarray(counts, dtype=np.int64).reshape(-1), requirements=("C", "W"))


# ---------------------------------------------------------------------------
# jitted helpers
# ---------------------------------------------------------------------------
@compiled(nogil=True)
def _exact_moments_into(v, masses, counts, out):
    """out[s] = sum_{k in s} m_s v_k v_k^T; species s holds the next counts[s] rows."""
    d = v.shape[1]
    hi = 0
    for s in range(counts.shape[0]):
        lo = hi
        hi = lo + counts[s]
        m = masses[s]
        for p in range(d):
            for q in range(d):
                out[s, p, q] = 0.0
        if d == 3:
            a00 = 0.0
            a01 = 0.0
            a02 = 0.0
            a11 = 0.0
            a12 = 0.0
            a22 = 0.0
            for k in range(lo, hi):
                x = v[k, 0]
                y = v[k, 1]
                z = v[k, 2]
                a00 += x * x
                a01 += x * y
                a02 += x * z
                a11 += y * y
                a12 += y * z
                a22 += z * z
            out[s, 0, 0] = m * a00
            out[s, 0, 1] = m * a01
            out[s, 1, 0] = m * a01
            out[s, 0, 2] = m * a02
            out[s, 2, 0] = m * a02
            out[s, 1, 1] = m * a11
            out[s, 1, 2] = m * a12
            out[s, 2, 1] = m * a12
            out[s, 2, 2] = m * a22
        else:
            a00 = 0.0
            a01 = 0.0
            a11 = 0.0
            for k in range(lo, hi):
                x = v[k, 0]
                y = v[k, 1]
                a00 += x * x
                a01 += x * y
                a11 += y * y
            out[s, 0, 0] = m * a00
            out[s, 0, 1] = m * a01
            out[s, 1, 0] = m * a01
            out[s, 1, 1] = m * a11


@compiled(nogil=True)
def _phys_moments_into(moments, c, b, out):
    """out[s] = c^2 A moments[s] A^T with A = I - b e_x e_y^T."""
    d = moments.shape[1]
    c2 = c * c
    for s in range(moments.shape[0]):
        mxx = moments[s, 0, 0]
        mxy = moments[s, 0, 1]
        myy = moments[s, 1, 1]
        out[s, 0, 0] = c2 * (mxx - 2.0 * b * mxy + b * b * myy)
        pxy = c2 * (mxy - b * myy)
        out[s, 0, 1] = pxy
        out[s, 1, 0] = pxy
        out[s, 1, 1] = c2 * myy
        if d == 3:
            pxz = c2 * (moments[s, 0, 2] - b * moments[s, 1, 2])
            out[s, 0, 2] = pxz
            out[s, 2, 0] = pxz
            pyz = c2 * moments[s, 1, 2]
            out[s, 1, 2] = pyz
            out[s, 2, 1] = pyz
            out[s, 2, 2] = c2 * moments[s, 2, 2]


@compiled(nogil=True)
def _fold_into(v, frame, masses, counts, recenter):
    """v <- physical V (c = 1, b = 0); if ``recenter``, also subtract the
    centre-of-mass velocity sum(m V)/sum(m) from every particle."""
    c = frame[0]
    b = frame[1]
    n, d = v.shape
    px = 0.0
    py = 0.0
    pz = 0.0
    mtot = 0.0
    hi = 0
    for s in range(counts.shape[0]):
        lo = hi
        hi = lo + counts[s]
        mtot += masses[s] * counts[s]
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for k in range(lo, hi):
            vx = v[k, 0]
            vy = v[k, 1]
            nx = c * (vx - b * vy)
            ny = c * vy
            v[k, 0] = nx
            v[k, 1] = ny
            sx += nx
            sy += ny
            if d == 3:
                nz = c * v[k, 2]
                v[k, 2] = nz
                sz += nz
        px += masses[s] * sx
        py += masses[s] * sy
        pz += masses[s] * sz
    frame[0] = 1.0
    frame[1] = 0.0
    if recenter:
        ux = px / mtot
        uy = py / mtot
        uz = pz / mtot
        for k in range(n):
            v[k, 0] -= ux
            v[k, 1] -= uy
            if d == 3:
                v[k, 2] -= uz


# ---------------------------------------------------------------------------
# the parts of step 3 (docs/kernel.md, 3a-3f) that both majorants share: each formula stands
# here once and is inlined into _collide_pair and _collide_pair_classes, so there is no call
# and the floating-point operations are those written out in either
# ---------------------------------------------------------------------------
_ZERO6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  #: six zero sums (the xx, xy, xz, yy, yz, zz of a symmetric tensor)


@njit(inline="always")
def _pair_factors(c, a, sig, m_i, m_j, alpha, bd, three):
    """The constants of step 3 for ordered pair (i, j).

    ``(1/c, jfac, jfac/m_i, jfac/m_j, lossfac, a sigma, a sigma/2, B_d^2, C_d, beta_d)``: the
    impulse ``J = jfac g.s`` with ``jfac = m_ij (1 + alpha_ij)`` (step 3e), the inelastic loss
    ``lossfac (g.s)^2`` with ``lossfac = m_ij (1 - alpha_ij^2) / 2`` (errata item 7), ``a sigma_ij``
    of ``g.s = w.s - a sigma_ij s_x s_y`` and the Rao-Blackwell constants of
    :func:`kinmix.esmc.rao_blackwell.expected_shear_transfer` (step 3f); ``m_ij`` the reduced mass.
    """
    m_red = m_i * m_j / (m_i + m_j)
    jfac = m_red * (1.0 + alpha)
    lossfac = 0.5 * m_red * (1.0 - alpha * alpha)
    c_d = C_3 if three else C_2
    beta_d = BETA_3 if three else BETA_2
    return 1.0 / c, jfac, jfac / m_i, jfac / m_j, lossfac, a * sig, a * sig * 0.5, bd * bd, c_d, beta_d


@njit(inline="always")
def _partner_rows(same, start_i, n_i, start_j, n_j):
    """``(first row, count)`` of the partners ``l`` of a ``k`` of species i (step 3a): species j,
    or for ``i == j`` the ``N_i - 1`` other rows of species i."""
    if same:
        return start_i, n_i - 1
    return start_j, n_j


@njit(inline="always")
def _draw_partner(sl, nl, u, same, k):
    """The partner ``l = sl + int(u nl)`` of ``k`` (step 3a), ``l += 1 if l >= k`` for ``i == j``."""
    l = sl + int(u * nl)
    if same and l >= k:
        l += 1
    return l


@njit(inline="always")
def _prefetch_rows(v, k, l, last):
    """Prefetch the rows of ``k`` and ``l`` (their first and last component)."""
    prefetch(v, k, 0)  # type: ignore[call-arg]  # a numba intrinsic: its typing context is implicit
    prefetch(v, k, last)
    prefetch(v, l, 0)
    prefetch(v, l, last)


@njit(inline="always")
def _relative_velocity(v, k, l, c, b, three):
    """``(w_x, w_y, w_z, |w|^2)`` of ``w = V_k - V_l = c (I - b E)(v_k - v_l)`` (step 3b; lazy frame)."""
    okx = v[k, 0]
    oky = v[k, 1]
    olx = v[l, 0]
    oly = v[l, 1]
    if three:
        okz = v[k, 2]
        olz = v[l, 2]
    else:
        okz = 0.0
        olz = 0.0
    dy = oky - oly
    wx = c * ((okx - olx) - b * dy)
    wy = c * dy
    wz = c * (okz - olz)
    return wx, wy, wz, wx * wx + wy * wy + wz * wz


@njit(inline="always")
def _passes_stage1(u, wmaj, shear, bd2, wsq):
    """Stage 1 (step 3c), ``u W_maj < W = B_d |w| + shear``, in squared form (no square root):
    ``thr < 0`` or ``thr^2 < B_d^2 |w|^2`` with ``thr = u W_maj - shear`` (``shear = S_d a sigma / 2``)."""
    thr = u * wmaj - shear
    return not ((thr >= 0.0) & (thr * thr >= bd2 * wsq))


@njit(inline="always")
def _hemisphere(wsq, u, bd, shear):
    """``(|w|, hemi)``: stage 2 proposes ``s`` from the cosine-weighted hemisphere around ``w_hat``
    iff ``|w| > 0`` and ``u W < B_d |w|`` (step 3d), else uniformly on the sphere."""
    wn = math.sqrt(wsq)
    W = bd * wn + shear
    return wn, (wn > 0.0) & (u * W < bd * wn)


@njit(inline="always")
def _sphere_point(u1, u2):
    """A uniform unit vector ``e`` of R^3 (step 3d): ``e_z = 2 u1 - 1``, azimuth ``2 pi u2``."""
    ez = 2.0 * u1 - 1.0
    cphi, sphi = sincos2pi(u2)
    r = math.sqrt(max(0.0, 1.0 - ez * ez))
    return r * cphi, r * sphi, ez


@njit(inline="always")
def _turn(hx, hy, u):
    """``(h_x, h_y)`` turned by ``psi`` with ``sin psi = 2u - 1``, ``cos psi = sqrt(1 - sin^2 psi)``:
    the d = 2 hemisphere direction around ``h = w_hat`` (step 3d)."""
    sp = 2.0 * u - 1.0
    cp = math.sqrt(max(0.0, 1.0 - sp * sp))
    return cp * hx - sp * hy, sp * hx + cp * hy


@njit(inline="always")
def _stage2(wx, wy, wz, sx, sy, sz, u, a_sig, half_as):
    """Stage 2's acceptance at the proposed ``s`` (step 3d): ``(g.s, accepted, band)`` with
    ``g.s = w.s - a sigma s_x s_y``, accepted iff ``g.s > 0`` and ``u (max(0, w.s) + a sigma/2) < g.s``,
    and the Rao-Blackwellised band correction at ``s`` (step 3f)."""
    ws = wx * sx + wy * sy + wz * sz
    gs = ws - a_sig * sx * sy
    ok = (gs > 0.0) & (u * (max(0.0, ws) + half_as) < gs)
    return gs, ok, band_correction(sx, sy, ws, gs, half_as)


@njit(inline="always")
def _kick(v, r, t, qx, sy, sz, three, m):
    """``v_r += t (q_x, s_y, s_z)`` for stored row ``r`` (one side of :func:`_collide`); returns the
    6-tuple ``m`` (xx, xy, xz, yy, yz, zz) with the change of ``v_r v_r^T`` added (z entries: d = 3 only)."""
    # the z component first, so that the row's last use is not inside a branch (there the
    # inlined reference count of ``v`` would not be pruned: an atomic pair per collision)
    if three:
        oz = v[r, 2]
        nz = oz + t * sz
        v[r, 2] = nz
    else:
        oz = nz = 0.0
    ox = v[r, 0]
    oy = v[r, 1]
    nx = ox + t * qx
    ny = oy + t * sy
    v[r, 0] = nx
    v[r, 1] = ny
    mxx, mxy, mxz, myy, myz, mzz = m
    mxx += nx * nx - ox * ox
    mxy += nx * ny - ox * oy
    myy += ny * ny - oy * oy
    if three:
        mxz += nx * nz - ox * oz
        myz += ny * nz - oy * oz
        mzz += nz * nz - oz * oz
    return mxx, mxy, mxz, myy, myz, mzz


@njit(inline="always")
def _collide(v, k, l, sx, sy, sz, gs, fk, fl, inv_c, b, jfac, sig, lossfac, three, km, lm, pm, loss):
    """Apply the accepted collision of ``k`` and ``l`` along ``s`` (step 3e) and add to its sums.

    ``V_k -= (J/m_i) s``, ``V_l += (J/m_j) s`` with ``J = jfac g.s``, in stored velocities
    ``v += (1/c)(I + b E) dV`` (``(I + b E) s = (s_x + b s_y, s_y, s_z)``; ``okx + (-t) q`` is
    ``okx - t q`` exactly); returns the sums ``km``, ``lm`` of the changes of ``v v^T`` of ``k`` and
    of ``l`` (:func:`_kick`), ``pm`` of the collisional transfer ``J sigma s s^T`` (eq. 5.9, 6-tuple
    xx, xy, xz, yy, yz, zz) and ``loss`` of the inelastic loss ``lossfac (g.s)^2``, each with this
    collision added.
    """
    tk = fk * gs * inv_c
    tl = fl * gs * inv_c
    qx = sx + b * sy
    km = _kick(v, k, -tk, qx, sy, sz, three, km)
    lm = _kick(v, l, tl, qx, sy, sz, three, lm)
    pxx, pxy, pxz, pyy, pyz, pzz = pm
    J = jfac * gs
    js = J * sig
    pxx += js * sx * sx
    pxy += js * sx * sy
    pxz += js * sx * sz
    pyy += js * sy * sy
    pyz += js * sy * sz
    pzz += js * sz * sz
    return km, lm, (pxx, pxy, pxz, pyy, pyz, pzz), loss + lossfac * gs * gs


@njit(inline="always")
def _add_moments(moments, s, m_s, sums, three):
    """``moments[s] += m_s sum(changes of v v^T)`` from the 6-tuple ``sums`` of :func:`_kick`."""
    xx, xy, xz, yy, yz, zz = sums
    # (the z block first: see _kick)
    if three:
        moments[s, 0, 2] += m_s * xz
        moments[s, 2, 0] += m_s * xz
        moments[s, 1, 2] += m_s * yz
        moments[s, 2, 1] += m_s * yz
        moments[s, 2, 2] += m_s * zz
    moments[s, 0, 0] += m_s * xx
    moments[s, 0, 1] += m_s * xy
    moments[s, 1, 0] += m_s * xy
    moments[s, 1, 1] += m_s * yy


@njit(inline="always")
def _close_stage(rng, s0, s1, s2, s3, moments, pc, i, j, m_i, m_j, km, lm, pm, jfac, sig, rb, three):
    """The end of a pair's step 3: store the generator's state, add the sums of :func:`_collide` to
    the moments of species i and j (times their masses; for ``i == j`` every slot gets i's addition
    first, as written out in order) and to ``pc`` (9 slots, ``J sigma s s^T``), and the
    Rao-Blackwellised ``jfac sigma rb`` to ``pc[9]`` (step 3f)."""
    rng[0] = s0
    rng[1] = s1
    rng[2] = s2
    rng[3] = s3
    _add_moments(moments, i, m_i, km, three)
    _add_moments(moments, j, m_j, lm, three)
    pxx, pxy, pxz, pyy, pyz, pzz = pm
    pc[0] += pxx
    pc[1] += pxy
    pc[2] += pxz
    pc[3] += pxy
    pc[4] += pyy
    pc[5] += pyz
    pc[6] += pxz
    pc[7] += pyz
    pc[8] += pzz
    pc[9] += jfac * sig * rb


@compiled(nogil=True)
def _collide_pair(
    v,
    c,
    b,
    moments,
    kappa,
    rng,
    pc,
    kbuf,
    lbuf,
    ubuf,
    wbuf,
    sbuf,
    dbuf,
    tbuf,
    rbuf,
    seen,
    i,
    j,
    start_i,
    n_i,
    start_j,
    n_j,
    ncand,
    wmax,
    u_ij,
    a,
    sig,
    m_i,
    m_j,
    alpha,
    bd,
    shear,
):
    """Process ``ncand`` candidates of ordered pair (i, j) (step 3 of the docstring).

    Candidates come in blocks of ``BLOCK``: for each candidate of the block, its pair
    (k, l) and its stage-1 uniform are drawn first (and the rows of k and l are
    prefetched, so that the block's random gathers overlap in memory). The block is
    then processed in sub-blocks, each in three passes that give exactly what
    processing the candidates one after the other would:

    1. for each candidate in order: ``w``, the majorant check and stage 1, without a
       branch on its outcome; the candidates that pass are listed with their ``w``.
       Each candidate also notes the last earlier candidate of the sub-block that
       shares its k or its l (``seen``, one bit per particle, set for the particles
       of the sub-block, says when to look; it is all zero again after each
       sub-block). A candidate that may exceed the majorant ends the sub-block unless
       it is its first (then the majorant is updated at once, as in order).
    2. the stage-2 uniforms of all passing candidates, in order (4 each for d = 3,
       3 for d = 2: a fixed number), then stage 2 for each of them, without branches
       (the loop is vectorised).
    3. in order, the accepted collisions are applied. A candidate whose k or l was
       changed by an earlier accepted collision of the sub-block saw a stale ``w`` in
       passes 1 and 2: the sub-block ends just before it (the generator is set back
       to after the draws of the passing candidates before it) and the next sub-block
       starts there with the current velocities.

    The operations on each candidate are those of the one-by-one order, so the result
    is bitwise the same. Scratch: ``kbuf``, ``lbuf`` (int64, BLOCK), ``ubuf``
    (float64, BLOCK), ``wbuf`` (float64, (4, BLOCK)), ``sbuf`` (float64, (5, BLOCK)),
    ``dbuf`` (float64, (4, BLOCK)), ``tbuf`` (int64, (5, BLOCK)), ``rbuf`` (float64,
    (5, BLOCK)); ``seen`` (uint8, ceil(N/8), all zero).

    Beside the chain, without a draw of its own, each candidate adds its expected
    collisional shear transfer (:mod:`kinmix.esmc.rao_blackwell`): the closed form over
    ``W_max`` for every candidate before the sub-block's end (from ``w`` and ``1/W_max``
    noted in ``rbuf`` by pass 1) and the band correction for each that passed stage 1 (``sbuf[5]``).

    Returns ``(accepted, exceedances, loss)``; mutates ``v``, ``moments``,
    ``kappa[i, j]``, ``rng`` and adds to ``pc`` (9 slots, sum J sigma s s^T; slot 9,
    the Rao-Blackwellised sum of J sigma s_x s_y).
    """
    d = v.shape[1]
    three = d == 3
    last = d - 1
    ndraw = 4 if three else 3
    inv_c, jfac, fk, fl, lossfac, a_sig, half_as, bd2, c_d, beta_d = _pair_factors(
        c, a, sig, m_i, m_j, alpha, bd, three
    )
    bd_u = bd * u_ij
    em2 = (wmax - shear) * (wmax - shear)
    inv_wmax = 1.0 / wmax
    rb = 0.0
    same = i == j
    sl, nl = _partner_rows(same, start_i, n_i, start_j, n_j)
    s0, s1, s2, s3 = rng[0], rng[1], rng[2], rng[3]
    accepted = 0
    exceed = 0
    loss = 0.0
    # the sums of _collide: the moment changes of species i (particles k) and of species j
    # (particles l), the collisional transfer J sigma s s^T
    km = _ZERO6
    lm = _ZERO6
    pm = _ZERO6
    done = 0
    while done < ncand:
        nb = min(BLOCK, ncand - done)
        done += nb
        # phase A: draw the pairs of the block, prefetch their rows
        for t in range(nb):
            u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
            k = start_i + int(u * n_i)
            u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
            l = _draw_partner(sl, nl, u, same, k)
            u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
            kbuf[t] = k
            lbuf[t] = l
            ubuf[t] = u
            _prefetch_rows(v, k, l, last)
        # phase B: sub-blocks [start, end)
        start = 0
        while start < nb:
            end = nb
            # pass 1: w, majorant check, stage 1; list the passing candidates (m) and
            # those whose k or l met a passing candidate before (mx)
            m = 0
            mx = 0
            marked = start
            for t in range(start, nb):
                k = kbuf[t]
                l = lbuf[t]
                # the last earlier candidate of the sub-block with k or l (rare: looked up
                # only when the particle's bit in ``seen`` is set)
                pk = -1
                pl = -1
                if (seen[k >> 3] >> (k & 7)) & 1:
                    for q in range(t - 1, start - 1, -1):
                        if kbuf[q] == k or lbuf[q] == k:
                            pk = q
                            break
                if (seen[l >> 3] >> (l & 7)) & 1:
                    for q in range(t - 1, start - 1, -1):
                        if kbuf[q] == l or lbuf[q] == l:
                            pl = q
                            break
                wx, wy, wz, wsq = _relative_velocity(v, k, l, c, b, three)
                # majorant check and stage 1 in squared form (no square root for the
                # candidates that are rejected): W = B_d |w| + shear > W_max iff
                # B_d^2 |w|^2 > (W_max - shear)^2, and stage 1 as _passes_stage1 says
                # (identical decisions up to rounding at the boundary)
                if bd2 * wsq > em2:
                    if t > start:
                        end = t
                        break
                    wn = math.sqrt(wsq)
                    W = bd * wn + shear
                    if W > wmax:
                        exceed += 1
                        kappa[i, j] = (W - shear) / bd_u
                        wmax = W
                        em2 = (wmax - shear) * (wmax - shear)
                        inv_wmax = 1.0 / wmax
                seen[k >> 3] |= np.uint8(1 << (k & 7))
                seen[l >> 3] |= np.uint8(1 << (l & 7))
                marked = t + 1
                passed = _passes_stage1(ubuf[t], wmax, shear, bd2, wsq)
                rbuf[0, t] = wx
                rbuf[1, t] = wy
                rbuf[2, t] = wsq
                rbuf[3, t] = inv_wmax
                tbuf[4, t] = 1 if passed else 0
                tbuf[2, t] = pk
                tbuf[3, t] = pl
                met = False
                if pk >= 0:
                    met = tbuf[4, pk] != 0
                if pl >= 0:
                    met = met or tbuf[4, pl] != 0
                tbuf[1, mx] = t
                mx += 1 if met else 0
                tbuf[0, m] = t
                wbuf[0, m] = wx
                wbuf[1, m] = wy
                wbuf[2, m] = wz
                wbuf[3, m] = wsq
                m += 1 if passed else 0
            # pass 2: the stage-2 uniforms of the passing candidates, then stage 2:
            # sigma_hat with density ~ max(0, w.s) + a sigma / 2 and the acceptance
            r0 = s0
            r1 = s1
            r2 = s2
            r3 = s3
            for p in range(m):
                for q in range(ndraw):
                    u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
                    dbuf[q, p] = u
            for p in range(m):
                wx = wbuf[0, p]
                wy = wbuf[1, p]
                wz = wbuf[2, p]
                wn, hemi = _hemisphere(wbuf[3, p], dbuf[0, p], bd, shear)
                if three:
                    ex, ey, ez = _sphere_point(dbuf[1, p], dbuf[2, p])
                    # normalize(w_hat + e) = normalize(w + |w| e); e = -w_hat
                    # (probability zero): s = w_hat
                    hx = wx + wn * ex
                    hy = wy + wn * ey
                    hz = wz + wn * ez
                    ns = math.sqrt(hx * hx + hy * hy + hz * hz)
                    pos = ns > 0.0
                    inv_ns = 1.0 / (ns if pos else (wn if wn > 0.0 else 1.0))
                    hx = (hx if pos else wx) * inv_ns
                    hy = (hy if pos else wy) * inv_ns
                    hz = (hz if pos else wz) * inv_ns
                    sx = hx if hemi else ex
                    sy = hy if hemi else ey
                    sz = hz if hemi else ez
                else:
                    u = dbuf[1, p]
                    inv_wn = 1.0 / (wn if wn > 0.0 else 1.0)
                    tx, ty = _turn(wx * inv_wn, wy * inv_wn, u)
                    ux, uy = sincos2pi(u)
                    sx = tx if hemi else ux
                    sy = ty if hemi else uy
                    sz = 0.0
                gs, ok, band = _stage2(wx, wy, wz, sx, sy, sz, dbuf[ndraw - 1, p], a_sig, half_as)
                sbuf[0, p] = sx
                sbuf[1, p] = sy
                sbuf[2, p] = sz
                sbuf[3, p] = gs
                sbuf[4, p] = 1.0 if ok else 0.0
                sbuf[5, p] = band
            # pass 3: apply the accepted collisions in order, up to the first candidate
            # whose k or l an earlier accepted collision of the sub-block changed
            xi = 0
            kept = 0
            for p in range(m):
                t = tbuf[0, p]
                while xi < mx and tbuf[1, xi] <= t:
                    tx = tbuf[1, xi]
                    xi += 1
                    pk = tbuf[2, tx]
                    pl = tbuf[3, tx]
                    if (pk >= 0 and tbuf[4, pk] == 3) or (pl >= 0 and tbuf[4, pl] == 3):
                        end = tx
                        break
                if t >= end:
                    break
                kept += 1
                rb += sbuf[5, p]
                if sbuf[4, p] == 0.0:
                    continue
                tbuf[4, t] = 3
                accepted += 1
                km, lm, pm, loss = _collide(
                    v, kbuf[t], lbuf[t], sbuf[0, p], sbuf[1, p], sbuf[2, p], sbuf[3, p],
                    fk, fl, inv_c, b, jfac, sig, lossfac, three, km, lm, pm, loss,
                )  # fmt: skip
            while xi < mx:
                tx = tbuf[1, xi]
                xi += 1
                if tx >= end:
                    break
                pk = tbuf[2, tx]
                pl = tbuf[3, tx]
                if (pk >= 0 and tbuf[4, pk] == 3) or (pl >= 0 and tbuf[4, pl] == 3):
                    end = tx
                    break
            # the expected transfer of the sub-block's candidates (a vectorised pass)
            for t in range(start, end):
                rbuf[4, t] = rbuf[3, t] * expected_shear_transfer(
                    rbuf[0, t], rbuf[1, t], rbuf[2, t], a_sig, c_d, beta_d
                )
            for t in range(start, end):
                rb += rbuf[4, t]
            for t in range(start, marked):
                seen[kbuf[t] >> 3] = 0
                seen[lbuf[t] >> 3] = 0
            if kept < m:
                # set the generator back to just after the kept candidates' draws
                s0 = r0
                s1 = r1
                s2 = r2
                s3 = r3
                for _ in range(kept * ndraw):
                    u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
            start = end
    _close_stage(rng, s0, s1, s2, s3, moments, pc, i, j, m_i, m_j, km, lm, pm, jfac, sig, rb, three)
    return accepted, exceed, loss


# ---------------------------------------------------------------------------
# the speed-class majorant (majorant = "classes"; docs/kernel.md, "Speed-class majorant")
# ---------------------------------------------------------------------------
MAJORANTS = L.MAJORANTS  #: the collision majorants of the run setting ``majorant``
MAJORANT_PAIR = 0  #: the kernel's code of ``"pair"``
MAJORANT_CLASSES = 1  #: ``"classes"``
MAJORANT_CLASSES_REBUILD = 2  #: ``"classes"`` with a thermostat that may change ``v``: rebuilt every step
CLASSES = 16  #: speed classes per species
AHEAD = 8  #: candidates whose uniforms are drawn, and rows prefetched, in advance
CLASS_LOW = 0.25  #: the upper edge of the slowest class, in units of the species' rms stored speed
CLASS_HIGH = 3.0  #: the lower edge of the fastest class (its bound: the largest speed in it)
#: relative margin on the class bound (covers the rounding of |w| and of the speeds)
_BOUND_MARGIN = 1e-9


@compiled(nogil=True)
def _build_classes(v, moments, masses, counts, perm, pos, cls, off, edge, edge2):
    """Sort every species' particles into ``CLASSES`` classes of stored speed ``|v_k|``.

    Class ``A < K-1`` of species ``s`` holds the speeds in ``(e_{A-1}, e_A]`` (class 0:
    ``[0, e_0]``), with geometric edges from ``CLASS_LOW`` to ``CLASS_HIGH`` times the rms
    stored speed of ``s``; the fastest class holds the rest and its bound ``edge[s, K-1]``
    is the largest speed in it (at least ``e_{K-2}``). Class ``A`` of ``s`` lists its
    ``off[s, A]`` rows in ``perm[off[s, K+A] :]``, a region of ``counts[s]`` places of its
    own (``perm``: int32, ``K N``), so that a particle changes class in O(1); ``pos[k]`` is
    the place of row ``k`` in its class's list and ``cls[k]`` (int8) its class. ``edge2``
    holds the squared edges (inf for the last). O(N).
    """
    d = v.shape[1]
    K = edge.shape[1]
    ratio = (CLASS_HIGH / CLASS_LOW) ** (1.0 / (K - 2))
    inv_lr2 = 1.0 / (2.0 * math.log(ratio))
    lo = 0
    for s in range(counts.shape[0]):
        n_s = counts[s]
        tr = 0.0
        for p in range(d):
            tr += moments[s, p, p]
        ms = masses[s] * n_s
        vrms = math.sqrt(tr / ms) if ms > 0.0 and tr > 0.0 else 1.0
        e = CLASS_LOW * vrms
        for A in range(K - 1):
            edge[s, A] = e
            edge2[s, A] = e * e
            e *= ratio
        edge2[s, K - 1] = np.inf
        top = edge[s, K - 2]
        inv_e02 = 1.0 / edge2[s, 0]
        for A in range(K):
            off[s, A] = 0
            off[s, K + A] = K * lo + A * n_s
        for k in range(lo, lo + n_s):
            q = v[k, 0] * v[k, 0] + v[k, 1] * v[k, 1]
            if d == 3:
                q += v[k, 2] * v[k, 2]
            # a first guess from the logarithm, then exact against the edges
            A = 0
            if q > edge2[s, 0]:
                A = min(K - 1, max(0, int(math.log(q * inv_e02) * inv_lr2)))
            while A < K - 1 and q > edge2[s, A]:
                A += 1
            while A > 0 and q <= edge2[s, A - 1]:
                A -= 1
            cls[k] = A
            perm[off[s, K + A] + off[s, A]] = k
            pos[k] = off[s, A]
            off[s, A] += 1
            if A == K - 1:
                top = max(top, math.sqrt(q))
        edge[s, K - 1] = top
        lo += n_s


@compiled(nogil=True)
def _class_weights(cum, i, j, same, n_i, nl, off, edge, beta, shear):
    """The cumulative weights of the candidate draws of ordered pair (i, j); returns their sum ``Z``.

    ``Z = sum_{k, l} W_kl`` over the candidate pairs with ``W_kl = beta (e_k + e_l) + shear``
    (``e_k`` the bound of ``k``'s class), written as a mixture: entry ``A < K``: ``k`` from
    class ``A`` of ``i`` (weight ``beta n_A e_A nl``, ``l`` uniform), entry ``K + B``: ``l``
    from class ``B`` of ``j`` (``beta n_i n_B e_B``, ``k`` uniform; for ``i == j`` folded into
    the first ``K``, twice their weight), entry ``2K``: both uniform (``shear n_i nl``).
    """
    K = edge.shape[1]
    tot = 0.0
    f = 2.0 if same else 1.0
    for A in range(K):
        tot += f * beta * off[i, A] * edge[i, A] * nl
        cum[A] = tot
    for B in range(K):
        if not same:
            tot += beta * n_i * off[j, B] * edge[j, B]
        cum[K + B] = tot
    tot += shear * n_i * nl
    cum[2 * K] = tot
    return tot


@compiled(nogil=True)
def _collide_pair_classes(
    v,
    c,
    b,
    moments,
    rng,
    pc,
    perm,
    pos,
    cls,
    off,
    edge,
    edge2,
    cum,
    ring,
    i,
    j,
    start_i,
    n_i,
    start_j,
    n_j,
    budget,
    Z,
    beta,
    a,
    sig,
    m_i,
    m_j,
    alpha,
    bd,
    shear,
):
    """Step 3 of ordered pair (i, j) with the speed-class majorant (docs/kernel.md).

    A candidate ``(k, l)`` is drawn with probability ``W_kl / Z`` (:func:`_class_weights`)
    and accepted with ``max(0, g.s) / W_kl``: stage 1 ``u W_kl < W``, stage 2 as in
    :func:`_collide_pair`. Its accepted rate is the pair kernel's, ``max(0, g.s) / Z`` per
    candidate, and ``W_kl >= B_d |w| + shear`` always (``beta`` holds the frame's norm),
    so there is nothing to exceed (an exceedance is still counted). The candidates are
    counted against the stage's duration: ``budget`` (``coef Z + remainder``, with ``Z``
    and ``cum`` from :func:`_class_weights`) candidates, and whenever an accepted collision
    moves a particle to another class ``Z`` changes and the remaining budget is rescaled
    by ``Z'/Z`` (the same remaining time). One candidate at a time. Returns
    ``(accepted, candidates, exceedances, loss, remainder)``.
    """
    d = v.shape[1]
    three = d == 3
    last = d - 1
    K = edge.shape[1]
    inv_c, jfac, fk, fl, lossfac, a_sig, half_as, bd2, c_d, beta_d = _pair_factors(
        c, a, sig, m_i, m_j, alpha, bd, three
    )
    same = i == j
    sl, nl = _partner_rows(same, start_i, n_i, start_j, n_j)
    s0, s1, s2, s3 = rng[0], rng[1], rng[2], rng[3]
    accepted = 0
    ncand = 0
    exceed = 0
    loss = 0.0
    rb = 0.0
    # the sums of _collide (as in _collide_pair)
    km = _ZERO6
    lm = _ZERO6
    pm = _ZERO6
    # the weight of one particle per unit bound in the entries of k's and of l's classes
    wk = (2.0 if same else 1.0) * beta * nl
    wl = wk if same else beta * n_i
    # the uniforms of the next AHEAD candidates are drawn in advance (a ring), and their rows,
    # mapped through the classes as they are now, prefetched; each candidate maps its own
    # uniforms again through the classes as they are when it is processed (the uniforms are
    # independent of the chain, so this is an exact draw whatever changed in between)
    for t in range(AHEAD):
        for q in range(4):
            u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
            ring[q, t] = u
    slot = 0
    while budget >= 1.0:
        budget -= 1.0
        ncand += 1
        us = ring[0, slot]
        um = ring[1, slot]
        uo = ring[2, slot]
        u1 = ring[3, slot]
        for q in range(4):
            u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
            ring[q, slot] = u
        # the candidate AHEAD on: its rows now, prefetched
        x = ring[0, slot] * Z
        t = 0
        for q in range(2 * K):
            t += 1 if cum[q] <= x else 0
        if t < K:
            pk_ = perm[off[i, K + t] + min(int(ring[1, slot] * off[i, t]), max(off[i, t] - 1, 0))]
            pl_ = sl + int(ring[2, slot] * nl)
        elif t < 2 * K:
            pl_ = perm[off[j, t] + min(int(ring[1, slot] * off[j, t - K]), max(off[j, t - K] - 1, 0))]
            pk_ = start_i + int(ring[2, slot] * n_i)
        else:
            pk_ = start_i + int(ring[1, slot] * n_i)
            pl_ = sl + int(ring[2, slot] * nl)
        _prefetch_rows(v, pk_, pl_, last)
        slot = slot + 1 if slot + 1 < AHEAD else 0
        # this candidate: which entry of the mixture, then the particles (an entry of an empty
        # class, whose weight is zero up to the rounding of the updates, is drawn again)
        while True:
            x = us * Z
            t = 0
            for q in range(2 * K):
                t += 1 if cum[q] <= x else 0
            if t == 2 * K:
                break
            if t < K:
                if off[i, t] > 0:
                    break
            elif off[j, t - K] > 0:
                break
            us, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        if t < K:
            k = perm[off[i, K + t] + min(int(um * off[i, t]), off[i, t] - 1)]
            l = _draw_partner(sl, nl, uo, same, k)
        elif t < 2 * K:
            B = t - K
            l = perm[off[j, K + B] + min(int(um * off[j, B]), off[j, B] - 1)]
            k = start_i + int(uo * n_i)
        else:
            k = start_i + int(um * n_i)
            l = _draw_partner(sl, nl, uo, same, k)
        wx, wy, wz, wsq = _relative_velocity(v, k, l, c, b, three)
        wkl = beta * (edge[i, cls[k]] + edge[j, cls[l]]) + shear
        if bd2 * wsq > (wkl - shear) * (wkl - shear):
            exceed += 1
        # (f) the expected transfer of every candidate, over its own majorant
        rb += expected_shear_transfer(wx, wy, wsq, a_sig, c_d, beta_d) / wkl
        if not _passes_stage1(u1, wkl, shear, bd2, wsq):
            continue
        # stage 2 (as _collide_pair's pass 2)
        u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        d0 = u
        u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        d1 = u
        u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        d2 = u
        if three:
            u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
            dlast = u
        else:
            dlast = d2
        wn, hemi = _hemisphere(wsq, d0, bd, shear)
        if three:
            ex, ey, ez = _sphere_point(d1, d2)
            if hemi:
                hx = wx + wn * ex
                hy = wy + wn * ey
                hz = wz + wn * ez
                ns_ = math.sqrt(hx * hx + hy * hy + hz * hz)
                if ns_ > 0.0:
                    sx = hx / ns_
                    sy = hy / ns_
                    sz = hz / ns_
                else:
                    sx = wx / wn
                    sy = wy / wn
                    sz = wz / wn
            else:
                sx = ex
                sy = ey
                sz = ez
        else:
            if hemi:
                sx, sy = _turn(wx / wn, wy / wn, d1)
            else:
                sx, sy = sincos2pi(d1)
            sz = 0.0
        gs, ok, band = _stage2(wx, wy, wz, sx, sy, sz, dlast, a_sig, half_as)
        rb += band
        if not ok:
            continue
        # accepted (e)
        accepted += 1
        km, lm, pm, loss = _collide(
            v, k, l, sx, sy, sz, gs, fk, fl, inv_c, b, jfac, sig, lossfac, three, km, lm, pm, loss
        )
        # the classes of k and l (written out here: a call that takes arrays costs their
        # reference counts at every collision); a changed Z rescales what is left of the stage
        for side in range(2):
            r = k if side == 0 else l
            sp_ = i if side == 0 else j
            first = 0 if (side == 0 or same) else K
            w = wk if side == 0 else wl
            q = v[r, 0] * v[r, 0] + v[r, 1] * v[r, 1]
            if three:
                q += v[r, 2] * v[r, 2]
            A = np.int64(cls[r])
            B = 0
            for C in range(K - 1):  # branch-free: the number of edges below the speed
                B += 1 if q > edge2[sp_, C] else 0
            if B != A:
                # the last of class A takes r's place; r goes at the end of class B
                p = pos[r]
                n_a = off[sp_, A] - 1
                last = perm[off[sp_, K + A] + n_a]
                perm[off[sp_, K + A] + p] = last
                pos[last] = p
                off[sp_, A] = n_a
                n_b = off[sp_, B]
                perm[off[sp_, K + B] + n_b] = r
                pos[r] = n_b
                off[sp_, B] = n_b + 1
                cls[r] = B
            rise = 0.0
            if B == K - 1:
                spd = math.sqrt(q)
                if spd > edge[sp_, K - 1]:
                    # the fastest class's bound rises, for all its members
                    rise = spd - edge[sp_, K - 1]
                    edge[sp_, K - 1] = spd
            if B != A or rise > 0.0:
                # one branch-free pass over the cumulative weights: r out of A, into B (at B's
                # bound before a rise), and the rise for every member of the fastest class
                dA = -w * edge[sp_, A] if B != A else 0.0
                dB = w * (edge[sp_, B] - rise) if B != A else 0.0
                dT = w * off[sp_, K - 1] * rise
                fa = first + A
                fb = first + B
                ft = first + K - 1
                for q2 in range(2 * K + 1):
                    cum[q2] += (dA if q2 >= fa else 0.0) + (dB if q2 >= fb else 0.0) + (dT if q2 >= ft else 0.0)
        Z_new = cum[2 * K]
        if Z_new != Z:
            budget *= Z_new / Z
            Z = Z_new
    _close_stage(rng, s0, s1, s2, s3, moments, pc, i, j, m_i, m_j, km, lm, pm, jfac, sig, rb, three)
    return accepted, ncand, exceed, loss, budget


@compiled(nogil=True)
def _class_arrays(n, ns, used):
    """The speed-class arrays of :func:`_run_steps` for ``n`` particles of ``ns`` species
    (``used`` false: the pair majorant, which reads none of them, gets tiny ones): ``perm``
    int32 (CLASSES n,), ``pos`` int32 (n,), ``built`` int64 (1,) (0: build them at the next
    step), ``cls`` int8 (n,), ``off`` int64 (ns, 2 CLASSES), ``edge``, ``edge2`` float64
    (ns, CLASSES), ``cum`` float64 (2 CLASSES + 1,); see :func:`_build_classes`."""
    m = n if used else 1
    perm = np.empty(CLASSES * m, dtype=np.int32)
    pos = np.empty(m, dtype=np.int32)
    built = np.zeros(1, dtype=np.int64)
    cls = np.zeros(m, dtype=np.int8)
    off = np.zeros((ns, 2 * CLASSES), dtype=np.int64)
    edge = np.zeros((ns, CLASSES), dtype=np.float64)
    edge2 = np.zeros((ns, CLASSES), dtype=np.float64)
    cum = np.zeros(2 * CLASSES + 1, dtype=np.float64)
    return perm, pos, built, cls, off, edge, edge2, cum


@compiled(nogil=True)
def _stream_mean_into(P, delta, weight, out):
    """Mean of the kinetic tensors over a streaming of shear displacement ``delta``.

    Streaming maps ``V_x -> V_x - tau V_y`` with ``tau`` rising linearly from 0 to
    ``delta = a dt/2``; ``P[s] = sum_s m V V^T`` at its start. The mean over ``tau``
    (``<tau> = delta/2``, ``<tau^2> = delta^2/3``) is exact:
    ``P_xx - delta P_xy + delta^2 P_yy / 3``, ``P_xy - delta P_yy / 2``,
    ``P_xz - delta P_yz / 2``; the rest is unchanged. ``out = weight * out + mean / 2``
    (``weight = 0`` starts the step's average -- ``out`` is then overwritten, never
    multiplied, so that uninitialised memory cannot leak in as ``0 * NaN`` -- and
    ``1`` adds its second half).
    """
    d = P.shape[1]
    for s in range(P.shape[0]):
        for p in range(d):
            for q in range(d):
                m = P[s, p, q]
                if p == 0 and q == 0:
                    m = m - delta * P[s, 0, 1] + delta * delta * P[s, 1, 1] / 3.0
                elif p == 0:
                    m = m - 0.5 * delta * P[s, 1, q]
                elif q == 0:
                    m = m - 0.5 * delta * P[s, p, 1]
                if weight == 0.0:
                    out[s, p, q] = 0.5 * m
                else:
                    out[s, p, q] = weight * out[s, p, q] + 0.5 * m


@compiled(nogil=True)
def _accumulate(acc, Pbar, pc, loss, t_pre, t_post, dt, a, nu_coef, counts, n, trs, injected):
    """Step 7: add one step's reduced observables to ``acc`` (see the ``ACC_*`` slots).

    Kinetic tensors are the step's time averages ``Pbar`` (both half-streams), each
    reduced by the temperature of that same average, in total and per species.
    Collisional transfer, loss and the shear rate belong to the collision stage, and
    are reduced by its temperature ``T_c = (T_pre + T_post)/2`` (just before and after
    it): with the streaming split symmetrically around the collisions, the step is then
    accurate to second order in ``dt`` (docs/simulation.md, "Time step"). ``trs``
    (float64, (s,)) is scratch for the species' traces; ``injected`` (float64, (s,)) the
    kinetic energy the thermostat's two stages put into each species in the step, reduced
    as the loss is (``zeta*``).
    """
    ns = Pbar.shape[0]
    d = Pbar.shape[1]
    ts0 = _slot_ts(ns)
    pks0 = _slot_pk_species(ns)
    tr_all = 0.0
    for s in range(ns):
        tr = 0.0
        for p in range(d):
            tr += Pbar[s, p, p]
        trs[s] = tr
        tr_all += tr
    T = tr_all / (d * n)
    NT = n * T
    for p in range(d):
        for q in range(d):
            tot = 0.0
            for s in range(ns):
                tot += Pbar[s, p, q]
                acc[pks0 + 9 * s + 3 * p + q] += dt * Pbar[s, p, q] / NT
            acc[ACC_PK + 3 * p + q] += dt * tot / NT
    for s in range(ns):
        if counts[s] > 0:
            acc[ts0 + s] += dt * (trs[s] / (d * counts[s])) / T
    t_c = 0.5 * (t_pre + t_post)
    NTc = n * t_c
    for p in range(9):
        acc[ACC_PC + p] += pc[p] / NTc
    acc[_slot_pc_rb(ns)] += pc[9] / NTc
    if nu_coef > 0.0:
        nu = nu_coef * math.sqrt(t_c)
        acc[ACC_ZETA] += loss / ((d / 2.0) * NTc * nu)
        acc[ACC_ASTAR] += dt * a / nu
        inj0 = _slot_injected(ns)
        for s in range(ns):
            acc[inj0 + s] += injected[s] / ((d / 2.0) * NTc * nu)
    acc[ACC_LOSS] += loss
    acc[ACC_INT_T] += dt * T
    acc[ACC_TIME] += dt
    acc[ACC_STEPS] += 1.0


@compiled(nogil=True)
def _run_steps(
    v,
    frame,
    moments,
    kappa,
    remainder,
    rng,
    masses,
    sigma,
    n_dens,
    chi,
    alpha,
    a,
    dt,
    nsteps,
    thermostat_step,
    thermostat_params,
    energy,
    nu_coef,
    counts,
    acc,
    seen,
    majorant,
    perm,
    pos,
    built,
    cls,
    off,
    edge,
    edge2,
    cum,
):
    d = v.shape[1]
    ns = counts.shape[0]
    npairs = ns * ns
    if d == 3:
        bd = math.pi
        sd = 4.0 * math.pi
    else:
        bd = 2.0
        sd = 2.0 * math.pi
    st_arr = np.empty(ns, dtype=np.int64)
    n = 0
    for s in range(ns):
        st_arr[s] = n
        n += counts[s]
    acc_pairs = _slot_accepted(ns)
    cand_pairs = _slot_candidates(ns)
    exc_pairs = _slot_exceedances(ns)
    P = np.empty((ns, d, d), dtype=np.float64)
    pc = np.zeros(10, dtype=np.float64)  # sum J sigma s s^T (9), the Rao-Blackwellised xy (1)
    Ts = np.empty(ns, dtype=np.float64)
    trs = np.empty(ns, dtype=np.float64)
    injected = np.empty(ns, dtype=np.float64)  # each species' kinetic energy change by the thermostat, per step
    kbuf = np.empty(BLOCK, dtype=np.int64)
    lbuf = np.empty(BLOCK, dtype=np.int64)
    ubuf = np.empty(BLOCK, dtype=np.float64)
    wbuf = np.empty((4, BLOCK), dtype=np.float64)
    sbuf = np.empty((6, BLOCK), dtype=np.float64)
    dbuf = np.empty((4, BLOCK), dtype=np.float64)
    tbuf = np.empty((5, BLOCK), dtype=np.int64)
    rbuf = np.empty((5, BLOCK), dtype=np.float64)
    ring = np.empty((4, AHEAD), dtype=np.float64)
    since_exact = 0
    Pbar = np.zeros((ns, d, d), dtype=np.float64)
    half = 0.5 * a * dt
    for step in range(nsteps):
        # 0. the thermostat's first stage (kinmix.esmc.thermostat_step); the species' energies around it
        # (read only: the chain is the same with or without them)
        _species_energies_into(moments, frame[0], frame[1], P, injected, -1.0, True)
        status = thermostat_step(0, v, frame, moments, masses, counts, rng, dt, thermostat_params, energy)
        if status != STATUS_OK:
            return status, step
        c = frame[0]
        b = frame[1]
        # 1. energy at the start of the step
        _phys_moments_into(moments, c, b, P)
        tr_all = 0.0
        for s in range(ns):
            tr = 0.0
            for p in range(d):
                tr += P[s, p, p]
            tr_all += tr
            injected[s] += 0.5 * tr
        e_start = 0.5 * tr_all
        if not (np.isfinite(e_start) and e_start > 0.0):
            return STATUS_BAD_ENERGY, step
        # 2. first half of the streaming, b += a dt/2; the kinetic tensor's mean over it
        _stream_mean_into(P, half, 0.0, Pbar)
        b = b + half
        frame[1] = b
        # species temperatures after the half-stream
        _phys_moments_into(moments, c, b, P)
        t_pre = 0.0
        for s in range(ns):
            tr = 0.0
            for p in range(d):
                tr += P[s, p, p]
            Ts[s] = tr / (d * counts[s]) if counts[s] > 0 else 0.0
            t_pre += Ts[s] * counts[s]
        t_pre = t_pre / n
        # 3. collisions
        for p in range(10):
            pc[p] = 0.0
        loss = 0.0
        beta = 0.0
        if majorant != MAJORANT_PAIR:
            if majorant == MAJORANT_CLASSES_REBUILD or built[0] == 0:
                # (re)build the speed classes: after a fold, at the start, or each step for a
                # thermostat that may change the stored velocities
                _build_classes(v, moments, masses, counts, perm, pos, cls, off, edge, edge2)
                built[0] = 1
            # B_d times the norm of the frame c (I - b E): |w| <= that (|v_k| + |v_l|)
            beta = bd * c * 0.5 * (abs(b) + math.sqrt(b * b + 4.0)) * (1.0 + _BOUND_MARGIN)
        for stage in range(2 * npairs):
            # the ordered pairs (0,0), (0,1), ..., (s-1,s-1) for dt/2 each, then in reverse
            pair = stage if stage < npairs else 2 * npairs - 1 - stage
            i = pair // ns
            j = pair % ns
            n_i = counts[i]
            n_j = counts[j]
            if n_i < 1 or n_j < 1 or (i == j and n_i < 2):
                continue
            sig = sigma[i, j]
            m_i = masses[i]
            m_j = masses[j]
            u_ij = math.sqrt(Ts[i] / m_i + Ts[j] / m_j)
            shear = sd * a * sig / 2.0
            sigp = sig if d == 2 else sig * sig
            if majorant != MAJORANT_PAIR:
                nl = n_i - 1 if i == j else n_j
                Z = _class_weights(cum, i, j, i == j, n_i, nl, off, edge, beta, shear)
                x = 0.25 * n_dens[j] * chi[i, j] * sigp * dt * (Z / nl) + remainder[i, j]
                if not (np.isfinite(x) and x < _MAX_CAND):
                    return STATUS_BAD_CANDIDATES, step
                nacc, ncand, nexc, ploss, rem = _collide_pair_classes(
                    v,
                    c,
                    b,
                    moments,
                    rng,
                    pc,
                    perm,
                    pos,
                    cls,
                    off,
                    edge,
                    edge2,
                    cum,
                    ring,
                    i,
                    j,
                    st_arr[i],
                    n_i,
                    st_arr[j],
                    n_j,
                    x,
                    Z,
                    beta,
                    a,
                    sig,
                    m_i,
                    m_j,
                    alpha[i, j],
                    bd,
                    shear,
                )
                remainder[i, j] = rem
                loss += ploss
                acc[acc_pairs + pair] += nacc
                acc[cand_pairs + pair] += ncand
                acc[exc_pairs + pair] += nexc
                since_exact += nacc
                continue
            wmax = bd * kappa[i, j] * u_ij + shear
            x = 0.25 * n_i * n_dens[j] * chi[i, j] * sigp * wmax * dt + remainder[i, j]
            if not (np.isfinite(x) and x < _MAX_CAND):
                return STATUS_BAD_CANDIDATES, step
            ncand = int(math.floor(x))
            remainder[i, j] = x - ncand
            nacc, nexc, ploss = _collide_pair(
                v,
                c,
                b,
                moments,
                kappa,
                rng,
                pc,
                kbuf,
                lbuf,
                ubuf,
                wbuf,
                sbuf,
                dbuf,
                tbuf,
                rbuf,
                seen,
                i,
                j,
                st_arr[i],
                n_i,
                st_arr[j],
                n_j,
                ncand,
                wmax,
                u_ij,
                a,
                sig,
                m_i,
                m_j,
                alpha[i, j],
                bd,
                shear,
            )
            loss += ploss
            acc[acc_pairs + pair] += nacc
            acc[cand_pairs + pair] += ncand
            acc[exc_pairs + pair] += nexc
            since_exact += nacc
        # 4. second half of the streaming
        _phys_moments_into(moments, c, b, P)
        tr = 0.0
        for s in range(ns):
            for p in range(d):
                tr += P[s, p, p]
        t_post = tr / (d * n)
        _stream_mean_into(P, half, 1.0, Pbar)
        b = b + half
        frame[1] = b
        # 5. thermostat
        _phys_moments_into(moments, c, b, P)
        tr = 0.0
        for s in range(ns):
            for p in range(d):
                tr += P[s, p, p]
        e_after = 0.5 * tr
        if not (np.isfinite(e_after) and e_after > 0.0):
            return STATUS_BAD_ENERGY, step
        energy[0] = e_start
        energy[1] = e_after
        energy[2] = loss
        _species_energies_into(moments, c, b, P, injected, -1.0, False)
        status = thermostat_step(1, v, frame, moments, masses, counts, rng, dt, thermostat_params, energy)
        if status != STATUS_OK:
            return status, step
        c = frame[0]
        b = frame[1]
        _species_energies_into(moments, c, b, P, injected, 1.0, False)
        # 6. fold / exact moments
        if abs(b) > 0.5 or c < 0.5 or c > 2.0:
            _fold_into(v, frame, masses, counts, True)
            _exact_moments_into(v, masses, counts, moments)
            since_exact = 0
            acc[ACC_FOLDS] += 1.0
            built[0] = 0  # the stored velocities changed: rebuild the speed classes
        elif since_exact >= EXACT_EVERY:
            _exact_moments_into(v, masses, counts, moments)
            since_exact = 0
        # 7. reduced accumulators: kinetic tensors averaged over the step's streaming,
        # the collisional ones and the rates at the temperature of the collision stage
        _accumulate(acc, Pbar, pc, loss, t_pre, t_post, dt, a, nu_coef, counts, n, trs, injected)
    return STATUS_OK, nsteps


@njit(inline="always")
def _species_energies_into(moments, c, b, P, out, sign, reset):
    """``out[s] (=|+=) sign * E_s``, the kinetic energy ``tr(P_s)/2`` of each species in the physical frame
    (the physical moments into ``P``): what the thermostat's stages changed, measured around them."""
    d = moments.shape[1]
    _phys_moments_into(moments, c, b, P)
    for s in range(P.shape[0]):
        tr = 0.0
        for p in range(d):
            tr += P[s, p, p]
        if reset:
            out[s] = sign * 0.5 * tr
        else:
            out[s] += sign * 0.5 * tr


@compiled(nogil=True)
def _temperatures_into(moments, c, b, counts, P, ts):
    """Partial temperatures ``ts[s] = tr(P_s)/(d N_s)`` of the physical moments (into
    ``P``); returns the total ``T``. Summed in the order numpy sums them."""
    d = moments.shape[1]
    _phys_moments_into(moments, c, b, P)
    tr_all = 0.0
    n = 0
    for s in range(counts.shape[0]):
        tr = P[s, 0, 0]
        for p in range(1, d):
            tr += P[s, p, p]
        ts[s] = tr / (d * counts[s])
        tr_all += tr
        n += counts[s]
    return tr_all / (d * n)


@compiled(nogil=True)
def _row_into(row, acc, cpp, T, ns):
    """One sample row of :func:`sample_columns` (``ns`` species) from a sample's accumulators."""
    time = acc[ACC_TIME]
    ts0 = _slot_ts(ns)
    row[0] = cpp
    row[1] = time
    row[2] = T
    row[3] = acc[ACC_ASTAR] / time
    row[4] = acc[ACC_PK] / time
    row[5] = acc[ACC_PK + 4] / time
    row[6] = acc[ACC_PK + 8] / time
    row[7] = acc[ACC_PK + 1] / time
    row[8] = acc[ACC_PC] / time
    row[9] = acc[ACC_PC + 4] / time
    row[10] = acc[ACC_PC + 8] / time
    row[11] = acc[ACC_PC + 1] / time
    for s in range(ns):
        row[12 + s] = acc[ts0 + s] / time
    row[12 + ns] = acc[ACC_ZETA] / time
    row[13 + ns] = _pair_sum(acc, _slot_accepted(ns), ns)
    row[14 + ns] = _pair_sum(acc, _slot_candidates(ns), ns)
    row[15 + ns] = _pair_sum(acc, _slot_exceedances(ns), ns)
    # the species' kinetic shear stresses, accumulated beside the total in step 7
    # (for a binary too); appended, so the columns before them keep their places
    pks0 = _slot_pk_species(ns)
    for s in range(ns):
        row[16 + ns + s] = acc[pks0 + 9 * s + 1] / time
    row[16 + 2 * ns] = acc[_slot_pc_rb(ns)] / time
    # the thermostat's energy input per species, where the caller's rows are wide enough for it: outside the
    # sample table (kinmix.esmc.schema.INJECTION_COLUMNS), whose columns stay what they were
    if row.shape[0] >= 17 + 3 * ns:
        inj0 = _slot_injected(ns)
        for s in range(ns):
            row[17 + 2 * ns + s] = acc[inj0 + s] / time


@njit(inline="always")
def _pair_sum(acc, first, ns):
    """The sum of a pair block of ``acc`` (``ns^2`` slots from ``first``), in pair order."""
    tot = 0.0
    for p in range(ns * ns):
        tot += acc[first + p]
    return tot


@compiled(nogil=True)
def _run_samples(
    v,
    frame,
    moments,
    kappa,
    remainder,
    rng,
    masses,
    sigma,
    n_dens,
    chi,
    alpha,
    a,
    thermostat_step,
    thermostat_params,
    energy,
    nu_coef,
    counts,
    rate_coef,
    speed_coef,
    time_step,
    sample_every,
    target_cpp,
    counters,
    min_exceed,
    max_exceed_frac,
    rows,
    majorant,
):
    ns = counts.shape[0]
    n = 0
    for s in range(ns):
        n += counts[s]
    x = np.empty(ns, dtype=np.float64)
    for s in range(ns):
        x[s] = counts[s] / n
    P = np.empty((ns, v.shape[1], v.shape[1]), dtype=np.float64)
    ts = np.empty(ns, dtype=np.float64)
    rates = np.empty((ns, ns), dtype=np.float64)
    acc = np.empty(_acc_size(ns), dtype=np.float64)
    seen = np.zeros((n + 7) // 8, dtype=np.uint8)
    perm, pos, built, cls, off, edge, edge2, cum = _class_arrays(n, ns, majorant != MAJORANT_PAIR)
    accepted = counters[0]
    steps = counters[1]
    total_cand = counters[2]
    total_exceed = counters[3]
    nrows = 0
    reason = SAMPLES_DONE
    status = STATUS_OK
    fail_step = 0
    while 2.0 * accepted / n < target_cpp:
        if nrows == rows.shape[0]:
            reason = SAMPLES_FULL
            break
        # the time step from the current partial temperatures and the Maxwellian
        # pair rates nu_ij = rate_coef_ij * mean relative speed
        _temperatures_into(moments, frame[0], frame[1], counts, P, ts)
        rmax = -np.inf
        per_particle = 0.0
        for i in range(ns):
            for j in range(ns):
                u = math.sqrt(ts[i] / masses[i] + ts[j] / masses[j])
                r = rate_coef[i, j] * (u * speed_coef[0] * speed_coef[1] / speed_coef[2])
                rates[i, j] = r
                rmax = max(rmax, r)
                per_particle += x[i] * r
        dt = time_step / rmax
        want = min(sample_every, target_cpp - 2.0 * accepted / n)
        ratio = want / (per_particle * dt)
        if not (np.isfinite(dt) and dt > 0.0 and np.isfinite(ratio) and ratio < _MAX_CAND):
            reason = SAMPLES_STEP_FAILED
            status = STATUS_BAD_ENERGY
            break
        nsteps = max(1, int(math.ceil(ratio)))
        acc[:] = 0.0
        # the speed classes are built afresh at the start of every sample (and after each
        # fold), so that the chain does not depend on how the samples are batched into calls
        # nor on where a checkpoint resumed it
        built[0] = 0
        status, fail_step = _run_steps(
            v,
            frame,
            moments,
            kappa,
            remainder,
            rng,
            masses,
            sigma,
            n_dens,
            chi,
            alpha,
            a,
            dt,
            nsteps,
            thermostat_step,
            thermostat_params,
            energy,
            nu_coef,
            counts,
            acc,
            seen,
            majorant,
            perm,
            pos,
            built,
            cls,
            off,
            edge,
            edge2,
            cum,
        )
        if status != STATUS_OK:
            reason = SAMPLES_STEP_FAILED
            break
        steps += nsteps
        # the sample's row
        nacc = _pair_sum(acc, _slot_accepted(ns), ns)
        accepted += nacc
        row = rows[nrows]
        T = _temperatures_into(moments, frame[0], frame[1], counts, P, ts)
        _row_into(row, acc, 2.0 * accepted / n, T, ns)
        finite = True
        for q in range(row.shape[0]):
            if not np.isfinite(row[q]):
                finite = False
        if not finite:
            reason = SAMPLES_NON_FINITE
            break
        nrows += 1
        total_exceed += row[15 + ns]
        total_cand += row[14 + ns]
        if total_exceed > min_exceed and total_exceed > max_exceed_frac * total_cand:
            reason = SAMPLES_EXCEEDED
            break
    counters[0] = accepted
    counters[1] = steps
    counters[2] = total_cand
    counters[3] = total_exceed
    return reason, status, fail_step, nrows


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------
def run_steps(
    v,
    frame,
    moments,
    kappa,
    remainder,
    rng,
    masses,
    sigma,
    n_dens,
    chi,
    alpha,
    a,
    dt,
    nsteps,
    w_loss,
    w_heat,
    nu_coef,
    counts,
    acc,
    *,
    thermostat=None,
    energy=None,
    majorant="pair",
):
    """Advance one replica of ``s`` species by ``nsteps`` time steps (see the module docstring).

    State (mutated in place): ``v`` float64 (N, d) stored velocities, species ``i`` in
    the ``counts[i]`` rows from ``species_starts(counts)[i]``; ``frame`` float64 [c, b];
    ``moments`` float64 (s, d, d); ``kappa`` float64 (s, s); ``remainder`` float64
    (s, s); ``rng`` uint64 (4,). Parameters: ``masses`` (s,), ``sigma`` (s, s) pair
    diameters sigma_ij, ``n_dens`` (s,) number densities n_j, ``chi`` (s, s) contact
    values, ``alpha`` (s, s) restitution; scalars ``a`` (shear rate, >= 0), ``dt``,
    ``nsteps``, thermostat weights ``w_loss``, ``w_heat``, ``nu_coef`` (nu = nu_coef
    sqrt(T), used only for ``ACC_ZETA`` and ``ACC_ASTAR``; those slots are skipped if
    nu_coef <= 0), species counts ``counts`` (s,) (each >= 2). ``acc`` float64
    (``acc_slots(s).size``,) accumulators (added to, never reset here).

    All arrays must be C-contiguous float64 (uint64 for ``rng``); nothing is validated.
    Returns ``(status, step)``: ``(STATUS_OK, nsteps)`` or an error code and the index
    (0-based, within this call) of the step that failed; after an error the state is
    part-way through that step and should be discarded. Releases the GIL.

    ``thermostat``: ``(step, params)`` of :mod:`kinmix.esmc.thermostat_step` (``None``: the
    Gaussian family's rescaling with ``w_loss``, ``w_heat``, which are then its parameters);
    ``energy``: its float64 ``[E_start, E_after, loss, injected]`` (``None``: a scratch array),
    whose last slot sums the energy the thermostat put in. ``majorant``: one of :data:`MAJORANTS`
    (``"pair"``, the chain of the pinned results; ``"classes"``, the speed-class majorant of
    docs/kernel.md, whose classes are built at the start of the call).
    """
    step_fn, step_params = _thermostat(thermostat, w_loss, w_heat)
    code = _majorant_code(majorant, step_fn)
    counts = _counts_array(counts)
    status, step = _run_steps(
        v,
        frame,
        moments,
        kappa,
        remainder,
        rng,
        _writable(masses),
        sigma,
        n_dens,
        chi,
        alpha,
        float(a),
        float(dt),
        int(nsteps),
        step_fn,
        step_params,
        _energy(energy),
        float(nu_coef),
        counts,
        acc,
        np.zeros((v.shape[0] + 7) // 8, dtype=np.uint8),
        code,
        *_class_arrays(v.shape[0], len(counts), code != MAJORANT_PAIR),
    )
    return int(status), int(step)


def run_samples(
    v,
    frame,
    moments,
    kappa,
    remainder,
    rng,
    masses,
    sigma,
    n_dens,
    chi,
    alpha,
    a,
    w_loss,
    w_heat,
    nu_coef,
    counts,
    time_step,
    sample_every,
    target_cpp,
    counters,
    rows,
    min_exceedances,
    max_exceedance_fraction,
    *,
    thermostat=None,
    energy=None,
    majorant="pair",
):
    """Advance one replica sample by sample up to ``target_cpp`` collisions per particle.

    State and parameters as :func:`run_steps`. One sample: the time step
    ``dt = time_step / max_ij nu_ij`` from the Maxwellian pair rates at the current
    partial temperatures, ``nu_ij = n_j chi_ij sigma_ij^(d-1) B_d <|g_ij|>`` with the
    mean relative speed ``<|g_ij|> = sqrt(2) Gamma((d+1)/2)/Gamma(d/2) u_ij``; then
    ``max(1, ceil(want / (nu dt)))`` steps (``nu = sum_ij x_i nu_ij``, ``want = min(
    sample_every, target_cpp - cpp)``); then one row of ``sample_columns(s)`` (time
    averages over the sample, ``T`` at its end) is written into ``rows`` (float64,
    (R, len(sample_columns(s)))), while ``cpp = 2 accepted / N < target_cpp``; rows ``s``
    wider also get the thermostat's energy input per species after those columns
    (:func:`kinmix.esmc.schema.injection_columns`).

    ``counters`` float64 ``[accepted, steps, candidates, exceedances]``, the replica's
    running totals, are updated in place. After each row the exceedance limit is
    checked: more than ``min_exceedances`` exceedances and more than
    ``max_exceedance_fraction`` of all candidates stops the run.

    Returns ``(reason, status, step, nrows)``: ``nrows`` rows written; ``reason`` one
    of ``SAMPLES_*``. With ``SAMPLES_STEP_FAILED``, ``status``/``step`` are those of
    :func:`run_steps` for the failed sample (``STATUS_BAD_ENERGY``, step 0, also when
    the temperatures give no finite time step); with ``SAMPLES_NON_FINITE`` the
    offending row is ``rows[nrows]`` (its steps and accepted collisions counted, its
    candidates and exceedances not). Releases the GIL. ``thermostat``, ``energy`` and ``majorant``
    as :func:`run_steps` (the classes are built at the start of every sample).
    """
    step_fn, step_params = _thermostat(thermostat, w_loss, w_heat)
    code = _majorant_code(majorant, step_fn)
    d = v.shape[1]
    counts = _counts_array(counts)
    width = len(sample_columns(len(counts)))
    if rows.shape[1] not in (width, width + len(counts)):
        raise ValueError(
            f"rows have {rows.shape[1]} columns, {width} for {len(counts)} species "
            f"(or {width + len(counts)} with the thermostat's energy input)"
        )
    masses = _writable(masses)  # a thermostat's step takes it as a writable array
    sigma = np.ascontiguousarray(sigma, dtype=np.float64)
    n_dens = np.ascontiguousarray(n_dens, dtype=np.float64)
    chi = np.ascontiguousarray(chi, dtype=np.float64)
    rate_coef = np.ascontiguousarray(n_dens[None, :] * chi * sigma ** (d - 1) * hemisphere_flux(d))
    speed_coef = np.array([math.sqrt(2), math.gamma((d + 1) / 2), math.gamma(d / 2)])
    reason, status, step, nrows = _run_samples(
        v,
        frame,
        moments,
        kappa,
        remainder,
        rng,
        masses,
        sigma,
        n_dens,
        chi,
        alpha,
        float(a),
        step_fn,
        step_params,
        _energy(energy),
        float(nu_coef),
        counts,
        rate_coef,
        speed_coef,
        float(time_step),
        float(sample_every),
        float(target_cpp),
        counters,
        float(min_exceedances),
        float(max_exceedance_fraction),
        rows,
        code,
    )
    return int(reason), int(status), int(step), int(nrows)


def _thermostat(thermostat, w_loss, w_heat):
    """The ``(step, params)`` the jitted loops call: ``thermostat``, or the rescaling of ``(w_loss, w_heat)``."""
    if thermostat is None:
        return rescaling(w_loss, w_heat)
    step, params = thermostat
    return step, np.ascontiguousarray(params, dtype=np.float64)


def _majorant_code(majorant, step_fn) -> int:
    """The kernel's code of ``majorant`` (:data:`MAJORANTS`): the classes are rebuilt every step
    unless the thermostat is the Gaussian family's rescaling, which changes the frame only."""
    if majorant == "pair":
        return MAJORANT_PAIR
    if majorant != "classes":
        raise ValueError(f"majorant {majorant!r}: one of {', '.join(MAJORANTS)}")
    return MAJORANT_CLASSES if step_fn is rescaling_step else MAJORANT_CLASSES_REBUILD


def _writable(masses) -> np.ndarray:
    """``masses`` as a C-contiguous, writable float64 array (the signature of a thermostat's step)."""
    return np.require(np.asarray(masses, dtype=np.float64), requirements=("C", "W"))


def _energy(energy) -> np.ndarray:
    return np.zeros(4, dtype=np.float64) if energy is None else energy


def physical_velocities(v, frame) -> np.ndarray:
    """Physical peculiar velocities V = c (I - b e_x e_y^T) v (a new array)."""
    c, b = float(frame[0]), float(frame[1])
    V = c * np.asarray(v, dtype=np.float64)
    V[:, 0] -= c * b * v[:, 1]
    return V


def exact_moments(v, masses, counts) -> np.ndarray:
    """Per-species ``sum m v v^T`` over the rows of ``v``, shape (s, d, d)."""
    v = np.ascontiguousarray(v, dtype=np.float64)
    counts = _counts_array(counts)
    out = np.empty((len(counts), v.shape[1], v.shape[1]), dtype=np.float64)
    _exact_moments_into(v, np.ascontiguousarray(masses, dtype=np.float64), counts, out)
    return out


def physical_moments(moments, frame) -> np.ndarray:
    """Per-species ``sum m V V^T`` of the physical velocities, from stored moments."""
    moments = np.ascontiguousarray(moments, dtype=np.float64)
    out = np.empty_like(moments)
    _phys_moments_into(moments, float(frame[0]), float(frame[1]), out)
    return out


def fold(v, frame, moments, masses, counts, recenter=True) -> None:
    """Fold the frame into ``v`` in place (c = 1, b = 0) and recompute ``moments``.

    With ``recenter`` (as the kernel does at every fold) the centre-of-mass velocity,
    zero up to round-off, is subtracted from every particle.
    """
    masses = np.ascontiguousarray(masses, dtype=np.float64)
    counts = _counts_array(counts)
    _fold_into(v, frame, masses, counts, bool(recenter))
    _exact_moments_into(v, masses, counts, moments)


class ReplicaState(NamedTuple):
    """The mutable arrays of one replica (see :func:`run_steps`)."""

    v: np.ndarray
    frame: np.ndarray
    moments: np.ndarray
    kappa: np.ndarray
    remainder: np.ndarray
    rng: np.ndarray


def init_state(counts, d, masses, T0, seed_sequence, kappa0=5.0) -> ReplicaState:
    """Maxwellian initial state of one replica of ``len(counts)`` species.

    Velocities of species s (the ``counts[s]`` rows after those of species ``< s``)
    are normal with variance T0/m_s per component (numpy
    ``Generator(PCG64(seed_sequence))``, species after species), then shifted to zero
    mean per species (as in Sec. V of the paper). The kernel's xoshiro256++ state comes
    from a child spawned from ``seed_sequence`` (:func:`kinmix.esmc.rng.seed_states`).
    ``frame = [1, 0]``, ``kappa = kappa0`` (5.0), ``remainder = 0``. ``seed_sequence``
    may be an int.
    """
    if not isinstance(seed_sequence, np.random.SeedSequence):
        seed_sequence = np.random.SeedSequence(seed_sequence)
    counts = _counts_array(counts)
    ns = len(counts)
    d = int(d)
    masses = np.asarray(masses, dtype=np.float64)
    gen = np.random.Generator(np.random.PCG64(seed_sequence))
    v = np.empty((int(counts.sum()), d), dtype=np.float64)
    for s, lo in enumerate(species_starts(counts)):
        hi = lo + counts[s]
        if hi > lo:
            blk = gen.standard_normal((hi - lo, d)) * math.sqrt(float(T0) / masses[s])
            blk -= blk.mean(axis=0)
            v[lo:hi] = blk
    rng = seed_states(seed_sequence, 1)[0].copy()
    frame = np.array([1.0, 0.0])
    moments = exact_moments(v, masses, counts)
    kappa = np.full((ns, ns), float(kappa0))
    remainder = np.zeros((ns, ns))
    return ReplicaState(v, frame, moments, kappa, remainder, rng)
