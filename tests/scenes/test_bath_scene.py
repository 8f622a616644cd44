"""A thermostat with parameters in a scene (a table ``thermostat = { name = "bath", friction = ... }``) and
as the one string run identities and sweep points carry (``bath(friction=0.5;bath_temperature=1)``); a list
of thermostats as a grid axis, one series each (the shipped ``bath`` scene)."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from kinmix import Mixture, evaluate, registry
from kinmix.cli import main
from kinmix.errors import ParameterError
from kinmix.plot.figures import series_label
from kinmix.scenes.scene import THERMOSTAT_AXIS, load_builtin, loads
from kinmix.scenes.study import plan, theory_rows

SCENE = """
name = "bath-scene"
title = "eta* with the stochastic bath"
thermostat = {thermostat}

[mixture]
x1 = 0.5
mass_ratio = 4
diameter_ratio = 2
phi = 0.1
alpha = [0.7, 1.0]

[theory]
names = ["gdh"]

[simulation]
enabled = false

[plot]
quantity = "eta"
x = "alpha"
"""


def scene(thermostat: str):
    return loads(SCENE.replace("{thermostat}", thermostat))


def test_a_configured_thermostat_is_one_string_and_back():
    bath = registry.get("thermostat", "bath").configured(friction=(0.3, 2.0), bath_temperature=1.5)
    assert bath.spec() == "bath(friction=0.3,2;bath_temperature=1.5)"
    again = registry.get("thermostat", bath.spec())
    assert again.spec() == bath.spec() and again.friction == (0.3, 2.0)
    assert registry.get("thermostat", "gaussian").spec() == "gaussian"


@pytest.mark.parametrize(
    "spec, field",
    [
        ("bath(friction=-1)", "friction"),
        ("bath(bath_temperature=0)", "bath_temperature"),
        ("bath(noise=1)", "noise"),
        ("bath(friction)", "thermostat"),
        ("gaussian(friction=1)", "friction"),
    ],
)
def test_a_bad_thermostat_string_names_its_field(spec, field):
    with pytest.raises(ParameterError) as info:
        registry.get("thermostat", spec)
    assert info.value.field == field


def test_a_scene_takes_the_bath_with_its_parameters():
    s = scene('{ name = "bath", friction = [0.5, 2.0], bath_temperature = 3.0 }')
    assert s.thermostat == "bath(friction=0.5,2;bath_temperature=3)"
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=np.array([0.7, 1.0]))
    (r,) = evaluate(mix, ["gdh"], thermostat=s.thermostat)
    (direct,) = evaluate(mix, ["gdh"], thermostat=registry.get("thermostat", "bath").configured(friction=(0.5, 2.0)))
    np.testing.assert_array_equal(r.eta, direct.eta)
    assert scene('"gaussian"').thermostat == "gaussian"


@pytest.mark.parametrize(
    "table, path",
    [
        ('{ name = "bath", friction = -0.5 }', "thermostat.friction"),
        ('{ name = "bath", friction = "strong" }', "thermostat.friction"),
        ('{ name = "bath", friction = [] }', "thermostat.friction"),
        ('{ name = "bath", bath_temperature = 0.0 }', "thermostat.bath_temperature"),
        ('{ name = "bath", noise = 1.0 }', "thermostat.noise"),
        ('{ name = "gaussian", friction = 1.0 }', "thermostat.friction"),
        ('{ name = "no-such-thermostat" }', "thermostat.name"),
        ("{ friction = 1.0 }", "thermostat.name"),
    ],
)
def test_a_bad_thermostat_table_names_its_key(table, path):
    with pytest.raises(ParameterError) as info:
        scene(table)
    assert info.value.field == path


def test_a_scene_with_the_bath_defaults_to_the_theories_that_include_it():
    text = SCENE.replace("{thermostat}", '{ name = "bath", friction = 0.5 }').replace('names = ["gdh"]', "")
    assert set(loads(text).theories) == {"gdh", "maxwellian"}
    with pytest.raises(ParameterError) as info:
        loads(SCENE.replace("{thermostat}", '{ name = "bath" }').replace('names = ["gdh"]', 'names = ["gdh", "sm"]'))
    assert info.value.field == "theory.names[1]"


# ------------------------------------------------- several thermostats, one series each
SHIPPED_KEYS = Path(__file__).parent / "data" / "shipped_plan_keys.json"


def several(entries: str) -> str:
    text = SCENE.replace("thermostat = {thermostat}", f"thermostat = {entries}")
    return text.replace('[simulation]\nenabled = false', "[simulation]\nprotocol = 'steady'\nparticles = 1000")


def test_the_shipped_bath_scene_draws_one_series_per_thermostat():
    s = load_builtin("bath")
    assert s.thermostats == (
        "gaussian",
        "bath(friction=0.1;bath_temperature=1)",
        "bath(friction=1;bath_temperature=1)",
    )
    assert s.series_axes == (THERMOSTAT_AXIS,) and s.theories == ("gdh",) and s.simulates
    assert s.mixture == {
        "x1": (0.5,),
        "mass_ratio": (4.0,),
        "diameter_ratio": (2.0,),
        "phi": (0.1,),
        "alpha": (0.6, 0.7, 0.8, 0.9, 1.0),
    }
    grid = s.grid()
    assert len(grid) == 15 and [p.thermostat for p in grid[::5]] == list(s.thermostats)
    quick = load_builtin("bath", quick=True)
    assert quick.mixture["alpha"] == (0.6, 1.0)
    assert (quick.simulation.particles, quick.simulation.replicas) == (1000, 4)
    # each thermostat's points are simulated with that thermostat, from seeds of their own
    points = plan(quick)
    assert [p.point.thermostat for p in points] == [t for t in s.thermostats for _ in range(2)]
    assert len({p.seed for p in points}) == len({p.point.key for p in points}) == 6


def test_a_quick_theory_only_run_writes_three_series(tmp_path, capsys):
    status = main(["reproduce", "bath", "--quick", "--theory-only", "--quiet", "--out", str(tmp_path)])
    assert status == 0, capsys.readouterr().err
    with open(tmp_path / "bath.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    curves = [r for r in rows if r["kind"] == "curve" and r["quantity"] == "eta"]
    series = {r["thermostat"] for r in curves}
    assert series == set(load_builtin("bath").thermostats)
    assert all(sum(r["thermostat"] == t for r in curves) == 51 for t in series)
    assert (tmp_path / "bath.png").stat().st_size > 10000
    # each series is that thermostat's theory: the first point of each curve against a direct evaluation
    for t in series:
        first = next(r for r in curves if r["thermostat"] == t)
        mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=float(first["alpha"]))
        (direct,) = evaluate(mix, ["gdh"], thermostat=t)
        assert float(first["value"]) == pytest.approx(float(direct.eta), rel=1e-12)
    s = load_builtin("bath")
    assert [series_label(s, (t,)) for t in s.thermostats] == [
        "Gaussian thermostat",
        "bath, $\\gamma^* = 0.1$",
        "bath, $\\gamma^* = 1$",
    ]


def test_theory_rows_of_several_thermostats_are_each_their_own():
    s = loads(several('["gaussian", { name = "bath", friction = 0.5 }]'))
    rows = theory_rows(s)
    values = {(r["thermostat"], r["alpha"]): r["value"] for r in rows if r["quantity"] == "eta"}
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=np.array([0.7, 1.0]))
    for spec in ("gaussian", "bath(friction=0.5;bath_temperature=1)"):
        (r,) = evaluate(mix, ["gdh"], thermostat=spec)
        assert [values[(spec, a)] for a in (0.7, 1.0)] == pytest.approx(list(r.eta), rel=1e-12)


@pytest.mark.parametrize(
    "entries, path",
    [
        ('["gaussian", "bath(friction=-1)"]', "thermostat[1].friction"),
        ('["gaussian", "bath(noise=1)"]', "thermostat[1].noise"),
        ('["gaussian", "bath(friction)"]', "thermostat[1]"),
        ('["gaussian", "no-such-thermostat"]', "thermostat[1]"),
        ('["gaussian", 3]', "thermostat[1]"),
        ('["gaussian", "gaussian"]', "thermostat[1]"),
        ('["gaussian", "gaussian(friction=1)"]', "thermostat[1].friction"),
        ('["gaussian", { name = "bath", friction = -0.5 }]', "thermostat[1].friction"),
        ("[]", "thermostat"),
    ],
)
def test_a_bad_thermostat_entry_is_one_line_naming_it(entries, path):
    with pytest.raises(ParameterError) as info:
        loads(several(entries))
    assert info.value.field == path
    assert "\n" not in str(info.value) and str(info.value).startswith(f"{path}: ")


def test_a_bad_thermostat_entry_exits_2_from_the_command_line(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(several('["gaussian", "bath(friction=-1)"]'))
    assert main(["run", str(path), "--theory-only", "--quiet", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith("thermostat[1].friction: -1.0 is not allowed; must be in [0, 1e+06]")


def test_the_stores_keys_of_the_shipped_single_thermostat_scenes_are_as_before():
    """A scene of one thermostat plans the same points (seeds, store keys) as before thermostats were an axis."""
    pinned = json.loads(SHIPPED_KEYS.read_text())
    for name, keys in pinned.items():
        figure, quick = name.split("-")
        assert [p.point.key for p in plan(load_builtin(figure, quick=quick == "True"))] == keys, name
