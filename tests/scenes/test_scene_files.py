"""Scene files: the shipped figures load and say what the captions say; bad scenes are one-line errors."""

import math

import pytest

from kinmix.errors import ParameterError
from kinmix.scenes import scene as scenes

from . import _toml

FIGURES = ["fig1", "fig2", "fig3", "fig4", "fig5"]
#: every shipped scene: the paper's figures, the example study of docs/polydisperse.md and the thermostats'
#: figure of docs/figures/bath.md
SHIPPED = sorted(FIGURES + ["lognormal", "bath"])


def minimal(**changes):
    doc = {
        "name": "tiny",
        "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1, "phi": 0.1, "alpha": 0.9},
        "plot": {"quantity": "eta", "x": "phi"},
    }
    for path, value in changes.items():
        node = doc
        keys = path.split("__")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    return doc


def load_doc(doc, quick=False):
    return scenes.loads(_toml.dumps(doc), quick=quick)


def error_of(doc, quick=False) -> str:
    with pytest.raises(ParameterError) as info:
        load_doc(doc, quick=quick)
    return str(info.value)


# ------------------------------------------------------------- shipped
def test_every_figure_ships_as_a_scene():
    assert scenes.builtin_names() == SHIPPED


@pytest.mark.parametrize("name", FIGURES)
@pytest.mark.parametrize("quick", [False, True])
def test_shipped_scene_loads(name, quick):
    s = scenes.load_builtin(name, quick=quick)
    assert s.name == name and s.dim == 3 and s.quick == quick
    assert s.mixture["x1"] == (0.5,)
    assert s.simulates and s.outputs.as_dict() == {"csv": True, "json": True, "png": True, "pdf": True}
    assert s.as_dict()["mixture"]["x1"] == [0.5]


@pytest.mark.parametrize("quick", [False, True])
def test_the_lognormal_study_loads(quick):
    s = scenes.load_builtin("lognormal", quick=quick)
    assert s.mixture == {"n_species": (2, 3, 4, 5, 6, 8), "phi": (0.2,), "alpha": (0.9,)}
    assert s.plot.quantity == "eta_vs_species" and s.theories == ("gdh", "sm")
    assert s.simulates is not quick  # --quick: the theories only
    if not quick:
        assert s.simulation.particles == 4000 and s.simulation.target_error == 0.01


def test_fig1_is_the_caption():
    s = scenes.load_builtin("fig1")
    assert s.mixture == {"x1": (0.5,), "mass_ratio": (4.0,), "diameter_ratio": (2.0,), "phi": (0.1,), "alpha": (0.8,)}
    assert s.simulation.protocol == "transient"
    assert s.simulation.shear_rates == (0.2, 0.3, 0.4)
    assert s.plot.quantity == "eta_ratio_vs_astar2" and s.plot.reference == "gdh"


def test_fig2_to_fig5_are_the_captions():
    f2, f3, f4, f5 = (scenes.load_builtin(n) for n in FIGURES[1:])
    assert (f2.mixture["diameter_ratio"], f2.mixture["phi"], f2.mixture["mass_ratio"]) == ((0.5,), (0.2,), (10.0, 2.0))
    assert f2.plot.quantity == "eta_c_ratio" and f2.plot.x == "alpha" and f2.theories == ("gdh", "sm", "sonine")
    assert (f3.mixture["diameter_ratio"], f3.mixture["mass_ratio"], f3.mixture["alpha"]) == (
        (2.0,),
        (10.0,),
        (0.5, 0.8),
    )
    assert f3.plot.quantity == "eta_c_ratio" and f3.plot.x == "phi"
    assert (f4.mixture["mass_ratio"], f4.mixture["diameter_ratio"], f4.mixture["alpha"]) == (
        (4.0,),
        (1.0,),
        (0.9, 0.8, 0.7),
    )
    assert f4.plot.quantity == "eta_c" and f4.theories == ("gdh", "sm", "sonine")
    assert (f5.mixture["diameter_ratio"], f5.mixture["phi"], f5.mixture["alpha"]) == ((1.0,), (0.1,), (0.9, 0.8, 0.7))
    assert f5.plot.quantity == "eta" and f5.plot.x == "mass_ratio" and f5.theories == ("gdh", "sonine")
    for s in (f2, f3, f4, f5):
        sim = s.simulation
        assert sim.protocol == "steady" and len(sim.shear_rates) >= 2
        n_esmc = len(s.mixture[s.plot.x])
        assert 4 <= n_esmc <= 6


def test_quick_overrides_only_with_quick():
    full, quick = scenes.load_builtin("fig4"), scenes.load_builtin("fig4", quick=True)
    assert quick.simulation.particles < full.simulation.particles
    assert quick.mixture == full.mixture and quick.plot == full.plot


def test_default_settings_reach_the_papers_statistics_budget():
    """Default runs spend at least 5e7 collisions per point (relative errors below ~1%)."""
    for name in FIGURES[1:]:
        sim = scenes.load_builtin(name).simulation
        per_point = sim.particles * sim.replicas * len(sim.shear_rates) * sim.collisions_per_particle / 2
        assert per_point >= 5e7, name


# ---------------------------------------------------------- validation
def test_minimal_scene_defaults():
    s = load_doc(minimal())
    assert s.theories == ("gdh", "sm", "maxwellian", "sonine") and s.simulation is None and s.plot.x == "phi"
    assert s.chi == "grundke-henderson" and s.thermostat == "gaussian"
    assert [p.phi for p in s.grid()] == [0.1]


def test_grid_is_the_product_of_the_lists():
    s = load_doc(minimal(mixture__phi=[0.1, 0.2, 0.3], mixture__alpha=[0.7, 0.9]))
    assert len(s.grid()) == 6 and s.varied == ("phi", "alpha") and s.series_axes == ("alpha",)


@pytest.mark.parametrize(
    "changes, field",
    [
        (dict(simulation__particles=-5), "simulation.particles"),
        (dict(simulation__particles=400.5), "simulation.particles"),
        (dict(simulation__particles="many"), "simulation.particles"),
        (dict(simulation__replicas=True), "simulation.replicas"),
        (dict(simulation__shear_rates=[0.05, float("nan")]), "simulation.shear_rates[1]"),
        (dict(simulation__collisions_per_particle=float("inf")), "simulation.collisions_per_particle"),
        (dict(simulation__protocol="sometimes"), "simulation.protocol"),
        (dict(simulation__partcles=400), "simulation.partcles"),
        (dict(mixture__phi=0.7), "mixture.phi"),
        (dict(mixture__phi=[0.1, 0.7]), "mixture.phi[1]"),
        (dict(mixture__x1=1.0), "mixture.x1"),
        (dict(mixture__alpha=0.0), "mixture.alpha"),
        (dict(mixture__alpha=[0.5, 0.5]), "mixture.alpha"),
        (dict(mixture__mass_ratio=1e300), "mixture.mass_ratio"),
        (dict(mixture__mass_ratio=1e-300), "mixture.mass_ratio"),
        (dict(mixture__dim=4), "mixture.dim"),
        (dict(mixture__colour="red"), "mixture.colour"),
        (dict(plot__quantity="viscosity"), "plot.quantity"),
        (dict(plot__x="temperature"), "plot.x"),
        (dict(plot__xlim=[1, 0]), "plot.xlim"),
        (dict(theory__names=["gdh", "nonsense"]), "theory.names[1]"),
        (dict(theory__curve={"start": 0.1, "stop": 0.9}), "theory.curve.stop"),
        (dict(chi="nonsense"), "chi"),
        (dict(outputs__csv="yes"), "outputs.csv"),
        (dict(name="../evil"), "name"),
        (dict(name="a/b"), "name"),
        (dict(name="nul\x00byte"), "name"),
        (dict(name=""), "name"),
        (dict(name="x" * 65), "name"),
        (dict(name=3), "name"),
        (dict(extra=1), "extra"),
        (dict(quick__simulation__particles=-1), "quick.simulation.particles"),
        (dict(quick__name="other"), "quick.name"),
    ],
)
def test_bad_value_names_the_key(changes, field):
    message = error_of(minimal(**changes))
    assert message.startswith(f"{field}: ")
    assert "\n" not in message and "is not allowed; must be" in message


def test_key_path_in_a_simulation_error_message_is_the_documented_form():
    message = error_of(minimal(simulation__particles=-5))
    assert message == "simulation.particles: -5 is not allowed; must be an integer in [200, 5000000]"


def test_missing_required_keys():
    doc = minimal()
    del doc["mixture"]["x1"]
    assert error_of(doc).startswith("mixture.x1: (missing)")
    doc = minimal()
    del doc["plot"]
    assert error_of(doc).startswith("plot: (missing)")
    doc = minimal()
    del doc["name"]
    assert error_of(doc).startswith("name: (missing)")


def test_a_scene_that_writes_no_figure_needs_no_plot_table():
    doc = minimal(outputs={"csv": True, "json": False, "png": False, "pdf": False})
    del doc["plot"]
    s = load_doc(doc)
    assert s.plot.quantity == scenes.DEFAULT_QUANTITY == "eta" and s.plot.x is None and not s.writes_figure
    doc["mixture"]["phi"] = [0.1, 0.2]
    assert load_doc(doc).plot.x == "phi"  # the one varied parameter, as with a [plot] table
    doc["mixture"]["alpha"] = [0.8, 0.9]
    assert load_doc(doc).plot.x is None  # two varied parameters: no figure, so no x axis is needed
    doc["theory"] = {"curve": {"start": 0.05, "stop": 0.3}}
    assert error_of(doc).startswith("theory.curve.parameter: (missing)")
    doc["theory"]["curve"]["parameter"] = "phi"
    assert load_doc(doc).curve.parameter == "phi"


def test_outputs_is_a_typed_table_of_the_declared_formats():
    s = load_doc(minimal(outputs={"pdf": False, "json": False}))
    assert isinstance(s.outputs, scenes.OutputsTable) and scenes.OutputsTable.KEYS == scenes.OUTPUTS
    assert (s.outputs.csv, s.outputs.json, s.outputs.png, s.outputs.pdf) == (True, False, True, False)
    assert s.outputs.written == ("csv", "png") and s.writes_figure
    # the keys given, in declaration order, then those filled in: as the validated table held them
    assert list(s.outputs.as_dict().items()) == [("json", False), ("pdf", False), ("csv", True), ("png", True)]
    assert s.as_dict()["outputs"] == s.outputs.as_dict()
    assert not load_doc(minimal(outputs={"png": False, "pdf": False})).writes_figure


@pytest.mark.parametrize("figure", ["png", "pdf"])
def test_a_scene_that_writes_a_figure_needs_a_plot_table(figure):
    doc = minimal(outputs={"csv": True, "png": figure == "png", "pdf": figure == "pdf"})
    del doc["plot"]
    message = error_of(doc)
    assert message.startswith("plot: (missing)") and "figure" in message


def test_plotted_quantities_come_from_the_registry():
    from kinmix.scenes import registered

    names = registered.names()
    assert {"eta", "eta_k", "eta_c", "eta_c_ratio", "temperature_ratio", "zeta", "eta_ratio_vs_astar2"} <= set(names)
    message = error_of(minimal(plot__quantity="viscosity"))
    assert message.endswith("one of: " + ", ".join(names))
    assert error_of(minimal(plot__reference="gdh")).endswith("left out unless plot.quantity is eta_ratio_vs_astar2")
    message = error_of(minimal(simulation__reference_replicas=4))
    assert message.endswith("left out unless plot.quantity is eta_c_ratio (it sizes the elastic reference runs)")


def test_a_species_without_enough_particles_is_refused():
    message = error_of(minimal(mixture__x1=0.01, simulation__particles=2000))
    assert message.startswith("simulation.particles: 2000")


def test_transient_series_needs_one_mixture_and_a_reference_theory():
    base = dict(
        plot__quantity="eta_ratio_vs_astar2", simulation__protocol="transient", simulation__shear_rates=[0.2, 0.3]
    )
    doc = minimal(**base)
    del doc["plot"]["x"]
    s = load_doc(doc)
    assert s.plot.reference == "gdh"
    doc["mixture"]["phi"] = [0.1, 0.2]
    assert error_of(doc).startswith("mixture.phi:")
    doc = minimal(**base)
    del doc["plot"]["x"]
    doc["simulation"]["protocol"] = "steady"
    assert error_of(doc).startswith("simulation.protocol:")


@pytest.mark.parametrize(
    "data, reason",
    [
        (b"", "a non-empty TOML document"),
        (b"   \n\t\n", "a non-empty TOML document"),
        (b"name = \"x\xff\xfe\"\n", "UTF-8"),
        (b"name = ", "valid TOML"),
        (b"[mixture\n", "valid TOML"),
        (b"# only a comment\n", "at least a name"),
    ],
)
def test_unreadable_documents(data, reason):
    with pytest.raises(ParameterError) as info:
        scenes.loads(data, source="bad.toml")
    message = str(info.value)
    assert message.startswith("scene: 'bad.toml'") and reason in message and "\n" not in message


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(ParameterError, match="^scene: .*readable file"):
        scenes.load(tmp_path / "absent.toml")
    with pytest.raises(ParameterError, match="^scene: .*not a directory"):
        scenes.load(tmp_path)


def test_scene_values_are_plain_and_finite():
    for name in FIGURES:
        s = scenes.load_builtin(name)
        for values in s.mixture.values():
            assert all(isinstance(v, float) and math.isfinite(v) for v in values)
