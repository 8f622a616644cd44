"""Time-step convergence of the ESMC: the measured quantities against dt.

Steady protocol at one reduced shear rate (default a* = 0.1, the larger of the
default pair), the same N, replicas and run length at every dt, for the Fig. 1
mixture and the benchmark mixture (m1/m2 = 10). Prints a Markdown table with
errors and, per quantity, the relative change from the smallest dt.

    python benchmarks/dt_convergence.py                 # about 10 minutes on 2 cores
    python benchmarks/dt_convergence.py --quick         # about 2 minutes, larger errors

Only the public API is used, so the same script measures an older kinmix.
"""

from __future__ import annotations

import argparse
import time

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator

MIXTURES = {
    "fig1": dict(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8),
    "bench": dict(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7),
}
QUANTITIES = ("eta", "eta_k", "eta_c", "temperature_ratio")
TIME_STEPS = (0.04, 0.02, 0.01, 0.005)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--astar", type=float, default=0.1)
    p.add_argument("--particles", type=int, default=4000)
    p.add_argument("--replicas", type=int, default=8)
    p.add_argument("--cpp", type=float, default=None, help="collisions per particle per replica")
    p.add_argument("--mixtures", default="fig1,bench")
    args = p.parse_args(argv)
    cpp = args.cpp or (1000.0 if args.quick else 5000.0)
    print(
        f"steady, a* = {args.astar}, N = {args.particles}, {args.replicas} replicas x {cpp:g} "
        "collisions per particle at every dt; warm-up >= 50"
    )
    for name in args.mixtures.split(","):
        sim = Simulator(Mixture.from_ratios(**MIXTURES[name]))
        rows = {}
        for dt in TIME_STEPS:
            t = time.perf_counter()
            res = sim.run(
                RunConfig(
                    particles=args.particles,
                    replicas=args.replicas,
                    collisions_per_particle=cpp,
                    shear_rates=(args.astar,),
                    time_step=dt,
                    warmup=50.0,
                    workers=2,
                    seed=int(dt * 1e5),
                )
            )
            rows[dt] = res.estimates
            print(f"  {name} dt={dt}: {time.perf_counter() - t:.1f} s", flush=True)
        print(f"\n{name}: {MIXTURES[name]}\n")
        print("| dt | " + " | ".join(QUANTITIES) + " |")
        print("|---|" + "---|" * len(QUANTITIES))
        finest = rows[TIME_STEPS[-1]]
        for dt in TIME_STEPS:
            cells = []
            for q in QUANTITIES:
                e, f = rows[dt][q], finest[q]
                rel = (e.value / f.value - 1) * 100
                cells.append(f"{e.value:.4f} +- {e.err:.4f} ({rel:+.2f} %)")
            print(f"| {dt} | " + " | ".join(cells) + " |")
        print()


if __name__ == "__main__":
    main()
