"""The typed grid point (:class:`kinmix.scenes.point.GridPoint`): the dict it stands for, pinned for every
shipped scene and for variants (a species axis, several thermostats, the elastic references of
``eta_c_ratio``); its fields from the declarations; the read-only mapping third-party quantities read.

The digests were recorded with the grid points as plain dicts, before the class; the points (their keys in
order, their values and types), their parameter columns and the runs the scene's quantity plans must not
change a byte of them.
"""

import hashlib
import itertools
import json

import attrs
import pytest

from kinmix.parameters import MIXTURE
from kinmix.scenes import rows
from kinmix.scenes import scene as scenes
from kinmix.scenes.plan import PlannedRun
from kinmix.scenes.point import ALPHAS, AXES, PARAMETERS, THERMOSTAT_AXIS, GridPoint, SpeciesPoint

from . import _toml
from .test_scene_bytes import VARIANTS

EXTRA = {
    "species_axis": {
        "name": "species_axis",
        "mixture": {"phi": [0.1, 0.2], "alpha": 0.9},
        "species": [
            {"x": [0.5, 0.4], "m": 1.0, "sigma": 1.0},
            {"x": 0.3, "m": 2.0, "sigma": 1.5},
            {"x": 0.2, "m": 8, "sigma": 2},
        ],
        "theory": {"names": ["gdh"], "curve": {"parameter": "x_1", "start": 0.3, "stop": 0.6, "points": 4}},
        "plot": {"quantity": "eta", "x": "x_1"},
        "simulation": {"particles": 2000},
        "thermostat": ["gaussian", "bath(friction=0.1)"],
    },
    "thermostats_ratio": {
        "name": "thermostats_ratio",
        "thermostat": ["gaussian", "bath(friction=1)"],
        "mixture": {
            "x1": [0.5, 0.25],
            "mass_ratio": 2,
            "diameter_ratio": 1.5,
            "phi": 0.1,
            "alpha": [0.8, 1.0],
            "alpha12": 0.9,
        },
        "simulation": {"particles": 800, "reference_replicas": 3},
        "plot": {"quantity": "eta_c_ratio", "x": "x1"},
        "outputs": {"png": False, "pdf": False},
    },
}

#: sha256 of the JSON of (grid points, their parameter columns, the planned runs) per scene, recorded with
#: the points as dicts
PINNED = {
    "bath": "29917f592118225ca24df7b04ed29c792e36ef177d8ba61b04b413ae9ca77d6b",
    "bath-quick": "624c2db7c230cafd20bb5b8cd4e6152268797cb66649e618363973f31152d3a8",
    "fig1": "16fa73a29277beafc9adada0e81adf0374a609b0398fec7ad21d6c9c3ac7fbcd",
    "fig1-quick": "a3d81e5f9e8b936384c25b22ef64b1e9cad402d64464fd2f3892c27094a4c65b",
    "fig2": "33c34335856f96dafab04a7a7e0ef87232114b99a65deee7db1aa63d7bcdea84",
    "fig2-quick": "1ab9d79a5f2d4cc4e8aed42e2d3f674b8e15d75f3b09bdcc70bfe0220af4b124",
    "fig3": "dc1d80831b47ed93026d974f4ad7b1134875287198be58b94dda8db9f9d7ca58",
    "fig3-quick": "c10ef01019da760fa475aa927efa0b7929128aeb98877fbb958a6457957d94e8",
    "fig4": "b8feeef1023a2ccbb56aee89976ab471cf93488fb4a57e64ed315a17f09489a6",
    "fig4-quick": "06ef7ad7448ea8b25d8088bda9d891dc1732bc8043b32990817aadc854bb4267",
    "fig5": "e7a63ab7481d02adb7ff437c447a19e16507f4f4ac6bb27267cd91aca56e59e0",
    "fig5-quick": "78cd17b9c30dda023090335299fde46a5ffbbc64977125b09e7551b32e6a67f7",
    "lognormal": "31cd8175d33109ed7249e386da742e5c85e4f12a2e28d92a6751a24fe5702ee1",
    "lognormal-quick": "07c5e01df7f5b2dc090ac6bb2a8e036e3a5af248f928b52d0b192c8c4002a010",
    "target_first": "3565084ac5dee065621bd97a34e19da0c20a5047dc34908877304f54f1eeebfc",
    "transient_binned": "5a3bf49f076f2f670e67c627657a2f575dced2bc068688e18f82655c4817a53b",
    "curve_log": "500b2330343ee80c3209a32f9e41036908ac430dc9cb2b858e8fdd826793be7f",
    "disabled": "23f9953250daed512758267a0a152f604e3909c68a52273fda9ddaa861c4d0ee",
    "species_axis": "74a83b186d71fbc1d15c9b4f9270b667f34cc9abeb9ab3c1365dc24495d3b4d9",
    "thermostats_ratio": "eb783fc2fb202d2ca7b1a17eb69c65297afcb2475ab3e68c0debff2768a6069c",
}


def _items(point) -> list:
    return list(dict(point).items())


def _record(scene) -> dict:
    grid = scene.grid()
    out = {"grid": [_items(p) for p in grid], "columns": [_items(rows.parameters(p)) for p in grid]}
    if scene.simulates:
        out["planned"] = [[_items(r.params), r.role, r.a0, r.replicas] for r in scene.quantity.plan(scene)]
    return out


def _scene(name: str):
    if name in VARIANTS or name in EXTRA:
        return scenes.loads(_toml.dumps({**VARIANTS, **EXTRA}[name]))
    base, _, quick = name.partition("-")
    return scenes.load_builtin(base, quick=bool(quick))


def test_every_shipped_scene_is_pinned():
    names = {f"{n}{q}" for n in scenes.builtin_names() for q in ("", "-quick")}
    assert names | set(VARIANTS) | set(EXTRA) == set(PINNED)


@pytest.mark.parametrize("name", sorted(PINNED))
def test_grid_points_columns_and_planned_runs_are_unchanged(name):
    record = _record(_scene(name))
    assert hashlib.sha256(json.dumps(record).encode()).hexdigest() == PINNED[name]


# ------------------------------------------------ the dict route (as the points were made before the class)
def _old_grid(scene) -> list[dict]:
    axes = scene.axes
    points = [dict(zip(axes, combo)) for combo in itertools.product(*(scene.mixture[a] for a in axes))]
    if scene.species is not None:
        points = [scene.species.expand(p) for p in points]
    if scene.thermostats:
        return [{THERMOSTAT_AXIS: t, **p} for t in scene.thermostats for p in points]
    return points


def _old_parameters(point: dict) -> dict:
    own = {THERMOSTAT_AXIS: point[THERMOSTAT_AXIS]} if THERMOSTAT_AXIS in point else {}
    if "n_species" in point:
        numbers = {k: (int(v) if k == "n_species" else float(v)) for k, v in point.items() if k != THERMOSTAT_AXIS}
        return {**numbers, **own}
    ratios = {k: point[k] for k in ("x1", "mass_ratio", "diameter_ratio", "phi")}
    for name in ALPHAS:
        ratios[name] = point[name] if name in point else point["alpha"]
    return {**{k: float(ratios[k]) for k in PARAMETERS}, **own}


def _old_along(scene, point: dict, axis: str, value: float) -> dict:
    if scene.species is None or axis in ("phi", "alpha"):
        return {**point, axis: value}
    moved = scene.species.expand({axis: value, "phi": point["phi"], "alpha": point["alpha"]})
    return {THERMOSTAT_AXIS: point[THERMOSTAT_AXIS], **moved} if THERMOSTAT_AXIS in point else moved


@pytest.mark.parametrize("name", sorted(PINNED))
def test_points_are_the_dicts_of_the_dict_route(name):
    scene = _scene(name)
    old = _old_grid(scene)
    new = scene.grid()
    assert [_items(p.as_dict()) for p in new] == [list(p.items()) for p in old]  # keys, order, values
    assert [[type(v) for v in p.as_dict().values()] for p in new] == [[type(v) for v in p.values()] for p in old]
    columns = [rows.parameters(p).as_dict() for p in new]
    assert [list(c.items()) for c in columns] == [list(_old_parameters(p).items()) for p in old]
    assert [[type(v) for v in c.values()] for c in columns] == [
        [type(v) for v in _old_parameters(p).values()] for p in old
    ]
    if scene.curve is not None:
        axis = scene.curve_table.parameter
        for p, q in zip(new[:3], old[:3]):
            for x in (float(scene.curve_table.start), float(scene.curve_table.stop)):
                assert _items(scene.along(p, axis, x).as_dict()) == list(_old_along(scene, q, axis, x).items())


# ------------------------------------------------------------ the class
def test_the_axis_fields_are_the_declared_axes():
    names = tuple(f.name for f in attrs.fields(GridPoint))
    assert names[: len(AXES)] == AXES and all(a in MIXTURE for a in AXES)
    assert names[len(AXES) :] == ("thermostat", "species", "order")


def test_a_binary_point_has_its_axes_as_fields_and_none_where_not_given():
    p = scenes.load_builtin("bath").grid()[0]
    assert p.thermostat == "gaussian" and p.species is None and p.n_species == 2
    assert (p.x1, p.mass_ratio, p.diameter_ratio, p.phi, p.alpha) == (0.5, 4, 2, 0.1, 0.6)
    assert p.alpha11 is None and p.coefficient("alpha12") == 0.6
    c = p.columns()
    assert (c.alpha, c.alpha11, c.alpha22, c.alpha12) == (None, 0.6, 0.6, 0.6)
    assert c.order == PARAMETERS + (THERMOSTAT_AXIS,) and isinstance(c.mass_ratio, float)


def test_a_species_point_holds_its_species_as_records():
    scene = _scene("species_axis")
    p = scene.grid()[0]
    assert p.thermostat == "gaussian" and p.n_species == 3
    assert p.species == (SpeciesPoint(0.5, 1.0, 1.0), SpeciesPoint(0.3, 2.0, 1.5), SpeciesPoint(0.2, 8.0, 2.0))
    assert p.triples() == [(0.5, 1.0, 1.0), (0.3, 2.0, 1.5), (0.2, 8.0, 2.0)]
    assert p.x1 is None and p.value("m_3") == 8.0 and p.value("n_species") == 3
    with pytest.raises(KeyError):
        p.value("m_4")


def test_the_mapping_reads_as_the_dict():
    point = scenes.load_builtin("bath").grid()[4]
    d = point.as_dict()
    assert list(point) == list(d) and len(point) == len(d) and dict(point) == d
    assert point == d and d == point and {**point} == d
    assert point["alpha"] == d["alpha"] and "phi" in point and "alpha11" not in point
    assert point.get("alpha11") is None and point.get("thermostat") == "gaussian"
    assert hash(point) == hash(GridPoint.of(dict(reversed(list(d.items()))))) and point == GridPoint.of(d)
    assert json.dumps(point.as_dict()) == json.dumps(d)
    with pytest.raises(KeyError):
        point["alpha11"]


def test_a_dict_of_a_point_round_trips():
    for name in ("bath", "lognormal"):
        for p in scenes.load_builtin(name).grid():
            assert GridPoint.of(p.as_dict()) == p and list(GridPoint.of(p.as_dict()).as_dict()) == list(p.as_dict())
            assert GridPoint.of(p) is p


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"phi": 0.1, "beta": 1.0}, "no key 'beta'"),
        ({"n_species": 2, "x_1": 0.5, "m_1": 1.0, "sigma_1": 1.0}, "columns x_k, m_k, sigma_k for k = 1..2"),
        ({"x_1": 0.5, "phi": 0.1}, "has 'n_species'"),
    ],
)
def test_a_dict_that_is_no_point_is_refused(values, message):
    with pytest.raises(ValueError, match=message):
        GridPoint.of(values)


def test_a_planned_run_given_a_dict_holds_its_point():
    params = {"x1": 0.5, "mass_ratio": 2.0, "diameter_ratio": 1.0, "phi": 0.1, **{a: 0.9 for a in ALPHAS}}
    run = PlannedRun(params, "grid", None, 2)
    assert isinstance(run.params, GridPoint) and run.params.as_dict() == params
    assert run.params.elastic().as_dict() == {**params, **{a: 1.0 for a in ALPHAS}}
    assert run.params.elastic().is_elastic() and not run.params.is_elastic()


def test_a_point_moves_along_an_axis_it_holds_only():
    p = scenes.load_builtin("bath").grid()[0]
    moved = p.moved("alpha", 0.75)
    assert moved.alpha == 0.75 and moved.order == p.order and moved.as_dict() == {**p.as_dict(), "alpha": 0.75}
    for axis in ("alpha11", "thermostat", "m_3"):
        with pytest.raises(ValueError, match="holds no axis"):
            p.moved(axis, 0.5)
