"""The public residual of the temperature-ratio solve (what the stability map reports)."""

import attrs
import numpy as np

from kinmix import Mixture, zeroth_order
from kinmix.theory.cooling import partial_cooling_rates, temperature_ratio_residual


def test_the_residual_vanishes_at_the_solution_and_measures_zeta1_minus_zeta2_elsewhere():
    mix = Mixture.from_ratios(x1=[0.1, 0.5, 0.9], mass_ratio=[0.01, 3.0, 100.0], diameter_ratio=2.0, phi=0.3, alpha=0.5)
    state = zeroth_order(mix)
    assert np.all(np.abs(temperature_ratio_residual(state)) < 1e-13)
    assert np.all(state.iterations >= 1)
    off = attrs.evolve(state, temperature_ratio=1.01 * state.temperature_ratio)
    residual = temperature_ratio_residual(off)
    z1, z2 = partial_cooling_rates(mix, state.chi, np.stack([1.01 * state.temperature_ratio, np.ones(3)]))
    assert np.all(np.sign(residual) == np.sign(z1 - z2)) and np.all(np.abs(residual) > 1e-4)
