"""The stochastic bath's ESMC against its theory: the time-step check, the cost against the Gaussian
thermostat, and eta* of a few mixtures; prints its figures (python benchmarks/bath_validation.py).

Timings are ratios of runs made side by side in this one process, after the kernels are compiled.
"""

import sys
import time

import numpy as np

from kinmix import Mixture, registry
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc.timeseries import mean_error, statistical_inefficiency


def bath(**values):
    return registry.get("thermostat", "bath").configured(**values)


def homogeneous(mix, thermostat, time_step, samples, particles=2000, seed=11):
    """Time averages of T/T_b and T1/T2 of an unsheared run, with calibrated errors."""
    sim = Simulator(mix, thermostat=thermostat)
    rep = sim.prepare(RunConfig(particles=particles, replicas=1, seed=seed, shear_rates=(0.01,)))[0]
    rep.shear_rate = 0.0
    rows = []
    rep.advance(20.0, time_step, 0.5)
    rep.advance(20.0 + 0.5 * samples, time_step, 0.5, on_sample=lambda r: rows.append(r.temperatures()))
    T = np.array([t for _, t in rows]) / thermostat.bath_temperature
    ratio = np.array([ts[0] / ts[1] for ts, _ in rows])
    out = []
    for x in (T, ratio):
        g = statistical_inefficiency(x)
        out.append((float(x.mean()), mean_error(x, g)))
    return out


def dt_check():
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.7)
    th = bath(friction=0.5)
    from kinmix.theory import zeroth_order

    st = zeroth_order(mix, thermostat=th)
    print(
        f"theory (Maxwellian zeta_i): T/T_b = {float(st.thermostat_temperature):.5f}, "
        f"T1/T2 = {float(st.temperature_ratio):.5f}"
    )
    for dt in (0.2, 0.1, 0.05, 0.025):
        (T, eT), (r, er) = homogeneous(mix, th, dt, 1200)
        print(f"time_step {dt:<6g} T/T_b = {T:.5f} +- {eT:.5f}   T1/T2 = {r:.5f} +- {er:.5f}")


def cost():
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    cfg = RunConfig(particles=4000, replicas=1, seed=2, shear_rates=(0.1,), collisions_per_particle=60, workers=1)
    times = {}
    for name, th in (("gaussian", "gaussian"), ("bath", bath(friction=0.5))):
        sim = Simulator(mix, thermostat=th)
        sim.run(RunConfig(particles=400, replicas=1, seed=1, shear_rates=(0.1,), collisions_per_particle=4, workers=1))
        t0 = time.perf_counter()
        sim.run(cfg)
        times[name] = time.perf_counter() - t0
    print(
        f"cost, N = 4000, 60 collisions per particle: gaussian {times['gaussian']:.2f} s, bath {times['bath']:.2f} s, "
        f"ratio {times['bath'] / times['gaussian']:.2f}"
    )


#: the mixtures of the ESMC-against-theory table: alpha 0.5-1, friction weak to strong, phi 0.05-0.3,
#: unequal masses and sizes
TABLE = [
    ("A", dict(x1=0.5, mass_ratio=4.0, diameter_ratio=2.0, phi=0.1, alpha=0.8), 0.5),
    ("B", dict(x1=0.3, mass_ratio=0.5, diameter_ratio=0.8, phi=0.25, alpha=0.6), 2.0),
    ("C", dict(x1=0.6, mass_ratio=2.0, diameter_ratio=1.5, phi=0.05, alpha=1.0), 0.1),
    ("D", dict(x1=0.5, mass_ratio=10.0, diameter_ratio=0.5, phi=0.2, alpha=0.5), 1.0),
    ("E", dict(x1=0.4, mass_ratio=3.0, diameter_ratio=1.2, phi=0.3, alpha=0.9), 0.05),
    ("F", dict(x1=0.5, mass_ratio=0.25, diameter_ratio=1.0, phi=0.15, alpha=0.7), 5.0),
]


def compare(names=None, particles=2000, replicas=4, cpp=300.0, workers=1):
    """The table of docs/simulation.md: T1/T2, eta*, eta_k*, eta_c* of GDH with the bath and the ESMC's."""
    print("| | mixture | gamma* | a* | T1/T2 ESMC | GDH | eta* ESMC | GDH | eta_k* ESMC | GDH | eta_c* ESMC | GDH |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for label, values, g in TABLE:
        if names and label not in names:
            continue
        mix = Mixture.from_ratios(**values)
        sim = Simulator(mix, thermostat=bath(friction=g), theories=["gdh"])
        cfg = RunConfig(particles=particles, replicas=replicas, seed=7, collisions_per_particle=cpp, workers=workers)
        t0 = time.perf_counter()
        res = sim.run(cfg)
        r = res.as_dict()
        th = sim.theory_values()["gdh"]
        cells = [
            f"{r[q]:.4f} +- {r[q + '_err']:.4f} | {th[q]:.4f}" for q in ("temperature_ratio", "eta", "eta_k", "eta_c")
        ]
        mixture = ", ".join(f"{k}={v:g}" for k, v in values.items())
        rates = ", ".join(f"{a:.3g}" for a in sim.resolve(cfg).shear_rates)
        print(f"| {label} | {mixture} | {g:g} | {rates} | " + " | ".join(cells) + " |")
        print(
            f"<!-- {label}: {time.perf_counter() - t0:.0f} s, converged {res.converged}, warnings {r['warnings']} -->"
        )
        sys.stdout.flush()


def sheared(time_steps=(0.02, 0.08), astar=0.2, friction=0.5):
    """The time-step check under shear (one steady a*, no extrapolation) and the wall time per run,
    the Gaussian thermostat's beside it at the same settings."""
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    for name, th in (("bath", bath(friction=friction)), ("gaussian", "gaussian")):
        sim = Simulator(mix, thermostat=th)
        sim.run(
            RunConfig(particles=400, replicas=1, seed=1, shear_rates=(astar,), collisions_per_particle=4, workers=1)
        )
        for dt in time_steps:
            cfg = RunConfig(
                particles=2000,
                replicas=4,
                seed=5,
                shear_rates=(astar,),
                collisions_per_particle=400,
                time_step=dt,
                workers=1,
            )
            t0 = time.perf_counter()
            r = sim.run(cfg).as_dict()
            wall = time.perf_counter() - t0
            print(
                f"{name:8s} a* = {astar} time_step {dt:<5g}: eta* = {r['eta']:.4f} +- {r['eta_err']:.4f}, "
                f"T1/T2 = {r['temperature_ratio']:.4f} +- {r['temperature_ratio_err']:.4f}, {wall:.1f} s"
            )
            sys.stdout.flush()


def calibration(seeds=40, astar=0.2, friction=0.5):
    """Seed-to-seed scatter of eta* and T1/T2 against the mean reported standard error."""
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    sim = Simulator(mix, thermostat=bath(friction=friction))
    values = {"eta": [], "temperature_ratio": []}
    errors = {"eta": [], "temperature_ratio": []}
    for seed in range(seeds):
        cfg = RunConfig(
            particles=1000, replicas=2, seed=100 + seed, shear_rates=(astar,), collisions_per_particle=200, workers=1
        )
        r = sim.run(cfg).as_dict()
        for q in values:
            values[q].append(r[q])
            errors[q].append(r[q + "_err"])
    for q in values:
        v, e = np.array(values[q]), np.array(errors[q])
        print(
            f"calibration {q}: {seeds} seeds, scatter {v.std(ddof=1):.5f}, mean reported error {e.mean():.5f}, "
            f"ratio {v.std(ddof=1) / e.mean():.2f}"
        )


def exact(name="A", friction=0.1, particles=4000, replicas=8, cpp=1000.0, workers=2):
    """The ESMC at alpha = 1 in the bath against the exact Enskog value converged in the Sonine order
    (tests/data/enskog_bath_reference.json) and GDH's first Sonine."""
    import json
    from pathlib import Path

    ref = json.loads((Path(__file__).parents[1] / "tests" / "data" / "enskog_bath_reference.json").read_text())
    (case,) = [m for m in ref["mixtures"] if m["name"] == name and m["friction"] == [friction, friction]]
    mix = Mixture.from_ratios(
        x1=case["x1"], mass_ratio=case["mass_ratio"], diameter_ratio=case["diameter_ratio"], phi=case["phi"], alpha=1.0
    )
    sim = Simulator(mix, chi="grundke-henderson", thermostat=bath(friction=friction), theories=["gdh"])
    cfg = RunConfig(particles=particles, replicas=replicas, seed=21, collisions_per_particle=cpp, workers=workers)
    t0 = time.perf_counter()
    res = sim.run(cfg)
    r = res.as_dict()
    print(
        f"exact Enskog, mixture {name}, friction {friction}, a* = {sim.resolve(cfg).shear_rates}, "
        f"{time.perf_counter() - t0:.0f} s, converged {res.converged} {r['warnings']}"
    )
    last = case["orders"][str(case["sonine_order"])]
    for q in ("eta", "eta_k", "eta_c"):
        print(
            f"   {q:6s} ESMC {r[q]:.4f} +- {r[q + '_err']:.4f}   exact {last[q]:.4f}   "
            f"first Sonine {case['orders']['1'][q]:.4f}"
        )


if __name__ == "__main__":
    parts = sys.argv[1:] or ["dt", "cost", "compare"]
    for part in parts:
        {
            "dt": dt_check,
            "cost": cost,
            "compare": compare,
            "sheared": sheared,
            "calibration": calibration,
            "exact": exact,
        }[part]()
        sys.stdout.flush()
