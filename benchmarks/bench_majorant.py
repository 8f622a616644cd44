"""The collision majorants side by side: ``majorant = "pair"`` (the default) against ``"classes"``.

For each mixture (Fig. 1, Fig. 2 with m1/m2 = 10, and a stiff m1/m2 = 50) and each N, one
replica of the default steady run at the design's smallest a* (default time step and
sample_every, ``workers = 1``) is warmed up for 5 collisions per particle and then advanced
``L`` more by ``Replica.advance`` (the loop ``Simulator.run`` runs, samples and their rows
included, the speed classes built at the start of each batch and after every fold): printed
are the candidates per accepted collision and the accepted collisions per second, by wall
clock and by the process's CPU time (the cores may be shared: the two majorants alternate,
repeat after repeat, and the medians are given).

``--estimate`` also runs ``Simulator.run`` at the Fig. 2 mixture with each majorant (4
replicas, default design) and prints eta*, eta_c* and T1/T2 with their errors and the
difference in combined errors.

    python benchmarks/bench_majorant.py [--particles 20000,200000] [--repeats 3] [--estimate]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from kinmix import Mixture  # noqa: E402
from kinmix.esmc import RunConfig, Simulator  # noqa: E402
from kinmix.esmc import kernel as K  # noqa: E402

MIXTURES = {
    "Fig. 1": dict(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8),
    "Fig. 2 (m1/m2 = 10)": dict(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7),
    "m1/m2 = 50": dict(x1=0.5, mass_ratio=50, diameter_ratio=1, phi=0.1, alpha=0.8),
}
#: collisions per particle timed at each N (about 1e6 accepted collisions or more)
LENGTH = {20000: 60.0, 200000: 10.0, 500000: 5.0}


def _replica(sim, particles, majorant):
    cfg = sim.resolve(RunConfig(particles=particles, replicas=1, workers=1, seed=3, majorant=majorant))
    rep = sim.prepare(cfg)[0]
    rep.advance(5.0, cfg.time_step, cfg.sample_every)
    return rep, cfg


def _timed_advance(rep, cfg, length):
    acc0, cand0, exc0 = rep.accepted, rep.candidates, rep.exceedances
    w0, c0 = time.perf_counter(), time.process_time()
    rep.advance(rep.collisions_per_particle + length, cfg.time_step, cfg.sample_every)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    acc = rep.accepted - acc0
    return (rep.candidates - cand0) / acc, acc / wall, acc / cpu, rep.exceedances - exc0


def throughput(particles, repeats):
    print("| mixture | N | majorant | candidates / accepted | accepted/s (wall) | accepted/s (CPU) | exceedances |")
    print("|---|---|---|---|---|---|---|")
    for name, kwargs in MIXTURES.items():
        sim = Simulator(Mixture.from_ratios(**kwargs))
        for n in particles:
            reps = {m: _replica(sim, n, m) for m in K.MAJORANTS}
            runs: dict = {m: [] for m in K.MAJORANTS}
            for _ in range(repeats):
                for m in K.MAJORANTS:  # alternating
                    runs[m].append(_timed_advance(*reps[m], LENGTH.get(n, 5.0)))
            for m in K.MAJORANTS:
                ratio, wall, cpu, exc = (statistics.median(r[q] for r in runs[m]) for q in range(4))
                print(f"| {name} | {n:.0e} | {m} | {ratio:.2f} | {wall:.3g} | {cpu:.3g} | {exc:g} |", flush=True)
            speed = statistics.median(r[2] for r in runs["classes"]) / statistics.median(r[2] for r in runs["pair"])
            print(f"| {name} | {n:.0e} | classes / pair (CPU) | | | {speed:.2f} | |", flush=True)


def estimate():
    sim = Simulator(Mixture.from_ratios(**MIXTURES["Fig. 2 (m1/m2 = 10)"]))
    res = {}
    for m in K.MAJORANTS:
        c0 = time.process_time()
        r = sim.run(RunConfig(replicas=4, workers=1, seed=5, collisions_per_particle=200.0, majorant=m))
        res[m] = r
        print(f"{m}: {r.collisions} collisions, wall {r.wall_time_s:.1f} s, CPU {time.process_time() - c0:.1f} s")
    print("| quantity | pair | classes | difference / combined error |")
    print("|---|---|---|---|")
    for q in ("eta", "eta_k", "eta_c", "temperature_ratio"):
        a, b = res["pair"].estimates[q], res["classes"].estimates[q]
        z = (b.value - a.value) / math.hypot(a.err, b.err)
        print(f"| {q} | {a.value:.4g} +- {a.err:.2g} | {b.value:.4g} +- {b.err:.2g} | {z:+.2f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", default="20000,200000")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--estimate", action="store_true")
    args = ap.parse_args()
    throughput([int(float(x)) for x in args.particles.split(",")], args.repeats)
    if args.estimate:
        estimate()


if __name__ == "__main__":
    main()
