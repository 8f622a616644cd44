"""The theory contract: a theory returns ShearViscosity (physical units at T = 1); kinmix checks,
reduces it and attaches the zeroth-order fields; diagnostics are declared and checked."""

import math

import numpy as np
import pytest

from kinmix import Mixture, evaluate, zeroth_order
from kinmix.errors import PluginError
from kinmix.theory.evaluation import checked_diagnostics, checked_evaluate
from kinmix.theory.interfaces import Diagnostic, KineticTheory, PlotStyle, ShearViscosity, TheoryResult
from kinmix.theory.units import collision_frequency

MIX = Mixture.from_ratios(x1=0.3, mass_ratio=5, diameter_ratio=0.6, phi=0.25, alpha11=0.6, alpha22=0.9, alpha12=0.7)
GRID = Mixture.from_ratios(x1=0.3, mass_ratio=[0.2, 5.0, 50.0], diameter_ratio=2.0, phi=0.1, alpha=0.8)


class Fixed(KineticTheory):
    """Returns whatever it was built with."""

    name = "fixed"

    def __init__(self, returned=None, diagnostics=()):
        self.returned = returned
        self.found = diagnostics

    def evaluate(self, state):
        return self.returned(state) if callable(self.returned) else self.returned

    def diagnostics(self, state):
        return self.found


def test_the_framework_reduces_the_physics_and_attaches_the_zeroth_order():
    state = zeroth_order(GRID)
    eta_k_species = np.stack([np.full(3, 0.5), np.full(3, 1.5)])
    result = checked_evaluate(Fixed(ShearViscosity(eta_k_species=eta_k_species, eta_c=np.full(3, 2.0))), state)
    assert isinstance(result, TheoryResult) and result.theory == "fixed"
    nu_over_n = collision_frequency(GRID) / GRID.number_density  # eta* = nu eta / (n T), T = 1
    np.testing.assert_allclose(result.eta, 4.0 * nu_over_n, rtol=1e-15)
    np.testing.assert_allclose(result.eta_k, 2.0 * nu_over_n, rtol=1e-15)
    np.testing.assert_allclose(result.eta_c, 2.0 * nu_over_n, rtol=1e-15)
    np.testing.assert_allclose(result.eta_k_species, eta_k_species * nu_over_n, rtol=1e-15)
    assert np.array_equal(result.temperature_ratio, state.temperature_ratio)
    np.testing.assert_allclose(result.zeta, state.zeta / collision_frequency(GRID), rtol=1e-15)


def test_no_kinetic_part_is_the_default():
    result = checked_evaluate(Fixed(lambda s: ShearViscosity(eta_c=np.ones(s.mixture.shape))), zeroth_order(GRID))
    assert np.shape(result.eta_k_species) == (2, 3) and not np.any(result.eta_k_species)
    assert np.array_equal(result.eta, result.eta_c) and not np.any(result.eta_k)


def test_a_complete_theory_result_is_taken_as_it_is():
    (gdh,) = evaluate(MIX, ["gdh"])
    assert checked_evaluate(Fixed(gdh), zeroth_order(MIX)) is gdh


@pytest.mark.parametrize(
    "returned, words",
    [
        (lambda s: {"eta_c": 1.0}, ("fixed", "dict", "ShearViscosity")),
        (lambda s: ShearViscosity(eta_c=np.ones(2)), ("fixed", "eta_c", "shape (2,)", "(3,)")),
        (lambda s: ShearViscosity(eta_c=np.ones(3), eta_k_species=np.ones(1)), ("fixed", "eta_k_species", "(s, ...)")),
        (lambda s: ShearViscosity(eta_c=np.ones(3), eta_k_species=np.ones(3)), ("fixed", "eta_k_species", "(2, 3)")),
        (
            lambda s: ShearViscosity(eta_c=np.ones(3), eta_k_species=np.ones((2, 2))),
            ("fixed", "eta_k_species", "(2, 3)"),
        ),
        (lambda s: ShearViscosity(eta_c=None), ("fixed", "eta_c", "real number")),
        (lambda s: ShearViscosity(eta_c=np.ones(3) * 1j), ("fixed", "eta_c")),
    ],
)
def test_a_broken_result_is_one_plugin_error_naming_the_plugin(returned, words):
    with pytest.raises(PluginError) as info:
        checked_evaluate(Fixed(returned), zeroth_order(GRID))
    assert all(w in str(info.value) for w in words), str(info.value)
    assert len(str(info.value).splitlines()) == 1


def test_finiteness_is_checked_on_request():
    def some_nan(state):
        return ShearViscosity(eta_c=np.array([1.0, math.nan, 1.0]))

    result = checked_evaluate(Fixed(some_nan), zeroth_order(GRID))  # NaN: outside a theory's domain
    assert np.isnan(result.eta[1]) and np.isfinite(result.eta[0])
    with pytest.raises(PluginError, match=r"'fixed': eta is not finite at 1 point\(s\)"):
        checked_evaluate(Fixed(some_nan), zeroth_order(GRID), require_finite=True)
    with pytest.raises(PluginError, match="'fixed'"):
        evaluate(GRID, [Fixed(some_nan)], require_finite=True)
    assert len(evaluate(GRID, ["gdh", "maxwellian"], require_finite=True)) == 2


def test_diagnostics_default_to_none_and_are_checked():
    state = zeroth_order(GRID)
    assert checked_diagnostics(registry_theory("maxwellian"), state) == ()
    names = [d.name for d in checked_diagnostics(registry_theory("gdh"), state)]
    assert names == ["rel_det", "cond2", "cond2_scaled"]
    good = Diagnostic("margin", np.ones(3), "margin")
    assert checked_diagnostics(Fixed(diagnostics=(good,)), state) == (good,)
    for bad, words in [
        (({"margin": 1.0},), "not a Diagnostic"),
        ((Diagnostic("margin", np.ones(2), "margin"),), "shape (2,)"),
        ((good, good), "two diagnostics named 'margin'"),
    ]:
        with pytest.raises(PluginError, match="'fixed'") as info:
            checked_diagnostics(Fixed(diagnostics=bad), state)
        assert words in str(info.value)
    with pytest.raises(ValueError):
        Diagnostic("margin", np.ones(3), "margin", worst="sideways")


def test_gdh_conditioning_is_its_own_diagnostic():
    from kinmix_plugins.gdh import collision_matrix, condition_number, kinetic_viscosities

    state = zeroth_order(GRID)
    rel_det, cond2, scaled = checked_diagnostics(registry_theory("gdh"), state)
    assert np.array_equal(rel_det.values, kinetic_viscosities(state)[1])
    assert rel_det.worst == "low" and rel_det.threshold == 1e-10 and rel_det.flagged == "near_singular_points"
    B = collision_matrix(state)
    for i in (0, 1):
        B[i, i] = B[i, i] - state.thermostat.zeta_weight() * state.zeta
    for k in range(3):
        s = np.linalg.svd(B[..., k], compute_uv=False)
        assert cond2.values[k] == pytest.approx(s[0] / s[1], rel=1e-12)
    assert np.all(scaled.values <= cond2.values * (1 + 1e-12))
    assert condition_number(np.eye(2)[:, :, None] * np.ones(3)).tolist() == [1.0, 1.0, 1.0]


def test_plot_style_is_typed():
    assert PlotStyle("black", "-").dash == "-" and PlotStyle("red", (0, (1, 1))).color == "red"
    with pytest.raises(TypeError):
        PlotStyle("black", 3)


def registry_theory(name):
    from kinmix import registry

    return registry.get("theory", name)


def test_a_theory_result_has_the_declared_fields_and_the_species_ones_have_a_species_axis():
    import attrs

    from kinmix import Mixture, evaluate, fields

    # the numbers of fields.ALL, the theory's name and the values of its declared parameters
    assert {f.name for f in attrs.fields(TheoryResult)} == {"theory", "parameters", *fields.ALL}
    mix = Mixture.from_ratios(x1=0.3, mass_ratio=3.0, diameter_ratio=0.7, phi=0.2, alpha=0.8)
    (result,) = evaluate(mix, ["gdh"])
    for name in fields.SCALARS:
        assert np.ndim(getattr(result, name)) == 0, name
    for name in fields.PER_SPECIES:
        assert np.shape(getattr(result, name)) == (2,), name
    # its record (kinmix theory --json) spells them in its own documented order (docs/cli.md), each once
    assert sorted(result.as_dict()) == sorted(["theory", *fields.ALL, "parameters"])
