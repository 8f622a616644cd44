"""Throughput and latency of the theory side, on one core.

Measures, for N random mixtures drawn over the full ranges kinmix supports
(m1/m2 in [1e-4, 1e4], sigma1/sigma2 in [0.1, 10], x1 in [1e-3, 1 - 1e-3],
phi from 1e-8 to just below the pair correlation's limit, each alpha_ij in
[0.05, 1]):

* GDH evaluations per second: ``kinmix.evaluate(mix, ["gdh"])`` on one array
  mixture, temperature ratio included (median of R runs, each on a freshly built
  ``Mixture`` so that no derived quantity is cached from the run before);
* the temperature-ratio solve alone, ``kinmix.theory.cooling.solve_temperature_ratio``
  (contact values computed beforehand);
* the latency of one call for a single (scalar) mixture, in microseconds.

Usage::

    python benchmarks/bench_theory.py                 # N = 1e6, d = 3, 5 repeats
    python benchmarks/bench_theory.py --n 200000 --dim 2 --repeat 3

Target: >= 1e6 GDH evaluations per second on one core.
"""

from __future__ import annotations

import os

# one core: no threaded BLAS / OpenMP, pinned to a single CPU where the OS allows it
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

import kinmix  # noqa: E402
from kinmix import Mixture, evaluate  # noqa: E402
from kinmix.registry import default_chi, get  # noqa: E402
from kinmix.theory.cooling import solve_temperature_ratio  # noqa: E402

TARGET = 1e6


def pin_to_one_core():
    if hasattr(os, "sched_setaffinity"):
        try:
            cpu = min(os.sched_getaffinity(0))
            os.sched_setaffinity(0, {cpu})
            return f"pinned to CPU {cpu}"
        except OSError:
            pass
    return "not pinned"


def random_parameters(n, dim, seed):
    rng = np.random.default_rng(seed)
    phi_max = get("chi", default_chi(dim)).phi_max(dim)
    return dict(
        x1=rng.uniform(1e-3, 1 - 1e-3, n),
        m1=10 ** rng.uniform(-4, 4, n),
        m2=np.ones(n),
        sigma1=10 ** rng.uniform(-1, 1, n),
        sigma2=np.ones(n),
        phi=10 ** rng.uniform(-8, np.log10(phi_max * (1 - 1e-6)), n),
        alpha11=rng.uniform(0.05, 1.0, n),
        alpha22=rng.uniform(0.05, 1.0, n),
        alpha12=rng.uniform(0.05, 1.0, n),
        dim=dim,
    )


def _quiet():
    ctx = warnings.catch_warnings()
    ctx.__enter__()
    warnings.simplefilter("ignore", UserWarning)  # freezing and PhysicsWarning are expected here
    return ctx


def time_evaluate(params, repeat):
    times = []
    for _ in range(repeat):
        mix = Mixture(**params)  # fresh: nothing cached from the previous run
        t0 = time.perf_counter()
        evaluate(mix, ["gdh"])
        times.append(time.perf_counter() - t0)
    return times


def time_construction(params, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        Mixture(**params)
        times.append(time.perf_counter() - t0)
    return times


def time_temperature_ratio(params, repeat):
    chi_plugin = get("chi", default_chi(params["dim"]))
    times, iterations = [], None
    for _ in range(repeat):
        mix = Mixture(**params)
        chi = chi_plugin.chi(mix)
        t0 = time.perf_counter()
        _, iterations = solve_temperature_ratio(mix, chi)
        times.append(time.perf_counter() - t0)
    return times, iterations


def time_single(params, calls):
    """Median latency of evaluate() for one scalar mixture (mixtures built beforehand)."""
    singles = [Mixture(**{k: (float(v[i]) if k != "dim" else v) for k, v in params.items()}) for i in range(calls)]
    evaluate(singles[0], ["gdh"])  # warm-up (imports, registry)
    samples = []
    for mix in singles:
        t0 = time.perf_counter()
        evaluate(mix, ["gdh"])
        samples.append(time.perf_counter() - t0)
    return samples


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=float, default=1e6, help="mixtures per array call (default 1e6)")
    parser.add_argument("--dim", type=int, default=3, choices=(2, 3))
    parser.add_argument("--repeat", type=int, default=5, help="runs; the median is reported (default 5)")
    parser.add_argument("--single-calls", type=int, default=2000, help="scalar calls for the latency (default 2000)")
    parser.add_argument("--seed", type=int, default=12345)
    args = parser.parse_args(argv)
    n = int(args.n)

    pinned = pin_to_one_core()
    ctx = _quiet()
    try:
        params = random_parameters(n, args.dim, args.seed)
        evaluate(Mixture(**random_parameters(1000, args.dim, args.seed + 1)), ["gdh"])  # warm-up

        t_eval = time_evaluate(params, args.repeat)
        t_build = time_construction(params, args.repeat)
        t_gamma, iterations = time_temperature_ratio(params, args.repeat)
        t_single = time_single(random_parameters(args.single_calls, args.dim, args.seed + 2), args.single_calls)
    finally:
        ctx.__exit__(None, None, None)

    med_eval, med_build, med_gamma = (statistics.median(t) for t in (t_eval, t_build, t_gamma))
    rate = n / med_eval
    print(
        f"kinmix {kinmix.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
        f"{platform.processor() or platform.machine()}, {pinned}"
    )
    print(f"{n:.3g} random mixtures, d={args.dim}, median of {args.repeat}")
    print(
        f"GDH evaluate (temperature ratio included): {med_eval:8.3f} s  -> {rate:12.4g} evaluations/s "
        f"[{'meets' if rate >= TARGET else 'below'} target {TARGET:.0e}/s]"
    )
    print(f"  runs: {', '.join(f'{t:.3f}' for t in t_eval)} s")
    print(f"Mixture construction (validation):          {med_build:8.3f} s  -> {n / med_build:12.4g} /s")
    print(
        f"temperature ratio alone:                    {med_gamma:8.3f} s  -> {n / med_gamma:12.4g} solves/s "
        f"(iterations: median {int(np.median(iterations))}, max {int(np.max(iterations))})"
    )
    lat = np.array(t_single) * 1e6
    print(
        f"single-mixture evaluate latency:            median {np.median(lat):8.1f} us, "
        f"p10 {np.percentile(lat, 10):.1f} us, p90 {np.percentile(lat, 90):.1f} us ({args.single_calls} calls)"
    )
    return rate


if __name__ == "__main__":
    main()
