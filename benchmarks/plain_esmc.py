"""A plain, independent ESMC (DSMC for the Enskog equation): the baseline of the speed benchmark.

Binary mixture of smooth inelastic hard spheres (d = 3) in simple shear flow, the
paper's *transient* protocol (Sec. V, with ERRATA items 2, 6, 7). Written on purpose
as a straightforward code -- it shares nothing with :mod:`kinmix.esmc` except the
mixture data (masses, diameters, densities, restitution, contact values chi_ij):

* every particle is touched every step (streaming ``V_x -= a V_y dt/2`` twice, the
  kinetic moments and the thermostat rescaling): O(N) work per step plus the
  collisions; no lazy frame, no incremental moments, no prefetch, no fastmath;
* random numbers: numba's ``np.random`` (MT19937) inside ``@njit``, seeded once per
  replica with ``np.random.seed(seed)`` in jitted code.

One time step (Strang-symmetric)
--------------------------------
1. Stream ``dt/2``: ``V_x -= a V_y dt/2`` for all particles; then the partial
   temperatures ``T_s = m_s sum_{k in s} V_k^2 / (3 N_s)`` and ``T`` (for the
   majorants and the normalisation of the collisional stress of this step).
2. Collisions, ordered pairs (0,0), (0,1), (1,0), (1,1). ``u = sqrt(T_i/m_i + T_j/m_j)``,
   majorant ``W = kappa_ij u + a sigma_ij / 2`` of ``g.s`` (``kappa_ij`` starts at 5
   and is raised to ``(g.s - a sigma_ij/2)/u`` whenever a candidate has ``g.s > W``,
   which is then also the new ``W``). Candidates: ``floor(x)``,
   ``x = (1/2) N_i (4 pi sigma_ij^2 n_j chi_ij W) dt + remainder_ij`` (eq. 5.5 with
   ``omega_max = 4 pi sigma^2 n_j chi_ij W``, ERRATA 2; the fractional part is
   carried over). For each: ``k`` uniform in species i, ``l`` uniform in species j
   (``l != k``), ``s`` uniform on the unit sphere, ``g.s = (V_k - V_l).s -
   a sigma_ij s_x s_y`` (``g = V_k - V_l - a sigma_ij s_y e_x``, Lagrangian frame);
   accept with probability ``max(0, g.s)/W`` (so the accepted rate is the Enskog
   ``n_j chi_ij sigma_ij^2 integral ds max(0, g.s)``). Accepted:
   ``J = m_ij (1 + alpha_ij) g.s``, ``V_k -= (J/m_i) s``, ``V_l += (J/m_j) s``;
   accumulate ``J sigma_ij s s^T`` (``P^c = (n/(N dt)) sum``, ERRATA 6) and the
   inelastic loss ``(1/2) m_ij (1 - alpha_ij^2) (g.s)^2`` (ERRATA 7).
3. Stream ``dt/2`` (all particles), accumulating the total momentum, kinetic energy
   and ``M = sum m V V^T``.
4. Gaussian thermostat restoring the inelastic loss only (transient protocol: the
   viscous heating stays, T grows and ``a* = a/nu(T)`` decays):
   ``V <- lambda (V - V_cm)`` with ``lambda = sqrt((E_c + loss)/E_c)``, ``E_c`` the
   energy of the centre-of-mass-free velocities. (Subtracting ``V_cm``, which is zero
   up to round-off, keeps the thermostat from amplifying round-off momentum.)

The kinetic stress is sampled at the end of each step (after step 4):
``P^k/(nT) = M/(N T)`` with ``M = lambda^2 (M - M_tot V_cm V_cm^T)``; the collisional
stress of the step is normalised with the ``T`` of step 1 (the collision stage), and
so is ``a* = a/nu(T)``. Samples are time averages over about ``sample_every``
collisions per particle; the time step is re-chosen before each sample as
``dt = dt_frac / max_ij nu_ij(T_s)`` (``nu_ij`` the Maxwellian Enskog frequency of
one particle of i with species j, so dt is ``dt_frac`` of the shortest mean free time).

Reduced units (eqs. 5.1.1-5.1.2): ``nu = sqrt(pi) n sigma_12^2 sqrt(2T/m_12)``,
``eta* = nu eta/(nT)``, ``a* = a/nu``, ``eta_k* = -P^k_xy/(nT a*)``,
``eta_c* = -P^c_xy/(nT a*)``.

Run:  python benchmarks/plain_esmc.py [--quick] [--particles 20000] [--replicas 6]
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

# sample columns
COLUMNS = (
    "cpp",
    "duration",
    "T",
    "astar",
    "pk_xx",
    "pk_yy",
    "pk_zz",
    "pk_xy",
    "pc_xx",
    "pc_yy",
    "pc_zz",
    "pc_xy",
    "t1",
    "t2",
    "zeta",
    "accepted",
    "candidates",
    "exceedances",
)
COL = {c: i for i, c in enumerate(COLUMNS)}

# accumulator slots of the kernel (one chunk of steps)
A_TIME, A_PK, A_PC, A_ASTAR, A_TS, A_ZETA, A_ACC, A_CAND, A_EXC = 0, 1, 5, 9, 10, 12, 13, 14, 15
A_SIZE = 16

FIG1 = dict(x1=0.5, mass_ratio=4.0, diameter_ratio=2.0, phi=0.1, alpha=0.8)


# ----------------------------------------------------------------------------- kernel
@njit
def seed_rng(seed):
    np.random.seed(seed)


@njit
def maxwellian(n0, n1, masses, T0):
    """Normal velocities with variance T0/m_s per component, zero mean per species."""
    n = n0 + n1
    V = np.empty((n, 3))
    for s in range(2):
        lo = 0 if s == 0 else n0
        hi = n0 if s == 0 else n
        sd = math.sqrt(T0 / masses[s])
        mean = np.zeros(3)
        for k in range(lo, hi):
            for c in range(3):
                V[k, c] = sd * np.random.standard_normal()
                mean[c] += V[k, c]
        for k in range(lo, hi):
            for c in range(3):
                V[k, c] -= mean[c] / (hi - lo)
    return V


@njit
def run_steps(V, n0, n1, masses, sigma, dens, chi, alpha, a, dt, nsteps, thermostat, kappa, remainder, nu_coef, acc):
    """Advance ``nsteps`` plain ESMC steps in place; add the chunk's sums to ``acc``.

    Returns 0, or 1 if the kinetic energy became non-finite or non-positive.
    """
    n = n0 + n1
    half = 0.5 * a * dt
    mtot = n0 * masses[0] + n1 * masses[1]
    four_pi = 4.0 * math.pi
    two_pi = 2.0 * math.pi
    Ts = np.zeros(2)
    for _step in range(nsteps):
        # 1. half stream, partial temperatures
        e0 = 0.0
        for k in range(n0):
            V[k, 0] -= half * V[k, 1]
            e0 += V[k, 0] * V[k, 0] + V[k, 1] * V[k, 1] + V[k, 2] * V[k, 2]
        e1 = 0.0
        for k in range(n0, n):
            V[k, 0] -= half * V[k, 1]
            e1 += V[k, 0] * V[k, 0] + V[k, 1] * V[k, 1] + V[k, 2] * V[k, 2]
        Ts[0] = masses[0] * e0 / (3.0 * n0)
        Ts[1] = masses[1] * e1 / (3.0 * n1)
        T_mid = (masses[0] * e0 + masses[1] * e1) / (3.0 * n)
        if not (T_mid > 0.0 and T_mid < 1e300):
            return 1
        # 2. collisions
        loss = 0.0
        pxx = 0.0
        pyy = 0.0
        pzz = 0.0
        pxy = 0.0
        for pair in range(4):
            i = pair // 2
            j = pair % 2
            si = 0 if i == 0 else n0
            ni = n0 if i == 0 else n1
            sj = 0 if j == 0 else n0
            nj = n0 if j == 0 else n1
            sig = sigma[i, j]
            mij = masses[i] * masses[j] / (masses[i] + masses[j])
            fac = mij * (1.0 + alpha[i, j])
            ci = fac / masses[i]
            cj = fac / masses[j]
            lossfac = 0.5 * mij * (1.0 - alpha[i, j] * alpha[i, j])
            u = math.sqrt(Ts[i] / masses[i] + Ts[j] / masses[j])
            shift = 0.5 * a * sig
            W = kappa[i, j] * u + shift
            x = 0.5 * ni * four_pi * sig * sig * dens[j] * chi[i, j] * W * dt + remainder[i, j]
            ncand = int(math.floor(x))
            remainder[i, j] = x - ncand
            acc[A_CAND] += ncand
            for _ in range(ncand):
                k = si + int(np.random.random() * ni)
                if i == j:
                    l = si + int(np.random.random() * (ni - 1))
                    if l >= k:
                        l += 1
                else:
                    l = sj + int(np.random.random() * nj)
                z = 2.0 * np.random.random() - 1.0
                ph = two_pi * np.random.random()
                r = math.sqrt(max(0.0, 1.0 - z * z))
                sx = r * math.cos(ph)
                sy = r * math.sin(ph)
                sz = z
                gs = (V[k, 0] - V[l, 0]) * sx + (V[k, 1] - V[l, 1]) * sy + (V[k, 2] - V[l, 2]) * sz - a * sig * sx * sy
                if gs > W:
                    kappa[i, j] = (gs - shift) / u
                    W = gs
                    acc[A_EXC] += 1.0
                if np.random.random() * W < gs:
                    dk = ci * gs
                    dl = cj * gs
                    V[k, 0] -= dk * sx
                    V[k, 1] -= dk * sy
                    V[k, 2] -= dk * sz
                    V[l, 0] += dl * sx
                    V[l, 1] += dl * sy
                    V[l, 2] += dl * sz
                    js = fac * gs * sig
                    pxx += js * sx * sx
                    pyy += js * sy * sy
                    pzz += js * sz * sz
                    pxy += js * sx * sy
                    loss += lossfac * gs * gs
                    acc[A_ACC] += 1.0
        # 3. half stream, momentum, energy and second moments
        px = 0.0
        py = 0.0
        pz = 0.0
        mxx = 0.0
        myy = 0.0
        mzz = 0.0
        mxy = 0.0
        for k in range(n):
            m = masses[0] if k < n0 else masses[1]
            V[k, 0] -= half * V[k, 1]
            vx = V[k, 0]
            vy = V[k, 1]
            vz = V[k, 2]
            px += m * vx
            py += m * vy
            pz += m * vz
            mxx += m * vx * vx
            myy += m * vy * vy
            mzz += m * vz * vz
            mxy += m * vx * vy
        # 4. thermostat (restores the inelastic loss only) and centre-of-mass removal
        cx = px / mtot
        cy = py / mtot
        cz = pz / mtot
        mxx -= mtot * cx * cx
        myy -= mtot * cy * cy
        mzz -= mtot * cz * cz
        mxy -= mtot * cx * cy
        e_c = 0.5 * (mxx + myy + mzz)
        if not (e_c > 0.0 and e_c < 1e300):
            return 1
        lam = math.sqrt((e_c + loss) / e_c) if thermostat else 1.0
        for k in range(n):
            V[k, 0] = lam * (V[k, 0] - cx)
            V[k, 1] = lam * (V[k, 1] - cy)
            V[k, 2] = lam * (V[k, 2] - cz)
        l2 = lam * lam
        T_end = l2 * (mxx + myy + mzz) / (3.0 * n)
        # 5. accumulate (reduced units)
        acc[A_TIME] += dt
        w = dt * l2 / (n * T_end)
        acc[A_PK + 0] += w * mxx
        acc[A_PK + 1] += w * myy
        acc[A_PK + 2] += w * mzz
        acc[A_PK + 3] += w * mxy
        w = 1.0 / (n * T_mid)
        acc[A_PC + 0] += w * pxx
        acc[A_PC + 1] += w * pyy
        acc[A_PC + 2] += w * pzz
        acc[A_PC + 3] += w * pxy
        nu = nu_coef * math.sqrt(T_mid)
        acc[A_ASTAR] += dt * a / nu
        acc[A_TS + 0] += dt * Ts[0] / T_mid
        acc[A_TS + 1] += dt * Ts[1] / T_mid
        acc[A_ZETA] += loss / (1.5 * n * T_mid * nu)
    return 0


# ----------------------------------------------------------------------------- driver
class Params:
    """What the kernel needs of a mixture (simulation units, T0 = 1)."""

    def __init__(self, mixture, N, chi=None):
        from kinmix import Mixture, registry

        if isinstance(mixture, dict):
            mixture = Mixture.from_ratios(**mixture)
        if mixture.dim != 3:
            raise ValueError("plain_esmc is for d = 3")
        self.mixture = mixture
        self.masses = np.ascontiguousarray(mixture.masses, dtype=float)
        self.sigma = np.ascontiguousarray(mixture.sigma_ij, dtype=float)
        self.dens = np.ascontiguousarray(mixture.densities, dtype=float)
        self.alpha = np.ascontiguousarray(mixture.alpha_ij, dtype=float)
        pc = registry.get("chi", chi or "grundke-henderson")
        self.chi = np.ascontiguousarray(pc.chi(mixture), dtype=float)
        self.n = float(mixture.number_density)
        m12 = self.masses[0] * self.masses[1] / (self.masses[0] + self.masses[1])
        # nu(T) = nu_coef sqrt(T), eq. (5.1.2)
        self.nu_coef = math.sqrt(math.pi) * self.n * self.sigma[0, 1] ** 2 * math.sqrt(2.0 / m12)
        self.n0 = int(round(float(mixture.x1) * N))
        self.n1 = int(N) - self.n0
        if min(self.n0, self.n1) < 2:
            raise ValueError("need at least 2 particles of each species")

    def pair_rates(self, Ts):
        """Maxwellian Enskog frequency of one particle of i colliding with species j."""
        m = self.masses
        u = np.sqrt(Ts[:, None] / m[:, None] + Ts[None, :] / m[None, :])
        return self.dens[None, :] * self.chi * self.sigma**2 * math.pi * math.sqrt(8.0 / math.pi) * u


def partial_temperatures(V, p):
    e = (V * V).sum(axis=1)
    return np.array([p.masses[0] * e[: p.n0].sum() / (3 * p.n0), p.masses[1] * e[p.n0 :].sum() / (3 * p.n1)])


def run_replica(
    mixture_params, N=20000, a0=0.4, cpp=200.0, seed=1, dt=0.02, sample_every=0.5, thermostat=True, kappa0=5.0
):
    """One transient replica: Maxwellian at T0 = 1, constant a = a0 nu(T0), ``cpp`` collisions
    per particle (``2 accepted / N``).

    Returns a dict: ``samples`` (rows of :data:`COLUMNS`, time averages over each
    sample), ``accepted``, ``kernel_s`` (wall seconds inside the kernel),
    ``cpu_s`` (CPU seconds of this thread inside the kernel), ``steps``.
    """
    p = mixture_params if isinstance(mixture_params, Params) else Params(mixture_params, N)
    seed_rng(int(seed))
    V = maxwellian(p.n0, p.n1, p.masses, 1.0)
    a = float(a0) * p.nu_coef
    kappa = np.full((2, 2), float(kappa0))
    remainder = np.zeros((2, 2))
    x = np.array([p.n0, p.n1]) / (p.n0 + p.n1)
    accepted = 0.0
    steps = 0
    rows = []
    wall = cpu = 0.0
    Nn = p.n0 + p.n1
    while 2.0 * accepted / Nn < cpp:
        Ts = partial_temperatures(V, p)
        rates = p.pair_rates(Ts)
        step = dt / float(rates.max())
        per_particle = float(np.sum(x[:, None] * rates))  # collisions per particle per unit time
        want = min(sample_every, cpp - 2.0 * accepted / Nn)
        nsteps = max(1, int(math.ceil(want / (per_particle * step))))
        acc = np.zeros(A_SIZE)
        t0, c0 = time.perf_counter(), time.thread_time()
        status = run_steps(
            V,
            p.n0,
            p.n1,
            p.masses,
            p.sigma,
            p.dens,
            p.chi,
            p.alpha,
            a,
            step,
            nsteps,
            bool(thermostat),
            kappa,
            remainder,
            p.nu_coef,
            acc,
        )
        wall += time.perf_counter() - t0
        cpu += time.thread_time() - c0
        if status != 0:
            raise RuntimeError(f"replica {seed}: bad kinetic energy after {steps} steps")
        steps += nsteps
        accepted += acc[A_ACC]
        tt = acc[A_TIME]
        T = float(((V * V).sum(axis=1) * np.where(np.arange(Nn) < p.n0, p.masses[0], p.masses[1])).sum() / (3 * Nn))
        rows.append(
            [
                2.0 * accepted / Nn,
                tt,
                T,
                acc[A_ASTAR] / tt,
                *(acc[A_PK : A_PK + 4] / tt),
                *(acc[A_PC : A_PC + 4] / tt),
                acc[A_TS] / tt,
                acc[A_TS + 1] / tt,
                acc[A_ZETA] / tt,
                acc[A_ACC],
                acc[A_CAND],
                acc[A_EXC],
            ]
        )
    return {
        "samples": np.array(rows),
        "accepted": accepted,
        "kernel_s": wall,
        "cpu_s": cpu,
        "steps": steps,
        "kappa": kappa.copy(),
    }


def observables(samples):
    s = samples
    a = s[:, COL["astar"]]
    with np.errstate(divide="ignore", invalid="ignore"):
        eta_k = -s[:, COL["pk_xy"]] / a
        eta_c = -s[:, COL["pc_xy"]] / a
        eta = eta_k + eta_c
    return {
        "astar": a,
        "eta_k": eta_k,
        "eta_c": eta_c,
        "eta": eta,
        "pressure_k": s[:, [COL["pk_xx"], COL["pk_yy"], COL["pk_zz"]]].mean(axis=1),
        "pressure_c": s[:, [COL["pc_xx"], COL["pc_yy"], COL["pc_zz"]]].mean(axis=1),
        "temperature_ratio": s[:, COL["t1"]] / s[:, COL["t2"]],
        "zeta": s[:, COL["zeta"]],
    }


def fit_c0(samples, quantity="eta", skip=0.25, weighted=False, return_c2=False):
    """``c0`` of the least-squares fit ``y(a*) = c0 + c2 a*^2`` over the samples after the
    first ``skip`` of the run (fraction of its collisions per particle; a number >= 1 is
    a fixed count of collisions per particle). ``weighted``: weight samples by duration."""
    if isinstance(samples, dict):
        samples = samples["samples"]
    obs = observables(samples)
    cpp = samples[:, COL["cpp"]]
    cut = skip * cpp[-1] if skip < 1 else skip
    late = cpp >= cut
    y = obs[quantity][late]
    a2 = obs["astar"][late] ** 2
    A = np.stack([np.ones_like(a2), a2], axis=1)
    if weighted:
        w = np.sqrt(samples[late, COL["duration"]])
        A, y = A * w[:, None], y * w
    (c0, c2), *_ = np.linalg.lstsq(A, y, rcond=None)
    return (float(c0), float(c2)) if return_c2 else float(c0)


def warmup():
    """Compile the kernel (outside any timing)."""
    run_replica(FIG1, N=400, cpp=1.0, seed=12345)


def time_to_error(
    mixture=FIG1,
    target=0.01,
    quantity="eta",
    N=20000,
    a0=0.4,
    cpp=200.0,
    dt=0.02,
    replicas=6,
    seed=1,
    skip=0.25,
    until_reached=False,
    max_replicas=200,
    verbose=False,
):
    """Core-seconds for the replica mean of ``c0`` (quantity ``eta``, ``eta_c``, ... or a tuple
    of them) to reach relative standard error ``target``.

    Runs ``replicas`` replicas one after the other on one core (``until_reached``: keeps
    adding replicas until the target is met, at most ``max_replicas``). Per quantity:
    ``mean``, ``scatter`` (replica standard deviation), ``sem``, ``replicas_needed =
    (scatter/(target mean))^2`` and ``core_s = core seconds per replica x replicas_needed``.
    A replica's core seconds are the CPU time of the kernel thread (numba compile time
    excluded); ``wall_s`` is the same in wall-clock seconds.
    """
    quantities = (quantity,) if isinstance(quantity, str) else tuple(quantity)
    p = Params(mixture, N)
    warmup()
    c0s = {q: [] for q in quantities}
    cpu, wall, accepted = [], [], []
    r = 0
    while True:
        out = run_replica(p, N=N, a0=a0, cpp=cpp, seed=seed + r, dt=dt)
        r += 1
        cpu.append(out["cpu_s"])
        wall.append(out["kernel_s"])
        accepted.append(out["accepted"])
        for q in quantities:
            c0s[q].append(fit_c0(out["samples"], q, skip=skip))
        if verbose:
            print(
                f"  replica {r}: "
                + "  ".join(f"c0[{q}]={c0s[q][-1]:.4f}" for q in quantities)
                + f"  cpu {out['cpu_s']:.1f} s  wall {out['kernel_s']:.1f} s  "
                f"{out['accepted'] / out['cpu_s']:.3e} coll/cpu-s  a*_end={out['samples'][-1, COL['astar']]:.3f}",
                flush=True,
            )
        if r < replicas:
            continue
        if not until_reached or r >= max_replicas:
            break
        vals = np.array(c0s[quantities[0]])
        if vals.std(ddof=1) / math.sqrt(r) < target * abs(vals.mean()) and all(
            np.std(c0s[q], ddof=1) / math.sqrt(r) < target * abs(np.mean(c0s[q])) for q in quantities
        ):
            break
    per_rep_cpu = float(np.mean(cpu))
    res = {
        "replicas": r,
        "cpu_per_replica_s": per_rep_cpu,
        "wall_per_replica_s": float(np.mean(wall)),
        "accepted_per_replica": float(np.mean(accepted)),
        "collisions_per_cpu_s": float(np.sum(accepted) / np.sum(cpu)),
        "collisions_per_wall_s": float(np.sum(accepted) / np.sum(wall)),
    }
    for q in quantities:
        v = np.array(c0s[q])
        mean, sd = float(v.mean()), float(v.std(ddof=1)) if r > 1 else float("nan")
        need = (sd / (target * abs(mean))) ** 2
        res[q] = {
            "values": v.tolist(),
            "mean": mean,
            "scatter": sd,
            "sem": sd / math.sqrt(r),
            "replicas_needed": need,
            "core_s": per_rep_cpu * need,
            "core_s_run": float(np.sum(cpu)),
        }
    return res


def throughput(N, cpp=20.0, a0=0.4, seed=7, repeats=3, mixture=FIG1):
    """Accepted collisions per second of kernel time (best and median of ``repeats`` runs of
    ``cpp`` collisions per particle, transient protocol, compile time excluded)."""
    p = Params(mixture, N)
    warmup()
    cpu_rates, wall_rates = [], []
    for r in range(repeats):
        out = run_replica(p, N=N, a0=a0, cpp=cpp, seed=seed + r)
        cpu_rates.append(out["accepted"] / out["cpu_s"])
        wall_rates.append(out["accepted"] / out["kernel_s"])
    return {
        "N": N,
        "cpu_median": float(np.median(cpu_rates)),
        "cpu_best": float(max(cpu_rates)),
        "wall_median": float(np.median(wall_rates)),
        "wall_best": float(max(wall_rates)),
        "acceptance": float(out["samples"][:, COL["accepted"]].sum() / out["samples"][:, COL["candidates"]].sum()),
    }


def equilibrium_pressure(mixture=None, N=20000, cpp=40.0, warm=5.0, seed=3):
    """Collisional pressure ``p_c/(nT)`` of an elastic mixture at rest (a = 0, no thermostat)
    against the collisional part of eq. (3.11): ``(2 pi/3) sum_ij sigma_ij^3 chi_ij n_i n_j
    mu_ji (1 + alpha_ij) / n`` (T_i = T). Returns (measured, error, theory)."""
    mixture = mixture or dict(FIG1, alpha=1.0)
    p = Params(mixture, N)
    out = run_replica(p, N=N, a0=0.0, cpp=cpp, seed=seed, thermostat=False)
    s = out["samples"]
    s = s[s[:, COL["cpp"]] > warm]
    pc = observables(s)["pressure_c"]
    w = s[:, COL["duration"]]
    mean = float(np.sum(pc * w) / np.sum(w))
    nb = 10
    edges = np.linspace(0, len(pc), nb + 1).astype(int)
    bm = [np.sum(pc[i:j] * w[i:j]) / np.sum(w[i:j]) for i, j in zip(edges[:-1], edges[1:])]
    err = float(np.std(bm, ddof=1) / math.sqrt(nb))
    mix = p.mixture
    mu_ji = np.swapaxes(mix.mu_ij, 0, 1)
    n = p.dens
    theory = float(
        (2 * math.pi / 3) * np.sum(p.sigma**3 * p.chi * n[:, None] * n[None, :] * mu_ji * (1 + p.alpha)) / p.n
    )
    return mean, err, theory


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="a < 60 s run: 3 replicas of 100 coll/particle, N = 2e4 only")
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--replicas", type=int, default=6)
    ap.add_argument("--cpp", type=float, default=200.0, help="collisions per particle per replica")
    ap.add_argument("--a0", type=float, default=0.4)
    ap.add_argument("--dt", type=float, default=0.02, help="fraction of the shortest mean free time")
    ap.add_argument("--target", type=float, default=0.01)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--throughput-N",
        type=int,
        nargs="*",
        default=None,
        help="particle numbers for the throughput figure (default: N and 1e5)",
    )
    ap.add_argument("--no-equilibrium", action="store_true")
    args = ap.parse_args()
    if args.quick:
        args.replicas, args.cpp = 3, 100.0
    t_start = time.perf_counter()
    t0 = time.perf_counter()
    warmup()
    print(f"numba compile + warm-up: {time.perf_counter() - t0:.1f} s")

    sizes = (
        args.throughput_N
        if args.throughput_N is not None
        else ([args.particles] if args.quick else [args.particles, 100000])
    )
    for N in sizes:
        tp = throughput(N, cpp=10.0 if args.quick else 20.0, repeats=1 if args.quick else 3)
        print(
            f"throughput N={N}: {tp['cpu_median']:.3e} accepted collisions per CPU-second "
            f"(best {tp['cpu_best']:.3e}; wall {tp['wall_median']:.3e}/s), acceptance {tp['acceptance']:.3f}",
            flush=True,
        )

    if not args.no_equilibrium:
        pc, err, th = equilibrium_pressure(N=args.particles, cpp=20.0 if args.quick else 100.0)
        print(
            f"equilibrium (a=0, alpha=1): p_c/(nT) = {pc:.5f} +- {err:.5f}   eq. (3.11): {th:.5f}   "
            f"ratio {pc / th:.5f}",
            flush=True,
        )

    print(
        f"transient: Fig. 1 mixture {FIG1}, N={args.particles}, a0*={args.a0}, C={args.cpp:g} "
        f"coll/particle, first 25% discarded, dt={args.dt} mft, {args.replicas} replicas",
        flush=True,
    )
    res = time_to_error(
        FIG1,
        target=args.target,
        quantity=("eta", "eta_c", "eta_k"),
        N=args.particles,
        a0=args.a0,
        cpp=args.cpp,
        dt=args.dt,
        replicas=args.replicas,
        seed=args.seed,
        verbose=True,
    )
    print(
        f"per replica: {res['cpu_per_replica_s']:.2f} core-s ({res['wall_per_replica_s']:.2f} wall-s), "
        f"{res['accepted_per_replica']:.3e} accepted collisions, {res['collisions_per_cpu_s']:.3e} coll/core-s"
    )
    theory = {"eta": 0.927266, "eta_c": 0.195947, "eta_k": 0.731318}
    try:
        from kinmix import registry
        from kinmix.theory.state import homogeneous_state

        mix = Params(FIG1, args.particles).mixture
        st = homogeneous_state(mix, registry.get("chi", "grundke-henderson"), registry.get("thermostat", "gaussian"))
        r = registry.get("theory", "gdh").evaluate(st).as_dict()
        theory = {q: float(r[q]) for q in theory}
    except Exception as exc:  # theory is only a comparison
        print(f"(GDH theory from kinmix failed: {exc}; using stored values)")
    for q in ("eta", "eta_c", "eta_k"):
        e = res[q]
        print(
            f"{q + '*':7s} c0 = {e['mean']:.4f} +- {e['sem']:.4f} (scatter {e['scatter']:.4f}, "
            f"{100 * e['sem'] / e['mean']:.2f}%)  GDH {theory[q]:.4f}  ratio {e['mean'] / theory[q]:.4f}  "
            f"values " + " ".join(f"{v:.4f}" for v in e["values"])
        )
    for q in ("eta", "eta_c"):
        e = res[q]
        print(
            f"RESULT {q}*: {100 * args.target:g}% standard error needs {e['replicas_needed']:.1f} replicas x "
            f"{res['cpu_per_replica_s']:.2f} core-s = {e['core_s']:.1f} core-s"
        )
    print(f"total wall time of this script: {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
