"""PhysicsWarning: a negative first-Sonine eta_k, and a near-singular first-order system."""

import warnings

import numpy as np
import pytest

from kinmix import Mixture, PhysicsWarning, evaluate
from kinmix.theory.interfaces import Thermostat

from . import reference as ref


def _grid(dim, phi):
    """A grid over mass ratio, size ratio, composition, density and restitution."""
    mr = np.logspace(-3, 3, 13)
    sr = np.logspace(-1, 1, 9)
    x1 = np.array([0.01, 0.2, 0.5, 0.8, 0.99])
    alpha = np.array([0.05, 0.15, 0.3])
    G = np.meshgrid(x1, mr, sr, phi, alpha, indexing="ij")
    return Mixture(
        x1=G[0],
        m1=1.3 * G[1],
        m2=1.3,
        sigma1=0.7 * G[2],
        sigma2=0.7,
        phi=G[3],
        alpha11=G[4],
        alpha22=G[4],
        alpha12=G[4],
        dim=dim,
    )


def _negative_point(dim, phi):
    mix = _grid(dim, phi)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicsWarning)
        (r,) = evaluate(mix, ["gdh"])
    negative = np.argwhere(r.eta_k < 0)
    assert len(negative), "no negative eta_k on the grid"
    index = tuple(negative[0])
    return Mixture(
        **{f: float(np.broadcast_to(getattr(mix, f), mix.shape)[index]) for f in mix.parameter_names()}, dim=dim
    )


def test_negative_eta_k_warns_below_freezing_d3():
    """Dense, very inelastic spheres, still below the freezing point 0.494."""
    mix = _negative_point(3, np.array([0.46, 0.48, 0.49]))
    with pytest.warns(PhysicsWarning, match="negative"):
        (r,) = evaluate(mix, ["gdh"])
    assert float(r.eta_k) < 0 and np.isfinite(r.eta)
    # the reference agrees that it is negative: a property of the truncation, not a bug
    p = ref.Params(
        x1=float(mix.x1),
        m1=float(mix.m1),
        m2=float(mix.m2),
        sigma1=float(mix.sigma1),
        sigma2=float(mix.sigma2),
        phi=float(mix.phi),
        alpha11=float(mix.alpha11),
        alpha22=float(mix.alpha22),
        alpha12=float(mix.alpha12),
        dim=3,
    )
    assert ref.evaluate(p)["gdh"]["eta_k"] == pytest.approx(float(r.eta_k), rel=1e-9)


def test_negative_eta_k_warns_d2():
    mix = _negative_point(2, np.array([0.6, 0.65, 0.69]))
    with pytest.warns(PhysicsWarning, match="negative"):
        evaluate(mix, ["gdh"])


def test_single_species_eta_k_changes_sign_where_the_formula_says():
    """One species, alpha = 0.05 (d=3): the numerator 1 - (2/5)(1+a)(1-3a) phi chi vanishes
    between phi = 0.45 and 0.494, so eta_k > 0 before and < 0 after, with the warning."""

    def numerator(phi):
        chi = (1 - phi / 2) / (1 - phi) ** 3
        return 1 - 2 / 5 * 1.05 * (1 - 3 * 0.05) * phi * chi

    assert numerator(0.45) > 0 > numerator(0.494)
    common = dict(x1=0.4, m1=2.0, m2=2.0, sigma1=1.6, sigma2=1.6, alpha11=0.05, alpha22=0.05, alpha12=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (r,) = evaluate(Mixture(**common, phi=0.45), ["gdh"])
    assert float(r.eta_k) > 0
    with pytest.warns(PhysicsWarning, match="negative"):
        (r,) = evaluate(Mixture(**common, phi=0.493), ["gdh"])
    assert float(r.eta_k) < 0


def test_no_physics_warning_for_an_ordinary_mixture():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evaluate(
            Mixture(x1=0.5, m1=4, m2=1, sigma1=2, sigma2=1, phi=0.1, alpha11=0.8, alpha22=0.8, alpha12=0.8),
            ["gdh", "sm", "maxwellian"],
        )


class _Tuned(Thermostat):
    """A thermostat whose lambda puts lambda*zeta on an eigenvalue of tau (test only)."""

    name = "tuned"

    def __init__(self, weight):
        self.weight = weight

    def zeta_weight(self):
        return self.weight

    def energy_weights(self):
        return (0.0, 0.0)


def test_near_singular_system_warns():
    """No built-in thermostat makes (tau - lambda zeta) singular on any grid tried (the relative
    determinant stays above 0.85); a thermostat plugin with lambda zeta = an eigenvalue of tau does."""
    p = ref.Params(x1=0.4, m1=3.0, m2=1.2, sigma1=1.3, sigma2=0.6, phi=0.2, alpha11=0.5, alpha22=0.6, alpha12=0.55)
    chi = ref.contact_values(p)
    temps = ref.temperatures_from_ratio(p, ref.temperature_ratio(p, chi))
    z = ref.partial_cooling_rates(p, chi, temps)[0]
    tau = ref.collision_matrix(p, chi, temps)
    tr, det = tau[0][0] + tau[1][1], tau[0][0] * tau[1][1] - tau[0][1] * tau[1][0]
    eigenvalue = 0.5 * (tr - (tr * tr - 4 * det) ** 0.5)
    weight = eigenvalue / z * (1 + 1e-12)
    mix = Mixture(
        x1=p.x1,
        m1=p.m1,
        m2=p.m2,
        sigma1=p.sigma1,
        sigma2=p.sigma2,
        phi=p.phi,
        alpha11=p.alpha11,
        alpha22=p.alpha22,
        alpha12=p.alpha12,
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        evaluate(mix, ["gdh"], thermostat=_Tuned(weight))
    messages = [str(w.message) for w in caught if issubclass(w.category, PhysicsWarning)]
    assert any("near-singular" in m for m in messages), messages
    assert not any(issubclass(w.category, RuntimeWarning) for w in caught)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evaluate(mix, ["gdh"], thermostat=_Tuned(0.9 * weight))
