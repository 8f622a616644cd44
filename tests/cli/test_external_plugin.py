"""Plugins defined outside kinmix are found by name through entry points and used by the CLI.

Each test writes a throwaway distribution into ``tmp_path`` (a module and a
``*.dist-info`` directory with ``entry_points.txt``), puts it on the path and
clears the registry's caches, exactly as ``pip install`` of a third-party
package would make it visible.
"""

import contextlib
import json
import os
import subprocess
import sys
import textwrap

import pytest

from kinmix import Mixture, evaluate, registry
from support import invoke

BASE = ["theory", "--x1", "0.5", "--mass-ratio", "4", "--diameter-ratio", "2", "--phi", "0.1", "--alpha", "0.8"]

TOY_MODULE = '''
"""A third-party kinmix plugin package (test fixture)."""
import math

import attrs

from kinmix.plugin import KineticTheory, ShearViscosity, Thermostat, TheoryResult
from kinmix.theory import checked_evaluate
from kinmix_plugins.gdh import GDH


class Toy(KineticTheory):
    """Twice the GDH viscosity."""

    name = "toy"
    description = "twice GDH (test plugin)"
    reference = "none"

    def evaluate(self, state):
        gdh = GDH().evaluate(state)
        return ShearViscosity(eta_k_species=2 * gdh.eta_k_species, eta_c=2 * gdh.eta_c)


class Legacy(KineticTheory):
    """Twice the GDH viscosity, returned as a whole reduced TheoryResult (the contract before ShearViscosity)."""

    name = "toy-legacy"
    description = "twice GDH, the older contract (test plugin)"
    reference = "none"

    def evaluate(self, state):
        gdh = checked_evaluate(GDH(), state)
        return TheoryResult(theory=self.name, eta=2 * gdh.eta, eta_k=2 * gdh.eta_k, eta_c=2 * gdh.eta_c,
                            eta_k_species=2 * gdh.eta_k_species, temperature_ratio=gdh.temperature_ratio,
                            zeta=gdh.zeta)


class NotANumber(KineticTheory):
    """A theory whose viscosity is NaN."""

    name = "toy-nan"
    description = "NaN viscosity (test plugin)"
    reference = "none"

    def evaluate(self, state):
        gdh = GDH().evaluate(state)
        return attrs.evolve(gdh, eta_c=math.nan)


class NotNumbers(KineticTheory):
    """A theory that puts a string where a viscosity goes."""

    name = "toy-string"
    description = "a string for eta (test plugin)"
    reference = "none"

    def evaluate(self, state):
        gdh = GDH().evaluate(state)
        return attrs.evolve(gdh, eta_c="not a number")


class WrongShape(KineticTheory):
    """A theory that returns two values where the mixture has one."""

    name = "toy-shape"
    description = "eta_c of the wrong shape (test plugin)"
    reference = "none"

    def evaluate(self, state):
        gdh = GDH().evaluate(state)
        return attrs.evolve(gdh, eta_c=[gdh.eta_c, gdh.eta_c])


class Misnamed(Toy):
    """Registered under another name than its own."""

    name = "toy-own-name"


class ToyThermostat(Thermostat):
    """Between the Gaussian thermostat (1) and free cooling (1/2)."""

    name = "toy-thermostat"
    description = "zeta weight 3/4 (test plugin)"
    reference = "none"

    def zeta_weight(self):
        return 0.75

    def energy_weights(self):
        return (0.5, 0.0)
'''

TOY_ENTRY_POINTS = """
[kinmix.theories]
toy = toy_theory:Toy
toy-legacy = toy_theory:Legacy
toy-nan = toy_theory:NotANumber
toy-string = toy_theory:NotNumbers
toy-shape = toy_theory:WrongShape
toy-alias = toy_theory:Misnamed

[kinmix.thermostats]
toy-thermostat = toy_theory:ToyThermostat
"""

BROKEN_ENTRY_POINTS = """
[kinmix.theories]
broken = kinmix_no_such_module_anywhere:Theory
"""


def write_distribution(root, name, entry_points, module_source=None):
    if module_source is not None:
        (root / f"{name}.py").write_text(textwrap.dedent(module_source))
    info = root / f"{name}-0.0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name.replace('_', '-')}\nVersion: 0.0.1\n")
    (info / "entry_points.txt").write_text(textwrap.dedent(entry_points).lstrip())


@contextlib.contextmanager
def on_path(monkeypatch, root):
    monkeypatch.syspath_prepend(str(root))  # also invalidates the import and metadata caches
    registry.clear_cache()
    try:
        yield root
    finally:
        registry.clear_cache()
        for module in ("toy_theory",):
            sys.modules.pop(module, None)


@pytest.fixture
def toy(tmp_path, monkeypatch):
    write_distribution(tmp_path, "toy_theory", TOY_ENTRY_POINTS, TOY_MODULE)
    with on_path(monkeypatch, tmp_path) as root:
        yield root


@pytest.fixture
def broken(tmp_path, monkeypatch):
    write_distribution(tmp_path, "broken_plugin", BROKEN_ENTRY_POINTS)
    with on_path(monkeypatch, tmp_path) as root:
        yield root


def reference_gdh(thermostat="gaussian"):
    mixture = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    return evaluate(mixture, theories=["gdh"], thermostat=thermostat)[0]


def test_toy_theory_is_not_there_without_its_distribution():
    assert "toy" not in registry.names("theory")
    status, _, err = invoke(*BASE, "--theory", "toy")
    assert status == 2 and "'toy'" in err


def test_toy_theory_in_process(toy):
    assert "toy" in registry.names("theory")
    status, out, err = invoke(*BASE, "--theory", "toy", "--theory", "gdh", "--json")
    assert status == 0, err
    results = {r["theory"]: r for r in json.loads(out)["results"]}
    gdh = reference_gdh()
    assert results["gdh"] == gdh.as_dict()
    assert results["toy"]["eta"] == pytest.approx(2 * float(gdh.eta), rel=1e-14)
    assert results["toy"]["eta_k_species"] == pytest.approx([2 * float(v) for v in gdh.eta_k_species], rel=1e-14)
    status, out, err = invoke(*BASE, "--theory", "toy")
    assert status == 0 and "toy" in out.splitlines()[-1]


def test_toy_theory_in_a_subprocess(toy):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(toy), env.get("PYTHONPATH", "")) if p)
    proc = subprocess.run(
        [sys.executable, "-m", "kinmix.cli", *BASE, "--theory", "toy", "--json"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    (result,) = json.loads(proc.stdout)["results"]
    assert result["theory"] == "toy"
    assert result["eta"] == pytest.approx(2 * float(reference_gdh().eta), rel=1e-14)
    proc = subprocess.run(
        [sys.executable, "-m", "kinmix.cli", "plugins", "--json"], capture_output=True, text=True, env=env, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    names = {(p["kind"], p["name"]) for p in json.loads(proc.stdout)["plugins"]}
    assert {("theory", "toy"), ("thermostat", "toy-thermostat"), ("theory", "gdh")} <= names


def test_toy_thermostat_sits_between_gaussian_and_free_cooling(toy):
    status, out, err = invoke(*BASE, "--theory", "gdh", "--thermostat", "toy-thermostat", "--json")
    assert status == 0, err
    payload = json.loads(out)
    assert payload["thermostat"] == "toy-thermostat"
    eta_k = payload["results"][0]["eta_k"]
    gaussian = float(reference_gdh("gaussian").eta_k)
    free = float(reference_gdh("free-cooling").eta_k)
    assert gaussian != free
    assert min(gaussian, free) < eta_k < max(gaussian, free)


def test_plugins_lists_the_toys(toy):
    status, out, err = invoke("plugins")
    assert status == 0, err
    rows = [line.split()[:2] for line in out.splitlines()]
    assert ["theory", "toy"] in rows and ["thermostat", "toy-thermostat"] in rows
    assert "twice GDH (test plugin)" in out


def test_unknown_name_lists_the_toy(toy):
    status, out, err = invoke(*BASE, "--theory", "toi")
    assert status == 2 and out == ""
    assert len(err.splitlines()) == 1
    assert "toy" in err and "gdh" in err


def test_non_finite_result_is_exit_1_without_json(toy):
    for extra in ([], ["--json"]):
        status, out, err = invoke(*BASE, "--theory", "gdh", "--theory", "toy-nan", *extra)
        assert status == 1
        assert out == ""
        assert len(err.splitlines()) == 1
        assert err.startswith("kinmix: error: ") and "toy-nan" in err and "eta" in err


def test_broken_plugin_is_a_warning_in_plugins(broken):
    assert "broken" in registry.names("theory")
    status, out, err = invoke("plugins")
    assert status == 0
    assert "gdh" in out and "broken" not in out
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("kinmix: warning: ") and "'broken'" in lines[0]
    assert "Traceback" not in err
    status, out, err = invoke("plugins", "--json")
    assert status == 0
    assert "broken" not in {p["name"] for p in json.loads(out)["plugins"]}


def test_broken_plugin_named_is_one_error_line(broken):
    status, out, err = invoke(*BASE, "--theory", "broken")
    assert status == 2 and out == ""
    assert len(err.splitlines()) == 1, err
    assert err.startswith("kinmix: error: --theory: 'broken'") and "kinmix_no_such_module_anywhere" in err
    # the other theories still work
    status, out, err = invoke(*BASE, "--theory", "gdh")
    assert status == 0, err


@pytest.mark.parametrize(
    "name, words",
    [
        ("toy-string", ("toy-string", "eta", "not a number")),
        ("toy-shape", ("toy-shape", "eta", "shape")),
    ],
)
def test_a_plugin_that_breaks_the_result_contract_is_one_line_naming_it(toy, name, words):
    status, out, err = invoke(*BASE, "--theory", name)
    assert status == 1 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("kinmix: error: ") and "Traceback" not in err
    assert all(w in err for w in words), err


def test_an_entry_point_under_another_name_than_its_class_is_refused(toy):
    status, out, err = invoke(*BASE, "--theory", "toy-alias")
    assert status == 2 and out == ""
    assert len(err.splitlines()) == 1 and "toy-alias" in err and "toy-own-name" in err


def test_a_plugin_written_against_the_older_contract_still_works(toy):
    status, out, err = invoke(*BASE, "--theory", "toy-legacy", "--theory", "toy", "--json")
    assert status == 0, err
    legacy, toy_row = json.loads(out)["results"]
    assert legacy["theory"] == "toy-legacy"
    for key in ("eta", "eta_k", "eta_c", "eta_k_species", "temperature_ratio", "zeta"):
        assert legacy[key] == pytest.approx(toy_row[key], rel=1e-14), key


# ------------------------------------------------- a theory nobody names
EXTRA_MODULE = '''
"""A third-party theory package: theories that appear without being named (test fixture)."""
import numpy as np

from kinmix.plugin import Diagnostic, KineticTheory, PlotStyle, ShearViscosity
from kinmix_plugins.maxwellian import eta_c_maxwellian


class Extra(KineticTheory):
    """Three times the Maxwellian collisional viscosity; declares a label, a style and a diagnostic."""

    name = "toy-extra"
    description = "three times Maxwellian eta_c (test plugin)"
    reference = "none"
    label = "Toy extra"
    style = PlotStyle(color="#123456", dash="--")

    def evaluate(self, state):
        return ShearViscosity(eta_c=3 * eta_c_maxwellian(state))

    def diagnostics(self, state):
        x1 = np.broadcast_to(state.mixture.x[0], state.mixture.shape)
        return (Diagnostic("toy_margin", x1, "margin", worst="low", threshold=0.5),)


class Disks(KineticTheory):
    """Disks only; no label, no style."""

    name = "toy-disks"
    description = "disks only (test plugin)"
    reference = "none"
    dims = (2,)

    def evaluate(self, state):
        return ShearViscosity(eta_c=eta_c_maxwellian(state), eta_k_species=np.zeros((2,) + state.mixture.shape))
'''

EXTRA_ENTRY_POINTS = """
[kinmix.theories]
toy-extra = toy_extra:Extra
toy-disks = toy_extra:Disks
"""


@pytest.fixture
def extra(tmp_path, monkeypatch):
    write_distribution(tmp_path, "toy_extra", EXTRA_ENTRY_POINTS, EXTRA_MODULE)
    with on_path(monkeypatch, tmp_path) as root:
        yield root
    sys.modules.pop("toy_extra", None)


def test_default_theory_lists_come_from_the_registry(extra):
    assert registry.default_theories(3) == ["gdh", "sm", "maxwellian", "sonine", "toy-extra"]
    assert registry.default_theories(2) == ["gdh", "maxwellian", "sonine", "toy-disks", "toy-extra"]


def test_an_unnamed_third_party_theory_shows_in_kinmix_theory(extra):
    status, out, err = invoke(*BASE, "--json")
    assert status == 0, err
    results = {r["theory"]: r for r in json.loads(out)["results"]}
    assert list(results) == ["gdh", "sm", "maxwellian", "sonine", "toy-extra"]
    assert results["toy-extra"]["eta_c"] == pytest.approx(3 * results["maxwellian"]["eta_c"], rel=1e-14)
    assert results["toy-extra"]["eta_k"] == 0 and results["toy-extra"]["eta"] == results["toy-extra"]["eta_c"]
    assert results["toy-extra"]["temperature_ratio"] == results["gdh"]["temperature_ratio"]
    status, out, err = invoke(*BASE)
    assert status == 0, err
    assert [line.split()[0] for line in out.splitlines()[2:]] == ["gdh", "sm", "maxwellian", "sonine", "toy-extra"]
    status, out, err = invoke(*BASE, "--dim", "2", "--json")
    assert status == 0, err
    names = [r["theory"] for r in json.loads(out)["results"]]
    assert names == ["gdh", "maxwellian", "sonine", "toy-disks", "toy-extra"]


def test_an_unnamed_third_party_theory_is_in_a_scenes_default_theories(extra):
    from kinmix.scenes.scene import validate
    from kinmix.scenes.study import theory_rows

    doc = {
        "name": "extra",
        "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1.5, "phi": 0.2, "alpha": [0.7, 0.9]},
        "plot": {"quantity": "eta_c", "x": "alpha"},
    }
    scene = validate(doc)
    assert scene.theories == ("gdh", "sm", "maxwellian", "sonine", "toy-extra")
    sources = {r["source"] for r in theory_rows(scene)}
    assert "toy-extra" in sources
    named = validate({**doc, "theory": {"names": ["gdh"]}})
    assert named.theories == ("gdh",)


def test_an_unnamed_third_party_theory_is_in_the_stability_map(extra, tmp_path):
    from kinmix.analysis.stability import evaluate_grid, markdown_summary, stability_map, summary_csv

    grid = evaluate_grid(3, 2)
    assert list(grid["theories"]) == ["gdh", "sm", "maxwellian", "sonine", "toy-extra"]
    margin = grid["theories"]["toy-extra"]["toy_margin"]
    assert margin.shape == grid["shape"]
    result = stability_map(2)
    rows = {(r["dim"], r["theory"]): r for r in result["summary"]}
    assert set(rows) == {(3, t) for t in ("gdh", "sm", "maxwellian", "sonine", "toy-extra")} | {
        (2, t) for t in ("gdh", "maxwellian", "sonine", "toy-disks", "toy-extra")
    }
    mine = rows[(3, "toy-extra")]
    assert mine["toy_margin_min"] == pytest.approx(1e-3) and mine["toy_margin_below_threshold_points"] == 16
    assert mine["rel_det_min"] is None and rows[(3, "gdh")]["toy_margin_min"] is None
    header = summary_csv(result["summary"]).splitlines()[0].split(",")
    assert header.index("log10_cond2_scaled_max") < header.index("toy_margin_min") < header.index("iterations_max")
    text = markdown_summary(result)
    assert "| min margin |" in text and "| margin<0.5 |" in text
    assert any(line.startswith("| 3 | toy-extra |") for line in text.splitlines())
    status, out, err = invoke("stability", "--points", "2", "--no-esmc", "--out", tmp_path / "st")
    assert status == 0, err
    assert "| 2 | toy-disks |" in out and "| 3 | toy-extra |" in out


def test_figures_take_a_theorys_declared_label_and_style_or_derive_them(extra):
    assert registry.theory_style("gdh") == ("GDH", "black", "-")
    assert registry.theory_style("sm") == ("SM", "#d62728", "--")
    assert registry.theory_style("maxwellian") == ("Maxwellian", "#1f77b4", ":")
    assert registry.theory_style("toy-extra") == ("Toy extra", "#123456", "--")
    derived = registry.theory_style("toy-disks")
    assert derived.label == "toy-disks"
    assert derived.color in registry.DERIVED_COLORS and derived.dash in registry.DERIVED_DASHES
    assert registry.theory_style("toy-disks") == derived
    # an unregistered name is derived too
    assert registry.theory_style("toy-extra-2")[1:] != registry.theory_style("toy-extra-3")[1:]


def test_a_third_party_theory_is_drawn_with_its_label(extra):
    pytest.importorskip("matplotlib")
    from kinmix.plot.figures import draw
    from kinmix.scenes.scene import validate
    from kinmix.scenes.study import run

    def figure(style):
        doc = {
            "name": "extra",
            "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1.5, "phi": 0.2, "alpha": [0.7, 0.9]},
            "theory": {"names": ["gdh", "toy-extra"]},
            "plot": {"quantity": "eta_c", "x": "alpha", "style": style},
        }
        return draw(run(validate(doc), simulate=False))

    fig = figure("auto")
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert "Toy extra" in labels and "GDH" in labels
    assert sorted(ln.get_linestyle() for ax in fig.axes for ln in ax.get_lines()) == ["-", "--"]
    fig = figure("series_dash")  # the theories by colour
    assert sorted(ln.get_color() for ax in fig.axes for ln in ax.get_lines()) == ["#123456", "black"]
