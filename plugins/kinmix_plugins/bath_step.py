"""The stochastic bath's velocity update in the ESMC time step: the exact Ornstein-Uhlenbeck map.

Between collisions a particle of species ``i`` obeys
``dV = -gamma_i V dt + sqrt(2 gamma_i T_b/m_i) dW`` (drag ``-gamma_i m_i V`` and white
noise), whose exact solution over a time ``h`` is

    V -> e^(-gamma_i h) V + sqrt((T_b/m_i)(1 - e^(-2 gamma_i h))) xi,    xi ~ N(0, I_d).

The kernel calls :func:`ornstein_uhlenbeck_step` at both ends of each time step
(:mod:`kinmix.esmc.thermostat_step`), each time with ``h = dt/2``, so that the step
is symmetric: ``B(dt/2) S(dt/2) C(dt) S(dt/2) B(dt/2)``.  The map is applied to the
physical peculiar velocities, so the frame is folded into the stored ones first
(``c = 1, b = 0``, no recentring: the drag, not a projection, holds the mean
velocity at the flow's) and the species' moments are recomputed exactly.  The
normal deviates come from the replica's own xoshiro256++ stream, two at a time by
Marsaglia's polar method, in particle order, the spare of d = 3 kept for the next
particle.  ``params = [T_b, gamma_1, ..., gamma_s]`` in simulation units.
"""

import math

from numba import cfunc, njit

from kinmix.plugin.compiled import STATUS_OK, STEP_SIGNATURE, xo_double


@njit(inline="always")
def normal_pair(s0, s1, s2, s3):
    """Two independent standard normal deviates by Marsaglia's polar method (a uniform point in the
    unit disk, ``sqrt(-2 ln q / q)`` times its coordinates): ``(z0, z1, s0, s1, s2, s3)``.  Twice as fast
    here as Box-Muller's cosine and sine."""
    while True:
        u1, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        u2, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        x = 2.0 * u1 - 1.0
        y = 2.0 * u2 - 1.0
        q = x * x + y * y
        if 0.0 < q < 1.0:
            break
    f = math.sqrt(-2.0 * math.log(q) / q)
    return x * f, y * f, s0, s1, s2, s3


@cfunc(STEP_SIGNATURE, cache=True)
def ornstein_uhlenbeck_step(stage, v, frame, moments, masses, counts, rng, dt, params, energy):
    h = 0.5 * dt
    tb = params[0]
    c = frame[0]
    b = frame[1]
    d = v.shape[1]
    s0 = rng[0]
    s1 = rng[1]
    s2 = rng[2]
    s3 = rng[3]
    spare = 0.0
    have_spare = False
    injected = 0.0
    hi = 0
    for s in range(counts.shape[0]):
        lo = hi
        hi = lo + counts[s]
        m = masses[s]
        g = params[1 + s]
        decay = math.exp(-g * h)
        amp = math.sqrt(tb / m * -math.expm1(-2.0 * g * h))
        a00 = 0.0
        a01 = 0.0
        a02 = 0.0
        a11 = 0.0
        a12 = 0.0
        a22 = 0.0
        e_old = 0.0
        e_new = 0.0
        for k in range(lo, hi):
            vx = c * (v[k, 0] - b * v[k, 1])
            vy = c * v[k, 1]
            vz = c * v[k, 2] if d == 3 else 0.0
            # two normals per pair; d = 3 takes a third from the next pair (its spare)
            z0, z1, s0, s1, s2, s3 = normal_pair(s0, s1, s2, s3)
            z2 = 0.0
            if d == 3:
                if have_spare:
                    z2 = spare
                    have_spare = False
                else:
                    z2, spare, s0, s1, s2, s3 = normal_pair(s0, s1, s2, s3)
                    have_spare = True
            nx = decay * vx + amp * z0
            ny = decay * vy + amp * z1
            nz = decay * vz + amp * z2
            v[k, 0] = nx
            v[k, 1] = ny
            e_old += vx * vx + vy * vy + vz * vz
            e_new += nx * nx + ny * ny + nz * nz
            a00 += nx * nx
            a01 += nx * ny
            a11 += ny * ny
            if d == 3:
                v[k, 2] = nz
                a02 += nx * nz
                a12 += ny * nz
                a22 += nz * nz
        moments[s, 0, 0] = m * a00
        moments[s, 0, 1] = m * a01
        moments[s, 1, 0] = m * a01
        moments[s, 1, 1] = m * a11
        if d == 3:
            moments[s, 0, 2] = m * a02
            moments[s, 2, 0] = m * a02
            moments[s, 1, 2] = m * a12
            moments[s, 2, 1] = m * a12
            moments[s, 2, 2] = m * a22
        injected += 0.5 * m * (e_new - e_old)
    frame[0] = 1.0
    frame[1] = 0.0
    rng[0] = s0
    rng[1] = s1
    rng[2] = s2
    rng[3] = s3
    energy[3] += injected
    return STATUS_OK
