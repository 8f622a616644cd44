"""A thermostat with parameters in a scene (a table ``thermostat = { name = "bath", friction = ... }``) and
as the one string run identities and sweep points carry (``bath(friction=0.5;bath_temperature=1)``)."""

import numpy as np
import pytest

from kinmix import Mixture, evaluate, registry
from kinmix.errors import ParameterError
from kinmix.scenes.scene import loads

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
