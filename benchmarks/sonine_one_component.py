"""The one-component dilute granular gas (two identical species) beyond the first Sonine approximation.

The shear viscosity eta/eta_0 of the homogeneous cooling state (free cooling) at Sonine orders
N = 1, 2, --nmax of the sonine plugin, whose zeroth order is Maxwellian (a_2 = 0), beside the
published standard first Sonine approximation *with* the fourth cumulant (Brey, Dufty, Kim and Santos,
PRE 58, 4638 (1998); Garzo and Dufty, PRE 59, 5895 (1999), d dimensions):

    eta/eta_0 = 1/(nu_eta* - zeta*/2),  nu_eta* = 3/(4d) (1 - alpha + 2d/3)(1 + alpha)(1 - a_2/32),
    zeta* = (d + 2)/(4d) (1 - alpha^2)(1 + 3 a_2/16),

with van Noije and Ernst's a_2 (which kinmix_plugins.sonine_hcs reproduces).  N = 1 is that formula
at a_2 = 0, and with zeroth_order = 1 (the a_2 in the zeroth order) the formula with a_2 (both tested);
the columns show how the higher Sonine terms of f^(1) compare with what a_2 does, at first Sonine and
at order --nmax.  Prints a markdown table.

Usage::

    python benchmarks/sonine_one_component.py [--dim 3] [--nmax 6]
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

from kinmix import Mixture, evaluate
from kinmix_plugins.sonine import Sonine

ALPHAS = [0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 1.0]


def a2_van_noije_ernst(alpha, d):
    return 16 * (1 - alpha) * (1 - 2 * alpha**2) / (9 + 24 * d - alpha * (41 - 8 * d) + 30 * alpha**2 * (1 - alpha))


def first_sonine(alpha, d, a2):
    nu = 3 / (4 * d) * (1 - alpha + 2 * d / 3) * (1 + alpha) * (1 - a2 / 32)
    zeta = (d + 2) / (4 * d) * (1 - alpha**2) * (1 + 3 * a2 / 16)
    return 1 / (nu - zeta / 2)


def plugin(alpha, d, order, zeroth=0):
    mix = Mixture.from_species([(0.5, 1.0, 1.0), (0.5, 1.0, 1.0)], phi=1e-12, alpha=np.full((2, 2), alpha), dim=d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        (r,) = evaluate(mix, [Sonine(order, zeroth)], thermostat="free-cooling")
    return float(r.eta) / ((d + 2) * math.gamma(d / 2) * math.pi ** (1 - d / 2) / 4)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dim", type=int, default=3)
    ap.add_argument("--nmax", type=int, default=6)
    args = ap.parse_args(argv)
    d, top = args.dim, args.nmax
    head = (
        f"| alpha | a2 (vNE) | 1st Sonine, a2 = 0 | 1st Sonine with a2 | N = 2 | N = {top} | N = {top} vs with a2 "
        f"| N = 2 with a2 | N = {top} with a2 | N = {top}: a2 effect |"
    )
    print(head)
    print("|---|---|---|---|---|---|---|---|---|---|")
    for alpha in ALPHAS:
        a2 = a2_van_noije_ernst(alpha, d)
        with_a2 = first_sonine(alpha, d, a2)
        values = [plugin(alpha, d, N) for N in (1, 2, top)]
        cumulant = [plugin(alpha, d, N, 1) for N in (1, 2, top)]
        assert abs(values[0] / first_sonine(alpha, d, 0.0) - 1) < 1e-8
        assert abs(cumulant[0] / with_a2 - 1) < 1e-8
        print(
            f"| {alpha:g} | {a2:.5f} | {values[0]:.5f} | {with_a2:.5f} | {values[1]:.5f} | {values[2]:.5f} "
            f"| {values[2] / with_a2 - 1:+.2%} | {cumulant[1]:.5f} | {cumulant[2]:.5f} "
            f"| {cumulant[2] / values[2] - 1:+.2%} |"
        )


if __name__ == "__main__":
    main()
