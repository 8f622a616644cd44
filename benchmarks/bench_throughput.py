"""ESMC throughput end to end, next to the kernel alone and the machine's limits.

Mixture: d = 3, x1 = 0.5, m1/m2 = 10, sigma1/sigma2 = 0.5, phi = 0.2, alpha = 0.7
(the default pair correlation), steady protocol at a* = 0.1, default time step and
sample_every, one replica, ``workers=1``. Printed, all measured in this run:

* the machine's limits: the inline xoshiro256++ generator (uniforms/s) and random
  gathers of 24-byte rows (3 float64) over 5e5 particles (and over 2e4, which fit in
  L2), indices precomputed and the rows prefetched a block of 64 ahead as the kernel
  does (gathers/s);
* the kernel alone (``kernel.run_steps`` at the time step ``Replica.advance`` picks):
  cost per candidate and per accepted collision (ns), candidates per accepted one;
* end to end: accepted collisions per second of ``Simulator.run`` (its own
  ``wall_time_s``, after a warm-up run that loads the compiled kernels), N = 2e4, 1e5,
  5e5;
* scaling: the time of (N, L), (2N, L) and (N, 2L) (L in collisions per particle)
  and the ratios to the first; the goal is <= 2.1.

Each figure is the median of the repeats (the cores may be shared: runs of the
compared cases alternate). Rates per CPU second (process time) are given beside the
wall-clock ones.

Run:  python benchmarks/bench_throughput.py  [--quick]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from kinmix import Mixture  # noqa: E402
from kinmix.esmc import RunConfig, Simulator  # noqa: E402
from kinmix.esmc import kernel as K  # noqa: E402
from kinmix.esmc.kernel import BLOCK, prefetch  # noqa: E402
from kinmix.esmc.rng import seed_states, xo_double  # noqa: E402

MIXTURE = dict(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7)
SHEAR_RATE = 0.1


# --------------------------------------------------------------- machine limits
@njit(nogil=True, cache=True)
def _draw_uniforms(rng, n):
    """``n`` uniforms from the inline generator (summed in four chains, so that the
    sum is not the bottleneck)."""
    s0 = rng[0]
    s1 = rng[1]
    s2 = rng[2]
    s3 = rng[3]
    t0 = 0.0
    t1 = 0.0
    t2 = 0.0
    t3 = 0.0
    for _ in range(n // 4):
        u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        t0 += u
        u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        t1 += u
        u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        t2 += u
        u, s0, s1, s2, s3 = xo_double(s0, s1, s2, s3)
        t3 += u
    rng[0] = s0
    rng[1] = s1
    rng[2] = s2
    rng[3] = s3
    return t0 + t1 + t2 + t3


@njit(nogil=True, cache=True)
def _gather_rows(v, idx, buf):
    """Copy the rows ``v[idx[t]]`` into ``buf`` (BLOCK, d) a block at a time, the block's
    rows prefetched first (as the kernel does); returns a checksum."""
    n = idx.shape[0]
    d = v.shape[1]
    last = d - 1
    total = 0.0
    for first in range(0, n, BLOCK):
        hi = min(n, first + BLOCK)
        for t in range(first, hi):
            prefetch(v, idx[t], 0)
            prefetch(v, idx[t], last)
        for t in range(first, hi):
            k = idx[t]
            for p in range(d):
                buf[t - first, p] = v[k, p]
        total += buf[0, 0]
    return total


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def machine_limits(repeats, n_draws, n_gathers, particles=(500_000, 20_000)):
    """Uniforms/s of the generator and gathers/s over each number of ``particles``."""
    rng = seed_states(1, 1)[0].copy()
    _draw_uniforms(rng, 1000)
    draws = []
    for _ in range(repeats):
        draws.append(n_draws / _timed(lambda: _draw_uniforms(rng, n_draws))[0])
    gathers = []
    buf = np.empty((BLOCK, 3))
    for n in particles:
        v = np.random.default_rng(0).standard_normal((n, 3))
        idx = np.random.default_rng(1).integers(0, n, n_gathers)
        _gather_rows(v, idx[:1000], buf)

        def gather(v=v, idx=idx):
            _gather_rows(v, idx, buf)

        gathers.append(statistics.median(n_gathers / _timed(gather)[0] for _ in range(repeats)))
    return statistics.median(draws), gathers


# ------------------------------------------------------------------- the kernel
_ACC2 = K.acc_slots(2)  # a binary's accumulator layout


def _config(particles, cpp):
    return RunConfig(
        particles=int(particles), replicas=1, workers=1, shear_rates=(SHEAR_RATE,), collisions_per_particle=float(cpp)
    )


def kernel_alone(sim, particles, collisions):
    """A function timing one repeat of run_steps (about ``collisions`` accepted ones), at
    the time step ``Replica.advance`` picks, after 5 collisions per particle: it returns
    (ns per candidate, ns per accepted, candidates per accepted, accepted/s wall, CPU)."""
    cfg = _config(particles, 1.0)
    rep = sim.prepare(cfg)[0]
    p, s = rep.params, rep.state
    rep.advance(5.0, cfg.time_step, cfg.sample_every)  # majorants settled
    dt = cfg.time_step / float(p.pair_rates(rep.temperatures()[0]).max())

    def steps(nsteps, acc):
        K.run_steps(
            s.v,
            s.frame,
            s.moments,
            s.kappa,
            s.remainder,
            s.rng,
            p.masses,
            p.sigma,
            p.densities,
            p.chi,
            p.alpha,
            rep.shear_rate,
            dt,
            nsteps,
            rep.weights[0],
            rep.weights[1],
            p.nu_coef,
            p.counts,
            acc,
        )

    acc = K.new_accumulators()
    steps(10, acc)
    nsteps = max(1, int(collisions / (acc[_ACC2.accepted : _ACC2.accepted + 4].sum() / 10)))

    def one():
        acc = K.new_accumulators()
        wall, cpu = _timed(lambda: steps(nsteps, acc))
        accepted = acc[_ACC2.accepted : _ACC2.accepted + 4].sum()
        cand = acc[_ACC2.candidates : _ACC2.candidates + 4].sum()
        return wall / cand * 1e9, wall / accepted * 1e9, cand / accepted, accepted / wall, accepted / cpu

    return one


def end_to_end(sim, particles, cpp):
    """(wall_time_s, accepted collisions, CPU seconds) of one Simulator.run."""
    c0 = time.process_time()
    res = sim.run(_config(particles, cpp))
    return res.wall_time_s, res.collisions, time.process_time() - c0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and collisions")
    opts = ap.parse_args()
    repeats = 3 if opts.quick else 5
    e2e_collisions = 5e6 if opts.quick else 3e7
    print(
        f"ESMC throughput -- {platform.processor() or platform.machine()}, {os.cpu_count()} logical CPUs, "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    rng_rate, (gather_rate, gather_small) = machine_limits(
        repeats, 20_000_000 if opts.quick else 100_000_000, 4_000_000 if opts.quick else 20_000_000
    )
    print(
        f"\nmachine limits: xoshiro256++ {rng_rate:.3g} uniforms/s ({1e9 / rng_rate:.2f} ns each); random "
        f"gathers of 24-byte rows, over 5e5 particles {gather_rate:.3g}/s ({1e9 / gather_rate:.2f} ns each), "
        f"over 2e4 {gather_small:.3g}/s ({1e9 / gather_small:.2f} ns)"
    )
    floor = 3e9 / rng_rate + 2e9 / gather_rate
    floor_small = 3e9 / rng_rate + 2e9 / gather_small
    print(
        f"  a candidate's least work (3 uniforms + 2 gathers): {floor:.2f} ns at N = 5e5, {floor_small:.2f} ns at 2e4"
    )

    sim = Simulator(Mixture.from_ratios(**MIXTURE))
    sim.run(_config(2000, 4.0))  # load the compiled kernels
    sizes = (20_000, 100_000, 500_000)
    print(
        "\n      N   kernel ns/cand  ns/accepted  cand/acc  kernel acc/s (wall, CPU)   end-to-end acc/s "
        "(wall, CPU)   e2e/kernel"
    )
    for n in sizes:
        kernel = kernel_alone(sim, n, e2e_collisions / 5)
        cpp = 2.0 * e2e_collisions / n
        krows, runs = [], []
        for _ in range(repeats):  # kernel and end to end alternate
            krows.append(kernel())
            runs.append(end_to_end(sim, n, cpp))
        ns_c, ns_a, ratio, k_wall, k_cpu = [statistics.median(r[c] for r in krows) for c in range(5)]
        e_wall = statistics.median(c / w for w, c, _ in runs)
        e_cpu = statistics.median(c / u for _, c, u in runs)
        print(
            f"{n:>7}  {ns_c:12.2f}  {ns_a:11.1f}  {ratio:8.2f}  {k_wall:12.3g} {k_cpu:10.3g}   "
            f"{e_wall:15.3g} {e_cpu:10.3g}   {e_wall / k_wall:10.3f}"
        )
    print(
        f"  (the machine's floor per candidate, 3 uniforms + 2 gathers: {floor_small:.2f} ns at 2e4, "
        f"{floor:.2f} ns at 5e5)"
    )

    n0, l0 = (20_000, 100.0) if opts.quick else (100_000, 200.0)
    cases = ((n0, l0), (2 * n0, l0), (n0, 2 * l0))
    times = {c: [] for c in cases}
    for _ in range(repeats):
        for c in cases:
            times[c].append(end_to_end(sim, *c)[:2])
    base = statistics.median(w for w, _ in times[cases[0]])
    print(
        f"\nscaling (Simulator.run wall_time_s, median of {repeats}):\n"
        "       N        L   collisions     time s   ratio   ns/collision"
    )
    for c in cases:
        t = statistics.median(w for w, _ in times[c])
        coll = statistics.median(n for _, n in times[c])
        print(f"{c[0]:>8} {c[1]:8g} {coll:12.4g} {t:10.3f} {t / base:7.3f} {1e9 * t / coll:10.1f}")
    print("\ngoal: >= 1e7 accepted collisions/s end to end; doubling N or L <= 2.1x the time")


if __name__ == "__main__":
    main()
