"""Calibration figures of the ESMC errors, as tests/esmc/test_calibration.py measures them.

For each case: 200 short steady runs (N = 1000, 2 replicas, a* = 0.1) against a
long reference with the same settings; prints, per quantity, the coverage of the
reference by value +- err and the seed scatter over the mean reported error.

    python benchmarks/calibration.py      # about 5 minutes on 2 cores
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "esmc"))
from test_calibration import CASES, QUANTITIES, RUNS, _config  # noqa: E402

from kinmix import Mixture  # noqa: E402
from kinmix.esmc import Simulator  # noqa: E402


def main():
    print("| case | quantity | reference | coverage of +-err | scatter / mean err |")
    print("|---|---|---|---|---|")
    for name, (kwargs, cpp) in sorted(CASES.items()):
        t = time.perf_counter()
        sim = Simulator(Mixture.from_ratios(**kwargs))
        reference = sim.run(_config(10 * cpp, 8, 10**6))
        runs = [sim.run(_config(cpp, 2, seed)) for seed in range(RUNS)]
        flagged = sum(not r.converged for r in runs)
        for q in QUANTITIES:
            ref = reference.estimates[q]
            v = np.array([r.estimates[q].value for r in runs])
            e = np.array([r.estimates[q].err for r in runs])
            cover = np.mean(np.abs(v - ref.value) <= e)
            print(f"| {name} | {q} | {ref.value:.4f} +- {ref.err:.4f} | {cover:.3f} | {v.std(ddof=1) / e.mean():.3f} |")
        print(f"| {name} | flagged unconverged | {flagged}/{RUNS} | | {time.perf_counter() - t:.0f} s |", flush=True)


if __name__ == "__main__":
    main()
