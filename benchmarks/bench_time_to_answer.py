"""Core-seconds to a 1 % error on eta* and eta_c*: kinmix against the plain baseline.

All measured in one run, per mixture (:data:`MIXTURES`: a point of each figure and
two stiff ones), N = 2e4, dt = 0.02 of the shortest mean free time:

* **plain**: :mod:`plain_esmc` -- an O(N)-per-step numba ESMC, the paper's transient
  protocol from a0* = 0.4, per-replica fit c0 + c2 a*^2, 200 collisions per particle;
  core-s to 1 % = (CPU s per replica) x (replica scatter / (0.01 mean))^2.
* **0.1**: kinmix's estimator of release 0.1 (steady, a* = 0.05 and 0.1, a line in
  a*^2; 4 replicas x 500 collisions per particle and shear rate);
* **kinmix**: the defaults (steady, three shear rates designed from the Weissenberg
  number, a quadratic in a*^2, lengths 1125/225/150; 4 replicas);
  for both, core-s to 1 % = (CPU s of the run) x (reported calibrated error /
  (0.01 value))^2. Beside the default, the same run estimated with the
  Rao-Blackwellised collisional stress (``collisional="rao-blackwell"``; same CPU s).
* **target**: the CPU seconds ``Simulator.run`` actually takes with
  ``target_error=0.01`` on that quantity (``kinmix simulate --target-error 0.01``),
  and the error it reached -- what a user waits for, pilot and overshoot included --
  at N = 2e4 and 4000 (:data:`TARGET_PARTICLES`).

    python benchmarks/bench_time_to_answer.py [--replicas 12] [--mixtures fig1,fig2|all]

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
from kinmix.esmc.replica import ReplicaOutcome  # noqa: E402
from kinmix.limits import LEGACY_STEADY_SHEAR_RATES  # noqa: E402

QUANTITIES = ("eta", "eta_c")
#: the five figure mixtures (a representative point of each) and two stiff ones
MIXTURES = {
    "fig1": dict(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8),
    "fig2": dict(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7),
    "fig3": dict(x1=0.5, mass_ratio=10, diameter_ratio=2, phi=0.25, alpha=0.5),
    "fig4": dict(x1=0.5, mass_ratio=4, diameter_ratio=1, phi=0.3, alpha=0.8),
    "fig5": dict(x1=0.5, mass_ratio=10, diameter_ratio=1, phi=0.1, alpha=0.7),
    "mass-ratio-50": dict(x1=0.5, mass_ratio=50, diameter_ratio=1, phi=0.1, alpha=0.8),
    "phi-0.4": dict(x1=0.5, mass_ratio=4, diameter_ratio=1, phi=0.4, alpha=0.8),
}


def kinmix_core_seconds(mixture: dict, seed: int = 0, particles: int = 20000, **config) -> dict:
    """CPU seconds to 1 % from one run of ``RunConfig(**config)`` (N = 2e4), one worker."""
    sim = Simulator(Mixture.from_ratios(**mixture))
    sim.run(RunConfig(particles=2000, replicas=1, collisions_per_particle=5, shear_rates=(0.1,)))  # compile
    cpu = time.process_time()
    res = sim.run(RunConfig(particles=particles, workers=1, seed=seed, **config))
    cpu = time.process_time() - cpu
    out = {"cpu_s": cpu, "converged": res.converged, "collisions": res.collisions, "target": res.target}
    outcomes = [
        ReplicaOutcome(astar=a, index=r, accepted=0.0, samples=t)
        for a, tables in res.samples
        for r, t in enumerate(tables)
    ]
    rb = sim.estimate(res.config, outcomes, theories=False, collisional="rao-blackwell")
    for q in QUANTITIES:
        e, f = res.estimates[q], rb.estimates[q]
        out[q] = {"value": e.value, "err": e.err, "core_s": cpu * (e.err / (0.01 * e.value)) ** 2}
        out[q + "_rb"] = {"value": f.value, "err": f.err, "core_s": cpu * (f.err / (0.01 * f.value)) ** 2}
    return out


#: the target-error runs use these N: the default, and one 5x smaller (the shortest trustworthy
#: run, about 100 collisions per particle per shear rate and replica, then costs 5x less)
TARGET_PARTICLES = (20000, 4000)


def _flag(run):
    return "" if run["converged"] else " (NOT CONVERGED)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicas", type=int, default=12, help="plain transient replicas (default 12)")
    ap.add_argument("--mixtures", default="fig1", help="comma-separated, of: " + ", ".join(MIXTURES) + " or all")
    ap.add_argument("--no-target", action="store_true", help="skip the target-error runs")
    args = ap.parse_args()
    names = list(MIXTURES) if args.mixtures == "all" else args.mixtures.split(",")
    print(
        "| mixture | quantity | plain: value, core-s to 1 % | 0.1: value +- err, core-s | "
        "kinmix: value +- err, core-s | kinmix, Rao-Blackwellised P^c (same run): value +- err, core-s | plain / 0.1 | "
        "plain / kinmix | plain / kinmix RB | --target-error 0.01: CPU s, reached |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        plain = P.time_to_error(
            MIXTURES[name], quantity=QUANTITIES, N=20000, a0=0.4, cpp=200.0, dt=0.02, replicas=args.replicas, seed=1000
        )
        old = kinmix_core_seconds(MIXTURES[name], shear_rates=LEGACY_STEADY_SHEAR_RATES)
        new = kinmix_core_seconds(MIXTURES[name])
        for q in QUANTITIES:
            p, o, k, ks = plain[q], old[q], new[q], new[q + "_rb"]
            target = "-"
            if not args.no_target:
                cells = []
                for n in TARGET_PARTICLES:
                    t = kinmix_core_seconds(MIXTURES[name], seed=1, particles=n, target_error=0.01, target_quantity=q)
                    tt = t["target"]
                    cells.append(
                        f"N={n}: {t['cpu_s']:.2f}, {100 * tt.relative_error:.2f} % "
                        f"({'met' if tt.met else 'NOT MET'}, {tt.rounds} rounds)"
                    )
                target = "; ".join(cells)
            print(
                f"| {name} | {q} | {p['mean']:.4f}, {p['core_s']:.1f} | {o['value']:.4f} +- {o['err']:.4f}, "
                f"{o['core_s']:.2f}{_flag(old)} | {k['value']:.4f} +- {k['err']:.4f}, "
                f"{k['core_s']:.2f}{_flag(new)} | {ks['value']:.4f} +- {ks['err']:.4f}, {ks['core_s']:.2f} | "
                f"{p['core_s'] / o['core_s']:.1f}x | {p['core_s'] / k['core_s']:.1f}x | "
                f"{p['core_s'] / ks['core_s']:.1f}x | {target} |",
                flush=True,
            )
        print(
            f"|  | throughput | {plain['collisions_per_cpu_s']:.3g} /CPU s | "
            f"{old['collisions'] / old['cpu_s']:.3g} /CPU s | {new['collisions'] / new['cpu_s']:.3g} /CPU s "
            "| | | | | |",
            flush=True,
        )


if __name__ == "__main__":
    main()
