"""A quantity defined outside kinmix is one class and an entry point: scenes, studies and figures use it unchanged.

The throwaway distribution is written into ``tmp_path`` exactly as
``tests/cli/test_external_plugin.py`` does for theories (a module and a
``*.dist-info`` with ``entry_points.txt``), so the registry finds it as it
would find an installed package's.
"""

import csv
import json
import sys

import pytest

from kinmix import Mixture, evaluate, registry
from kinmix.cli import main

from . import _toml

FRACTION_MODULE = '''
"""A third-party quantity (test fixture): the kinetic share eta_k*/eta* of the shear viscosity."""
from kinmix.plugin.quantity import PlannedRun, Quantity, refuse, row


class EtaKFraction(Quantity):
    """eta_k*/eta*, from the theories and from every ESMC run; one extra run per grid point at twice phi."""

    name = "eta_k_fraction"
    description = "eta_k*/eta* (test plugin)"
    label = "kinetic share"

    def validate(self, draft):
        if draft.simulation is not None and draft.simulation["protocol"] != "steady":
            refuse("simulation.protocol", draft.simulation["protocol"], "steady for eta_k_fraction")

    def plan(self, scene):
        runs = super().plan(scene)
        return runs + [PlannedRun({**r.params, "phi": 2 * r.params["phi"]}, "denser", r.a0, 1) for r in runs]

    def theory_values(self, values):
        return {t: values.values[t]["eta_k"] / values.values[t]["eta"] for t in values.theories}

    def esmc_point_rows(self, scene, point, points):
        rows = super().esmc_point_rows(scene, point, points)
        (eta_k, _), (eta, _) = point.estimate("eta_k"), point.estimate("eta")
        rows.append(
            row(scene, point.planned.params, "point", "esmc", self.name, eta_k / eta, None, converged=point.converged)
        )
        return rows
'''

ENTRY_POINTS = """
[kinmix.quantities]
eta_k_fraction = kinmix_fraction:EtaKFraction
"""


@pytest.fixture
def fraction(tmp_path, monkeypatch):
    root = tmp_path / "dist"
    root.mkdir()
    (root / "kinmix_fraction.py").write_text(FRACTION_MODULE)
    info = root / "kinmix_fraction-0.0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: kinmix-fraction\nVersion: 0.0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS.lstrip())
    monkeypatch.syspath_prepend(str(root))
    registry.clear_cache()
    try:
        yield root
    finally:
        registry.clear_cache()
        sys.modules.pop("kinmix_fraction", None)


def scene_file(tmp_path, **sections):
    doc = {
        "name": "share",
        "mixture": {"x1": 0.5, "mass_ratio": 4, "diameter_ratio": 1, "phi": [0.1, 0.2], "alpha": 0.8},
        "theory": {"names": ["gdh", "sm"], "curve": {"start": 0.05, "stop": 0.3, "points": 11}},
        "plot": {"quantity": "eta_k_fraction"},
        "outputs": {"json": False, "pdf": False},
    }
    doc.update(sections)
    path = tmp_path / "share.toml"
    path.write_text(_toml.dumps(doc))
    return path


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def share(theory, phi):
    (result,) = evaluate(
        Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=1, phi=phi, alpha=0.8), theories=[theory]
    )
    return float(result.eta_k / result.eta)


def test_the_quantity_does_not_exist_without_its_distribution(tmp_path, capsys):
    assert "eta_k_fraction" not in registry.names("quantity")
    status = main(["run", str(scene_file(tmp_path)), "--out", str(tmp_path / "out"), "--quiet"])
    assert status == 2
    err = capsys.readouterr().err
    assert err.startswith("kinmix: error: plot.quantity: 'eta_k_fraction'") and "eta_c_ratio" in err


def test_a_registered_quantity_runs_a_theory_scene_with_its_rows_curves_and_figure(fraction, tmp_path, capsys):
    out = tmp_path / "out"
    status = main(["run", str(scene_file(tmp_path)), "--out", str(out), "--quiet"])
    assert status == 0, capsys.readouterr().err
    rows = read_csv(out / "share.csv")
    points = [r for r in rows if r["kind"] == "point" and r["quantity"] == "eta_k_fraction"]
    assert len(points) == 4  # two theories at two grid points
    for r in points:
        assert float(r["value"]) == pytest.approx(share(r["source"], float(r["phi"])), rel=1e-12)
    curve = [r for r in rows if r["kind"] == "curve"]
    assert len(curve) == 22 and {r["quantity"] for r in curve} == {"eta_k_fraction"}
    assert (out / "share.png").read_bytes()[:4] == b"\x89PNG"

    from kinmix.plot import figures
    from kinmix.scenes import scene as scenes
    from kinmix.scenes import study

    result = study.run(scenes.load(scene_file(tmp_path)), simulate=False)
    assert figures.draw(result).axes[0].get_ylabel() == "kinetic share"


def test_a_registered_quantity_plans_validates_and_makes_the_esmc_rows(fraction, tmp_path, monkeypatch):
    import kinmix.sweep.run
    from kinmix.errors import ParameterError
    from kinmix.scenes import scene as scenes
    from kinmix.scenes import study
    from kinmix.sweep.store import StoredResult

    simulation = {"protocol": "steady", "particles": 400, "replicas": 2, "seed": 3, "shear_rates": [0.1, 0.2]}
    loaded = scenes.load(scene_file(tmp_path, simulation=simulation))
    planned = study.plan(loaded)
    assert [(p.role, p.params["phi"]) for p in planned] == [
        ("grid", 0.1),
        ("grid", 0.2),
        ("denser", 0.2),
        ("denser", 0.4),
    ]
    assert [r.replicas for r in loaded.quantity.plan(loaded)] == [2, 2, 1, 1]
    assert study.estimated_store_bytes(loaded) > 0

    def fake_sweep(points, store, executor=None, **kwargs):
        record = {"eta": 2.0, "eta_err": 0.1, "eta_k": 0.5, "eta_k_err": 0.05, "converged": True}
        return {p.key: StoredResult(record) for p in points}

    monkeypatch.setattr(kinmix.sweep.run, "run_sweep", fake_sweep)
    result = study.run(loaded, tmp_path / "store")
    esmc = result.select(source="esmc", quantity="eta_k_fraction")
    assert [r["value"] for r in esmc] == [0.25, 0.25]  # the grid points only, not the denser runs
    assert [c["esmc"] for c in study.comparison(result)] == [0.25, 0.25]
    assert {p["role"] for p in result.points} == {"grid", "denser"}

    transient = {**simulation, "protocol": "transient", "shear_rates": [0.2]}
    with pytest.raises(ParameterError, match="^simulation.protocol: 'transient'.*steady for eta_k_fraction"):
        scenes.load(scene_file(tmp_path, simulation=transient))


def test_kinmix_plugins_lists_the_quantities(fraction, capsys):
    assert main(["plugins", "--json"]) == 0
    found = {(p["kind"], p["name"]) for p in json.loads(capsys.readouterr().out)["plugins"]}
    assert {("quantity", "eta_k_fraction"), ("quantity", "eta_c_ratio"), ("quantity", "eta")} <= found


@pytest.fixture
def broken_quantity(tmp_path, monkeypatch):
    root = tmp_path / "broken"
    root.mkdir()
    info = root / "kinmix_broken_quantity-0.0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: kinmix-broken-quantity\nVersion: 0.0.1\n")
    (info / "entry_points.txt").write_text("[kinmix.quantities]\nbroken = kinmix_no_such_module_anywhere:Quantity\n")
    monkeypatch.syspath_prepend(str(root))
    registry.clear_cache()
    try:
        yield root
    finally:
        registry.clear_cache()


def test_a_quantity_that_does_not_load_breaks_no_other_scene(broken_quantity, tmp_path):
    from kinmix.errors import ParameterError
    from kinmix.scenes import scene as scenes

    assert "broken" in registry.names("quantity")
    assert scenes.load_builtin("fig2").plot.quantity == "eta_c_ratio"
    with pytest.raises(ParameterError, match="^plot.quantity: 'broken'.*a plugin that loads"):
        scenes.load(scene_file(tmp_path, plot={"quantity": "broken"}))
