"""Core-seconds to 1 % standard error of the replica-mean eta* and eta_c*: plain ESMC baseline.

For each run length C (collisions per particle) runs R transient replicas of the
plain kernel of :mod:`plain_esmc` (Fig. 1 mixture, a0* = 0.4, dt = 0.02 of the
shortest mean free time, first 25 % discarded, per-replica fit c0 + c2 a*^2) and
prints, per quantity, the replica-mean c0 with its standard error, the ratio to GDH,
and core-seconds to 1 % = (core-s per replica) x (scatter / (0.01 mean))^2.

    python benchmarks/bench_time_to_error.py [--cpp 100 200 400] [--replicas 12] [--dt 0.02]
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import plain_esmc as P  # noqa: E402

GDH = {"eta": 0.927266, "eta_c": 0.195947, "eta_k": 0.731318}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cpp", type=float, nargs="+", default=[100.0, 200.0, 400.0])
    ap.add_argument("--replicas", type=int, default=12)
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--dt", type=float, default=0.02)
    ap.add_argument("--a0", type=float, default=0.4)
    ap.add_argument("--skip", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--target", type=float, default=0.01)
    args = ap.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    print(
        f"plain ESMC, Fig. 1 mixture, N={args.particles}, a0*={args.a0}, dt={args.dt} mft, "
        f"skip={args.skip}, R={args.replicas}",
        flush=True,
    )
    for C in args.cpp:
        res = P.time_to_error(
            P.FIG1,
            target=args.target,
            quantity=("eta", "eta_c", "eta_k"),
            N=args.particles,
            a0=args.a0,
            cpp=C,
            dt=args.dt,
            replicas=args.replicas,
            seed=args.seed,
            skip=args.skip,
        )
        line = (
            f"C={C:6.0f}: {res['cpu_per_replica_s']:6.2f} core-s/replica "
            f"({res['collisions_per_cpu_s']:.3e} coll/core-s)"
        )
        for q in ("eta", "eta_c", "eta_k"):
            e = res[q]
            line += (
                f" | {q}* {e['mean']:.4f}+-{e['sem']:.4f} (/GDH {e['mean'] / GDH[q]:.4f}, "
                f"sd {e['scatter']:.4f}, to {100 * args.target:g}%: {e['core_s']:.1f} core-s)"
            )
        print(line, flush=True)


if __name__ == "__main__":
    main()
