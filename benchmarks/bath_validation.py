"""The stochastic bath's ESMC against its theory: the time-step check, the cost against the Gaussian
thermostat, and eta* of a few mixtures; prints its figures (python benchmarks/bath_validation.py).

Timings are ratios of runs made side by side in this one process, after the kernels are compiled.
"""

import math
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
    print(f"theory (Maxwellian zeta_i): T/T_b = {float(st.thermostat_temperature):.5f}, T1/T2 = {float(st.temperature_ratio):.5f}")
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
    print(f"cost, N = 4000, 60 collisions per particle: gaussian {times['gaussian']:.2f} s, bath {times['bath']:.2f} s, "
          f"ratio {times['bath'] / times['gaussian']:.2f}")


def compare():
    cases = [
        ("m1/m2=4 s=2 phi=0.1 a=0.8 g=0.5", Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8), 0.5),
        ("m1/m2=0.5 s=0.8 phi=0.25 a=0.6 g=2", Mixture.from_ratios(x1=0.3, mass_ratio=0.5, diameter_ratio=0.8, phi=0.25, alpha=0.6), 2.0),
        ("m1/m2=2 s=1.5 phi=0.05 a=1 g=0.1", Mixture.from_ratios(x1=0.6, mass_ratio=2, diameter_ratio=1.5, phi=0.05, alpha=1.0), 0.1),
    ]
    for label, mix, g in cases:
        sim = Simulator(mix, thermostat=bath(friction=g), theories=["gdh"])
        cfg = RunConfig(particles=2000, replicas=4, seed=7, collisions_per_particle=300, workers=2)
        t0 = time.perf_counter()
        r = sim.run(cfg).as_dict()
        th = sim.theory_values()["gdh"]
        print(f"{label}: a* = {sim.resolve(cfg).shear_rates}  ({time.perf_counter() - t0:.0f} s)")
        for q in ("temperature_ratio", "eta", "eta_k", "eta_c"):
            print(f"   {q:18s} ESMC {r[q]:.4f} +- {r[q + '_err']:.4f}   GDH {th[q]:.4f}")
        print("   warnings:", r["warnings"])


if __name__ == "__main__":
    parts = sys.argv[1:] or ["dt", "cost", "compare"]
    for part in parts:
        {"dt": dt_check, "cost": cost, "compare": compare}[part]()
        sys.stdout.flush()
