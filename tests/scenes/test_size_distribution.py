"""[size_distribution]: the Gauss-Hermite discretisation's moments, its refusals, and eta* converging with
the number of species (the quantity eta_vs_species)."""

import math

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import ParameterError
from kinmix.scenes import scene as scenes
from kinmix.scenes import study
from kinmix.scenes.species import SizeDistribution
from kinmix.theory.evaluation import evaluate
from kinmix_plugins.size_distribution import distribution_unit

from . import _toml


def distribution(**changes):
    doc = {
        "name": "dist",
        "mixture": {"phi": 0.2, "alpha": 0.9},
        "size_distribution": {"kind": "lognormal", "mean": 1.0, "sd": 0.3, "order": [2, 3, 4, 5, 6]},
        "theory": {"names": ["gdh", "sm"]},
        "plot": {"quantity": "eta_vs_species"},
        "outputs": {"png": False, "pdf": False},
    }
    doc["size_distribution"].update(changes)
    return doc


def load(doc):
    return scenes.loads(_toml.dumps(doc))


def moments(dist, order, k):
    sigma, x = dist.nodes(order)
    return math.fsum(xi * si**k for xi, si in zip(x, sigma))


@pytest.mark.parametrize("order", [2, 3, 5, 10])
def test_a_gaussian_is_integrated_exactly(order):
    dist = SizeDistribution(kind="gaussian", mean=1.0, sd=0.15, sigma_g=None, density=1.0, orders=(order,))
    exact = {1: 1.0, 2: 1.0 + 0.15**2, 3: 1.0 + 3 * 0.15**2}
    for k in (1, 2, 3):
        assert dist.moment(k) == pytest.approx(exact[k], rel=1e-15)
        assert moments(dist, order, k) == pytest.approx(exact[k], rel=1e-12, abs=0)


def test_a_lognormal_converges_to_its_moments():
    dist = SizeDistribution(kind="lognormal", mean=1.3, sd=None, sigma_g=math.exp(0.3), density=1.0, orders=(10,))
    mu, s = dist.log_parameters()
    assert s == pytest.approx(0.3, rel=1e-15) and dist.moment(1) == pytest.approx(1.3, rel=1e-15)
    for k in (1, 2, 3):
        exact = math.exp(k * mu + k * k * s * s / 2)
        errors = [abs(moments(dist, n, k) / exact - 1) for n in (2, 4, 6, 10)]
        assert errors[-1] < 1e-12
        assert all(b < a for a, b in zip(errors, errors[1:]) if a > 1e-15)
    from_sd = SizeDistribution(kind="lognormal", mean=2.0, sd=0.5, sigma_g=None, density=1.0, orders=(10,))
    assert from_sd.moment(2) - from_sd.moment(1) ** 2 == pytest.approx(0.25, rel=1e-12)  # sd is sigma's


def test_the_species_are_the_nodes_by_number_with_mass_sigma_to_the_d():
    scene = load(distribution(density=2.0, order=3))
    (point,) = scene.grid()
    z, w = np.polynomial.hermite_e.hermegauss(3)
    mu, s = scene.species.source.log_parameters()
    np.testing.assert_allclose([s.sigma for s in point.species], np.exp(mu + s * z), rtol=1e-15)
    np.testing.assert_allclose([s.x for s in point.species], w / w.sum(), rtol=1e-15)
    assert point.species[1].m == pytest.approx(2.0 * point.species[1].sigma ** 3, rel=1e-15)


def test_the_rows_are_the_theories_in_the_units_of_the_mean():
    scene = load(distribution())
    rows = study.theory_rows(scene)
    (row,) = [r for r in rows if r["n_species"] == 4 and r["source"] == "gdh" and r["quantity"] == "eta_vs_species"]
    params = scene.grid()[2]
    species = params.triples()
    (gdh,) = evaluate(Mixture.from_species(species, phi=0.2, alpha=0.9), theories=["gdh"])
    assert row["value"] == pytest.approx(float(gdh.eta) * distribution_unit(params, scene.species.source, 3), rel=1e-12)
    assert row["sigma_5"] is None  # a point of four species leaves the fifth's columns empty


@pytest.mark.parametrize("theory", ["gdh", "sm"])
def test_eta_converges_with_the_order(theory):
    scene = load(distribution(order=[2, 3, 4, 5, 6]))
    rows = study.theory_rows(scene)
    eta = [r["value"] for r in rows if r["source"] == theory and r["quantity"] == "eta_vs_species"]
    steps = [abs(b - a) for a, b in zip(eta, eta[1:])]
    assert all(b < a / 3 for a, b in zip(steps, steps[1:])), steps
    assert steps[-1] < 1e-5 * eta[-1]
    # in the units of species 1 and 2 (the two smallest, which move with the order) it does not
    plain = [r["value"] for r in rows if r["source"] == theory and r["quantity"] == "eta"]
    assert abs(plain[-1] / plain[-2] - 1) > 100 * steps[-1] / eta[-1]


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"kind": "gaussian", "sd": 0.6, "order": [2, 5]}, "size_distribution.order[1]: 5 is not allowed; must be an"),
        ({"kind": "gaussian", "sd": None, "sigma_g": 1.5}, "size_distribution.sigma_g: 1.5 is not allowed"),
        ({"sd": None}, "size_distribution.sd: (missing) is not allowed; must be given, or sigma_g"),
        ({"sigma_g": 1.2}, "size_distribution.sd: 0.3 is not allowed; must be given, or sigma_g instead"),
        ({"order": 1}, "size_distribution.order: 1 is not allowed; must be an integer in [2, 10]"),
        ({"order": [2, 11]}, "size_distribution.order[1]: 11 is not allowed"),
        ({"kind": "weibull"}, "size_distribution.kind: weibull is not allowed; must be one of: lognormal, gaussian"),
        ({"mean": -1.0}, "size_distribution.mean: -1.0 is not allowed"),
        ({"sigma_g": 40.0, "sd": None, "order": 10}, "size_distribution.order: 10 is not allowed; must be an order"),
    ],
)
def test_a_bad_distribution_is_one_line(changes, message):
    doc = distribution()
    for key, value in changes.items():
        if value is None:
            doc["size_distribution"].pop(key)
        else:
            doc["size_distribution"][key] = value
    with pytest.raises(ParameterError) as info:
        load(doc)
    assert str(info.value).replace("'", "").startswith(message) and "\n" not in str(info.value)


def test_species_and_a_distribution_are_one_or_the_other():
    doc = distribution()
    doc["species"] = [{"x": 0.5, "m": 1, "sigma": 1}, {"x": 0.5, "m": 2, "sigma": 1}]
    with pytest.raises(ParameterError, match=r"^size_distribution: .* must be left out with \[\[species\]\]"):
        load(doc)


def test_eta_vs_species_needs_a_distribution():
    doc = distribution()
    del doc["size_distribution"]
    doc["species"] = [{"x": 0.5, "m": 1, "sigma": 1}, {"x": 0.5, "m": 2, "sigma": 1}]
    with pytest.raises(ParameterError, match=r"^size_distribution: \(missing\) is not allowed"):
        load(doc)


def test_esmc_runs_the_orders_whose_species_have_enough_particles():
    doc = distribution(order=[2, 3, 4, 5])
    doc["simulation"] = {"particles": 4000, "replicas": 2, "collisions_per_particle": 20}
    planned = study.plan(load(doc))
    assert [p.params.n_species for p in planned] == [2, 3, 4]  # order 5: 1.1 % of 4000 is 45
    assert planned[2].point.mixture.n_species == 4
    doc["simulation"]["particles"] = 300  # order 2 has 150 each, but it is not in the grid
    doc["size_distribution"]["order"] = [3, 4]
    with pytest.raises(ParameterError, match=r"^simulation.particles: 300 is not allowed"):
        load(doc)


def test_the_lognormal_study_runs_quick(tmp_path):
    import csv

    from kinmix.cli import main

    out = tmp_path / "out"
    assert main(["reproduce", "lognormal", "--quick", "--out", str(out), "--quiet"]) == 0
    assert {p.name for p in out.iterdir()} >= {"lognormal.csv", "lognormal.json", "lognormal.png", "lognormal.pdf"}
    with open(out / "lognormal.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["quantity"] == "eta_vs_species" and r["source"] == "gdh"]
    assert [int(r["n_species"]) for r in rows] == [2, 3, 4, 5, 6, 8]
    assert abs(float(rows[-1]["value"]) / float(rows[-2]["value"]) - 1) < 1e-5


# ------------------------------------------------- [quick.size_distribution]
def test_quick_size_distribution_changes_its_keys_with_quick_only():
    doc = distribution()
    doc["quick"] = {"size_distribution": {"order": [2, 3]}}
    full, quick = scenes.loads(_toml.dumps(doc)), scenes.loads(_toml.dumps(doc), quick=True)
    assert full.mixture["n_species"] == (2, 3, 4, 5, 6) and quick.mixture["n_species"] == (2, 3)
    assert quick.species.source.sd == full.species.source.sd == 0.3  # the keys not given are the scene's
    rows = [r for r in study.theory_rows(quick) if r["source"] == "gdh" and r["quantity"] == "eta_vs_species"]
    assert [r["n_species"] for r in rows] == [2, 3]
    assert quick.as_dict()["size_distribution"]["order"] == [2, 3]


def test_quick_sd_or_sigma_g_replaces_the_other():
    doc = distribution()
    doc["quick"] = {"size_distribution": {"sigma_g": 1.5}}
    quick = scenes.loads(_toml.dumps(doc), quick=True).species.source
    assert (quick.sd, quick.sigma_g) == (None, 1.5)
    assert quick.log_parameters()[1] == pytest.approx(math.log(1.5), rel=1e-15)


@pytest.mark.parametrize(
    "override, message",
    [
        ({"order": [2, 11]}, "quick.size_distribution.order[1]: 11 is not allowed; must be an integer in [2, 10]"),
        ({"order": 1}, "quick.size_distribution.order: 1 is not allowed; must be an integer in [2, 10]"),
        ({"mean": -1.0}, "quick.size_distribution.mean: -1.0 is not allowed; must be a finite number > 0"),
        ({"kind": "weibull"}, "quick.size_distribution.kind: weibull is not allowed; must be one of: lognormal"),
        ({"colour": 1}, "quick.size_distribution.colour: 1 is not allowed; must be a known key (one of: kind"),
        ({"sd": 0.2, "sigma_g": 1.2}, "quick.size_distribution.sd: 0.2 is not allowed; must be given, or sigma_g"),
    ],
)
def test_a_bad_quick_size_distribution_is_one_line_without_quick(override, message):
    doc = distribution()
    doc["quick"] = {"size_distribution": override}
    with pytest.raises(ParameterError) as info:
        load(doc)
    assert str(info.value).replace("'", "").startswith(message) and "\n" not in str(info.value)


def test_quick_species_are_refused_for_a_distribution():
    doc = distribution()
    doc["quick"] = {"species": [{"x": 0.5, "m": 1, "sigma": 1}, {"x": 0.5, "m": 2, "sigma": 1}]}
    with pytest.raises(ParameterError, match=r"^quick.species: .* must be left out unless the scene has \[\[species"):
        load(doc)


def test_no_dense_curve_along_the_number_of_species():
    doc = distribution()
    doc["plot"] = {"quantity": "eta", "x": "n_species"}
    doc["theory"]["curve"] = {"start": 2, "stop": 4}
    with pytest.raises(ParameterError, match=r"^theory.curve.parameter: 'n_species' is not allowed; must be phi, al"):
        load(doc)
