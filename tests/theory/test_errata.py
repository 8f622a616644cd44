"""One test per erratum of docs/errata.md that concerns the theory side.

Each shows that kinmix follows the corrected formula AND that the paper's
transcription would fail the same check (so the test could fail).  Items 2, 6
and 7 concern the simulator and are tested with it.
"""

import math

import numpy as np
import pytest

from kinmix import Mixture, ParameterError, evaluate, zeroth_order
from kinmix.theory.pressure import pressure_parts
from kinmix.theory.units import reduced_viscosity

from . import reference as ref


def _identical(x1, m, sigma, phi, alpha, dim):
    return Mixture(
        x1=x1, m1=m, m2=m, sigma1=sigma, sigma2=sigma, phi=phi, alpha11=alpha, alpha22=alpha, alpha12=alpha, dim=dim
    )


def _single_species_expected(p, lam=1.0):
    """Reduced eta_k of the one-component gas that identical species must reduce to."""
    d, sigma, m, alpha = p.dim, p.sigma1, p.m1, p.alpha11
    chi = ref.contact_values(p)[0][0]
    n = ref.total_density(p)
    return ref.reduced(p, ref.single_species_eta_k(d, n, sigma, m, alpha, chi, lam))


def _reference_eta_k(p, factor):
    """Reduced GDH eta_k from the reference, with or without the erratum-1 factor."""
    return ref.evaluate(p, tau11_sigma12_factor=factor)["gdh"]["eta_k"]


# ---------------------------------------------------------------- item 1
@pytest.mark.parametrize("dim", [2, 3])
def test_erratum_1_tau11_cross_term_carries_sigma12_single_species(dim):
    """Identical species (sigma = 1.7, m = 2.5) reduce to the one-component nu_eta only with
    the factor sigma_12^(d-1) in the cross term of tau_11 (eq. 3.20)."""
    x1, m, sigma, alpha = 0.3, 2.5, 1.7, 0.7
    phi = np.array([0.01, 0.1, 0.3])
    (r,) = evaluate(_identical(x1, m, sigma, phi, alpha, dim), ["gdh"])
    for k, ph in enumerate(phi):
        p = ref.Params(
            x1=x1, m1=m, m2=m, sigma1=sigma, sigma2=sigma, phi=ph, alpha11=alpha, alpha22=alpha, alpha12=alpha, dim=dim
        )
        expected = _single_species_expected(p)
        assert float(r.eta_k[k]) == pytest.approx(expected, rel=1e-12)  # kinmix: corrected
        assert _reference_eta_k(p, True) == pytest.approx(expected, rel=1e-12)
        as_printed = _reference_eta_k(p, False)
        assert abs(as_printed / expected - 1) > 0.05  # the paper's transcription misses it
        # ... and the misprint is invisible at sigma = 1, which is why every test uses sigma != 1
        p1 = ref.Params(
            x1=x1, m1=m, m2=m, sigma1=1.0, sigma2=1.0, phi=ph, alpha11=alpha, alpha22=alpha, alpha12=alpha, dim=dim
        )
        assert _reference_eta_k(p1, False) == pytest.approx(_single_species_expected(p1), rel=1e-12)


@pytest.mark.parametrize("x1,m1,m2,s1,s2", [(0.5, 4.0, 2.0, 3.0, 1.5), (0.2, 0.2, 2.0, 4.5, 1.5)])
def test_erratum_1_tau11_cross_term_dilute_elastic_mixture(x1, m1, m2, s1, s2):
    """Dilute elastic mixture: Chapman-Cowling (HCB 8.2-22) holds with the factor, not without."""
    mix = Mixture(x1=x1, m1=m1, m2=m2, sigma1=s1, sigma2=s2, phi=1e-9, alpha11=1, alpha22=1, alpha12=1)
    (r,) = evaluate(mix, ["gdh"])
    cc = ref.chapman_cowling_dilute(x1, m1, m2, s1, s2)
    assert float(r.eta_k / reduced_viscosity(1.0, mix)) == pytest.approx(cc, rel=1e-6)
    p = ref.Params(x1=x1, m1=m1, m2=m2, sigma1=s1, sigma2=s2, phi=1e-9, alpha11=1, alpha22=1, alpha12=1)
    to_physical = ref.total_density(p) / ref.collision_frequency(p)
    assert _reference_eta_k(p, True) * to_physical == pytest.approx(cc, rel=1e-6)
    assert abs(_reference_eta_k(p, False) * to_physical / cc - 1) > 0.1


def test_erratum_1_tau11_cross_term_is_a_frequency():
    """Dimensional check: scaling every length by s leaves eta* unchanged only with the factor."""
    base = dict(x1=0.4, m1=3.0, m2=1.2, sigma1=1.3, sigma2=0.6, phi=0.2, alpha11=0.8, alpha22=0.7, alpha12=0.75)
    p = ref.Params(**base)
    q = ref.Params(**{**base, "sigma1": 5 * base["sigma1"], "sigma2": 5 * base["sigma2"]})
    assert _reference_eta_k(q, True) == pytest.approx(_reference_eta_k(p, True), rel=1e-12)
    assert abs(_reference_eta_k(q, False) / _reference_eta_k(p, False) - 1) > 0.05
    (a,) = evaluate(Mixture(**base), ["gdh"])
    (b,) = evaluate(Mixture(**{**base, "sigma1": 5 * base["sigma1"], "sigma2": 5 * base["sigma2"]}), ["gdh"])
    assert float(b.eta_k) == pytest.approx(float(a.eta_k), rel=1e-12)


# ---------------------------------------------------------------- item 3
def test_erratum_3_pressure_is_kinetic_plus_collisional():
    """Eq. (3.11) reads p = sum_i n_i T_i + (collisional): the kinetic part is sum x_i T_i = 1
    even when T1 != T2, and the collisional part is the double sum of (3.11)."""
    mix = Mixture(x1=0.3, m1=6.0, m2=1.5, sigma1=2.2, sigma2=0.8, phi=0.3, alpha11=0.5, alpha22=0.9, alpha12=0.7)
    state = zeroth_order(mix)
    assert abs(float(state.temperature_ratio) - 1) > 0.1
    kinetic, collisional = pressure_parts(state)
    x1 = 0.3
    T1, T2 = state.temperatures
    assert float(kinetic) == pytest.approx(float(x1 * T1 + (1 - x1) * T2), rel=1e-14)
    assert float(kinetic) == pytest.approx(1.0, rel=1e-14)
    p = ref.Params(x1=0.3, m1=6.0, m2=1.5, sigma1=2.2, sigma2=0.8, phi=0.3, alpha11=0.5, alpha22=0.9, alpha12=0.7)
    want = ref.evaluate(p)["pressure"]
    assert float(collisional) == pytest.approx(want[1], rel=1e-12)


@pytest.mark.parametrize(
    "dim,chi_fn,eos,coefficient",
    [
        (3, lambda f: (1 - f / 2) / (1 - f) ** 3, lambda f: (1 + f + f**2 - f**3) / (1 - f) ** 3, 4),
        (2, lambda f: (1 - 7 * f / 16) / (1 - f) ** 2, lambda f: (1 + f**2 / 8) / (1 - f) ** 2, 2),
    ],
)
def test_erratum_3_elastic_single_species_equation_of_state(dim, chi_fn, eos, coefficient):
    """Elastic identical species: p/(nT) = 1 + 2^(d-1) phi chi, i.e. Carnahan-Starling (d=3)
    and Henderson (d=2)."""
    phi = np.array([1e-4, 0.05, 0.2, 0.35, 0.45])
    state = zeroth_order(_identical(0.35, 2.5, 1.7, phi, 1.0, dim))
    kinetic, collisional = pressure_parts(state)
    total = kinetic + collisional
    np.testing.assert_allclose(total, 1 + coefficient * phi * chi_fn(phi), rtol=1e-12)
    np.testing.assert_allclose(total, eos(phi), rtol=1e-12)


def test_erratum_3_elastic_mixture_is_bmcsl():
    """Elastic sphere mixture with the contact values (6.1): the virial route gives the
    Boublik-Mansoori-Carnahan-Starling-Leland equation of state."""
    x1, s1, s2 = 0.3, 2.2, 0.7
    phi = np.array([0.01, 0.1, 0.25, 0.4])
    mix = Mixture(x1=x1, m1=3.0, m2=1.0, sigma1=s1, sigma2=s2, phi=phi, alpha11=1, alpha22=1, alpha12=1)
    kinetic, collisional = pressure_parts(zeroth_order(mix))
    rho = mix.number_density
    xi = [math.pi / 6 * rho * (x1 * s1**k + (1 - x1) * s2**k) for k in range(4)]
    bmcsl = (
        6
        / (math.pi * rho)
        * (xi[0] / (1 - xi[3]) + 3 * xi[1] * xi[2] / (1 - xi[3]) ** 2 + (3 - xi[3]) * xi[2] ** 3 / (1 - xi[3]) ** 3)
    )
    np.testing.assert_allclose(kinetic + collisional, bmcsl, rtol=1e-12)


# ---------------------------------------------------------------- item 4
def test_erratum_4_zeroth_order_is_the_hcs_equation():
    """Eq. (3.9) is formally the HCS equation: T1/T2, T_i and zeta^(0) are the same for the
    Gaussian thermostat and free cooling; only first order (lambda zeta) differs."""
    rng = np.random.default_rng(4)
    n = 50
    mix = Mixture(
        x1=rng.uniform(0.05, 0.95, n),
        m1=10 ** rng.uniform(-2, 2, n),
        m2=1.3,
        sigma1=10 ** rng.uniform(-0.7, 0.7, n),
        sigma2=0.8,
        phi=rng.uniform(0.01, 0.4, n),
        alpha11=rng.uniform(0.2, 0.95, n),
        alpha22=rng.uniform(0.2, 0.95, n),
        alpha12=rng.uniform(0.2, 0.95, n),
    )
    g = zeroth_order(mix, thermostat="gaussian")
    f = zeroth_order(mix, thermostat="free-cooling")
    np.testing.assert_array_equal(g.temperature_ratio, f.temperature_ratio)
    np.testing.assert_array_equal(g.temperatures, f.temperatures)
    np.testing.assert_array_equal(g.zeta, f.zeta)
    rg, rf = evaluate(mix, ["gdh"], thermostat="gaussian")[0], evaluate(mix, ["gdh"], thermostat="free-cooling")[0]
    np.testing.assert_array_equal(rg.temperature_ratio, rf.temperature_ratio)
    np.testing.assert_array_equal(rg.zeta, rf.zeta)
    assert np.all(np.abs(rg.eta_k / rf.eta_k - 1) > 1e-3)  # first order does depend on the driving


# ---------------------------------------------------------------- item 5
def test_erratum_5_grundke_henderson_refuses_disks():
    mix = Mixture(x1=0.5, m1=2.0, m2=1.0, sigma1=1.5, sigma2=1.0, phi=0.2, alpha11=0.9, alpha22=0.9, alpha12=0.9, dim=2)
    with pytest.raises(ParameterError, match="dim") as info:
        evaluate(mix, ["gdh"], chi="grundke-henderson")
    assert info.value.field == "dim"
    assert "2" in str(info.value)
    (r,) = evaluate(mix, ["gdh"])  # the default for d=2 is the disk form
    assert np.isfinite(r.eta)


def test_erratum_5_disk_form_refuses_spheres():
    mix = Mixture(x1=0.5, m1=2.0, m2=1.0, sigma1=1.5, sigma2=1.0, phi=0.2, alpha11=0.9, alpha22=0.9, alpha12=0.9)
    with pytest.raises(ParameterError, match="dim"):
        evaluate(mix, ["gdh"], chi="jenkins-mancini")


def test_erratum_5_disk_form_reduces_to_henderson():
    phi = np.linspace(0.01, 0.69, 12)
    for x1, sigma in ((0.2, 1.7), (0.7, 0.3)):
        state = zeroth_order(_identical(x1, 1.0, sigma, phi, 0.8, 2), chi="jenkins-mancini")
        np.testing.assert_allclose(
            state.chi, np.broadcast_to((1 - 7 * phi / 16) / (1 - phi) ** 2, (2, 2, 12)), rtol=1e-13
        )


def test_erratum_5_grundke_henderson_reduces_to_carnahan_starling():
    phi = np.linspace(0.01, 0.49, 12)
    for x1, sigma in ((0.2, 1.7), (0.7, 0.3)):
        state = zeroth_order(_identical(x1, 1.0, sigma, phi, 0.8, 3), chi="grundke-henderson")
        np.testing.assert_allclose(state.chi, np.broadcast_to((1 - phi / 2) / (1 - phi) ** 3, (2, 2, 12)), rtol=1e-13)


def test_erratum_5_sphere_formula_is_wrong_for_disks():
    """Eq. (6.1) applied to equal disks is not Henderson's disk contact value (so a d=2 form is needed)."""
    phi = 0.3
    sphere_form = (1 - phi / 2) / (1 - phi) ** 3
    disk_form = (1 - 7 * phi / 16) / (1 - phi) ** 2
    assert abs(sphere_form / disk_form - 1) > 0.2
    state = zeroth_order(_identical(0.5, 1.0, 1.0, phi, 1.0, 2))
    assert float(state.chi[0, 0]) == pytest.approx(disk_form, rel=1e-13)
