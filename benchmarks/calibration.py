"""Calibration figures of the ESMC errors, as tests/esmc/test_calibration.py measures them.

For each case: 200 short steady runs (N = 1000, 2 replicas, a* = 0.1) against a
long reference with the same settings (8 replicas x 40 short runs' length); prints,
per quantity, the coverage of the reference by value +- err, the seed scatter over
the mean reported error, and where the mean of the 200 runs lies from the reference
(in standard errors of that mean, and in the two combined); for eta_c* and eta* also
those of the Rao-Blackwellised collisional stress, estimated from the same runs
(``collisional="rao-blackwell"``), beside the sampled one.

    python benchmarks/calibration.py      # about 6 minutes on 2 shared cores (5.3 CPU minutes)
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "esmc"))
from test_calibration import CASES, ROWS, RUNS, reference_and_runs  # noqa: E402


def main():
    print(
        "| case | quantity | reference | coverage of +-err | scatter / mean err | mean err | short mean - reference |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, (kwargs, cpp) in sorted(CASES.items()):
        t, c = time.perf_counter(), time.process_time()
        reference, runs = reference_and_runs(kwargs, cpp)
        flagged = sum(not r["sampled"].converged for r in runs)
        for q, est in ROWS:
            ref = reference[est].estimates[q]
            v = np.array([r[est].estimates[q].value for r in runs])
            e = np.array([r[est].estimates[q].err for r in runs])
            cover = np.mean(np.abs(v - ref.value) <= e)
            sem = v.std(ddof=1) / math.sqrt(len(v))
            off = v.mean() - ref.value
            label = q if est == "sampled" else f"{q} (Rao-Blackwellised P^c_xy)"
            print(
                f"| {name} | {label} | {ref.value:.4f} +- {ref.err:.4f} | {cover:.3f} | "
                f"{v.std(ddof=1) / e.mean():.3f} | {e.mean():.4f} | "
                f"{off / sem:+.1f} SEM, {off / math.hypot(sem, ref.err):+.1f} combined |"
            )
        print(
            f"| {name} | flagged unconverged | {flagged}/{RUNS} | | {time.perf_counter() - t:.0f} s wall, "
            f"{time.process_time() - c:.0f} s CPU | | |",
            flush=True,
        )


if __name__ == "__main__":
    main()
