"""The ESMC at the stiff corners: does a default-design run converge, and what would 1 % cost?

One short run per corner (the designed three shear rates, the default time step and
warm-up rule, ``--particles`` N unless the corner needs more to hold 100 particles of
its rarest species, ``--replicas`` replicas, ``--cpp`` collisions per particle of the
shortest shear rate's unit, one worker), around the base point x1 = 1/2,
sigma1/sigma2 = 1, m1/m2 = 4, phi = 0.2, alpha = 0.7 (d = 3), each corner changing what its
name says. Printed per corner: whether the run converged (and its first warning), the
run's CPU seconds, the core-seconds to a 1 % error on eta*, eta_c* and T1/T2
(``CPU s x (err / (0.01 value))^2``, from the run's own calibrated errors), the time
step (``time_step`` of the shortest mean free time, the default) and the warm-up
(median over replicas and shear rates, collisions per particle), and the difference
from GDH.

These are probes, kept short (the machine is shared): a corner that does not converge
at this length is reported as such, with what it says is missing.

    python benchmarks/stiff_corners.py [--particles 4000] [--replicas 2] [--cpp 300] [--only NAME,...]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from kinmix import Mixture, registry
from kinmix.errors import KinmixError
from kinmix.esmc import RunConfig, Simulator

BASE = dict(x1=0.5, mass_ratio=4.0, diameter_ratio=1.0, phi=0.2, alpha=0.7)
#: the freezing fraction of hard spheres (the Grundke-Henderson plugin's)
PHI_FREEZE_3D = registry.get("chi", registry.default_chi(3)).phi_freeze(3)  # the default chi's, as declared


def corners() -> dict:
    """Name -> (mixture, least N for 100 particles of the rarest species)."""
    out = {}
    for mr in (1e2, 1e3, 1e4):
        for ratio, label in ((mr, f"m1/m2 = {mr:g}"), (1 / mr, f"m1/m2 = 1/{mr:g}")):
            out[label] = (Mixture.from_ratios(**dict(BASE, mass_ratio=ratio)), 0)
    for sr in (5.0, 10.0):
        out[f"sigma1/sigma2 = {sr:g}"] = (Mixture.from_ratios(**dict(BASE, diameter_ratio=sr)), 0)
    out["x1 = 1e-3 (tracer; m1/m2 = 10)"] = (Mixture.from_ratios(**dict(BASE, x1=1e-3, mass_ratio=10.0)), 100_000)
    for a in (0.1, 0.05):
        out[f"alpha = {a:g}"] = (Mixture.from_ratios(**dict(BASE, alpha=a)), 0)
    phi = 0.9 * PHI_FREEZE_3D
    out[f"phi = {phi:.3f} (0.9 of freezing)"] = (
        Mixture.from_ratios(**dict(BASE, phi=phi)),
        0,
    )
    out["d = 2 (m1/m2 = 10; phi = 0.3)"] = (Mixture.from_ratios(**dict(BASE, mass_ratio=10.0, phi=0.3, dim=2)), 0)
    masses = np.geomspace(1.0, 1e3, 5)
    out["s = 5 (equal x; masses 1 to 1e3)"] = (
        Mixture.from_species([(0.2, float(m), 1.0) for m in masses], phi=0.2, alpha=0.7),
        0,
    )
    return out


def _est(e) -> str:
    if e.value is None:
        return "-"
    return f"{e.value:.4g} +- {e.err:.2g}" if e.err else f"{e.value:.4g}"


def _pct(x) -> str:
    return "-" if not math.isfinite(x) else f"{100 * x:+.1f} %"


def probe(mix, particles, replicas, cpp) -> dict:
    sim = Simulator(mix, theories=["gdh"])
    gdh = sim.theory_values().get("gdh", {})
    cfg = RunConfig(particles=particles, replicas=replicas, collisions_per_particle=cpp, workers=1, seed=1)
    cpu = time.process_time()
    res = sim.run(cfg)
    cpu = time.process_time() - cpu
    row = {"converged": res.converged, "warning": res.warnings[0] if res.warnings else "", "cpu_s": cpu}
    row["time_step"] = res.config.time_step
    row["warmup"] = float(np.median([w for ws in res.warmup for w in ws])) if res.warmup else float("nan")
    for q in ("eta", "eta_c", "temperature_ratio"):
        e = res.estimates[q]
        ok = e.value is not None and e.err is not None and e.value != 0
        row[q] = e
        row[q + "_core_s"] = cpu * (e.err / (0.01 * abs(e.value))) ** 2 if ok else float("nan")
        g = gdh.get(q)
        row[q + "_gdh"] = (e.value / g - 1) if ok and g else float("nan")
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=4000)
    ap.add_argument("--replicas", type=int, default=2)
    ap.add_argument("--cpp", type=float, default=300.0)
    ap.add_argument("--only", default="", help="comma-separated corner names (default: all)")
    args = ap.parse_args()
    Simulator(Mixture.from_ratios(**BASE)).compile_kernels()
    print(
        "| corner | N | converged | CPU s | core-s to 1 %: eta*, eta_c*, T1/T2 | dt (x mean free time) | warm-up | "
        "eta* | vs GDH | eta_c* | vs GDH | T1/T2 | vs GDH | first warning |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    wanted = set(filter(None, args.only.split(",")))
    for name, (mix, least) in corners().items():
        if wanted and name not in wanted:
            continue
        n = max(args.particles, least)
        try:
            r = probe(mix, n, args.replicas, args.cpp)
        except KinmixError as exc:
            print(f"| {name} | {n} | failed | | | | | | | | | | | {type(exc).__name__}: {exc} |", flush=True)
            continue

        cost = ", ".join(
            "-" if not math.isfinite(r[q + "_core_s"]) else f"{r[q + '_core_s']:.3g}"
            for q in ("eta", "eta_c", "temperature_ratio")
        )
        print(
            f"| {name} | {n} | {'yes' if r['converged'] else '**no**'} | {r['cpu_s']:.1f} | {cost} | "
            f"{r['time_step']:g} | {r['warmup']:.0f} | {_est(r['eta'])} | {_pct(r['eta_gdh'])} | {_est(r['eta_c'])} | "
            f"{_pct(r['eta_c_gdh'])} | {_est(r['temperature_ratio'])} | {_pct(r['temperature_ratio_gdh'])} | "
            f"{r['warning'][:160]} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
