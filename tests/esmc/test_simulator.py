"""Statistical tests of the ESMC simulator against exact facts and the theory.

Seeds are fixed; tolerances are stated in standard errors (or in the percentages
the physics allows, where a theory is only approximate).
"""

import math

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import ParameterError
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc.replica import COL
from kinmix.theory.evaluation import zeroth_order
from kinmix.theory.pressure import pressure_parts
from kinmix.theory.units import collision_frequency

pytestmark = pytest.mark.slow


def _equilibrium_mixture():
    return Mixture.from_ratios(x1=0.4, mass_ratio=3.0, diameter_ratio=1.6, phi=0.25, alpha=1.0)


def test_equilibrium_collisional_pressure_matches_eq_3_11():
    """Errata items 2 and 6: with chi_ij in the rate and the n/(N dt) prefactor, p_c is eq. (3.11)'s.

    Without chi_ij the measured p_c would be low by ~chi (~1.5 here); with the paper's
    n/(2N dt) it would be half.  Tolerance: 4 standard errors.
    """
    mix = _equilibrium_mixture()
    sim = Simulator(mix, thermostat="gaussian")
    result = sim.run(
        RunConfig(
            particles=4000,
            replicas=4,
            seed=11,
            protocol="steady",
            shear_rates=(0.0,),
            collisions_per_particle=40,
            warmup=2.0,
            workers=2,
        )
    )
    _, p_c = pressure_parts(zeroth_order(mix))
    est = result.estimates["pressure_c"]
    assert est.err is not None and est.err < 0.01 * p_c
    assert abs(est.value - p_c) < 4 * est.err, (est, p_c)
    assert abs(result.estimates["pressure_k"].value - 1.0) < 1e-9  # energy held exactly
    assert result.estimates["eta"].value is None  # no shear, no viscosity


def test_equilibrium_velocities_are_maxwellian_per_species():
    mix = _equilibrium_mixture()
    result = Simulator(mix).run(
        RunConfig(
            particles=6000,
            replicas=1,
            seed=3,
            protocol="steady",
            shear_rates=(0.0,),
            collisions_per_particle=10,
            warmup=1.0,
        ),
        keep_velocities=True,
    )
    V = result.final_velocities[0]
    n1 = int(round(0.4 * 6000))
    for sl, m in ((slice(0, n1), 3.0), (slice(n1, None), 1.0)):
        comp = V[sl].ravel() * math.sqrt(m)  # unit variance if T_s = T = 1
        k = comp.size
        assert abs(comp.var() - 1.0) < 4 * math.sqrt(2 / k)
        kurt = np.mean(comp**4) / comp.var() ** 2
        assert abs(kurt - 3.0) < 4 * math.sqrt(24 / k)


def test_homogeneous_temperature_ratio_matches_eq_3_7():
    """a = 0, alpha = 0.8, m1/m2 = 4: T1/T2 within 1.5% of the Maxwellian prediction (eq. 3.7)."""
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4.0, diameter_ratio=1.5, phi=0.1, alpha=0.8)
    result = Simulator(mix).run(
        RunConfig(
            particles=20000,
            replicas=4,
            seed=5,
            protocol="steady",
            shear_rates=(0.0,),
            collisions_per_particle=40,
            workers=2,
        )
    )
    theory = float(zeroth_order(mix).temperature_ratio)
    measured = result.estimates["temperature_ratio"]
    assert theory > 1.05  # the test is not trivially at equipartition
    assert abs(measured.value / theory - 1) < 0.015
    assert measured.err < 0.005 * measured.value  # the 1.5% test is resolved


def test_cooling_rate_is_the_inelastic_loss_alone():
    """Errata item 7: zeta* is the inelastic loss; an elastic sheared run has zeta* = 0 exactly
    while its temperature grows by the whole viscous heating -a P_xy (kinetic + collisional)."""
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=2.0, diameter_ratio=0.7, phi=0.2, alpha=1.0)
    result = Simulator(mix).run(
        RunConfig(
            particles=3000, replicas=1, seed=9, protocol="transient", shear_rates=(0.3,), collisions_per_particle=20
        )
    )
    table = result.samples[0][1][0]
    assert np.all(table[:, COL["zeta"]] == 0.0)
    # d ln T / dt = -(2/d) a P*_xy: integrate the measured stress over the samples
    nu_coef = float(collision_frequency(mix))
    a = 0.3 * nu_coef
    d = mix.dim
    pxy = table[:, COL["pk_xy"]] + table[:, COL["pc_xy"]]
    rows = slice(1, None)  # from the end of the first sample on (the initial T is 1 only up to 1/sqrt(N))
    predicted = np.sum(-(2 / d) * a * pxy[rows] * table[rows, COL["duration"]])
    measured = math.log(table[-1, COL["T"]] / table[0, COL["T"]])
    kinetic_only = np.sum(-(2 / d) * a * table[rows, COL["pk_xy"]] * table[rows, COL["duration"]])
    assert abs(measured - predicted) < 0.01 * predicted
    assert abs(measured - kinetic_only) > 0.05 * predicted  # the collisional heating is really there


def test_fig1_mixture_at_default_settings_is_converged_and_near_gdh():
    """The default run converges; GDH (first Sonine) within 2 % + 2 sigma.

    2 % is the physics, not the statistics: at alpha = 1 the first Sonine value of
    this mixture is 1.7 % below the exact Enskog one (tests/data/enskog_reference.json,
    mixture A); the simulation's own accuracy is tested against exact Enskog
    (test_exact_enskog.py) and in dt (test_accuracy.py)."""
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    result = Simulator(mix, theories=["gdh", "sm"]).run(RunConfig(workers=2, seed=1))
    assert result.converged, result.warnings
    gdh = result.theories["gdh"]
    est = result.estimates
    for q in ("eta", "eta_k", "eta_c"):
        assert abs(est[q].value / gdh[q] - 1) < 0.02 + 2 * est[q].err / gdh[q], (q, est[q], gdh[q])
    assert est["eta"].err < 0.012 * gdh["eta"]


def test_results_do_not_depend_on_the_number_of_workers():
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7)
    cfg = dict(particles=1000, replicas=3, seed=4, protocol="steady", shear_rates=(0.1,), collisions_per_particle=8)
    one = Simulator(mix).run(RunConfig(workers=1, **cfg)).as_dict()
    two = Simulator(mix).run(RunConfig(workers=2, **cfg)).as_dict()
    one.pop("wall_time_s"), two.pop("wall_time_s")
    assert one == two


def test_extreme_mass_ratios_run_and_are_finite():
    for ratio in (100.0, 0.01):
        mix = Mixture.from_ratios(x1=0.5, mass_ratio=ratio, diameter_ratio=1.0, phi=0.1, alpha=0.8)
        res = Simulator(mix).run(
            RunConfig(
                particles=600,
                replicas=1,
                seed=2,
                protocol="steady",
                shear_rates=(0.1,),
                collisions_per_particle=10,
                warmup=2,
            )
        )
        for q in ("eta", "eta_k", "eta_c", "temperature_ratio", "zeta"):
            assert math.isfinite(res.estimates[q].value)
        # ten collisions per particle: finite, and said to be far too short
        assert not res.converged and any("production too short" in w for w in res.warnings)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(particles=150), "particles"),
        (dict(replicas=0), "replicas"),
        (dict(shear_rates=(-0.1,)), "shear_rates"),
        (dict(shear_rates=(float("nan"),)), "shear_rates"),
        (dict(collisions_per_particle=0), "collisions_per_particle"),
        (dict(protocol="sometimes"), "protocol"),
        (dict(seed=-1), "seed"),
        (dict(protocol="transient", shear_rates=(0.1, 0.2)), "shear_rates"),
    ],
)
def test_bad_run_settings_name_the_field(kwargs, field):
    with pytest.raises(ParameterError, match=f"^{field}:"):
        RunConfig(**kwargs)


def test_mole_fraction_leaving_a_species_without_particles_is_refused():
    mix = Mixture.from_ratios(x1=0.01, mass_ratio=2, diameter_ratio=1, phi=0.1, alpha=0.9)
    with pytest.raises(ParameterError, match="^particles:"):
        Simulator(mix).run(RunConfig(particles=2000, replicas=1))


def test_steady_protocol_refuses_a_thermostat_that_does_not_restore_the_loss():
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=2, diameter_ratio=1, phi=0.1, alpha=0.9)
    with pytest.raises(ParameterError, match="^thermostat:"):
        Simulator(mix, thermostat="free-cooling").run(RunConfig(particles=400, replicas=1))
