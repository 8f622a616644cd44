"""One declaration per parameter: the same range in the library, a scene and the command line; the
documentation's tables are the generated ones; field names are translated in one place."""

import contextlib
import io
import re
import time
from pathlib import Path

import pytest

from kinmix import Mixture
from kinmix.cli import main
from kinmix.errors import ParameterError
from kinmix.esmc import RunConfig
from kinmix.parameter_tables import TABLES, markdown
from kinmix.parameters import ALL, MIXTURE, RUN, VALUE_TYPES, cli_field, scene_field, spelled
from kinmix.scenes import scene

from . import _toml

ROOT = Path(__file__).resolve().parents[2]
MARKED = re.compile(r"<!-- parameters: ([a-z-]+) -->\n(.*?)\n<!-- parameters: end -->", re.S)


def invoke(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(list(argv))
    return status, out.getvalue(), err.getvalue()


def scene_doc(**mixture):
    doc = {
        "name": "ranges",
        "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1, "phi": 0.1, "alpha": 0.9, **mixture},
        "plot": {"quantity": "eta", "x": "phi"},
    }
    return doc


# ------------------------------------------------------------------ docs
def test_the_pages_hold_the_generated_tables():
    found = {}
    for page in ("docs/scenes.md", "docs/cli.md"):
        for name, text in MARKED.findall((ROOT / page).read_text()):
            found[name] = text
    assert set(found) == set(TABLES), "every table appears once in the pages (python -m kinmix.parameter_tables)"
    for name, table in TABLES.items():
        assert found[name] == table(), f"{name}: regenerate with python -m kinmix.parameter_tables --markdown"


def test_the_tables_are_printed():
    from kinmix.parameter_tables import main as print_tables

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert print_tables(["--markdown"]) == 0
    assert out.getvalue() == markdown()
    assert all(f"<!-- parameters: {name} -->" in out.getvalue() for name in TABLES)


def test_every_declaration_is_complete():
    for p in ALL.values():
        assert p.value_type in VALUE_TYPES
        assert p.flag is not None or p.key is not None, p.name
        assert p.allowed()
        defaults = p.default if isinstance(p.default, tuple) else (p.default,)
        for default in defaults if p.default is not None else ():
            assert p.check(default) == default, p.name  # a default within its own range


# ------------------------------------------------------------- one range
@pytest.mark.parametrize(
    "name, inside, outside",
    [
        ("mass_ratio", [1e-6, 1e5, 1e6], [0.9e-6, 1.1e6]),
        ("diameter_ratio", [1e-3, 0.05, 20.0, 1e3], [0.9e-3, 1.1e3]),
        ("alpha", [1e-6, 0.005, 1.0], [0.9e-6, 1.0 + 1e-9]),
        ("x1", [1e-12, 1e-4, 1 - 1e-12], [0.0, 1.0]),
        ("phi", [1e-12, 1e-9], [0.0, 0.9e-12]),
    ],
)
def test_library_command_line_and_scene_accept_the_same_mixtures(name, inside, outside):
    def library(value):
        args = dict(x1=0.5, mass_ratio=2.0, diameter_ratio=1.0, phi=0.1, alpha=0.9)
        Mixture.from_ratios(**{**args, name: value})

    def command_line(value):
        flag = MIXTURE[name].flag
        args = {"--x1": "0.5", "--mass-ratio": "2", "--diameter-ratio": "1", "--phi": "0.1", "--alpha": "0.9"}
        args[flag] = repr(value)
        argv = [x for kv in args.items() for x in kv]
        return invoke("theory", *argv, "--theory", "maxwellian", "--json")

    def in_scene(value):
        scene.loads(_toml.dumps(scene_doc(**{name: value})))

    for value in inside:
        library(value)
        in_scene(value)
        status, _, err = command_line(value)
        assert status == 0, err
    for value in outside:
        with pytest.raises(ParameterError) as info:
            library(value)
        assert info.value.field == ("alpha11" if name == "alpha" else name)  # alpha sets the three
        with pytest.raises(ParameterError) as info:
            in_scene(value)
        assert info.value.field == f"mixture.{name}"
        status, _, err = command_line(value)
        assert status == 2 and err.startswith(f"kinmix: error: {cli_field(name)}: "), err


@pytest.mark.parametrize(
    "key, value",
    [("shear_rates", [0.0005, 0.95]), ("collisions_per_particle", 0.75), ("seed", 2**40), ("max_time", 1e8)],
)
def test_a_scene_takes_what_run_config_takes(key, value):
    sim = {"particles": 400, key: value, "sample_every": 0.5}
    if key == "collisions_per_particle":
        sim["sample_every"] = 0.25
    if key == "max_time":
        sim["target_error"] = 0.05
    doc = {**scene_doc(), "simulation": sim}
    loaded = scene.loads(_toml.dumps(doc))
    settings = {k: v for k, v in loaded.simulation_table.as_dict().items() if k in RUN and RUN[k].flag is not None}
    RunConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in settings.items()})


def test_the_ranges_of_run_config_and_the_scene_are_the_declarations():
    for name in ("particles", "replicas", "time_step", "sample_every", "collisions_per_particle", "warmup"):
        p = RUN[name]
        with pytest.raises(ParameterError) as info:
            RunConfig(**{name: (p.high or 0) * 2 + 1})
        assert info.value.field == name and info.value.allowed == p.allowed()
        doc = {**scene_doc(), "simulation": {name: (p.high or 0) * 2 + 1}}
        with pytest.raises(ParameterError) as info:
            scene.loads(_toml.dumps(doc))
        assert info.value.field == f"simulation.{name}" and info.value.allowed == p.allowed()


# ------------------------------------------------------------- field names
def test_the_library_raises_its_own_field_names():
    with pytest.raises(ParameterError) as info:
        RunConfig(shear_rates=(0.1, 2.0))
    assert info.value.field == "shear_rates"
    with pytest.raises(ParameterError) as info:
        RunConfig(target_error=0.1, target_quantity="pressure_k")
    assert info.value.field == "target_quantity"
    with pytest.raises(ParameterError) as info:
        Mixture(x1=0.5, m1=1e7, m2=1.0, sigma1=1.0, sigma2=1.0, phi=0.1, alpha11=1, alpha22=1, alpha12=1)
    assert info.value.field == "mass_ratio"


@pytest.mark.parametrize(
    "field, flag, key",
    [
        ("mass_ratio", "mass-ratio", "mixture.mass_ratio"),
        ("m1", "mass-ratio", "mixture.mass_ratio"),
        ("sigma2", "diameter-ratio", "mixture.diameter_ratio"),
        ("shear_rates", "shear-rate", "simulation.shear_rates"),
        ("target_quantity", "quantity", "simulation.target_quantity"),
        ("particles", "particles", "simulation.particles"),
        ("budget", "budget", "budget"),  # not declared: as it is
    ],
)
def test_one_table_spells_a_field_for_each_layer(field, flag, key):
    assert cli_field(field) == flag
    assert scene_field(field) == key
    with pytest.raises(ParameterError) as info, spelled(scene_field):
        raise ParameterError(field, 1, "x")
    assert info.value.field == key and str(info.value) == f"{key}: 1 is not allowed; must be x"


def test_scene_field_with_an_index():
    assert scene_field("phi", 2) == "mixture.phi[2]"


def test_the_command_line_names_the_option_of_a_library_error():
    status, _, err = invoke("simulate", *LIGHT, "--shear-rate", "0.1", "--shear-rate", "1.5", "--quiet")
    assert status == 2 and err.startswith("kinmix: error: shear-rate: 1.5 is not allowed; must be in [0, 1)"), err
    status, _, err = invoke("simulate", *LIGHT, "--weissenberg", "0.1,0.1", "--quiet")
    assert status == 2 and err.startswith("kinmix: error: weissenberg: "), err


# --------------------------------------------------------------- run sizes
LIGHT = ["--x1", "0.5", "--mass-ratio", "2", "--diameter-ratio", "1", "--phi", "0.1", "--alpha", "0.9"]


@pytest.mark.parametrize(
    "sizes, field, words",
    [
        (["--particles", "1e99"], "particles", "[200, 5000000]"),
        (["--replicas", "1e99"], "replicas", "[1, 1000]"),
        (["--particles", "100000000", "--replicas", "4"], "particles", "[200, 5000000]"),
        (["--particles", "4000000", "--replicas", "1000"], "particles", "fits in memory"),
    ],
)
@pytest.mark.parametrize("command", ["simulate", "convergence"])
def test_a_run_too_big_is_one_line_in_under_a_second(tmp_path, command, sizes, field, words):
    extra = ["--out", str(tmp_path / "out")] if command == "convergence" else []
    t = time.perf_counter()
    status, out, err = invoke(command, *LIGHT, *sizes, *extra, "--quiet")
    assert time.perf_counter() - t < 1.0
    assert status == 2 and out == "", err
    assert err.count("\n") == 1 and err.startswith(f"kinmix: error: {field}: ") and words in err, err
    assert not (tmp_path / "out").exists()


def test_a_run_that_does_not_fit_under_a_memory_limit_is_refused(monkeypatch):
    from kinmix import limits

    monkeypatch.setattr(limits, "available_memory_bytes", lambda: 10**9)
    status, out, err = invoke("simulate", *LIGHT, "--particles", "4000000", "--replicas", "4", "--quiet")
    assert status == 2 and out == "" and "fits in memory" in err and err.count("\n") == 1, err
    config = RunConfig(particles=4_000_000, replicas=4)
    with pytest.raises(ParameterError, match="fits in memory") as info:
        config.check_fits_in_memory(3)
    assert info.value.field == "particles"


def test_the_simulator_refuses_a_run_too_big_before_allocating(monkeypatch):
    from kinmix import limits
    from kinmix.esmc import Simulator

    monkeypatch.setattr(limits, "available_memory_bytes", lambda: 10**9)
    sim = Simulator(Mixture.from_ratios(x1=0.5, mass_ratio=2, diameter_ratio=1, phi=0.1, alpha=0.9))
    t = time.perf_counter()
    with pytest.raises(ParameterError, match="fits in memory"):
        sim.run(RunConfig(particles=4_000_000, replicas=4, shear_rates=(0.05, 0.1)))
    assert time.perf_counter() - t < 1.0


def test_the_address_space_limit_counts_as_available_memory(monkeypatch):
    import resource

    from kinmix import limits

    monkeypatch.setattr(resource, "getrlimit", lambda which: (2 * 10**9, resource.RLIM_INFINITY))
    assert limits.available_memory_bytes() <= 2 * 10**9


def test_a_scene_whose_task_does_not_fit_is_refused(monkeypatch):
    from kinmix import limits

    monkeypatch.setattr(limits, "available_memory_bytes", lambda: 10**9)
    sim = {"particles": 4_000_000, "replicas": 4, "target_error": 0.05}
    with pytest.raises(ParameterError, match="fits in memory") as info:
        scene.loads(_toml.dumps({**scene_doc(), "simulation": sim}))
    assert info.value.field == "simulation.particles"
    scene.loads(_toml.dumps({**scene_doc(), "simulation": {"particles": 4_000_000, "replicas": 4}}))  # one replica


# ---------------------------------------------------------- theory-only
def test_a_disabled_simulation_is_checked_key_by_key_only():
    # each of these would be refused in a simulating scene
    for sim in (
        {"enabled": False, "warmup": 600},  # >= the default run length
        {"enabled": False, "max_time": 5},  # without target_error
        {"enabled": False, "particles": 200},  # too few of species 1 at x1 = 0.1
        {"enabled": False, "bin_collisions": 2},  # for the steady protocol
    ):
        loaded = scene.loads(_toml.dumps({**scene_doc(x1=0.1), "simulation": sim}))
        assert loaded.simulation is None and not loaded.simulates
        with pytest.raises(ParameterError):
            scene.loads(_toml.dumps({**scene_doc(x1=0.1), "simulation": {**sim, "enabled": True}}))
    with pytest.raises(ParameterError) as info:
        scene.loads(_toml.dumps({**scene_doc(), "simulation": {"enabled": False, "particles": -5}}))
    assert info.value.field == "simulation.particles"


@pytest.mark.parametrize(
    "settings, field",
    [
        (dict(particles=10**99), "particles"),
        (dict(particles=1e99), "particles"),
        (dict(replicas=10**99), "replicas"),
        (dict(particles=100_000_000, replicas=4), "particles"),
        (dict(collisions_per_particle=1e300), "collisions_per_particle"),
    ],
)
def test_the_library_refuses_a_run_too_big_at_once(settings, field):
    t = time.perf_counter()
    with pytest.raises(ParameterError) as info:
        RunConfig(**settings)
    assert info.value.field == field and time.perf_counter() - t < 1.0


def test_a_scene_refuses_a_run_too_big_in_one_line(tmp_path):
    sim = {"particles": 10**12, "replicas": 4}
    path = tmp_path / "big.toml"
    path.write_text(_toml.dumps({**scene_doc(), "simulation": sim}))
    t = time.perf_counter()
    status, out, err = invoke("run", str(path), "--out", str(tmp_path / "out"), "--quiet")
    assert time.perf_counter() - t < 1.0
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("kinmix: error: simulation.particles: 1000000000000 is not allowed"), err


@pytest.mark.parametrize(
    "settings, field",
    [
        ({"protocol": "transient", "shear_rates": [0.2], "target_error": 0.01}, "target_error"),
        ({"max_time": 10.0}, "max_time"),
        ({"collisions_per_particle": 50.0, "warmup": 50.0}, "warmup"),
    ],
)
def test_the_rules_between_run_settings_are_one_check_for_library_and_scene(settings, field):
    """RunConfig and a scene's [simulation] refuse the same combinations, on the same field, with one message."""
    with pytest.raises(ParameterError) as lib:
        RunConfig(**settings)
    doc = scene_doc(x1=0.5, mass_ratio=2.0, diameter_ratio=1.5, phi=0.1, alpha=0.9)
    doc["simulation"] = dict(settings)
    with pytest.raises(ParameterError) as sc:
        scene.loads(_toml.dumps(doc))
    assert lib.value.field == field
    assert sc.value.field == f"simulation.{field}"
    assert (sc.value.value, sc.value.allowed) == (lib.value.value, lib.value.allowed)


def test_a_scene_sets_the_designed_weissenberg_numbers():
    """[simulation] weissenberg reaches the run's RunConfig; with shear_rates, or one number alone, it is refused."""
    from kinmix.scenes import study

    doc = scene_doc(x1=0.5, mass_ratio=2.0, diameter_ratio=1.5, phi=0.1, alpha=0.9)
    doc["simulation"] = {"weissenberg": [0.15, 0.3, 0.45], "particles": 400, "replicas": 2}
    (planned,) = study.plan(scene.loads(_toml.dumps(doc)))
    assert planned.point.config.weissenberg == (0.15, 0.3, 0.45) and planned.point.config.designed
    for bad in ({"weissenberg": [0.2, 0.3], "shear_rates": [0.05, 0.1]}, {"weissenberg": [0.2]}):
        doc["simulation"] = bad
        with pytest.raises(ParameterError, match="^simulation.weissenberg: "):
            scene.loads(_toml.dumps(doc))
