"""ESMC throughput against the number of species (accepted collisions per second, one core).

Mixtures: d = 3, s = 2, 3, 5 species of equal mole fractions with diameters spaced
evenly in [0.8, 1.25] and masses proportional to sigma^3, phi = 0.2, BMCSL contact
values, alpha = 0.8, a* = 0.1 held steady (thermostat weights (1, 1)), the run
defaults' time step and sample length. N = 2e4 and 1e5.

Each run: warm-up (compilation, majorants settled, 10 collisions per particle), then
the median of 3 repeats of ``Replica.advance`` over about 1e6 accepted collisions (the
whole sample loop: time step, steps, rows), per wall-clock second and per CPU second
of the calling thread (they differ when other processes share the cores). The last
column is the throughput relative to the binary's at the same N.

Run:  python benchmarks/bench_polydisperse_esmc.py  [--quick]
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

from kinmix.esmc import kernel as K  # noqa: E402
from kinmix.esmc import replica as R  # noqa: E402
from kinmix.parameters import RUN  # noqa: E402

SPECIES = (2, 3, 5)
PARTICLES = (20_000, 100_000)
PHI, ALPHA, ASTAR = 0.2, 0.8, 0.1


def bmcsl_chi(n_dens, diameters):
    """BMCSL contact values of hard spheres, chi_ij (s, s)."""
    xi2 = math.pi / 6 * float(np.sum(n_dens * diameters**2))
    xi3 = math.pi / 6 * float(np.sum(n_dens * diameters**3))
    h = diameters[:, None] * diameters[None, :] / (diameters[:, None] + diameters[None, :])
    return 1 / (1 - xi3) + 3 * xi2 * h / (1 - xi3) ** 2 + 2 * xi2**2 * h**2 / (1 - xi3) ** 3


def mixture(s, particles):
    """The kernel parameters of ``s`` species (see the module docstring)."""
    diameters = np.linspace(0.8, 1.25, s)
    masses = diameters**3
    counts = np.full(s, particles // s)
    counts[0] += particles - counts.sum()
    x = counts / particles
    n = PHI / (math.pi / 6 * float(np.sum(x * diameters**3)))
    sigma = 0.5 * (diameters[:, None] + diameters[None, :])
    m12 = masses[0] * masses[1] / (masses[0] + masses[1])
    nu_coef = math.sqrt(math.pi) * n * sigma[0, 1] ** 2 * math.sqrt(2.0 / m12)
    return R.KernelParams(
        dim=3,
        masses=masses,
        sigma=sigma,
        densities=x * n,
        chi=bmcsl_chi(x * n, diameters),
        alpha=np.full((s, s), ALPHA),
        nu_coef=nu_coef,
        counts=counts,
    )


def timed(fn):
    w0, c0 = time.perf_counter(), time.thread_time()
    fn()
    return time.perf_counter() - w0, time.thread_time() - c0


def bench(s, particles, repeats, collisions):
    """``(accepted/s wall, accepted/s CPU, candidates per accepted)``, medians of ``repeats``."""
    params = mixture(s, particles)
    state = K.init_state(params.counts, 3, params.masses, 1.0, np.random.SeedSequence([s, particles]))
    rep = R.Replica(params=params, state=state, shear_rate=ASTAR * params.nu_coef, weights=(1.0, 1.0), astar=ASTAR)
    time_step, sample_every = RUN["time_step"].default, RUN["sample_every"].default
    rep.advance(10.0, time_step, sample_every)
    per_repeat = 2.0 * collisions / particles
    rows = []
    for _ in range(repeats):
        accepted, candidates = rep.accepted, rep.candidates
        goal = rep.collisions_per_particle + per_repeat
        wall, cpu = timed(lambda goal=goal: rep.advance(goal, time_step, sample_every))
        done = rep.accepted - accepted
        rows.append((done / wall, done / cpu, (rep.candidates - candidates) / done))
    return [statistics.median(r[c] for r in rows) for c in range(3)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 repeat, fewer collisions")
    opts = ap.parse_args()
    repeats = 1 if opts.quick else 3
    collisions = 2e5 if opts.quick else 1e6
    print(
        f"ESMC throughput against the number of species -- {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} logical CPUs, load average {os.getloadavg()[0]:.2f}"
    )
    print("\n|      N |  s | accepted/s (wall) | accepted/s (CPU) | candidates/accepted | CPU rate / binary's |")
    print("|-------:|---:|------------------:|-----------------:|--------------------:|--------------------:|")
    for particles in PARTICLES:
        binary = None
        for s in SPECIES:
            wall, cpu, per = bench(s, particles, repeats, collisions)
            binary = cpu if s == 2 else binary
            print(f"| {particles:6d} | {s:2d} | {wall:17.3g} | {cpu:16.3g} | {per:19.2f} | {cpu / binary:19.2f} |")
    print("\ntarget: s = 5 within 20 % of the binary's throughput (issue 11, item 7)")


if __name__ == "__main__":
    main()
