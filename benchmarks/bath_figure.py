"""eta*(alpha) for the Gaussian thermostat and the stochastic bath at two frictions: GDH's lines and
ESMC points with their errors (python benchmarks/bath_figure.py [--out DIR] [--quick]).

Writes ``bath_eta_alpha.csv`` (every point) and ``bath_eta_alpha.png`` into ``--out`` and prints the
points.  The mixture is the paper's Fig. 1 one (x1 = 1/2, m1/m2 = 4, sigma1/sigma2 = 2, phi = 0.1).
"""

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

from kinmix import Mixture, evaluate, registry
from kinmix.esmc import RunConfig, Simulator

MIX = dict(x1=0.5, mass_ratio=4.0, diameter_ratio=2.0, phi=0.1)
CURVES = [("gaussian", {}), ("bath", {"friction": 0.1}), ("bath", {"friction": 1.0})]


def thermostat(name, values):
    return registry.get("thermostat", name).configured(**values)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=".")
    ap.add_argument("--quick", action="store_true", help="fewer, shorter runs")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    alphas = np.linspace(0.5, 1.0, 51)
    points = (0.6, 1.0) if args.quick else (0.6, 0.8, 1.0)
    rows = []
    for name, values in CURVES:
        th = thermostat(name, values)
        (line,) = evaluate(Mixture.from_ratios(**MIX, alpha=alphas), ["gdh"], thermostat=th)
        rows += [dict(kind="curve", thermostat=th.spec(), alpha=a, eta=e, err="") for a, e in zip(alphas, line.eta)]
        for alpha in points:
            sim = Simulator(Mixture.from_ratios(**MIX, alpha=alpha), thermostat=th, theories=["gdh"])
            cfg = RunConfig(
                particles=1000 if args.quick else 2000,
                replicas=4,
                seed=3,
                collisions_per_particle=100 if args.quick else 300,
                workers=1,
            )
            t0 = time.perf_counter()
            res = sim.run(cfg)
            est = res.estimates["eta"]
            gdh = float(sim.theory_values()["gdh"]["eta"])
            rows.append(dict(kind="esmc", thermostat=th.spec(), alpha=alpha, eta=est.value, err=est.err))
            print(
                f"{th.spec():40s} alpha {alpha:.2f}: ESMC {est.value:.4f} +- {est.err:.4f}, GDH {gdh:.4f} "
                f"({(est.value / gdh - 1) * 100:+.1f} %, {time.perf_counter() - t0:.0f} s"
                + ("" if res.converged else f", not converged: {res.warnings}")
                + ")"
            )
            sys.stdout.flush()
    with open(out / "bath_eta_alpha.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["kind", "thermostat", "alpha", "eta", "err"])
        w.writeheader()
        w.writerows(rows)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.6))
    for (name, values), color in zip(CURVES, ("black", "#1f77b4", "#d62728")):
        spec = thermostat(name, values).spec()
        label = "Gaussian" if name == "gaussian" else f"bath, $\\gamma^* = {values['friction']:g}$"
        c = [r for r in rows if r["thermostat"] == spec and r["kind"] == "curve"]
        p = [r for r in rows if r["thermostat"] == spec and r["kind"] == "esmc"]
        ax.plot([r["alpha"] for r in c], [r["eta"] for r in c], color=color, label=label + " (GDH)")
        ax.errorbar(
            [r["alpha"] for r in p],
            [r["eta"] for r in p],
            yerr=[r["err"] for r in p],
            fmt="o",
            color=color,
            ms=4,
            capsize=2,
        )
    ax.set_xlabel(r"$\alpha$")
    ax.set_ylabel(r"$\eta^*$")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "bath_eta_alpha.png", dpi=120)


if __name__ == "__main__":
    main()
