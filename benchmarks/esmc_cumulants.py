"""The ESMC's fourth cumulants a_2,i against the theory's (kinmix.esmc.cumulants, kinmix_plugins.sonine_hcs).

Steady runs (Gaussian thermostat, d = 3) at a* = 0 (the homogeneous state) and a* = 0.1, with the
segment-end snapshots of kinmix.esmc.cumulants; beside them the first-order a_2,i at the Maxwellian
temperatures (sonine_hcs.cumulants) and in the consistent first-order state (non_gaussian_state), and
T1/T2 of the ESMC (extrapolated to a* = 0), of the Maxwellian closure and with the cumulants.  Prints
a markdown table and the process CPU time.

Usage::

    python benchmarks/esmc_cumulants.py [--particles 4000] [--replicas 8] [--collisions 400]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from kinmix import Mixture, zeroth_order
from kinmix.esmc import cumulants
from kinmix.esmc.config import RunConfig
from kinmix.esmc.simulator import Simulator
from kinmix_plugins import sonine_hcs

POINTS = [  # label, species [(x, m, sigma)], phi, alpha
    ("one species, dilute", [(0.5, 1.0, 1.0), (0.5, 1.0, 1.0)], 0.01, 0.5),
    ("one species, dilute", [(0.5, 1.0, 1.0), (0.5, 1.0, 1.0)], 0.01, 0.8),
    ("Fig. 2, m1/m2 = 10", [(0.5, 10.0, 0.5), (0.5, 1.0, 1.0)], 0.2, 0.5),
    ("Fig. 2, m1/m2 = 2", [(0.5, 2.0, 0.5), (0.5, 1.0, 1.0)], 0.2, 0.5),
    ("Fig. 3, phi = 0.05", [(0.5, 10.0, 2.0), (0.5, 1.0, 1.0)], 0.05, 0.5),
]


def pm(value, err) -> str:
    return f"{value:+.4f} ± {err:.4f}"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=4000)
    ap.add_argument("--replicas", type=int, default=8)
    ap.add_argument("--collisions", type=float, default=400.0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    print(
        "| point | alpha | a2_1 ESMC a*=0 | a2_2 ESMC a*=0 | a2_1, a2_2 ESMC a*=0.1 | theory, Maxwellian T "
        "| theory, consistent T | T1/T2 ESMC | Maxwellian | with a2 |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    cpu = time.process_time()
    for label, species, phi, alpha in POINTS:
        mix = Mixture.from_species(species, phi=phi, alpha=np.full((2, 2), alpha))
        cfg = RunConfig(
            particles=args.particles,
            replicas=args.replicas,
            seed=11,
            protocol="steady",
            shear_rates=(0.0, 0.1),
            collisions_per_particle=args.collisions,
            workers=args.workers,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result, est = cumulants.measure(Simulator(mix), cfg)
        state = zeroth_order(mix)
        a2_m, _ = sonine_hcs.cumulants(state)
        ng = sonine_hcs.non_gaussian_state(state)
        t = result.estimates["temperature_ratio"]
        e0, e1 = est
        print(
            f"| {label} | {alpha:g} | {pm(e0.value[0], e0.error[0])} | {pm(e0.value[1], e0.error[1])} "
            f"| {e1.value[0]:+.4f}, {e1.value[1]:+.4f} | {a2_m[0]:+.4f}, {a2_m[1]:+.4f} "
            f"| {ng.a2[0]:+.4f}, {ng.a2[1]:+.4f} | {t.value:.4f} ± {t.err:.4f} | {float(state.temperature_ratio):.4f} "
            f"| {float(ng.temperature_ratio):.4f} |"
        )
    print(f"\nprocess CPU time: {time.process_time() - cpu:.1f} s")


if __name__ == "__main__":
    main()
