"""Validation of the Rao-Blackwellised collisional stress as an alternative estimator of eta_c* (not the default).

Two parts, each from default runs (the designed three shear rates, N = 20000 unless
``--particles``), every run estimated twice from the same samples: with the
Rao-Blackwellised ``P^c_xy`` (``collisional="rao-blackwell"``) and with the sampled
transfer of the accepted collisions (the default):

* **exact Enskog** (alpha = 1, the mixtures of ``tests/data/enskog_reference.json``):
  each estimate against the exact value, in errors; the issue's criterion is 2.5
  errors + 0.1 %;
* **alpha < 1** (the figure mixtures of ``bench_time_to_answer.py``): the two
  estimates against each other, in combined errors (the criterion: 2 combined
  errors + 0.3 %; they are positively correlated, so this is conservative), and the
  variance ratio (sampled err / Rao-Blackwellised err)^2 at equal run length.

The seed-to-seed calibration is ``benchmarks/calibration.py`` (200 runs per case).

    python benchmarks/rao_blackwell_validation.py [--part enskog|figures|all] [--cpp 1000]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_time_to_answer import MIXTURES  # noqa: E402

from kinmix import Mixture  # noqa: E402
from kinmix.esmc import RunConfig, Simulator  # noqa: E402
from kinmix.esmc.replica import ReplicaOutcome  # noqa: E402

REFERENCE = json.loads((Path(__file__).resolve().parents[1] / "tests" / "data" / "enskog_reference.json").read_text())


def both(sim, cfg):
    """The run estimated with the Rao-Blackwellised and with the sampled ``P^c_xy``, and the run's CPU s."""
    t = time.process_time()
    res = sim.run(cfg)
    cpu = time.process_time() - t
    outcomes = [
        ReplicaOutcome(astar=a, index=r, accepted=0.0, samples=table)
        for a, tables in res.samples
        for r, table in enumerate(tables)
    ]
    return sim.estimate(cfg, outcomes, theories=False, collisional="rao-blackwell"), res, cpu


def enskog(args):
    print("| mixture | quantity | exact | Rao-Blackwellised | (in errors) | sampled | (in errors) |")
    print("|---|---|---|---|---|---|---|")
    for ref in REFERENCE["mixtures"]:
        mix = Mixture.from_ratios(
            x1=ref["x1"], mass_ratio=ref["mass_ratio"], diameter_ratio=ref["diameter_ratio"], phi=ref["phi"], alpha=1.0
        )
        cfg = RunConfig(particles=args.particles, replicas=4, collisions_per_particle=args.cpp, workers=2, seed=11)
        rb, old, _ = both(Simulator(mix), cfg)
        for q in ("eta", "eta_c"):
            a, b, x = rb.estimates[q], old.estimates[q], ref[q]
            ok = abs(a.value - x) <= 2.5 * a.err + 0.001 * x
            print(
                f"| {ref['name']} | {q} | {x:.4f} | {a.value:.4f} +- {a.err:.4f} | {(a.value - x) / a.err:+.1f}"
                f"{'' if ok else ' FAIL'} | {b.value:.4f} +- {b.err:.4f} | {(b.value - x) / b.err:+.1f} |",
                flush=True,
            )
        if not rb.converged:
            print(f"| {ref['name']} | not converged: {'; '.join(rb.warnings)} |")


def figures(args):
    print(
        "| mixture | quantity | Rao-Blackwellised | sampled | difference (combined errors) | variance ratio | CPU s |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, kwargs in MIXTURES.items():
        cfg = RunConfig(particles=args.particles, replicas=4, collisions_per_particle=args.cpp, workers=1, seed=5)
        rb, old, cpu = both(Simulator(Mixture.from_ratios(**kwargs)), cfg)
        for q in ("eta", "eta_c"):
            a, b = rb.estimates[q], old.estimates[q]
            z = (a.value - b.value) / math.hypot(a.err, b.err)
            ok = abs(a.value - b.value) <= 2 * math.hypot(a.err, b.err) + 0.003 * abs(b.value)
            print(
                f"| {name} | {q} | {a.value:.4f} +- {a.err:.4f} | {b.value:.4f} +- {b.err:.4f} | {z:+.2f}"
                f"{'' if ok else ' FAIL'} | {(b.err / a.err) ** 2:.2f} | {cpu:.1f} |",
                flush=True,
            )
        if not rb.converged:
            print(f"| {name} | not converged: {'; '.join(rb.warnings)} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="all", choices=("enskog", "figures", "all"))
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--cpp", type=float, default=1000.0, help="collisions per particle and shear rate")
    args = ap.parse_args()
    if args.part in ("enskog", "all"):
        enskog(args)
    if args.part in ("figures", "all"):
        figures(args)


if __name__ == "__main__":
    main()
