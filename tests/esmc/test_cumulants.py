"""The ESMC's fourth cumulants (kinmix.esmc.cumulants): the estimator on exact distributions, the observer
outside the Markov chain (the sample tables bitwise those of a run without it), a_2 = 0 at equilibrium, and
the homogeneous cooling state's a_2 beside the first-order theory (fixed seeds, small runs)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.esmc import cumulants
from kinmix.esmc.config import RunConfig
from kinmix.esmc.simulator import Simulator


@pytest.mark.parametrize("d", [2, 3])
def test_the_estimator_on_distributions_with_known_cumulants(d):
    rng = np.random.default_rng(4)
    # every speed equal: <V^4> = <V^2>^2, a2 = d/(d+2) - 1 exactly
    shell = rng.normal(size=(1000, d))
    shell *= 1.7 / np.linalg.norm(shell, axis=1)[:, None]
    # two speeds r1, r2 in equal numbers: <V^4>/<V^2>^2 = 2 (r1^4 + r2^4)/(r1^2 + r2^2)^2
    two = np.concatenate([shell[:500] / 1.7 * 0.5, shell[500:] / 1.7 * 2.0])
    sums = cumulants.species_sums(np.concatenate([shell, two]), [0, 1000], [1000, 1000])
    a2 = cumulants.fourth_cumulant(sums, d)
    assert a2[0] == pytest.approx(d / (d + 2) - 1, rel=1e-13)
    ratio = 2 * (0.5**4 + 2.0**4) / (0.5**2 + 2.0**2) ** 2
    assert a2[1] == pytest.approx(d / (d + 2) * ratio - 1, rel=1e-13)
    # Maxwellian: a2 = 0 within its sampling error sqrt(8/(d (d+2) N)) (delta method)
    n = 400_000
    gauss = cumulants.fourth_cumulant(cumulants.species_sums(rng.normal(size=(n, d)), [0], [n]), d)
    assert abs(gauss[0]) < 4 * math.sqrt(8 / (d * (d + 2) * n))


def run(alpha, *, particles=2000, replicas=4, collisions=150.0, observer=None, seed=5):
    mix = Mixture.from_species([(0.5, 1.0, 1.0), (0.5, 1.0, 1.0)], phi=0.01, alpha=np.full((2, 2), alpha))
    config = RunConfig(
        particles=particles,
        replicas=replicas,
        seed=seed,
        protocol="steady",
        shear_rates=(0.0, 0.1),
        collisions_per_particle=collisions,
        workers=2,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # short runs: the estimator's length checks may warn
        if observer is None:
            return Simulator(mix).run(config)
        return Simulator(mix).run(config, on_segment=observer)


def test_the_observer_leaves_the_sample_tables_bitwise_unchanged():
    snaps = cumulants.Snapshots(dim=3)
    watched = run(0.7, particles=400, replicas=2, collisions=40.0, observer=snaps)
    plain = run(0.7, particles=400, replicas=2, collisions=40.0)
    for (a, tables), (b, others) in zip(watched.samples, plain.samples):
        assert a == b
        for t, u in zip(tables, others):
            assert np.array_equal(t, u)  # bitwise: the observer reads a copy of the velocities
    assert sorted(snaps.records) == [(0.0, 0), (0.0, 1), (0.1, 0), (0.1, 1)]
    for rows in snaps.records.values():
        cpp = [c for c, _ in rows]
        assert cpp == sorted(cpp) and cpp[-1] >= 40.0
        assert all(sums[:, 0].tolist() == [200, 200] for _, sums in rows)


def test_equilibrium_has_no_fourth_cumulant():
    """alpha = 1: the Maxwellian, a2 = 0 per species, resolved to a few 1e-3 (a 1 % bias of <V^4> would be
    0.01); the Gaussian thermostat's fixed energy biases it by -2/(d N + 2) ~ -3e-4 only."""
    snaps = cumulants.Snapshots(dim=3)
    run(1.0, observer=snaps)
    for e in cumulants.estimate(snaps):
        assert e.replicas == 4 and e.snapshots >= 5
        assert np.all(e.error < 0.003), e
        assert np.all(np.abs(e.value) < 3 * e.error + 1e-3), e


def test_the_cooling_state_a2_is_near_the_first_order_theory():
    """alpha = 0.5, two identical species (the one-component gas): the ESMC's a2 at a* = 0 is clearly
    positive and within 15 % of van Noije and Ernst's first-order 0.0525 (it comes out ~10 % below it:
    the first-order truncation; benchmarks/esmc_cumulants.py, docs/simulation.md)."""
    snaps = cumulants.Snapshots(dim=3)
    run(0.5, particles=4000, collisions=200.0, observer=snaps)
    d, alpha = 3, 0.5
    theory = 16 * (1 - alpha) * (1 - 2 * alpha**2) / (9 + 24 * d - alpha * (41 - 8 * d) + 30 * alpha**2 * (1 - alpha))
    (homogeneous, sheared) = cumulants.estimate(snaps)
    assert homogeneous.astar == 0.0 and sheared.astar == 0.1
    assert np.all(homogeneous.value > 10 * homogeneous.error), homogeneous
    assert np.all(np.abs(homogeneous.value / theory - 1) < 0.15), homogeneous
