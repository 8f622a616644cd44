"""Invariances of the theories for s species (hypothesis, s from 2 to 6, unequal species).

* **split**: one species split into two identical ones (any fractions) changes
  no reduced output and no temperature;
* **binary**: ``s = 2`` through :meth:`Mixture.from_species` gives today's binary results;
* **single species**: all species identical gives the one-component formulas (eqs. 6.2-6.6);
* **relabelling**: permuting species 3..s permutes the per-species outputs only; a
  permutation that brings species k, l to places 1, 2 changes ``eta*`` by the unit
  factor ``nu'/nu = (sigma_kl/sigma_12)^(d-1) sqrt(m_12/m_kl)`` and ``zeta*`` by its inverse.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kinmix import Mixture

from .checks import THERMOSTATS, close, evaluate_quietly
from .strategies import dims, restitution, species_specs

RTOL = 1e-12
EXAMPLES = 40
_close = functools.partial(close, rtol=RTOL)


def _scale(r):
    """The size of the terms that make eta_k (it may cancel towards 0 in the dense, very inelastic corner)."""
    return float(np.max(np.abs(np.asarray(r.eta_k_species))) + abs(float(r.eta_c)))


def _split(spec, k, fraction):
    """``spec`` with species ``k`` split into two identical ones, the second appended last."""
    species = list(spec["species"])
    x, m, sigma = species[k]
    species[k] = (fraction * x, m, sigma)
    species.append(((1 - fraction) * x, m, sigma))
    a = np.asarray(spec["alpha"], float)
    s = a.shape[0]
    alpha = np.empty((s + 1, s + 1))
    alpha[:s, :s] = a
    alpha[s, :s] = alpha[:s, s] = a[k]
    alpha[s, s] = a[k, k]
    return dict(spec, species=species, alpha=alpha)


def _relabelled(spec, order):
    a = np.asarray(spec["alpha"], float)
    return dict(spec, species=[spec["species"][k] for k in order], alpha=a[np.ix_(order, order)])


@settings(deadline=None, max_examples=EXAMPLES)
@given(species_specs(), st.data(), THERMOSTATS)
def test_splitting_a_species_changes_nothing(spec, data, thermostat):
    s = len(spec["species"])
    k = data.draw(st.integers(0, s - 1), label="k")
    fraction = data.draw(st.floats(0.01, 0.99), label="fraction")
    whole = Mixture.from_species(**spec)
    split = Mixture.from_species(**_split(spec, k, fraction))
    for r, q in zip(evaluate_quietly(whole, thermostat), evaluate_quietly(split, thermostat)):
        scale = _scale(r)
        for field in ("eta", "eta_k", "eta_c"):
            assert _close(getattr(q, field), getattr(r, field), scale=scale), (r.theory, field)
        assert _close(q.zeta, r.zeta, atol=1e-14), r.theory
        T, Tq = np.asarray(r.temperatures), np.asarray(q.temperatures)
        assert _close(Tq[:s], T) and _close(Tq[s], T[k])
        assert _close(q.temperature_ratio, r.temperature_ratio)
        # the two halves share species k's kinetic part in proportion to their fractions
        eta_k = np.asarray(r.eta_k_species)
        halves = np.asarray(q.eta_k_species)[[k, s]]
        assert _close(halves, [fraction * eta_k[k], (1 - fraction) * eta_k[k]], scale=scale)


@settings(deadline=None, max_examples=EXAMPLES)
@given(species_specs(min_species=2, max_species=2), THERMOSTATS)
def test_two_species_through_from_species_equal_the_binary(spec, thermostat):
    (x1, m1, s1), (_, m2, s2) = spec["species"]
    a = spec["alpha"]
    binary = Mixture(
        x1=x1, m1=m1, m2=m2, sigma1=s1, sigma2=s2, phi=spec["phi"], alpha11=a[0][0], alpha22=a[1][1],
        alpha12=a[0][1], dim=spec["dim"],
    )  # fmt: skip
    listed = Mixture.from_species(**spec)
    assert listed.n_species == binary.n_species == 2
    for r, q in zip(evaluate_quietly(binary, thermostat), evaluate_quietly(listed, thermostat)):
        scale = _scale(r)
        for field in ("eta", "eta_k", "eta_c", "eta_k_species"):
            assert _close(getattr(q, field), getattr(r, field), scale=scale), (r.theory, field)
        assert _close(q.zeta, r.zeta, atol=1e-14), r.theory
        for field in ("temperature_ratio", "temperatures"):
            assert _close(getattr(q, field), getattr(r, field)), (r.theory, field)


def _single_species_eta_k_star(d, phi, sigma, m, alpha, chi, lam):
    """The one-component first-Sonine ``eta_k* = nu eta_k/(nT)`` (T = 1), written out:
    ``eta_k = nT [1 - 2^(d-2)/(d+2) (1+a)(1-3a) phi chi] / (nu_eta - lambda zeta)``,
    ``nu_eta = 3/(4d) chi (1 - a + 2d/3)(1 + a) nu0``, ``zeta = (d+2)/(4d)(1 - a^2) chi nu0``,
    ``nu0 = n sigma^(d-1) sqrt(T/m) 8 pi^((d-1)/2)/((d+2) Gamma(d/2))``; ``nu = sqrt(pi) n sigma^(d-1) sqrt(4T/m)``."""
    v = math.pi ** (d / 2) / (2**d * math.gamma(d / 2 + 1))
    n = phi / (v * sigma**d)
    nu0 = n * sigma ** (d - 1) * math.sqrt(1 / m) * 8 * math.pi ** ((d - 1) / 2) / ((d + 2) * math.gamma(d / 2))
    nu_eta = 3 / (4 * d) * chi * (1 - alpha + 2 * d / 3) * (1 + alpha) * nu0
    zeta = (d + 2) / (4 * d) * (1 - alpha**2) * chi * nu0
    eta = n * (1 - 2 ** (d - 2) / (d + 2) * (1 + alpha) * (1 - 3 * alpha) * phi * chi) / (nu_eta - lam * zeta)
    nu = math.sqrt(math.pi) * n * sigma ** (d - 1) * math.sqrt(4 / m)
    return nu * eta / n


@settings(deadline=None, max_examples=EXAMPLES)
@given(
    dims(),
    st.integers(2, 6),
    st.floats(1e-3, 1e3),
    st.floats(1e-2, 1e2),
    restitution(),
    st.floats(1e-4, 0.45),
    st.lists(st.floats(0.05, 1.0), min_size=6, max_size=6),
    THERMOSTATS,
)
def test_identical_species_are_the_single_component_gas(dim, s, m, sigma, alpha, phi, weights, thermostat):
    """Eq. (6.2) (SM), eqs. (6.3)-(6.6) (GDH's eta_c ratio, d = 3) and the one-component eta_k."""
    total = sum(weights[:s])
    species = [(w / total, m, sigma) for w in weights[:s]]
    mix = Mixture.from_species(species, phi=phi, alpha=alpha, dim=dim)
    elastic = Mixture.from_species(species, phi=phi, alpha=1.0, dim=dim)
    results = {r.theory: r for r in evaluate_quietly(mix, thermostat)}
    elastic_results = {r.theory: r for r in evaluate_quietly(elastic, thermostat)}
    assert np.allclose(results["gdh"].temperatures, 1.0, rtol=1e-13, atol=0)
    chi = (1 - phi / 2) / (1 - phi) ** 3 if dim == 3 else (1 - 7 * phi / 16) / (1 - phi) ** 2
    lam = 1.0 if thermostat == "gaussian" else 0.5
    eta_k = _single_species_eta_k_star(dim, phi, sigma, m, alpha, chi, lam)
    gdh = results["gdh"]
    assert math.isclose(float(gdh.eta_k), eta_k, rel_tol=1e-11, abs_tol=1e-12 * _scale(gdh))
    x = np.array([sp[0] for sp in species])
    assert _close(gdh.eta_k_species, x * float(gdh.eta_k), rtol=1e-11, scale=_scale(gdh))
    if dim == 3:
        assert math.isclose(results["sm"].eta_c / elastic_results["sm"].eta_c, (1 + alpha) / 2, rel_tol=1e-12)
        if thermostat == "gaussian":
            C = 5 * math.pi / (96 * phi * chi) * (1 + 8 / 5 * phi * chi)
            B = (5 * math.pi / (16 * phi * chi) * (1 - 2 / 5 * (1 + alpha) * (1 - 3 * alpha) * phi * chi)
                 / ((1 + alpha) * (2 + alpha)))  # fmt: skip
            want = (1 + alpha) / 2 * (1 + B) / (1 + C)
            assert math.isclose(gdh.eta_c / elastic_results["gdh"].eta_c, want, rel_tol=1e-11)


@settings(deadline=None, max_examples=EXAMPLES)
@given(species_specs(min_species=3), st.data(), THERMOSTATS)
def test_relabelling_species(spec, data, thermostat):
    s = len(spec["species"])
    order = data.draw(st.permutations(range(s)), label="order")
    tail = [0, 1] + data.draw(st.permutations(range(2, s)), label="tail")
    base = Mixture.from_species(**spec)
    k, l = order[0], order[1]
    d = spec["dim"]
    sig = base.sigma_ij
    m_red = base.reduced_mass_ij
    unit = (sig[k, l] / sig[0, 1]) ** (d - 1) * math.sqrt(m_red[0, 1] / m_red[k, l])
    for permutation, factor in ((tail, 1.0), (order, unit)):
        moved = Mixture.from_species(**_relabelled(spec, permutation))
        for r, q in zip(evaluate_quietly(base, thermostat), evaluate_quietly(moved, thermostat)):
            scale = _scale(r)
            for field in ("eta", "eta_k", "eta_c"):
                assert _close(getattr(q, field), factor * getattr(r, field), rtol=1e-11, scale=factor * scale)
            assert _close(q.eta_k_species, factor * np.asarray(r.eta_k_species)[permutation], rtol=1e-11,
                          scale=factor * scale)  # fmt: skip
            assert _close(q.zeta, r.zeta / factor, rtol=1e-11, atol=1e-14)
            assert _close(q.temperatures, np.asarray(r.temperatures)[permutation], rtol=1e-11)
            T = np.asarray(r.temperatures)
            assert _close(q.temperature_ratio, T[k] / T[l] if permutation is order else r.temperature_ratio, rtol=1e-11)
