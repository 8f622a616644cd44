"""Convergence of the Sonine theory in its order: eta*, eta_k*, eta_c* and T1/T2 against N.

For the paper's figure mixtures and two stiff ones (m1/m2 = 50; sigma1/sigma2 = 5) at
alpha = 0.3 ... 1 (Gaussian thermostat, d = 3, the default pair correlation), prints a markdown
table: eta* at N = 1 (GDH) ... --nmax, the last relative increment |eta*_N/eta*_(N-1) - 1|, the
first N from which every later increment (up to --nmax) is below 1e-4, and eta_k*, eta_c* at --nmax.  T1/T2 is
that of the Maxwellian zeroth order at every N (the expansion is of f^(1) only).

Usage::

    python benchmarks/sonine_convergence.py [--nmax 6] [--dim 3]
"""

from __future__ import annotations

import argparse
import warnings

from kinmix import Mixture, evaluate
from kinmix_plugins.sonine import Sonine

MIXTURES = [  # label, x1, m1/m2, sigma1/sigma2, phi
    ("fig1", 0.5, 4.0, 2.0, 0.1),
    ("fig2 m=10", 0.5, 10.0, 0.5, 0.2),
    ("fig2 m=2", 0.5, 2.0, 0.5, 0.2),
    ("fig3 phi=0.05", 0.5, 10.0, 2.0, 0.05),
    ("fig3 phi=0.25", 0.5, 10.0, 2.0, 0.25),
    ("fig4 phi=0.3", 0.5, 4.0, 1.0, 0.3),
    ("fig5 m=10", 0.5, 10.0, 1.0, 0.1),
    ("m1/m2=50", 0.5, 50.0, 1.0, 0.1),
    ("sigma1/sigma2=5", 0.5, 1.0, 5.0, 0.1),
]
ALPHAS = [0.3, 0.5, 0.7, 0.9, 1.0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nmax", type=int, default=6)
    ap.add_argument("--dim", type=int, default=3)
    args = ap.parse_args(argv)
    orders = range(1, args.nmax + 1)
    head = " | ".join(f"N={N}" for N in orders)
    print(f"| mixture | alpha | T1/T2 | {head} | last incr. | conv. 1e-4 from | eta_k* | eta_c* |")
    print("|" + "---|" * (len(orders) + 7))
    for label, x1, mr, dr, phi in MIXTURES:
        for alpha in ALPHAS:
            mix = Mixture.from_ratios(x1=x1, mass_ratio=mr, diameter_ratio=dr, phi=phi, alpha=alpha, dim=args.dim)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = evaluate(mix, [Sonine(N) for N in orders])
            eta = [float(r.eta) for r in res]
            incr = [abs(eta[k] / eta[k - 1] - 1) for k in range(1, len(eta))]
            conv = next((N for N in orders[:-1] if all(i < 1e-4 for i in incr[N - 1 :])), None)
            cells = " | ".join(f"{e:.6f}" for e in eta)
            top = res[-1]
            print(
                f"| {label} | {alpha} | {float(top.temperature_ratio):.5f} | {cells} | {incr[-1]:.1e} | "
                f"{conv if conv is not None else f'> {args.nmax}'} | {float(top.eta_k):.6f} | {float(top.eta_c):.6f} |"
            )


if __name__ == "__main__":
    main()
