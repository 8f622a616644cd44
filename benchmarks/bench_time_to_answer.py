"""Core-seconds to a 1 % error on eta* and eta_c*: kinmix's default estimator against the plain baseline.

Both measured in one run on the Fig. 1 mixture (x1 = 1/2, m1/m2 = 4, sigma1/sigma2 = 2,
phi = 0.1, alpha = 0.8), N = 2e4, dt = 0.02 of the shortest mean free time:

* **plain**: :mod:`plain_esmc` -- an O(N)-per-step numba ESMC, the paper's transient
  protocol from a0* = 0.4, per-replica fit c0 + c2 a*^2, 200 collisions per particle;
  core-s to 1 % = (CPU s per replica) x (replica scatter / (0.01 mean))^2.
* **kinmix**: ``Simulator.run(RunConfig(workers=1, ...))`` at the defaults (steady,
  a* = 0.05 and 0.1 extrapolated, 4 replicas x 500 collisions per particle); core-s
  to 1 % = (CPU s of the run) x (reported calibrated error / (0.01 value))^2.

    python benchmarks/bench_time_to_answer.py [--replicas 12]

The ratio plain / kinmix is the figure of the ESMC speed goal (30x).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import plain_esmc as P  # noqa: E402

from kinmix import Mixture  # noqa: E402
from kinmix.esmc import RunConfig, Simulator  # noqa: E402

QUANTITIES = ("eta", "eta_c")


def kinmix_core_seconds(seed: int = 0) -> dict:
    sim = Simulator(Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8))
    sim.run(RunConfig(particles=2000, replicas=1, collisions_per_particle=5, shear_rates=(0.1,)))  # compile
    cpu = time.process_time()
    res = sim.run(RunConfig(particles=20000, workers=1, seed=seed))
    cpu = time.process_time() - cpu
    out = {"cpu_s": cpu, "converged": res.converged, "collisions": res.collisions}
    for q in QUANTITIES:
        e = res.estimates[q]
        out[q] = {"value": e.value, "err": e.err, "core_s": cpu * (e.err / (0.01 * e.value)) ** 2}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicas", type=int, default=12, help="plain transient replicas (default 12)")
    args = ap.parse_args()
    plain = P.time_to_error(P.FIG1, quantity=QUANTITIES, N=20000, a0=0.4, cpp=200.0, dt=0.02,
                            replicas=args.replicas, seed=1000)
    mine = kinmix_core_seconds()
    print(f"plain : {plain['collisions_per_cpu_s']:.3g} accepted collisions per CPU s, "
          f"{plain['cpu_per_replica_s']:.1f} CPU s per replica, {plain['replicas']} replicas")
    print(f"kinmix: {mine['collisions'] / mine['cpu_s']:.3g} accepted collisions per CPU s end to end, "
          f"{mine['cpu_s']:.1f} CPU s, converged={mine['converged']}")
    print("| quantity | plain: value, core-s to 1 % | kinmix: value +- err, core-s to 1 % | plain / kinmix |")
    print("|---|---|---|---|")
    for q in QUANTITIES:
        p, k = plain[q], mine[q]
        print(f"| {q} | {p['mean']:.4f}, {p['core_s']:.1f} | {k['value']:.4f} +- {k['err']:.4f}, "
              f"{k['core_s']:.1f} | {p['core_s'] / k['core_s']:.2f}x |")


if __name__ == "__main__":
    main()
