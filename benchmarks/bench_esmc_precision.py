"""Wall time for the ESMC to reach 1% standard error on eta_c*.

The case of the ESMC issue: d=3, x1=1/2, sigma1/sigma2=1/2, m1/m2=10, phi=0.2,
alpha=0.7.  Steady protocol, a* = 0.05 and 0.1 extrapolated in a*^2 (the
Navier-Stokes value), replicas run on all cores.  The run length doubles until
the relative standard error of the extrapolated eta_c* is below the target; the
wall time of that run is the figure.  Also prints the collision rate.

    python benchmarks/bench_esmc_precision.py [--target 0.01] [--particles 20000]
"""

import argparse
import os
import time

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--target", type=float, default=0.01)
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--replicas", type=int, default=4)
    ap.add_argument("--start", type=float, default=50.0, help="first run length, collisions per particle")
    ap.add_argument("--shear-rates", type=float, nargs="+", default=[0.05, 0.1])
    args = ap.parse_args()
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7)
    sim = Simulator(mix, theories=["gdh", "sm"])
    workers = os.cpu_count() or 1
    # compile once outside the timing
    sim.run(RunConfig(particles=400, replicas=1, collisions_per_particle=2, shear_rates=(0.1,)))
    cpp = args.start
    print(
        f"case: x1=0.5 m1/m2=10 sigma1/sigma2=0.5 phi=0.2 alpha=0.7; N={args.particles}, "
        f"R={args.replicas}, a*={args.shear_rates}, {workers} workers"
    )
    while True:
        cfg = RunConfig(
            particles=args.particles,
            replicas=args.replicas,
            seed=1,
            protocol="steady",
            shear_rates=tuple(args.shear_rates),
            collisions_per_particle=cpp,
            workers=workers,
        )
        t0 = time.perf_counter()
        res = sim.run(cfg)
        wall = time.perf_counter() - t0
        e = res.estimates["eta_c"]
        rel = e.err / e.value
        rate = res.collisions / wall
        print(
            f"C={cpp:7.0f} coll/particle  wall={wall:7.2f} s  collisions={res.collisions:.3e} "
            f"({rate:.3e}/s, {rate / workers:.3e}/s/core)  eta_c*={e.value:.4f} +- {e.err:.4f} "
            f"({100 * rel:.2f}%)  GDH {res.theories['gdh']['eta_c']:.4f}  SM {res.theories['sm']['eta_c']:.4f}  "
            f"eta*={res.estimates['eta'].value:.4f} +- {res.estimates['eta'].err:.4f} "
            f"(GDH {res.theories['gdh']['eta']:.4f})"
        )
        if rel < args.target:
            print(
                f"RESULT: {100 * args.target:.1f}% standard error on eta_c* reached in {wall:.1f} s on {workers} cores"
            )
            break
        cpp *= 2


if __name__ == "__main__":
    main()
