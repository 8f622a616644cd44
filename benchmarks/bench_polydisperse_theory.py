"""Throughput of the theory side for s species, on one core.

For N random mixtures of s = 2, 3, 5, 10 species (masses log-uniform in
[0.01, 100], diameters in [0.3, 3], mole fractions from weights in [0.05, 1],
each alpha_ij in [0.05, 1], phi in [1e-4, 0.45]), times
``kinmix.evaluate(mix, ["gdh"])`` on one array mixture built by
``Mixture.from_species``, the zeroth-order temperatures included (median of R
runs, each on a fresh ``Mixture`` so nothing is cached).  For s > 2 the
temperature solve and GDH run compiled (``kinmix.theory.cooling_kernel``,
``kinmix_plugins.gdh_kernel``); a first, untimed call on a few mixtures compiles
them (or loads numba's cache).  For comparison, the binary built by the binary
constructor (the bracketed binary temperature solve and Cramer's rule, numpy) is
measured in the same run.

Usage::

    python benchmarks/bench_polydisperse_theory.py               # N = 1e5, 3 repeats
    python benchmarks/bench_polydisperse_theory.py --n 20000 --repeat 5

Target: >= 1e5 mixtures/s for s = 10.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

from kinmix import Mixture, PhysicsWarning, evaluate  # noqa: E402

TARGET = 1e5
SPECIES = (2, 3, 5, 10)


def random_species(n, s, dim, seed):
    """``from_species`` keyword arguments for ``n`` random mixtures of ``s`` species."""
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0.05, 1.0, (s, n))
    x = weights / weights.sum(axis=0)
    m = 10 ** rng.uniform(-2, 2, (s, n))
    sigma = 10 ** rng.uniform(-0.5, 0.5, (s, n))
    a = rng.uniform(0.05, 1.0, (s, s, n))
    alpha = np.triu(np.moveaxis(a, -1, 0)) + np.swapaxes(np.triu(np.moveaxis(a, -1, 0), 1), -1, -2)
    return dict(
        species=list(zip(x, m, sigma)),
        phi=rng.uniform(1e-4, 0.45, n),
        alpha=np.moveaxis(alpha, 0, -1),
        dim=dim,
    )


def rate(build, repeat):
    """Median mixtures per second of ``evaluate(build(), ["gdh"])``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicsWarning)
        evaluate(build(), ["gdh"])  # compiles (or loads) the kernels this mixture takes
    times = []
    for _ in range(repeat):
        mix = build()
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PhysicsWarning)
            evaluate(mix, ["gdh"])
        times.append(time.perf_counter() - t0)
    return int(np.prod(mix.shape)) / statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--dim", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        except OSError:
            pass
    print(f"GDH with temperatures, N = {args.n} mixtures, d = {args.dim}, median of {args.repeat}")
    binary = random_species(args.n, 2, args.dim, seed=0)
    (x1, m1, s1), (_, m2, s2) = binary["species"]
    a = binary["alpha"]

    def old_binary():
        return Mixture(
            x1=x1, m1=m1, m2=m2, sigma1=s1, sigma2=s2, phi=binary["phi"], alpha11=a[0, 0], alpha22=a[1, 1],
            alpha12=a[0, 1], dim=args.dim,
        )  # fmt: skip

    print(f"  binary constructor (s = 2)   {rate(old_binary, args.repeat):12.0f} mixtures/s")
    for s in SPECIES:
        spec = random_species(args.n, s, args.dim, seed=s)
        got = rate(lambda spec=spec: Mixture.from_species(**spec), args.repeat)
        flag = "" if s != 10 else ("   (target 1e5: met)" if got >= TARGET else "   (target 1e5: NOT met)")
        print(f"  from_species, s = {s:<2}         {got:12.0f} mixtures/s{flag}")


if __name__ == "__main__":
    main()
