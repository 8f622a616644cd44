"""A theory's declared parameters (``KineticTheory.parameters``): the sonine theory's ``order`` from the
library, the command line (``kinmix theory --order``) and a scene (``[theory] order``), its bad values as one
line naming the field, and the order used in the results."""

from __future__ import annotations

import json
import warnings

import pytest

from kinmix import Mixture, ParameterError, evaluate, registry
from kinmix.scenes.rows import TheoryValues
from kinmix.scenes.rows import parameters as grid_parameters
from kinmix.scenes.scene import loads
from kinmix_plugins import sonine
from support import invoke

BASE = ["theory", "--x1", "0.5", "--mass-ratio", "4", "--diameter-ratio", "2", "--phi", "0.1", "--alpha", "0.8"]
MIXTURE = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)


def quiet(mixture, theories):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return evaluate(mixture, theories)


def one_error_line(status, out, err):
    assert status == 2, err
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("kinmix: error: "), err
    return lines[0]


# ------------------------------------------------------------------ the declaration and the library
def test_order_is_one_declaration_with_the_plugins_range_and_default():
    p, zeroth = sonine.Sonine.parameters
    assert (zeroth.name, zeroth.low, zeroth.high, zeroth.default) == ("zeroth_order", 0, 1, 0)
    assert (zeroth.flag, zeroth.key, zeroth.table) == ("--zeroth-order", "zeroth_order", "theory")
    assert (p.name, p.low, p.high, p.default) == ("order", 1, sonine.MAX_ORDER, sonine.DEFAULT_ORDER)
    assert (p.flag, p.key, p.table) == ("--order", "order", "theory")
    declared, owners = registry.theory_parameters()["order"]
    assert registry.theory_parameters()["zeroth_order"][0] is zeroth
    assert declared is p and owners == ("sonine",)
    assert sonine.Sonine().parameter_values() == {"order": sonine.DEFAULT_ORDER, "zeroth_order": 0}


def test_configured_sets_the_order_and_keeps_the_class():
    base = registry.get("theory", "sonine")
    third = base.configured(order=3)
    assert type(third) is sonine.Sonine and third.order == 3 and base.order == sonine.DEFAULT_ORDER
    assert base.configured() is base
    (a,) = quiet(MIXTURE, [third])
    (b,) = quiet(MIXTURE, [sonine.Sonine(3)])
    assert float(a.eta) == float(b.eta)
    assert a.parameters == {"order": 3, "zeroth_order": 0} and a.as_dict()["parameters"] == a.parameters
    (gdh,) = evaluate(MIXTURE, ["gdh"])
    assert gdh.parameters == {}


@pytest.mark.parametrize("value", [0, 99, 2.5, True, "3", None])
def test_a_bad_order_is_a_parameter_error_on_order(value):
    with pytest.raises(ParameterError) as err:
        registry.get("theory", "sonine").configured(order=value)
    assert err.value.field == "order"
    assert err.value.allowed == f"an integer in [1, {sonine.MAX_ORDER}]"


def test_a_theory_without_the_parameter_refuses_it():
    with pytest.raises(ParameterError) as err:
        registry.get("theory", "gdh").configured(order=3)
    assert err.value.field == "order"
    assert "theory 'gdh' has no such parameter (its parameters: none)" in str(err.value)


# ------------------------------------------------------------------ the command line
def test_the_order_option_sets_the_sonine_order_and_the_json_says_so():
    status, out, err = invoke(*BASE, "--theory", "gdh", "--theory", "sonine", "--order", "2", "--json")
    assert status == 0, err
    rows = json.loads(out)["results"]
    assert [(r["theory"], r["parameters"]) for r in rows] == [("gdh", {}), ("sonine", {"order": 2, "zeroth_order": 0})]
    (expected,) = quiet(MIXTURE, [sonine.Sonine(2)])
    assert rows[1]["eta"] == float(expected.eta)
    assert rows[0]["eta"] == float(evaluate(MIXTURE, ["gdh"])[0].eta)  # gdh untouched


def test_without_the_option_the_default_order_is_used_and_shown():
    status, out, err = invoke(*BASE, "--theory", "sonine", "--json")
    assert status == 0, err
    (row,) = json.loads(out)["results"]
    assert row["parameters"] == {"order": sonine.DEFAULT_ORDER, "zeroth_order": 0}


def test_the_default_theories_take_the_order_where_declared():
    status, out, err = invoke(*BASE, "--order", "1", "--json")
    assert status == 0, err
    rows = {r["theory"]: r for r in json.loads(out)["results"]}
    assert rows["sonine"]["parameters"] == {"order": 1, "zeroth_order": 0}
    assert rows["sonine"]["eta"] == pytest.approx(rows["gdh"]["eta"], rel=1e-12)  # order 1 is GDH


@pytest.mark.parametrize("text", ["0", "99", "2.5", "x", "nan", ""])
def test_a_bad_order_option_is_one_line_exit_2(text):
    line = one_error_line(*invoke(*BASE, "--theory", "sonine", "--order", text))
    assert line == f"kinmix: error: order: {text!r} is not allowed; must be an integer in [1, {sonine.MAX_ORDER}]"


def test_the_order_given_to_gdh_is_one_line_exit_2():
    line = one_error_line(*invoke(*BASE, "--theory", "gdh", "--order", "3"))
    assert line == "kinmix: error: order: '3' is not allowed; must be given with a theory that has it (sonine)"


def test_the_help_lists_the_declared_option():
    status, out, _ = invoke("theory", "--help")
    assert status == 0
    assert "--order N" in out and "theories: sonine" in out


# ------------------------------------------------------------------ a scene
SCENE = """name = "orders"
[mixture]
x1 = 0.5
mass_ratio = 4
diameter_ratio = 2
phi = 0.1
alpha = [0.7, 0.9]
[theory]
names = ["gdh", "sonine"]
{order}
[plot]
quantity = "eta"
x = "alpha"
"""


def test_a_scene_sets_the_order_of_its_theories():
    scene = loads(SCENE.format(order="order = 2"))
    assert scene.theory_parameters == {"order": 2}
    assert scene.as_dict()["theory"]["order"] == 2
    assert [t.parameter_values() for t in scene.theory_plugins()] == [{}, {"order": 2, "zeroth_order": 0}]
    values = TheoryValues.at(scene, [grid_parameters(p) for p in scene.grid()])
    for i, alpha in enumerate((0.7, 0.9)):
        mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=alpha)
        (expected,) = quiet(mix, [sonine.Sonine(2)])
        assert values.value("sonine", "eta", i) == pytest.approx(float(expected.eta), rel=1e-13)
    default = loads(SCENE.format(order=""))
    assert default.theory_parameters == {}
    defaults = {"order": sonine.DEFAULT_ORDER, "zeroth_order": 0}
    assert [t.parameter_values() for t in default.theory_plugins()] == [{}, defaults]


@pytest.mark.parametrize("value", ["0", "9", "2.5", '"3"', "true"])
def test_a_bad_scene_order_names_its_key(value):
    with pytest.raises(ParameterError) as err:
        loads(SCENE.format(order=f"order = {value}"))
    assert err.value.field == "theory.order"


def test_a_scene_order_without_a_theory_that_has_it_is_refused():
    with pytest.raises(ParameterError) as err:
        loads(SCENE.format(order="order = 3").replace('["gdh", "sonine"]', '["gdh"]'))
    assert err.value.field == "theory.order"
    assert "given with a theory that has it (sonine)" in str(err.value)


# ------------------------------------------------------------------ the zeroth order with the cumulants
def test_zeroth_order_one_takes_the_cumulants_state():
    """zeroth_order = 1: the result's T1/T2, T_i and zeta* are those of sonine_hcs.non_gaussian_state, and
    eta is the order-N viscosity evaluated at that state with its a_2,i in the zeroth-order distributions;
    alpha = 1 gives zeroth_order = 0's result."""
    import attrs

    from kinmix import zeroth_order
    from kinmix.theory.evaluation import checked_evaluate
    from kinmix_plugins import sonine_hcs

    mix = Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.5)
    plain, moved = quiet(mix, [sonine.Sonine(4), sonine.Sonine(4, zeroth_order=1)])
    assert moved.parameters == {"order": 4, "zeroth_order": 1}
    state = zeroth_order(mix)
    ng = sonine_hcs.non_gaussian_state(state)
    assert float(moved.temperature_ratio) == pytest.approx(float(ng.temperature_ratio), rel=1e-14)
    assert float(moved.temperature_ratio) / float(plain.temperature_ratio) - 1 == pytest.approx(0.0237, abs=5e-4)
    assert float(moved.zeta) == pytest.approx(float(ng.zeta / state.nu), rel=1e-14)
    shifted = attrs.evolve(state, temperatures=ng.temperatures, temperature_ratio=ng.temperature_ratio, zeta=ng.zeta)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        direct = checked_evaluate(sonine.Sonine(4), shifted)  # the Maxwellians at the moved temperatures
        physical = sonine.Sonine(4)._evaluate(shifted, ng.a2)
        maxwellian = sonine.Sonine(4)._evaluate(shifted)
    with_a2 = {"eta_k": float(sum(physical.eta_k_species)), "eta_c": float(physical.eta_c)}
    without = {"eta_k": float(sum(maxwellian.eta_k_species)), "eta_c": float(maxwellian.eta_c)}
    for field in ("eta_k", "eta_c"):
        ratio = float(getattr(moved, field)) / float(getattr(direct, field))
        assert ratio == pytest.approx(with_a2[field] / without[field], rel=1e-13)
    assert abs(float(moved.eta) / float(direct.eta) - 1) > 1e-4  # the a_2,i in the integrals do count
    elastic = Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=1.0)
    a, b = quiet(elastic, [sonine.Sonine(3), sonine.Sonine(3, zeroth_order=1)])
    assert float(b.eta) == pytest.approx(float(a.eta), rel=1e-13)
    assert float(b.temperature_ratio) == pytest.approx(1.0, rel=1e-13)


def test_the_zeroth_order_option_and_its_bad_values():
    status, out, err = invoke(*BASE, "--theory", "sonine", "--zeroth-order", "1", "--order", "3", "--json")
    assert status == 0, err
    (row,) = json.loads(out)["results"]
    assert row["parameters"] == {"order": 3, "zeroth_order": 1}
    (expected,) = quiet(MIXTURE, [sonine.Sonine(3, zeroth_order=1)])
    assert row["eta"] == float(expected.eta) and row["temperature_ratio"] == float(expected.temperature_ratio)
    for text in ("2", "-1", "0.5"):
        line = one_error_line(*invoke(*BASE, "--theory", "sonine", "--zeroth-order", text))
        assert line == f"kinmix: error: zeroth-order: {text!r} is not allowed; must be an integer in [0, 1]"
    line = one_error_line(*invoke(*BASE, "--theory", "gdh", "--zeroth-order", "1"))
    assert "must be given with a theory that has it (sonine)" in line


def test_a_scene_takes_the_zeroth_order_too():
    scene = loads(SCENE.format(order="order = 3\nzeroth_order = 1"))
    assert scene.theory_parameters == {"order": 3, "zeroth_order": 1}
    (_, theory) = scene.theory_plugins()
    assert (theory.order, theory.zeroth_order) == (3, 1)
    with pytest.raises(ParameterError) as err:
        loads(SCENE.format(order="zeroth_order = 2"))
    assert err.value.field == "theory.zeroth_order"


# ------------------------------------------------------------------ one implementation for theories and thermostats
def test_theories_and_thermostats_share_one_implementation_of_their_parameters():
    """Declarations, the check of given values and the values by name are those of DeclaredParameters for
    both kinds; each kind keeps only where its values live."""
    from kinmix.theory.interfaces import DeclaredParameters, KineticTheory, Thermostat

    for kind in (KineticTheory, Thermostat):
        assert issubclass(kind, DeclaredParameters)
        for method in ("declarations", "checked_parameters", "undeclared", "parameter_values", "value"):
            assert method not in vars(kind), (kind, method)
    theory = registry.get("theory", "sonine")
    assert theory.declarations() == {"order": sonine.ORDER, "zeroth_order": sonine.ZEROTH_ORDER}
    assert theory.configured(order=3).value("order") == 3
    gaussian = registry.get("thermostat", "gaussian")
    assert gaussian.declarations() == {} and gaussian.parameter_values() == {}


@pytest.mark.parametrize("kind, name, good", [("theory", "sonine", "order"), ("thermostat", "bath", "friction")])
def test_a_name_not_declared_is_refused_before_any_value_is_checked(kind, name, good):
    """Both kinds: an unknown name is the error even where a declared one is out of range as well."""
    plugin = registry.get(kind, name)
    with pytest.raises(ParameterError) as err:
        plugin.configured(**{good: -1}, spelled_wrong=2.0)
    assert err.value.field == "spelled_wrong"
    assert f"{kind} {name!r} has no such parameter" in str(err.value)
    with pytest.raises(ParameterError) as err:
        plugin.configured(**{good: -1})
    assert err.value.field == good


def test_a_theory_declaring_what_is_not_a_parameter_is_a_plugin_error():
    from kinmix.errors import PluginError
    from kinmix.theory.interfaces import KineticTheory

    class Odd(KineticTheory):
        name = "odd"
        parameters = ("order",)  # type: ignore[assignment] - the mistake under test

        def evaluate(self, state):
            raise NotImplementedError

    with pytest.raises(PluginError, match="theory 'odd': parameter 'order' is not a Parameter"):
        Odd().parameter_values()
