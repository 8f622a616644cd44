"""How far the fourth cumulants a_2,i of the homogeneous state move T1/T2 and eta*.

For the figure mixtures (Gaussian thermostat, d = 3, the default pair correlation) and two stiff ones,
the homogeneous state to first order in the a_2,i (kinmix_plugins.sonine_hcs.non_gaussian_state: the
T_i at which the partial cooling rates with the cumulants are equal) against the Maxwellian one of
eq. (3.5.0): T1/T2, a_2,1, a_2,2, zeta, and eta* of GDH and of the Sonine theory (default order)
evaluated at the shifted temperatures and cooling rate.  The a_2,i enter only the zeroth order here:
the viscosity's collision integrals keep Maxwellians (their a_2 terms are not done), so the eta*
column measures the part of the non-Gaussian correction that comes through T_i and zeta.

Usage::

    python benchmarks/sonine_non_gaussian.py
"""

from __future__ import annotations

import warnings

import attrs

from kinmix import Mixture, zeroth_order
from kinmix.theory.evaluation import checked_evaluate
from kinmix_plugins import gdh, sonine_hcs
from kinmix_plugins.sonine import Sonine

MIXTURES = [  # label, x1, m1/m2, sigma1/sigma2, phi
    ("fig1", 0.5, 4.0, 2.0, 0.1),
    ("fig2 m=10", 0.5, 10.0, 0.5, 0.2),
    ("fig2 m=2", 0.5, 2.0, 0.5, 0.2),
    ("fig3 phi=0.05", 0.5, 10.0, 2.0, 0.05),
    ("fig4 phi=0.3", 0.5, 4.0, 1.0, 0.3),
    ("fig5 m=10", 0.5, 10.0, 1.0, 0.1),
    ("m1/m2=50", 0.5, 50.0, 1.0, 0.1),
    ("s1/s2=10, m1/m2=1e3", 0.5, 1e3, 10.0, 0.1),
]
ALPHAS = [0.5, 0.7, 0.9]


def main() -> None:
    print(
        "| mixture | alpha | T1/T2 Maxwellian | T1/T2 with a2 | change | a2_1 | a2_2 | zeta change "
        "| eta* GDH change | eta* Sonine change |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    theories = (gdh.GDH(), Sonine())
    for label, x1, mr, dr, phi in MIXTURES:
        for alpha in ALPHAS:
            mix = Mixture.from_ratios(x1=x1, mass_ratio=mr, diameter_ratio=dr, phi=phi, alpha=alpha)
            state = zeroth_order(mix)
            ng = sonine_hcs.non_gaussian_state(state)
            shifted = attrs.evolve(
                state, temperatures=ng.temperatures, temperature_ratio=ng.temperature_ratio, zeta=ng.zeta
            )
            changes = []
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                for theory in theories:
                    before = float(checked_evaluate(theory, state).eta)
                    after = float(checked_evaluate(theory, shifted).eta)
                    changes.append(after / before - 1)
            ratio0, ratio = float(state.temperature_ratio), float(ng.temperature_ratio)
            print(
                f"| {label} | {alpha:g} | {ratio0:.5f} | {ratio:.5f} | {ratio / ratio0 - 1:+.2%} "
                f"| {float(ng.a2[0]):+.4f} | {float(ng.a2[1]):+.4f} | {float(ng.zeta / state.zeta) - 1:+.2%} "
                f"| {changes[0]:+.2%} | {changes[1]:+.2%} |"
            )


if __name__ == "__main__":
    main()
