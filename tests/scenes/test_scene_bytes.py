"""What a scene writes of itself is pinned byte for byte: ``Scene.as_dict()`` as the JSON provenance writes it,
and the store keys and run configurations of the points it plans, for every shipped scene (full and
``--quick``) and for scenes whose tables give their keys in an order other than the declarations'.

The digests were recorded before the scene sections became typed classes; a change of the sections'
representation must not change a byte of any of them.
"""

import hashlib
import json

import pytest

from kinmix.outputs import json_bytes
from kinmix.scenes import scene as scenes
from kinmix.scenes import study

from . import _toml

#: scenes beyond the shipped ones: keys given out of declaration order, defaults filled after them,
#: the optional keys of [simulation], [plot] and [theory.curve]
VARIANTS = {
    "target_first": {
        "name": "target_first",
        "mixture": {"x1": 0.5, "mass_ratio": [1.0, 2.0], "diameter_ratio": 1, "phi": 0.1, "alpha": 0.9},
        "simulation": {"target_error": 0.05, "particles": 400, "max_time": 30.0, "target_quantity": "eta_k"},
        "plot": {"legend": "upper left", "quantity": "eta", "xlim": [0.5, 2.5], "markers": ["o", "s"]},
        "outputs": {"png": False, "pdf": False},
    },
    "transient_binned": {
        "name": "transient_binned",
        "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1, "phi": 0.1, "alpha": 0.8},
        "simulation": {
            "replicas": 2,
            "protocol": "transient",
            "shear_rates": [0.3, 0.2],
            "collisions_per_particle": 20,
            "sample_every": 0.5,
            "bin_collisions": 2,
            "seed": 7,
        },
        "plot": {"quantity": "eta_ratio_vs_astar2", "ylim": [0.5, 1.5], "style": "series_dash"},
    },
    "curve_log": {
        "name": "curve_log",
        "mixture": {"x1": 0.5, "mass_ratio": [0.5, 1.0, 4.0], "diameter_ratio": 1, "phi": 0.2, "alpha": 0.9},
        "theory": {"names": ["gdh", "sm"], "curve": {"scale": "log", "stop": 5.0, "start": 0.25, "points": 11}},
        "simulation": {"weissenberg": [0.1, 0.2], "particles": 500, "warmup": 5, "time_step": 0.1},
        "plot": {"quantity": "eta", "xscale": "log", "xlabel": "m", "ylabel": "eta*"},
    },
    "disabled": {
        "name": "disabled",
        "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1, "phi": [0.1, 0.2], "alpha": 0.9},
        "simulation": {"enabled": False, "particles": 400},
        "outputs": {"png": False, "pdf": False},
    },
}

#: sha256 of (as_dict JSON bytes, planned store keys and configurations) per scene, recorded before the change
PINNED = {
    "fig1": (
        "f3a54398a97ab60254628083983b2ddd321f922ef6ad57aaaab79e66d821fd15",
        "045ad6d8901d4b975d6b1821a935e3c4622e437b0cac690edce2cbc031b42729",
    ),
    "fig1-quick": (
        "35d66be7c30f9b79f1371ca539cbb4a7c683a1005cd3404fb75f14325ada3473",
        "1fbaf7a356e5745572a46fdfa4edfa5c2e63004eb2717166ef439260f74fce3a",
    ),
    "fig2": (
        "25f938f398cd96534e7a7c7dbf080b0434af9e0ec81477596e3ec9272b9bc2ba",
        "dfb7fee503a122a11f083e03d3230a9fe833f57f7874cf137e7e3dec5dd0cb7f",
    ),
    "fig2-quick": (
        "4e7f905005d0451ef3e9e0287a2ea506a98375bd26895cef23a69b16aa917ab8",
        "fef3dd550ba5c6d1e586d71938ed5ca08127a04d97c087b47e6e091447ed0d7f",
    ),
    "fig3": (
        "09da27bbc80687ca426320166d9453210de21e4baf6d1db629a31215f4803ccf",
        "39b6e4e00129ea3bb5776ee601dcd0febe3f49c297080218a68ab054f30994e3",
    ),
    "fig3-quick": (
        "fc3a4e34a8e284a74f295105a5f5c72a2178abaca4880fb89b45d329f49038c1",
        "ed9d13a9016b922e007b49f5097bdd5a5dd59842e5a027af1f12844a83a36448",
    ),
    "fig4": (
        "5cd60f3b734cf4afe301907e81859c358cb57bcdbbf6e992dfc2738eeae5f71c",
        "11379ce2b60dd354efb0c94551067ec89b6467263880d208b0d46c0224f4b5bb",
    ),
    "fig4-quick": (
        "15b50cf53220230eb75358c52163214d0cb56264f95724c72c856ec3f99dc1e2",
        "99d14266a3c7517c50aa0d503b10ebb30f63585bffba0c059335c2ff136c7a95",
    ),
    "fig5": (
        "8b52472c2a04868d38ce350da8e74daa38dcf64f1b4ef8aaadba2009d618a7e3",
        "7688ec441dc498d448c6d93bf6fafb3c8dfce2f374ee35bfa6cb593acdaaf207",
    ),
    "fig5-quick": (
        "3476a2d171145366d1c7d3cc9136240528f0f4624f24be3d40f9bc4fb6a0c689",
        "feb981271913ac06071e12ec2375da181fd1362b5bcf4cdb1c998923dae2e415",
    ),
    "lognormal": (
        "83dcdb4c87f3a585ac384a691a31efb25a233949363b47f9ce19827792d5fc10",
        "48268fa5c2017e70a7d56e0fe180fcd3056f4cebed07788421d1943f4ca35a61",
    ),
    "lognormal-quick": (
        "63fe3ec6e4bf556f2131ede6880983a6f6b63e4c19db349eb43580a5deb4f6c7",
        "4f53cda18c2baa0c0354bb5f9a3ecbe5ed12ab4d8e11ba873c2f11161202b945",
    ),
    "curve_log": (
        "7d58e265a9449a5d37013be34b12b5695b8df1328cdd491bf5b40f6d97ccc6ce",
        "d9abf6b186bfeb6c2c7c4cf1e70fbfbff3f16d63224b7db5bd9eb3605ceba596",
    ),
    "disabled": (
        "4015106dcc7ed354847273e8aaed31d082419889f3d2674d1051ce757720fc6a",
        "4f53cda18c2baa0c0354bb5f9a3ecbe5ed12ab4d8e11ba873c2f11161202b945",
    ),
    "target_first": (
        "1e5e90e039dda5cfe588ae2a7138473877a2c242e7e785b84824eb5eead3d2be",
        "3e7bab1ed7e96aa7bc26df67aad44413baa49097755649503e2a64d7eb4e741e",
    ),
    # the bath scene, recorded on the scene code before the tables became typed
    "bath": (
        "8392ff990098e61d89617e1cdffeee30f4c644f162b8e32b2ef1912884314739",
        "e7cc8b38a813104c0ebd62b0414b7929b0e21c8e4799c05f69a47baae9207e51",
    ),
    "bath-quick": (
        "97598697ca0f67753bbf44672bc2ac7bb9d22c4584519df1e9bd6166fa0bbb3f",
        "80dfb43200b5efb1290016d77308b7ab16c2056691214fb4ffac7a89044e27bb",
    ),
    "transient_binned": (
        "1c70d0fadb929e3469ccdb44bbdf00f998dcafa0a3b1854f73c0875cdd0f11cd",
        "fba60c15767774a844b89cfce161cadb333d333737aef27f53c2e050a0b9fd42",
    ),
}


def _scene(name: str, quick: bool) -> scenes.Scene:
    if name in VARIANTS:
        return scenes.loads(_toml.dumps(VARIANTS[name]), quick=quick)
    return scenes.load_builtin(name, quick=quick)


def _digests(scene: scenes.Scene) -> tuple[str, str]:
    as_dict = hashlib.sha256(json_bytes(scene.as_dict())).hexdigest()
    planned = [
        {"key": p.point.key, "role": p.role, "a0": p.a0, "seed": p.seed, "point": p.point.as_dict()}
        for p in (study.plan(scene) if scene.simulates else [])
    ]
    return as_dict, hashlib.sha256(json.dumps(planned, sort_keys=True).encode()).hexdigest()


CASES = [(name, quick) for name in sorted(scenes.builtin_names()) for quick in (False, True)]
CASES += [(name, False) for name in sorted(VARIANTS)]


@pytest.mark.parametrize(("name", "quick"), CASES)
def test_scene_bytes_unchanged(name, quick):
    assert _digests(_scene(name, quick)) == PINNED[f"{name}{'-quick' if quick else ''}"]


def test_the_tables_are_typed_from_their_declarations():
    """[simulation] has one field per run setting declared with a scene key; [plot] and [theory.curve] one per key."""
    from kinmix.parameters import RUN

    assert scenes.SimulationTable.KEYS == tuple(p.key for p in RUN.values() if p.key is not None)
    assert scenes.PlotTable.KEYS == scenes.PLOT_KEYS and scenes.CurveTable.KEYS == scenes.CURVE_KEYS
    s = _scene("curve_log", False)
    assert isinstance(s.simulation, scenes.SimulationTable) and isinstance(s.curve, scenes.CurveTable)
    assert s.simulation.weissenberg == (0.1, 0.2) and s.simulation.target_error is None
    assert s.curve.parameter == "mass_ratio" and s.plot.xscale == "log" and s.plot.xlim is None
    assert scenes.SimulationTable.of(s.simulation.as_dict()) == s.simulation
    with pytest.raises(AttributeError):
        s.plot.x = "phi"  # type: ignore[misc]
    with pytest.raises(ValueError, match="no key 'colour'"):
        scenes.PlotTable.of({"quantity": "eta", "colour": "red"})
