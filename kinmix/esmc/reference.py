"""Slow, obvious reference implementation of the ESMC time step.

The same Markov chain as :mod:`kinmix.esmc.kernel` -- the same operations and the same
random draws in the same order -- written plainly: physical peculiar velocities ``V``
are updated eagerly (streaming and thermostat touch every particle), energies and
temperatures are computed from ``V`` directly, and there is no lazy frame, no fold and
no incremental moment bookkeeping. The random numbers come from the pure-Python
:class:`~kinmix.esmc.rng.PyXoshiro256pp` (bit-identical to the kernel's generator).

The only trace of the kernel's frame is the schedule of the centre-of-mass
recentering (step 5 of the kernel's docstring): two bookkeeping scalars
``b_track += a dt`` and ``c_track *= lambda`` mirror the kernel's ``b`` and ``c``; when
``|b_track| > 0.5`` or ``c_track`` leaves ``[0.5, 2]`` the centre-of-mass velocity is
subtracted from every particle and the trackers are reset to ``[1, 0]``.

It exists to test the kernel; see the kernel's module docstring for the algorithm.
(The kernel evaluates the majorant and stage-1 comparisons in squared form and its
arithmetic is arranged differently, so the two agree to round-off, not bit for bit.)
"""

from __future__ import annotations

import math

import numpy as np

from kinmix.esmc import kernel as _k
from kinmix.esmc.rao_blackwell import band_correction, expected_shear_transfer, hemisphere_coefficients
from kinmix.esmc.rng import PyXoshiro256pp

__all__ = ["reference_run_steps"]


def _species_rows(starts, counts):
    """The row slice of each species."""
    return [slice(int(lo), int(lo) + int(c)) for lo, c in zip(starts, counts)]


def _kinetic_energy(V, masses, rows):
    """(1/2) sum m V^2."""
    return 0.5 * sum(masses[s] * float(np.sum(V[r] ** 2)) for s, r in enumerate(rows))


def _species_tensors(V, masses, rows):
    """Per-species ``sum m V V^T``, shape (s, d, d)."""
    return np.stack([masses[s] * V[r].T @ V[r] for s, r in enumerate(rows)])


def _stream_mean(P, delta):
    """Mean of the tensors ``P`` (s, d, d) over a streaming ``V_x -= tau V_y``, tau in [0, delta].

    Written out from ``V_x(tau) = V_x - tau V_y``, ``<tau> = delta/2``, ``<tau^2> = delta^2/3``.
    """
    out = P.copy()
    out[:, 0, 0] = P[:, 0, 0] - 2.0 * (delta / 2.0) * P[:, 0, 1] + (delta * delta / 3.0) * P[:, 1, 1]
    out[:, 0, 1:] = P[:, 0, 1:] - (delta / 2.0) * P[:, 1, 1:]
    out[:, 1:, 0] = P[:, 1:, 0] - (delta / 2.0) * P[:, 1:, 1]
    return out


def _direction(gen, d, w, wn, W, bd):
    """Draw sigma_hat with density proportional to max(0, w.s) + a sigma/2 (norm. W)."""
    wx, wy, wz = w
    hemi = wn > 0.0 and gen.next_double() * W < bd * wn
    if d == 3:
        # e uniform on the unit sphere
        ez = 2.0 * gen.next_double() - 1.0
        phi = 2.0 * math.pi * gen.next_double()
        r = math.sqrt(max(0.0, 1.0 - ez * ez))
        e = (r * math.cos(phi), r * math.sin(phi), ez)
        if not hemi:
            return e
        # cosine-weighted hemisphere around w_hat: normalize(w_hat + e), computed as
        # normalize(w + |w| e)
        s = (wx + wn * e[0], wy + wn * e[1], wz + wn * e[2])
        ns = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
        if ns > 0.0:
            return (s[0] / ns, s[1] / ns, s[2] / ns)
        return (wx / wn, wy / wn, wz / wn)  # e = -w_hat (probability zero)
    u = gen.next_double()
    if hemi:
        # w_hat rotated by psi = arcsin(2u - 1)
        inv_wn = 1.0 / wn
        sin_psi = 2.0 * u - 1.0
        cos_psi = math.sqrt(max(0.0, 1.0 - sin_psi * sin_psi))
        hx, hy = wx * inv_wn, wy * inv_wn
        return (cos_psi * hx - sin_psi * hy, sin_psi * hx + cos_psi * hy, 0.0)
    th = 2.0 * math.pi * u
    return (math.cos(th), math.sin(th), 0.0)


def _collide_pair(V, gen, i, j, starts, counts, ncand, wmax, u_ij, kappa, a, sig, masses, alp, bd, shear, acc, pc, rb):
    """All candidates of ordered pair (i, j); returns ``(inelastic loss, final W_max)``.

    ``rb[0]`` gets the Rao-Blackwellised shear transfer of every candidate
    (:mod:`kinmix.esmc.rao_blackwell`), which takes no draw.
    """
    d = V.shape[1]
    ns = len(counts)
    slots = _k.acc_slots(ns)
    pair = ns * i + j
    n_i, n_j = counts[i], counts[j]
    m_i, m_j = float(masses[i]), float(masses[j])
    m_red = m_i * m_j / (m_i + m_j)
    c_d, beta_d = hemisphere_coefficients(d)
    jsig = m_red * (1.0 + alp) * sig
    loss = 0.0
    # the candidates come in blocks of BLOCK: first, for each candidate of the block,
    # its pair (k, l) and its stage-1 uniform are drawn; then the block's candidates
    # are processed one after the other (stage-2 draws as they are needed)
    for first in range(0, ncand, _k.BLOCK):
        block = []
        for _ in range(min(_k.BLOCK, ncand - first)):
            k = starts[i] + int(gen.next_double() * n_i)
            if i == j:
                l = starts[i] + int(gen.next_double() * (n_i - 1))
                if l >= k:
                    l += 1
            else:
                l = starts[j] + int(gen.next_double() * n_j)
            block.append((k, l, gen.next_double()))
        for k, l, u1 in block:
            # relative velocity and majorant update
            w = [float(V[k, p]) - float(V[l, p]) for p in range(d)] + [0.0] * (3 - d)
            wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
            W = bd * wn + shear
            if W > wmax:
                acc[slots.exceedances + pair] += 1
                kappa[i, j] = (W - shear) / (bd * u_ij)
                wmax = W
            # the candidate's expected transfer over the hemisphere w.s > 0
            rb[0] += jsig * expected_shear_transfer(w[0], w[1], wn * wn, a * sig, c_d, beta_d) / wmax
            # stage 1: accept with probability W / W_max
            if not (u1 * wmax < W):
                continue
            # stage 2: direction from the proposal, then accept with
            # probability max(0, g.s) / (max(0, w.s) + a sigma / 2)
            s = _direction(gen, d, w, wn, W, bd)
            ws = w[0] * s[0] + w[1] * s[1] + w[2] * s[2]
            gs = ws - a * sig * s[0] * s[1]  # g.s with g = V_k - V_l - sigma a s_y e_x
            u = gen.next_double()
            # and the rest of it, on the band where w.s and g.s differ in sign
            rb[0] += jsig * band_correction(s[0], s[1], ws, gs, a * sig * 0.5)
            if not (gs > 0.0 and u * (max(0.0, ws) + a * sig * 0.5) < gs):
                continue
            # accepted: eqs (5.6)-(5.7)
            acc[slots.accepted + pair] += 1
            J = m_red * (1.0 + alp) * gs
            for p in range(d):
                V[k, p] -= (J / m_i) * s[p]
                V[l, p] += (J / m_j) * s[p]
            pc += J * sig * np.outer(s, s)
            loss += 0.5 * m_red * (1.0 - alp * alp) * gs * gs
    return loss, wmax


def reference_run_steps(
    V,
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
    tracker=None,
):
    """Advance physical velocities ``V`` (N, d) by ``nsteps`` steps, eagerly.

    Arguments as :func:`kinmix.esmc.kernel.run_steps`, except that ``V`` holds the
    physical peculiar velocities (there is no frame and no moments array). ``V``,
    ``kappa``, ``remainder``, ``rng`` (uint64[4]) and ``acc`` are updated in place
    (``acc[ACC_FOLDS]`` is not counted). ``tracker`` is a float64 array
    ``[c_track, b_track]`` for the recentering schedule (the kernel's ``frame`` at the
    start; ``[1, 0]`` if None), updated in place.
    Returns ``(status, step)`` with the kernel's status codes.
    """
    if tracker is None:
        tracker = np.array([1.0, 0.0])
    d = V.shape[1]
    counts = [int(c) for c in counts]
    ns = len(counts)
    n = sum(counts)
    slots = _k.acc_slots(ns)
    bd = _k.hemisphere_flux(d)
    sd = _k.sphere_area(d)
    starts = [int(s) for s in _k.species_starts(counts)]
    rows = _species_rows(starts, counts)
    # the ordered pairs for dt/2 each, then again for dt/2 in reverse order
    pairs = [(i, j) for i in range(ns) for j in range(ns)]
    pairs = pairs + pairs[::-1]
    gen = PyXoshiro256pp(rng)
    try:
        for step in range(nsteps):
            # 1. energy at the start of the step
            e_start = _kinetic_energy(V, masses, rows)
            if not (math.isfinite(e_start) and e_start > 0.0):
                return _k.STATUS_BAD_ENERGY, step
            # 2. first half of the streaming, eq (5.4.0): V_x -= a V_y dt/2 for every
            # particle; the kinetic tensors are averaged over it
            half = 0.5 * a * dt
            Pbar = 0.5 * _stream_mean(_species_tensors(V, masses, rows), half)
            V[:, 0] -= half * V[:, 1]
            tracker[1] = tracker[1] + half
            # species temperatures after the half-stream
            T_s = [masses[s] * float(np.sum(V[r] ** 2)) / (d * counts[s]) for s, r in enumerate(rows)]
            t_pre = sum(T_s[s] * counts[s] for s in range(ns)) / n
            # 3. collisions
            loss = 0.0
            pc = np.zeros((3, 3))
            rb = np.zeros(1)
            for i, j in pairs:
                n_i, n_j = counts[i], counts[j]
                if n_i < 1 or n_j < 1 or (i == j and n_i < 2):
                    continue
                sig = float(sigma[i, j])
                u_ij = math.sqrt(T_s[i] / masses[i] + T_s[j] / masses[j])
                shear = sd * a * sig / 2.0
                wmax = bd * float(kappa[i, j]) * u_ij + shear
                sigp = sig if d == 2 else sig * sig
                x = 0.25 * n_i * float(n_dens[j]) * float(chi[i, j]) * sigp * wmax * dt + float(remainder[i, j])
                if not (math.isfinite(x) and x < _k._MAX_CAND):
                    return _k.STATUS_BAD_CANDIDATES, step
                ncand = int(math.floor(x))
                remainder[i, j] = x - ncand
                acc[slots.candidates + ns * i + j] += ncand
                ploss, wmax = _collide_pair(
                    V,
                    gen,
                    i,
                    j,
                    starts,
                    counts,
                    ncand,
                    wmax,
                    u_ij,
                    kappa,
                    a,
                    sig,
                    masses,
                    float(alpha[i, j]),
                    bd,
                    shear,
                    acc,
                    pc,
                    rb,
                )
                loss += ploss
            # 4. second half of the streaming
            t_post = 2.0 * _kinetic_energy(V, masses, rows) / (d * n)
            Pbar = Pbar + 0.5 * _stream_mean(_species_tensors(V, masses, rows), half)
            V[:, 0] -= half * V[:, 1]
            tracker[1] = tracker[1] + half
            # 5. thermostat: V -> lambda V
            e_after = _kinetic_energy(V, masses, rows)
            if not (math.isfinite(e_after) and e_after > 0.0):
                return _k.STATUS_BAD_ENERGY, step
            e_target = e_after + w_loss * loss - w_heat * (e_after + loss - e_start)
            if not (math.isfinite(e_target) and e_target > 0.0):
                return _k.STATUS_BAD_TARGET, step
            lam = math.sqrt(e_target / e_after)
            # the energy the rescaling puts into each species, (lambda^2 - 1) E_s
            injected = [(lam * lam - 1.0) * 0.5 * masses[s] * float(np.sum(V[r] ** 2)) for s, r in enumerate(rows)]
            V *= lam
            tracker[0] = tracker[0] * lam
            # 6. centre-of-mass recentering on the kernel's fold schedule
            if abs(tracker[1]) > 0.5 or tracker[0] < 0.5 or tracker[0] > 2.0:
                mtot = sum(masses[s] * counts[s] for s in range(ns))
                U = sum(masses[s] * V[r].sum(axis=0) for s, r in enumerate(rows)) / mtot
                V -= U
                tracker[0] = 1.0
                tracker[1] = 0.0
            # 7. accumulators: kinetic tensors averaged over the streaming, the rest at
            # the temperature of the collision stage
            trs = [float(np.trace(Pbar[s])) for s in range(ns)]
            T = sum(trs) / (d * n)
            NT = n * T
            P = Pbar.sum(axis=0)
            for p in range(d):
                for q in range(d):
                    acc[_k.ACC_PK + 3 * p + q] += dt * P[p, q] / NT
                    for s in range(ns):
                        acc[slots.pk_species + 9 * s + 3 * p + q] += dt * Pbar[s, p, q] / NT
            for s in range(ns):
                acc[slots.ts + s] += dt * (trs[s] / (d * counts[s])) / T
            t_c = 0.5 * (t_pre + t_post)
            acc[_k.ACC_PC : _k.ACC_PC + 9] += (pc / (n * t_c)).ravel()
            acc[slots.pc_rb] += rb[0] / (n * t_c)
            if nu_coef > 0.0:
                nu = nu_coef * math.sqrt(t_c)
                acc[_k.ACC_ZETA] += loss / ((d / 2.0) * n * t_c * nu)
                acc[_k.ACC_ASTAR] += dt * a / nu
                for s in range(ns):
                    acc[slots.injected + s] += injected[s] / ((d / 2.0) * n * t_c * nu)
            acc[_k.ACC_LOSS] += loss
            acc[_k.ACC_INT_T] += dt * T
            acc[_k.ACC_TIME] += dt
            acc[_k.ACC_STEPS] += 1.0
        return _k.STATUS_OK, nsteps
    finally:
        rng[:] = gen.to_array()
