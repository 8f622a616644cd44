"""Scenes of s species: [[species]] tables, a grid over one species property (x_k rescaling the others),
alpha_pairs, their rows and one-line errors, dense curves along a species axis, [[quick.species]]; a tiny
ternary simulated end to end through the sweep store."""

import csv
import io
import math

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import ParameterError
from kinmix.scenes import scene as scenes
from kinmix.scenes import study
from kinmix.scenes.rows import columns
from kinmix.theory.evaluation import evaluate

from . import _toml

TERNARY = [
    {"x": 0.5, "m": 1.0, "sigma": 1.0},
    {"x": 0.3, "m": 2.0, "sigma": 1.5},
    {"x": 0.2, "m": 8.0, "sigma": 2.0},
]


def ternary(species=None, **mixture):
    return {
        "name": "ternary",
        "mixture": {"phi": [0.1, 0.2], "alpha": 0.9, **mixture},
        "species": [dict(s) for s in (species or TERNARY)],
        "theory": {"names": ["gdh", "sm"]},
        "outputs": {"png": False, "pdf": False},
    }


def load(doc):
    return scenes.loads(_toml.dumps(doc))


def error_of(doc) -> str:
    with pytest.raises(ParameterError) as info:
        load(doc)
    return str(info.value)


def test_theory_rows_are_evaluate_on_the_species_mixture():
    scene = load(ternary(alpha_pairs=[[3, 1, 0.7]]))
    rows = study.theory_rows(scene)
    alpha = np.full((3, 3), 0.9)
    alpha[0, 2] = alpha[2, 0] = 0.7
    triples = [(s["x"], s["m"], s["sigma"]) for s in TERNARY]
    for phi in (0.1, 0.2):
        gdh, sm = evaluate(Mixture.from_species(triples, phi=phi, alpha=alpha), theories=["gdh", "sm"])
        for name, result in (("gdh", gdh), ("sm", sm)):
            for q in ("eta", "eta_k", "eta_c", "temperature_ratio", "zeta"):
                (r,) = [r for r in rows if r["phi"] == phi and r["source"] == name and r["quantity"] == q]
                assert r["value"] == pytest.approx(float(getattr(result, q)), rel=1e-12)
                assert (r["n_species"], r["m_3"], r["sigma_2"], r["alpha"]) == (3, 8.0, 1.5, 0.9)


def test_the_columns_name_every_species():
    scene = load(ternary())
    assert columns(scene) == (
        "dim",
        "n_species",
        *(f"{p}_{i}" for i in (1, 2, 3) for p in ("x", "m", "sigma")),
        "phi",
        "alpha",
        "kind",
        "source",
        "quantity",
        "value",
        "err",
        "converged",
    )


def test_a_grid_over_one_species_property():
    species = [dict(s) for s in TERNARY]
    species[2]["m"] = [4.0, 8.0, 16.0]
    doc = ternary(species)
    doc["mixture"]["phi"] = 0.1
    doc["plot"] = {"quantity": "eta"}
    scene = load(doc)
    assert scene.varied == ("m_3",) and scene.plot.x == "m_3"
    etas = [r for r in study.theory_rows(scene) if r["source"] == "gdh" and r["quantity"] == "eta"]
    assert [r["m_3"] for r in etas] == [4.0, 8.0, 16.0]
    assert len({r["value"] for r in etas}) == 3
    one = Mixture.from_species([(0.5, 1, 1), (0.3, 2, 1.5), (0.2, 16.0, 2)], phi=0.1, alpha=0.9)
    assert etas[2]["value"] == pytest.approx(float(evaluate(one, theories=["gdh"])[0].eta), rel=1e-12)


def test_the_csv_of_a_species_scene(tmp_path):
    from kinmix.cli import main

    path = tmp_path / "s.toml"
    path.write_text(_toml.dumps(ternary()))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--theory-only", "--quiet"]) == 0
    table = list(csv.DictReader(io.StringIO((tmp_path / "out" / "ternary.csv").read_text())))
    assert len(table) == 2 * 2 * 5
    assert table[0]["n_species"] == "3" and table[0]["m_3"] == "8.0"


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d["species"][1].update(m=-1), "species[2].m: -1 is not allowed; must be a finite number > 0"),
        (lambda d: d["species"][0].update(x=0.6), "species: [0.6, 0.3, 0.2] is not allowed; must be x summing to 1"),
        (lambda d: d["species"][0].pop("sigma"), "species[1].sigma: (missing) is not allowed"),
        (
            lambda d: d["species"][0].update(x=[0.5, 1.0]),
            "species[1].x[1]: 1.0 is not allowed; must be in (0, 1), at least 1e-12 from either end (a value of the "
            "grid axis x_1)",
        ),
        (lambda d: d["species"][0].update(colour=1), "species[1].colour: 1 is not allowed"),
        (lambda d: d.update(species=d["species"][:1]), "species: 1 is not allowed; must be 2 to 10 [[species]] tables"),
        (lambda d: d["mixture"].update(x1=0.5), "mixture.x1: 0.5 is not allowed"),
        (lambda d: d["mixture"].update(alpha_pairs=[[1, 4, 0.8]]), "mixture.alpha_pairs[0]: [1, 4] is not allowed"),
        (lambda d: d["mixture"].update(alpha_pairs=[[1, 2, 1.5]]), "mixture.alpha_pairs[0][2]: 1.5 is not allowed"),
        (lambda d: d["mixture"].pop("alpha"), "mixture.alpha: (missing) is not allowed"),
        (lambda d: d["species"][2].update(m=1e7), "species[3].m: 10000000.0 is not allowed; must be within a factor"),
        (lambda d: d.update(plot={"quantity": "eta_c_ratio", "x": "phi"}), "plot.quantity: eta_c_ratio is not"),
    ],
)
def test_a_bad_species_scene_is_one_line(change, message):
    doc = ternary()
    change(doc)
    text = error_of(doc).replace("'", "")  # a list is shown quoted
    assert text.startswith(message) and "\n" not in text


def test_two_species_lists_are_refused():
    species = [dict(s) for s in TERNARY]
    species[1]["m"], species[2]["sigma"] = [1.0, 2.0], [2.0, 3.0]
    assert (
        error_of(ternary(species))
        .replace("'", "")
        .startswith("species[3].sigma: [2.0, 3.0] is not allowed; must be a number")
    )


def test_alpha_pairs_need_species():
    doc = {"name": "b", "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1, "phi": 0.1, "alpha": 0.9}}
    doc["mixture"]["alpha_pairs"] = [[1, 2, 0.8]]
    doc["outputs"] = {"png": False, "pdf": False}
    assert (
        error_of(doc).replace("'", "").startswith("mixture.alpha_pairs: [[1, 2, 0.8]] is not allowed; must be left out")
    )


def test_a_species_with_too_few_particles_is_refused():
    species = [dict(s) for s in TERNARY]
    species[0]["x"], species[2]["x"] = 0.65, 0.05
    doc = ternary(species, phi=0.1)
    doc["simulation"] = {"particles": 1500}
    assert error_of(doc).startswith("simulation.particles: 1500 is not allowed; must be enough for >= 100")


def test_a_ternary_scene_end_to_end_and_restarted(tmp_path):
    species = [{"x": 0.4, "m": 1.0, "sigma": 1.0}, {"x": 0.3, "m": 1.0, "sigma": 1.5}, {"x": 0.3, "m": 2.0, "sigma": 2}]
    doc = ternary(species, phi=0.1)
    doc["theory"] = {"names": ["gdh"]}
    doc["simulation"] = {"particles": 1500, "replicas": 2, "collisions_per_particle": 40}
    scene = load(doc)
    store = tmp_path / "store"
    first = study.run(scene, store, workers=1)
    esmc = {r["quantity"]: r for r in first.rows if r["source"] == "esmc"}
    gdh = {r["quantity"]: r for r in first.rows if r["source"] == "gdh"}
    assert set(esmc) == {"eta", "eta_k", "eta_c", "temperature_ratio", "zeta"}
    assert esmc["eta"]["n_species"] == 3 and esmc["eta"]["err"] > 0
    assert abs(esmc["eta"]["value"] / gdh["eta"]["value"] - 1) < 0.3  # 40 collisions per particle: rough
    (point,) = first.points
    assert len(point["mixture"]["species"]) == 3
    key = point["key"]
    stamp = {p.name: p.stat().st_mtime_ns for p in (store / key).iterdir()}
    again = study.run(scene, store, workers=1)
    assert again.rows == first.rows
    assert {p.name: p.stat().st_mtime_ns for p in (store / key).iterdir()} == stamp
    from kinmix.outputs import csv_bytes

    text = csv_bytes(first.rows, first.columns).decode()
    assert text.splitlines()[0].startswith("dim,n_species,x_1,m_1,sigma_1,x_2")


def test_two_species_tables_simulate_the_binary_they_spell():
    """A binary given as [[species]] is the same sweep point, and store key, as its ratios."""
    two = ternary([{"x": 0.5, "m": 1.0, "sigma": 1.0}, {"x": 0.5, "m": 2.0, "sigma": 1.5}], phi=0.1)
    two["simulation"] = {"particles": 1000}
    ratios = {
        "name": "binary",
        "mixture": {"x1": 0.5, "mass_ratio": 0.5, "diameter_ratio": 1 / 1.5, "phi": 0.1, "alpha": 0.9},
        "simulation": {"particles": 1000},
        "outputs": {"png": False, "pdf": False},
    }
    (species_point,), (binary_point,) = study.plan(load(two)), study.plan(load(ratios))
    assert "species" not in species_point.point.identity.store_record()["mixture"]
    # the same mixture up to units: m2 = 2, sigma2 = 1.5 against the ratios' m2 = sigma2 = 1
    assert species_point.point.mixture.mass_ratio == binary_point.point.mixture.mass_ratio


def test_a_dense_curve_of_a_species_scene():
    doc = ternary()
    doc["theory"]["curve"] = {"start": 0.05, "stop": 0.3, "points": 6}
    doc["plot"] = {"quantity": "eta", "x": "phi"}
    rows = [r for r in study.theory_rows(load(doc)) if r["kind"] == "curve" and r["source"] == "gdh"]
    assert [r["phi"] for r in rows] == pytest.approx([0.05, 0.1, 0.15, 0.2, 0.25, 0.3])
    triples = [(s["x"], s["m"], s["sigma"]) for s in TERNARY]
    (gdh,) = evaluate(Mixture.from_species(triples, phi=0.15, alpha=0.9), theories=["gdh"])
    assert rows[2]["value"] == pytest.approx(float(gdh.eta), rel=1e-12)


def test_kinmix_run_refuses_a_bad_species_in_one_line(tmp_path, capsys):
    from kinmix.cli import main

    doc = ternary()
    doc["species"][1]["m"] = -1
    path = tmp_path / "bad.toml"
    path.write_text(_toml.dumps(doc))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == "kinmix: error: species[2].m: -1 is not allowed; must be a finite number > 0\n"
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------ a grid over x_k
def test_a_grid_over_a_mole_fraction_keeps_the_others_proportions():
    species = [dict(s) for s in TERNARY]
    species[0]["x"] = [0.2, 0.5, 0.8]
    doc = ternary(species, phi=0.1)
    scene = load(doc)
    assert scene.varied == ("x_1",) and scene.plot.x == "x_1"
    for point, x1 in zip(scene.grid(), (0.2, 0.5, 0.8)):
        x = [s.x for s in point.species]
        assert x[0] == x1 and math.fsum(x) == pytest.approx(1, abs=1e-15)
        assert x[1] / x[2] == pytest.approx(0.3 / 0.2, rel=1e-14)
    assert [s.x for s in scene.grid()[0].species[1:]] == pytest.approx([0.48, 0.32], rel=1e-14)
    rows = [r for r in study.theory_rows(scene) if r["source"] == "gdh" and r["quantity"] == "eta"]
    (gdh,) = evaluate(Mixture.from_species([(0.8, 1, 1), (0.12, 2, 1.5), (0.08, 8, 2)], phi=0.1, alpha=0.9), ["gdh"])
    assert rows[2]["value"] == pytest.approx(float(gdh.eta), rel=1e-12)
    # at the x_1 the species list gives, the point is the scene without the list
    (plain,) = [r for r in study.theory_rows(load(ternary(phi=0.1))) if r["source"] == "gdh" and r["quantity"] == "eta"]
    assert {**rows[1], "value": None} == {**plain, "value": None}  # the same species, exactly
    assert rows[1]["value"] == pytest.approx(plain["value"], rel=1e-15)  # one vectorised call of three, one of one


def test_along_x_k_the_given_others_are_proportions():
    species = [{"x": [0.25, 0.5], "m": 1.0, "sigma": 1.0}, {"x": 0.9, "m": 2.0, "sigma": 1.0}]
    species.append({"x": 0.3, "m": 4.0, "sigma": 1.0})  # 0.9 : 0.3, though they do not sum to 1 - x_1
    point = load(ternary(species, phi=0.1)).grid()[0]
    assert [s.x for s in point.species] == pytest.approx([0.25, 0.5625, 0.1875], rel=1e-14)


@pytest.mark.parametrize(
    "x, message",
    [
        ([0.2, 1.2], "species[1].x[1]: 1.2 is not allowed; must be in (0, 1), at least 1e-12 from either end"),
        ([0.2, -0.1], "species[1].x[1]: -0.1 is not allowed; must be in (0, 1)"),
        ([0.2, 0.0], "species[1].x[1]: 0.0 is not allowed; must be in (0, 1)"),
        ([0.2, 1 - 1e-11], "species[1].x[1]: 0.99999999999 is not allowed; must be a value leaving species 3 a mole"),
    ],
)
def test_a_mole_fraction_axis_outside_0_1_is_one_line(x, message):
    species = [dict(s) for s in TERNARY]
    species[0]["x"], species[2]["x"] = x, 0.01
    text = error_of(ternary(species))
    assert text.startswith(message) and "\n" not in text
    if "leaving" not in message:
        assert text.endswith("(a value of the grid axis x_1)")


def test_a_mole_fraction_axis_is_the_one_species_list():
    species = [dict(s) for s in TERNARY]
    species[0]["x"], species[1]["m"] = [0.2, 0.4], [1.0, 2.0]
    text = error_of(ternary(species)).replace("'", "")
    assert (
        text
        == "species[2].m: [1.0, 2.0] is not allowed; must be a number: only one species property may be a list (x_1 is)"
    )


def test_a_mole_fraction_axis_is_checked_for_particles_per_species():
    species = [dict(s) for s in TERNARY]
    species[0]["x"] = [0.2, 0.9]  # species 3 then has 0.2 / 0.5 * 0.1 = 4 %: 60 of 1500
    doc = ternary(species, phi=0.1)
    doc["simulation"] = {"particles": 1500}
    assert error_of(doc).startswith("simulation.particles: 1500 is not allowed; must be enough for >= 100")
    doc["simulation"]["particles"] = 2500
    assert load(doc).simulates


def test_binary_ratios_still_grid_over_x1():
    doc = {"name": "b", "mixture": {"x1": [0.2, 0.5], "mass_ratio": 2, "diameter_ratio": 1, "phi": 0.1, "alpha": 0.9}}
    doc["outputs"] = {"png": False, "pdf": False}
    scene = load(doc)
    assert scene.varied == ("x1",) and [p.x1 for p in scene.grid()] == [0.2, 0.5]


# --------------------------------------------- dense curves along species
def _curve_scene(prop, number, values, curve):
    species = [dict(s) for s in TERNARY]
    species[number - 1][prop] = values
    doc = ternary(species, phi=0.1)
    doc["theory"] = {"names": ["gdh"], "curve": curve}
    doc["plot"] = {"quantity": "eta"}
    return doc


@pytest.mark.parametrize(
    "prop, number, values, curve, xs",
    [
        ("m", 3, [4.0, 16.0], {"start": 1, "stop": 100, "points": 3, "scale": "log"}, [1, 10, 100]),
        ("sigma", 2, [1.0, 2.0], {"start": 0.5, "stop": 2.5, "points": 3}, [0.5, 1.5, 2.5]),
        ("x", 1, [0.2, 0.8], {"start": 0.1, "stop": 0.9, "points": 5}, [0.1, 0.3, 0.5, 0.7, 0.9]),
    ],
)
def test_a_dense_curve_along_a_species_axis(prop, number, values, curve, xs):
    scene = load(_curve_scene(prop, number, values, curve))
    axis = f"{prop}_{number}"
    assert scene.curve.parameter == axis == scene.plot.x
    rows = [r for r in study.theory_rows(scene) if r["kind"] == "curve" and r["quantity"] == "eta"]
    assert [r[axis] for r in rows] == pytest.approx(xs, rel=1e-14)
    for r in rows:
        triples = [(r[f"x_{k}"], r[f"m_{k}"], r[f"sigma_{k}"]) for k in (1, 2, 3)]
        expected = [list(t) for t in ((0.5, 1.0, 1.0), (0.3, 2.0, 1.5), (0.2, 8.0, 2.0))]
        expected[number - 1][("x", "m", "sigma").index(prop)] = r[axis]
        if prop == "x":  # the others keep 0.3 : 0.2
            expected[1][0], expected[2][0] = 0.6 * (1 - r[axis]), 0.4 * (1 - r[axis])
        assert np.array(triples) == pytest.approx(np.array(expected), rel=1e-14)
        (gdh,) = evaluate(Mixture.from_species(triples, phi=0.1, alpha=0.9), theories=["gdh"])
        assert r["value"] == pytest.approx(float(gdh.eta), rel=1e-12)
    assert len({r["value"] for r in rows}) == len(xs)


@pytest.mark.parametrize(
    "prop, number, values, curve, message",
    [
        ("m", 3, [4.0, 16.0], {"start": 1, "stop": 1e7}, "theory.curve.stop: 10000000.0 is not allowed; must be a"),
        ("m", 3, [4.0, 16.0], {"start": -1, "stop": 10}, "theory.curve.start: -1.0 is not allowed; must be within"),
        ("x", 1, [0.2, 0.8], {"start": 0.1, "stop": 1.0}, "theory.curve.stop: 1.0 is not allowed; must be within"),
        ("sigma", 2, [1.0, 2.0], {"start": 0.001, "stop": 2}, "theory.curve.start: 0.001 is not allowed; must be a"),
        ("m", 3, [4.0, 16.0], {"start": 20, "stop": 10}, "theory.curve.stop: 10.0 is not allowed; must be > theory"),
    ],
)
def test_a_species_curve_beyond_the_species_ranges_is_one_line(prop, number, values, curve, message):
    text = error_of(_curve_scene(prop, number, values, curve))
    assert text.startswith(message) and "\n" not in text


def test_a_species_curve_is_drawn(tmp_path):
    from kinmix.cli import main

    doc = _curve_scene("m", 3, [4.0, 16.0], {"start": 1, "stop": 100, "points": 21, "scale": "log"})
    doc["plot"]["xscale"] = "log"
    doc["outputs"] = {"csv": True, "json": False, "png": True, "pdf": False}
    path = tmp_path / "s.toml"
    path.write_text(_toml.dumps(doc))
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--theory-only", "--quiet"]) == 0
    assert (tmp_path / "out" / "ternary.png").stat().st_size > 0
    table = list(csv.DictReader(io.StringIO((tmp_path / "out" / "ternary.csv").read_text())))
    assert sum(r["kind"] == "curve" for r in table) == 21


# ------------------------------------------------------ [[quick.species]]
def test_quick_species_replace_the_list_with_quick_only():
    doc = ternary(phi=0.1)
    doc["quick"] = {"species": [{"x": 0.5, "m": 1.0, "sigma": 1.0}, {"x": 0.5, "m": [2.0, 4.0], "sigma": 1.0}]}
    full, quick = scenes.loads(_toml.dumps(doc)), scenes.loads(_toml.dumps(doc), quick=True)
    assert full.species.source.max_species == 3 and full.varied == ()
    assert quick.species.source.max_species == 2 and quick.mixture["m_2"] == (2.0, 4.0)
    assert [r["m_2"] for r in study.theory_rows(quick) if r["source"] == "gdh" and r["quantity"] == "eta"] == [2, 4]
    assert quick.as_dict()["species"][1]["m"] == [2.0, 4.0]


@pytest.mark.parametrize(
    "quick, message",
    [
        ({"species": [{"x": 0.5, "m": 1, "sigma": 1}, {"x": 0.5, "m": -1, "sigma": 1}]}, "quick.species[2].m: -1 is"),
        ({"species": [{"x": 0.5, "m": 1, "sigma": 1}, {"x": 0.4, "m": 1, "sigma": 1}]}, "quick.species: [0.5, 0.4]"),
        ({"species": [{"x": 0.5, "m": 1, "sigma": 1}, {"x": 0.5, "m": 1}]}, "quick.species[2].sigma: (missing) is"),
        ({"species": [{"x": 1, "m": 1, "sigma": 1}]}, "quick.species: 1 is not allowed; must be 2 to 10 [[quick.s"),
        ({"species": {"x": 1}}, "quick.species: {x: 1} is not allowed; must be [[quick.species]] tables"),
        (
            {"species": [{"x": 0.5, "m": 1, "sigma": 1}, {"x": 0.5, "m": [2, 1e7], "sigma": 1}]},
            "quick.species[2].m[1]: 10000000.0 is not allowed; must be within a factor 1e+06",
        ),
        ({"size_distribution": {"order": 2}}, "quick.size_distribution: {order: 2} is not allowed; must be left out"),
        ({"species": [{"x": 0.5, "m": 1, "sigma": 1, "colour": 1}] * 2}, "quick.species[1].colour: 1 is not allowed"),
    ],
)
def test_a_bad_quick_species_is_one_line_without_quick(quick, message):
    doc = ternary()
    doc["quick"] = quick
    text = error_of(doc).replace("'", "").replace('"', "")
    assert text.startswith(message) and "\n" not in text
