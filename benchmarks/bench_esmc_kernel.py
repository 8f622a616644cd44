"""Throughput of the ESMC kernel (accepted collisions per second on one core).

Mixture: d = 3, x1 = 0.5, m1/m2 = 10, sigma1/sigma2 = 0.5, phi = 0.2, chi_ij = 1.6,
alpha = 0.7, a* = a/nu = 0.1 held steady (thermostat weights (1, 1): total energy held),
time step of the paper, dt = 5e-3 lambda_11/V_01(0). N = 1e5 and 5e5.

For each N: warm-up (compilation, majorants settled), then the median of 5 repeats,
reported both per wall-clock second and per CPU second of the calling thread (the
two differ when other processes share the cores). The lazy-frame kernel is compared
with a naive eager numba kernel (same algorithm and generator, but streaming,
thermostat, energies and pressure sums touch every particle every step) at the same dt.

Run:  python benchmarks/bench_esmc_kernel.py  [--quick]
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from kinmix.esmc import kernel as K  # noqa: E402
from kinmix.esmc.rng import next_double  # noqa: E402

_ACC2 = K.acc_slots(2)  # a binary's accumulator layout
_ACCEPTED, _CANDIDATES = _ACC2.accepted, _ACC2.candidates


# --------------------------------------------------------------------------- naive
@njit(nogil=True, cache=True)
def naive_run_steps(
    V, kappa, remainder, rng, masses, sigma, n_dens, chi, alpha, a, dt, nsteps, w_loss, w_heat, n0, n1, acc
):
    """Eager ESMC steps on physical velocities: O(N) work per step plus collisions."""
    n, d = V.shape
    bd = math.pi if d == 3 else 2.0
    sd = 4.0 * math.pi if d == 3 else 2.0 * math.pi
    cnt = (n0, n1)
    start = (0, n0)
    for _ in range(nsteps):
        e_start = 0.0
        for k in range(n):
            m = masses[0] if k < n0 else masses[1]
            for p in range(d):
                e_start += 0.5 * m * V[k, p] * V[k, p]
        for k in range(n):  # streaming
            V[k, 0] -= a * V[k, 1] * dt
        Ts = np.zeros(2)
        for k in range(n):
            s = 0 if k < n0 else 1
            for p in range(d):
                Ts[s] += masses[s] * V[k, p] * V[k, p]
        Ts[0] /= d * n0
        Ts[1] /= d * n1
        loss = 0.0
        for pair in range(4):
            i = pair // 2
            j = pair % 2
            sig = sigma[i, j]
            mi = masses[i]
            mj = masses[j]
            mr = mi * mj / (mi + mj)
            u_ij = math.sqrt(Ts[i] / mi + Ts[j] / mj)
            shear = sd * a * sig / 2.0
            wmax = bd * kappa[i, j] * u_ij + shear
            x = 0.5 * cnt[i] * n_dens[j] * chi[i, j] * sig ** (d - 1) * wmax * dt + remainder[i, j]
            ncand = int(math.floor(x))
            remainder[i, j] = x - ncand
            acc[_CANDIDATES + pair] += ncand
            for _ in range(ncand):
                k = start[i] + int(next_double(rng) * cnt[i])
                if i == j:
                    l = start[i] + int(next_double(rng) * (cnt[i] - 1))
                    if l >= k:
                        l += 1
                else:
                    l = start[j] + int(next_double(rng) * cnt[j])
                wx = V[k, 0] - V[l, 0]
                wy = V[k, 1] - V[l, 1]
                wz = V[k, 2] - V[l, 2] if d == 3 else 0.0
                wn = math.sqrt(wx * wx + wy * wy + wz * wz)
                W = bd * wn + shear
                if W > wmax:
                    kappa[i, j] = (W - shear) / (bd * u_ij)
                    wmax = W
                if not (next_double(rng) * wmax < W):
                    continue
                hemi = wn > 0.0 and next_double(rng) * W < bd * wn
                ez = 2.0 * next_double(rng) - 1.0
                phi = 2.0 * math.pi * next_double(rng)
                r = math.sqrt(max(0.0, 1.0 - ez * ez))
                sx = r * math.cos(phi)
                sy = r * math.sin(phi)
                sz = ez
                if hemi:
                    sx = wx / wn + sx
                    sy = wy / wn + sy
                    sz = wz / wn + sz
                    ns = math.sqrt(sx * sx + sy * sy + sz * sz)
                    sx /= ns
                    sy /= ns
                    sz /= ns
                ws = wx * sx + wy * sy + wz * sz
                gs = ws - a * sig * sx * sy
                if not (gs > 0.0 and next_double(rng) * (max(0.0, ws) + a * sig * 0.5) < gs):
                    continue
                J = mr * (1.0 + alpha[i, j]) * gs
                V[k, 0] -= J / mi * sx
                V[k, 1] -= J / mi * sy
                V[l, 0] += J / mj * sx
                V[l, 1] += J / mj * sy
                if d == 3:
                    V[k, 2] -= J / mi * sz
                    V[l, 2] += J / mj * sz
                loss += 0.5 * mr * (1.0 - alpha[i, j] ** 2) * gs * gs
                acc[_ACCEPTED + pair] += 1
        e_after = 0.0
        for k in range(n):
            m = masses[0] if k < n0 else masses[1]
            for p in range(d):
                e_after += 0.5 * m * V[k, p] * V[k, p]
        e_target = e_after + w_loss * loss - w_heat * (e_after + loss - e_start)
        lam = math.sqrt(e_target / e_after)
        pxy = 0.0
        for k in range(n):  # thermostat and the kinetic pressure sum
            m = masses[0] if k < n0 else masses[1]
            for p in range(d):
                V[k, p] *= lam
            pxy += m * V[k, 0] * V[k, 1]
        acc[K.ACC_PK + 1] += dt * pxy
        acc[K.ACC_TIME] += dt
    return 0


# --------------------------------------------------------------------------- setup
def mixture(N):
    d = 3
    x1 = 0.5
    m = np.array([10.0, 1.0])
    s = np.array([0.5, 1.0])
    phi = 0.2
    n = phi / ((math.pi / 6.0) * (x1 * s[0] ** 3 + (1 - x1) * s[1] ** 3))
    n_dens = np.array([x1 * n, (1 - x1) * n])
    sigma = 0.5 * (s[:, None] + s[None, :])
    chi = np.full((2, 2), 1.6)
    alpha = np.full((2, 2), 0.7)
    m12 = m[0] * m[1] / m.sum()
    nu_coef = math.sqrt(math.pi) * n * sigma[0, 1] ** 2 * math.sqrt(2.0 / m12)
    a = 0.1 * nu_coef  # a* = 0.1 at T = 1
    lam11 = 1.0 / (math.sqrt(2.0) * math.pi * n_dens[0] * sigma[0, 0] ** 2)
    dt = 5e-3 * lam11 / math.sqrt(2.0 / m[0])
    n0 = int(N * x1)
    return dict(
        d=d, masses=m, sigma=sigma, n_dens=n_dens, chi=chi, alpha=alpha, a=a, dt=dt, nu_coef=nu_coef, n0=n0, n1=N - n0
    )


def timed(fn):
    w0, c0 = time.perf_counter(), time.thread_time()
    fn()
    return time.perf_counter() - w0, time.thread_time() - c0


def bench_lazy(N, repeats, collisions_per_repeat):
    p = mixture(N)
    st = K.init_state((p["n0"], p["n1"]), p["d"], p["masses"], 1.0, np.random.SeedSequence(N))
    args = (p["masses"], p["sigma"], p["n_dens"], p["chi"], p["alpha"], p["a"], p["dt"])
    tail = (1.0, 1.0, p["nu_coef"], (p["n0"], p["n1"]))
    acc = K.new_accumulators()
    K.run_steps(*st, *args, 20, *tail, acc)  # compile and settle the majorants
    per_step = 2.0 * acc[_ACC2.accepted : _ACC2.accepted + 4].sum() / (20 * N)
    nsteps = max(1, int(collisions_per_repeat / (0.5 * per_step * N)))
    K.run_steps(*st, *args, nsteps, *tail, K.new_accumulators())
    rows = []
    for _ in range(repeats):
        acc = K.new_accumulators()
        wall, cpu = timed(lambda acc=acc: K.run_steps(*st, *args, nsteps, *tail, acc))
        accepted = acc[_ACC2.accepted : _ACC2.accepted + 4].sum()
        cand = acc[_ACC2.candidates : _ACC2.candidates + 4].sum()
        rows.append((accepted / wall, accepted / cpu, cand / accepted, wall / nsteps, accepted / nsteps))
    return p, st, nsteps, rows, per_step


def bench_naive(N, st, p, nsteps):
    V = K.physical_velocities(st.v, st.frame)
    kappa, rem, rng = st.kappa.copy(), st.remainder.copy(), st.rng.copy()
    args = (p["masses"], p["sigma"], p["n_dens"], p["chi"], p["alpha"], p["a"], p["dt"])
    naive_run_steps(V, kappa, rem, rng, *args, 2, 1.0, 1.0, p["n0"], p["n1"], K.new_accumulators())
    acc = K.new_accumulators()
    wall, cpu = timed(lambda: naive_run_steps(V, kappa, rem, rng, *args, nsteps, 1.0, 1.0, p["n0"], p["n1"], acc))
    accepted = acc[_ACC2.accepted : _ACC2.accepted + 4].sum()
    return accepted / wall, accepted / cpu, wall / nsteps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 repeat, fewer collisions")
    opts = ap.parse_args()
    repeats = 1 if opts.quick else 5
    coll = 5e5 if opts.quick else 3e6
    print(
        f"ESMC kernel benchmark -- {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} logical CPUs, load average {os.getloadavg()[0]:.2f}"
    )
    for N in (100_000, 500_000):
        p, st, nsteps, rows, per_step = bench_lazy(N, repeats, coll)
        med = [statistics.median(r[c] for r in rows) for c in range(5)]
        print(
            f"\nN = {N:,}: dt = {p['dt']:.4g} (paper's 5e-3 lambda_11/V_01), "
            f"{2.0 * med[4] / N:.4f} collisions per particle per step, a* = 0.1"
        )
        print(
            f"  lazy kernel : {med[0]:.3g} accepted collisions/s (wall), "
            f"{med[1]:.3g} /s (CPU time), {med[2]:.2f} candidates per accepted "
            f"[median of {repeats} x {nsteps} steps, {med[4]:.0f} collisions/step]"
        )
        nv_steps = max(2, nsteps // 8)
        nw, nc, nstep = bench_naive(N, st, p, nv_steps)
        print(f"  naive eager : {nw:.3g} accepted collisions/s (wall), {nc:.3g} /s (CPU time) [{nv_steps} steps]")
        print(
            f"  speed-up    : {med[0] / nw:.1f}x (wall), {med[1] / nc:.1f}x (CPU); "
            f"time per step {med[3] * 1e3:.2f} ms vs {nstep * 1e3:.2f} ms"
        )
    print("\ntarget: >= 1e7 accepted collisions/s/core")


if __name__ == "__main__":
    main()
