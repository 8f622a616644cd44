"""Evaluation time of the Sonine theory at its default order, side by side with GDH in the same run.

For ``--n`` random binaries (m1/m2 in [1e-2, 1e2], sigma1/sigma2 in [0.3, 3], x1 in [0.05, 0.95],
phi in [1e-3, 0.4], each alpha_ij in [0.3, 1]) it times ``kinmix.evaluate(mix, [theory])`` on one
array mixture (median of ``--repeat`` runs, each on a fresh ``Mixture``), and one call for a
scalar mixture; both theories in this one process, so their ratio is what to read (the absolute
times depend on the machine and its load).

Usage::

    python benchmarks/bench_sonine.py                 # n = 2000, d = 3, 5 repeats
    python benchmarks/bench_sonine.py --dim 2 --order 6
    python benchmarks/bench_sonine.py --zeroth-order 1 --n 500    # adds zeroth_order = 1 (the a_2,i)

Target: one binary in well under a millisecond at the default order.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

from kinmix import Mixture, evaluate  # noqa: E402
from kinmix_plugins.sonine import DEFAULT_ORDER, Sonine  # noqa: E402
from kinmix_plugins.sonine_integrals import tables  # noqa: E402


def binaries(n, dim, seed):
    rng = np.random.default_rng(seed)
    return dict(
        x1=rng.uniform(0.05, 0.95, n),
        mass_ratio=10 ** rng.uniform(-2, 2, n),
        diameter_ratio=10 ** rng.uniform(-0.5, 0.5, n),
        phi=rng.uniform(1e-3, 0.4, n),
        alpha=rng.uniform(0.3, 1.0, n),
        dim=dim,
    )


def timed(fields, theory, repeat, cpu=False):
    """Median wall time of ``evaluate`` (``cpu``: also the median process CPU time)."""
    runs, cpus = [], []
    for _ in range(repeat):
        mix = Mixture.from_ratios(**fields)
        t0, c0 = time.perf_counter(), time.process_time()
        evaluate(mix, [theory])
        runs.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return (statistics.median(runs), statistics.median(cpus)) if cpu else statistics.median(runs)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--dim", type=int, default=3)
    ap.add_argument("--order", type=int, default=DEFAULT_ORDER)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--zeroth-order", type=int, default=0, help="1: also time Sonine(order, zeroth_order=1)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    tables(args.order, args.dim)
    print(f"tables loaded (order {args.order}, d = {args.dim}): {time.perf_counter() - t0:.3f} s, once per process")
    fields = binaries(args.n, args.dim, 1)
    scalar = {k: (v[0] if k != "dim" else v) for k, v in fields.items()}
    theories = {"gdh": "gdh", f"sonine (order {args.order})": Sonine(args.order)}
    if args.zeroth_order:
        theories[f"sonine (order {args.order}, K=1)"] = Sonine(args.order, args.zeroth_order)
    print(f"{'theory':<26} {'array: us/mixture':>18} {'scalar call: us':>16} {'array: CPU us/mixture':>22}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        evaluate(Mixture.from_ratios(**scalar), [Sonine(args.order)])  # warm-up
        rows = {}
        for name, theory in theories.items():
            per, cpu = (v / args.n * 1e6 for v in timed(fields, theory, args.repeat, cpu=True))
            one = timed(scalar, theory, args.repeat * 4) * 1e6
            rows[name] = (per, one)
            print(f"{name:<26} {per:>18.1f} {one:>16.1f} {cpu:>22.1f}")
    (g_per, g_one), (s_per, s_one), *more = rows.values()
    print(f"ratio sonine/gdh: array {s_per / g_per:.1f}x, scalar call {s_one / g_one:.1f}x")
    for k_per, k_one in more:
        print(f"ratio zeroth_order 1/0: array {k_per / s_per:.1f}x, scalar call {k_one / s_one:.1f}x")


if __name__ == "__main__":
    main()
