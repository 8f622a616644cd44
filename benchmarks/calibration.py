"""Calibration figures of the ESMC errors, as tests/esmc/test_calibration.py measures them.

For each case: 200 short steady runs (N = 1000, 2 replicas, a* = 0.1) against a
long reference with the same settings; prints, per quantity, the coverage of the
reference by value +- err and the seed scatter over the mean reported error; and
for eta_c* and eta* also those of the Rao-Blackwellised collisional stress, estimated
from the same runs (``collisional="rao-blackwell"``), beside the default (sampled) one.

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
from kinmix.esmc.replica import ReplicaOutcome  # noqa: E402


def estimated_with(sim, result, collisional):
    """``result`` estimated again with the estimator ``collisional`` of ``P^c_xy`` (same samples)."""
    outcomes = [
        ReplicaOutcome(astar=a, index=r, accepted=0.0, samples=table)
        for a, tables in result.samples
        for r, table in enumerate(tables)
    ]
    return sim.estimate(result.config, outcomes, theories=False, collisional=collisional)


def main():
    print("| case | quantity | reference | coverage of +-err | scatter / mean err | mean err |")
    print("|---|---|---|---|---|---|")
    for name, (kwargs, cpp) in sorted(CASES.items()):
        t = time.perf_counter()
        sim = Simulator(Mixture.from_ratios(**kwargs))
        reference = sim.run(_config(10 * cpp, 8, 10**6))
        runs = [sim.run(_config(cpp, 2, seed)) for seed in range(RUNS)]
        flagged = sum(not r.converged for r in runs)
        rb_runs = [estimated_with(sim, r, "rao-blackwell") for r in runs]
        rb_reference = estimated_with(sim, reference, "rao-blackwell")
        rows = [(q, q, reference, runs) for q in QUANTITIES]
        rows += [(q, f"{q} (Rao-Blackwellised P^c_xy)", rb_reference, rb_runs) for q in ("eta", "eta_c")]
        for q, label, ref_run, these in rows:
            ref = ref_run.estimates[q]
            v = np.array([r.estimates[q].value for r in these])
            e = np.array([r.estimates[q].err for r in these])
            cover = np.mean(np.abs(v - ref.value) <= e)
            print(
                f"| {name} | {label} | {ref.value:.4f} +- {ref.err:.4f} | {cover:.3f} | "
                f"{v.std(ddof=1) / e.mean():.3f} | mean err {e.mean():.4f} |"
            )
        print(f"| {name} | flagged unconverged | {flagged}/{RUNS} | | {time.perf_counter() - t:.0f} s | |", flush=True)


if __name__ == "__main__":
    main()
