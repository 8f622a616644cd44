"""Bad parameters raise ParameterError naming the field and the value; plugins are checked."""

import math

import numpy as np
import pytest

from kinmix import Mixture, ParameterError, evaluate, zeroth_order
from kinmix.errors import UnknownPluginError
from kinmix.theory.interfaces import KineticTheory, PairCorrelation, Thermostat

GOOD = dict(x1=0.4, m1=3.0, m2=1.2, sigma1=1.3, sigma2=0.6, phi=0.2, alpha11=0.8, alpha22=0.7, alpha12=0.75)

NAN, INF = float("nan"), float("inf")
BAD = [
    ("x1", 0.0),
    ("x1", 1.0),
    ("x1", -0.2),
    ("x1", 1.5),
    ("x1", NAN),
    ("x1", INF),
    ("phi", 0.0),
    ("phi", -0.1),
    ("phi", 1.0),
    ("phi", NAN),
    ("phi", INF),
    ("alpha11", 0.0),
    ("alpha11", 1.0 + 1e-9),
    ("alpha22", -0.5),
    ("alpha12", 2.0),
    ("alpha12", NAN),
    ("alpha22", INF),
    ("m1", 0.0),
    ("m1", -1.0),
    ("m2", 0.0),
    ("m2", NAN),
    ("m1", INF),
    ("sigma1", 0.0),
    ("sigma2", -2.0),
    ("sigma1", NAN),
    ("sigma2", INF),
]


@pytest.mark.parametrize("field,value", BAD, ids=[f"{f}={v}" for f, v in BAD])
def test_bad_field_is_named_with_its_value(field, value):
    with pytest.raises(ParameterError) as info:
        Mixture(**{**GOOD, field: value})
    message = str(info.value)
    assert message.startswith(field + ":")
    assert repr(float(value)) in message
    assert info.value.field == field
    assert info.value.value == value or (math.isnan(value) and math.isnan(info.value.value))
    assert "\n" not in message


@pytest.mark.parametrize("field,value", [("x1", 1.2), ("phi", -0.3), ("alpha12", 0.0), ("m2", NAN)])
def test_bad_element_of_an_array_is_named(field, value):
    arr = np.full(5, GOOD[field])
    arr[3] = value
    with pytest.raises(ParameterError) as info:
        Mixture(**{**GOOD, field: arr})
    assert str(info.value).startswith(field + ":")
    assert repr(float(value)) in str(info.value)


@pytest.mark.parametrize("dim", [4, 1, 0, 2.5, "three", None])
def test_bad_dimension(dim):
    with pytest.raises(ParameterError) as info:
        Mixture(**GOOD, dim=dim)
    assert str(info.value).startswith("dim:")
    assert repr(dim) in str(info.value) or str(dim) in str(info.value)


def test_valid_edges_are_accepted():
    Mixture(**{**GOOD, "alpha11": 1.0, "alpha22": 1.0, "alpha12": 1.0})
    Mixture(**{**GOOD, "x1": 1e-3, "phi": 1e-8, "alpha11": 0.05})
    Mixture(**{**GOOD, "x1": 1 - 1e-3, "m1": 1e-4 * GOOD["m2"], "sigma1": 0.1 * GOOD["sigma2"]})
    Mixture(**{**GOOD, "m1": 1e4 * GOOD["m2"], "sigma1": 10 * GOOD["sigma2"]})
    Mixture(**GOOD, dim=2.0)


def test_evolve_revalidates():
    import attrs

    mix = Mixture(**GOOD)
    with pytest.raises(ParameterError, match="x1"):
        attrs.evolve(mix, x1=0.0)


def test_shapes_that_do_not_broadcast():
    with pytest.raises(ParameterError, match="broadcast"):
        Mixture(**{**GOOD, "x1": np.full(3, 0.5), "phi": np.full(4, 0.1)})


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(mass_ratio=0.0), "mass_ratio"),
        (dict(mass_ratio=-2.0), "mass_ratio"),
        (dict(diameter_ratio=NAN), "diameter_ratio"),
        (dict(diameter_ratio=INF), "diameter_ratio"),
    ],
)
def test_from_ratios_names_the_ratio(kwargs, field):
    args = dict(x1=0.5, mass_ratio=2.0, diameter_ratio=1.5, phi=0.1, alpha=0.9)
    with pytest.raises(ParameterError) as info:
        Mixture.from_ratios(**{**args, **kwargs})
    assert str(info.value).startswith(field + ":")


def test_from_ratios_needs_every_restitution_coefficient():
    with pytest.raises(ParameterError, match="alpha22"):
        Mixture.from_ratios(x1=0.5, mass_ratio=2.0, diameter_ratio=1.5, phi=0.1, alpha11=0.9, alpha12=0.8)
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=2.0, diameter_ratio=1.5, phi=0.1, alpha=0.9, alpha22=0.7)
    assert (mix.alpha11, mix.alpha22, mix.alpha12) == (0.9, 0.7, 0.9)


def test_sm_refuses_disks():
    mix = Mixture(**GOOD, dim=2)
    with pytest.raises(ParameterError) as info:
        evaluate(mix, ["sm"])
    assert info.value.field == "dim"
    assert str(info.value).startswith("dim: 2")


@pytest.mark.parametrize("phi", [0.64, 0.7, np.array([0.1, 0.65, 0.2])])
def test_grundke_henderson_refuses_phi_at_random_close_packing(phi):
    with pytest.raises(ParameterError) as info:
        evaluate(Mixture(**{**GOOD, "phi": phi}), ["gdh"], chi="grundke-henderson")
    assert info.value.field == "phi"
    bad = float(np.max(phi))
    assert repr(bad) in str(info.value)
    assert "0.64" in str(info.value)


def test_disk_pair_correlation_refuses_phi_at_close_packing():
    with pytest.raises(ParameterError) as info:
        evaluate(Mixture(**{**GOOD, "phi": 0.83}, dim=2), ["gdh"])
    assert info.value.field == "phi"


def test_freezing_warns_but_evaluates():
    with pytest.warns(UserWarning, match="freezing"):
        (r,) = evaluate(Mixture(**{**GOOD, "phi": 0.55}), ["maxwellian"])
    assert np.isfinite(r.eta)


@pytest.mark.parametrize(
    "kind,kwargs,available",
    [
        ("theory", lambda: dict(theories=["no-such-theory"]), ["gdh", "maxwellian", "sm"]),
        ("chi", lambda: dict(chi="no-such-chi"), ["grundke-henderson", "jenkins-mancini"]),
        ("thermostat", lambda: dict(thermostat="no-such-thermostat"), ["free-cooling", "gaussian"]),
    ],
)
def test_unknown_plugin_lists_the_available_names(kind, kwargs, available):
    with pytest.raises(UnknownPluginError) as info:
        evaluate(Mixture(**GOOD), **kwargs())
    message = str(info.value)
    assert "no-such-" in message
    for name in available:
        assert name in message
        assert name in info.value.available
    assert isinstance(info.value, ParameterError)


def test_incomplete_plugins_fail_at_construction():
    class NoEvaluate(KineticTheory):
        name = "broken"

    class NoContactValues(PairCorrelation):
        name = "broken"

        def phi_max(self, dim):
            return 0.5

        def phi_freeze(self, dim):
            return 0.4

    class NoZetaWeight(Thermostat):
        name = "broken"

        def energy_weights(self):
            return (1.0, 0.0)

    for cls in (NoEvaluate, NoContactValues, NoZetaWeight):
        with pytest.raises(TypeError):
            cls()


def test_plugin_instances_are_accepted():
    from kinmix_plugins.gaussian import Gaussian
    from kinmix_plugins.gdh import GDH
    from kinmix_plugins.grundke_henderson import GrundkeHenderson

    mix = Mixture(**GOOD)
    (a,) = evaluate(mix, [GDH()], chi=GrundkeHenderson(), thermostat=Gaussian())
    (b,) = evaluate(mix, ["gdh"])
    assert float(a.eta) == float(b.eta)
    assert zeroth_order(mix).iterations.dtype.kind == "i"


@pytest.mark.parametrize("name, a, b", [("mass_ratio", "m1", "m2"), ("diameter_ratio", "sigma1", "sigma2")])
def test_a_ratio_at_the_end_of_its_range_is_valid_both_ways_round(name, a, b):
    from kinmix.parameters import MIXTURE

    base = dict(x1=0.5, m1=1.0, m2=1.0, sigma1=1.0, sigma2=1.0, phi=0.1, alpha11=0.9, alpha22=0.9, alpha12=0.9)
    low, high = MIXTURE[name].low, MIXTURE[name].high
    edge = {**base, a: low * 10.0, b: 10.0}  # the ratio rounds to low, its inverse just above high
    Mixture(**edge)
    Mixture(**{**edge, a: edge[b], b: edge[a]})
    for outside in (high * (1 + 1e-9), low * (1 - 1e-9)):
        with pytest.raises(ParameterError, match=f"^{name}: "):
            Mixture(**{**base, a: outside})
