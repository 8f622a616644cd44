"""Hostile scene files: every one is exit status 2 and one stderr line naming the key; nothing is written.

Documents are valid scenes with one key given a hostile value (wrong type,
NaN, infinities, huge or tiny numbers, names with path tricks or NUL), valid
scenes with an unknown key, random TOML documents, and random bytes.
"""

import datetime
import io
import tempfile
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinmix.cli import main

from . import _toml

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def base_document() -> dict:
    return {
        "name": "hostile",
        "title": "a scene under attack",
        "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1.5, "phi": 0.2, "alpha": [0.7, 0.9]},
        "theory": {"names": ["gdh", "sm"]},
        "simulation": {
            "protocol": "steady",
            "particles": 400,
            "replicas": 2,
            "shear_rates": [0.1, 0.2],
            "collisions_per_particle": 30,
            "warmup": 5,
            "time_step": 0.02,
            "sample_every": 0.5,
            "seed": 3,
        },
        "plot": {"quantity": "eta_c", "x": "alpha"},
        "outputs": {"csv": True},
    }


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("hostile")


def run_scene_bytes(workdir: Path, data: bytes):
    folder = Path(tempfile.mkdtemp(dir=workdir))
    scene = folder / "scene.toml"
    scene.write_bytes(data)
    out = folder / "out"
    stdout, stderr = io.StringIO(), io.StringIO()
    with redirect_stdout(stdout), redirect_stderr(stderr):
        status = main(["run", str(scene), "--out", str(out), "--theory-only", "--quiet"])
    return status, stdout.getvalue(), stderr.getvalue(), out


def assert_one_line_refusal(status, stdout, stderr, out, field=None):
    assert status == 2, (status, stderr)
    assert stdout == ""
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("kinmix: error: ") and "Traceback" not in stderr
    if field is not None:
        assert lines[0].startswith(f"kinmix: error: {field}"), (field, lines[0])
    assert not out.exists(), "an output was written for a refused scene"


# ------------------------------------------------------------ strategies
nan_inf = st.sampled_from([float("nan"), float("inf"), float("-inf")])
huge = st.one_of(st.floats(min_value=1e10, max_value=1e308), st.integers(min_value=10**10, max_value=2**63 - 1))
negative = st.one_of(st.floats(min_value=-1e308, max_value=-1e-300), st.integers(min_value=-(2**63), max_value=-1))
#: below the smallest value of every mixture parameter (x1 and phi from 1e-12; kinmix.parameters)
tiny = st.floats(min_value=1e-300, max_value=1e-13)
junk_strings = st.text(max_size=30)
wrong_types = st.one_of(
    junk_strings,
    st.booleans(),
    st.just([]),
    st.dictionaries(st.sampled_from(["a", "b"]), st.integers(), max_size=2),
    st.datetimes(min_value=datetime.datetime(1900, 1, 1), max_value=datetime.datetime(2100, 1, 1)),
)
bad_numbers = st.one_of(nan_inf, huge, negative, wrong_types)
bad_numbers_or_tiny = st.one_of(bad_numbers, tiny)

NUMERIC_KEYS = {
    "mixture.x1": bad_numbers_or_tiny,
    "mixture.mass_ratio": bad_numbers_or_tiny,
    "mixture.diameter_ratio": bad_numbers_or_tiny,
    "mixture.phi": bad_numbers_or_tiny,
    "mixture.alpha": bad_numbers_or_tiny,
    "simulation.particles": bad_numbers_or_tiny,
    "simulation.replicas": bad_numbers_or_tiny,
    # any integer >= 0 is a seed; a tiny run length or shear rate is within its range
    "simulation.seed": st.one_of(nan_inf, negative, wrong_types, tiny),
    "simulation.collisions_per_particle": bad_numbers,
    "simulation.shear_rates": bad_numbers,
    "simulation.warmup": bad_numbers,
    "simulation.time_step": bad_numbers,
    "simulation.sample_every": bad_numbers,
    "simulation.target_error": bad_numbers,
    "simulation.max_time": bad_numbers,
}
hostile_names = st.one_of(
    st.sampled_from(
        [
            "../evil",
            "..",
            ".",
            "a/b",
            "/etc/passwd",
            "nul\x00byte",
            "",
            "x" * 65,
            "a b",
            "a.b",
            "C:\\x",
            "\u00e9t\u00e9",
            "a\nb",
            "~user",
        ]
    ),
    st.text(min_size=1, max_size=80).filter(
        lambda s: any(not (c.isascii() and (c.isalnum() or c in "_-")) for c in s) or len(s) > 64
    ),
    st.integers(),
    st.floats(allow_nan=True),
    st.booleans(),
    st.lists(st.integers(), max_size=2),
)
TEXT_KEYS = {
    "name": hostile_names,
    "title": st.one_of(st.integers(), st.booleans(), st.just("x" * 201), st.just("has\x00nul")),
    "plot.quantity": st.one_of(
        junk_strings.filter(lambda s: s not in ("eta", "eta_k", "eta_c", "eta_c_ratio", "temperature_ratio", "zeta")),
        st.integers(),
        st.booleans(),
    ),
    "plot.x": st.one_of(st.just("temperature"), st.integers(), st.booleans()),
    "simulation.protocol": st.one_of(junk_strings.filter(lambda s: s not in ("steady", "transient")), st.integers()),
    "theory.names": st.one_of(
        st.just("gdh"),
        st.integers(),
        st.lists(junk_strings.filter(lambda s: s not in ("gdh", "sm", "maxwellian")), min_size=1, max_size=3),
    ),
    "chi": st.one_of(junk_strings.filter(lambda s: s not in ("grundke-henderson",)), st.integers()),
    "thermostat": st.one_of(junk_strings.filter(lambda s: s not in ("gaussian",)), st.integers()),
    "outputs.csv": st.one_of(st.integers(), junk_strings, nan_inf),
    "simulation.enabled": st.one_of(st.integers(), junk_strings),
}
HOSTILE = {**NUMERIC_KEYS, **TEXT_KEYS}

KNOWN = {
    "",
    "name",
    "title",
    "description",
    "chi",
    "thermostat",
    "mixture",
    "theory",
    "simulation",
    "plot",
    "outputs",
    "quick",
    "dim",
    "x1",
    "mass_ratio",
    "diameter_ratio",
    "phi",
    "alpha",
    "alpha11",
    "alpha22",
    "alpha12",
    "names",
    "curve",
    "enabled",
    "protocol",
    "particles",
    "replicas",
    "reference_replicas",
    "seed",
    "shear_rates",
    "collisions_per_particle",
    "warmup",
    "time_step",
    "sample_every",
    "bin_collisions",
    "target_error",
    "target_quantity",
    "max_time",
    "quantity",
    "x",
    "reference",
    "xscale",
    "yscale",
    "xlim",
    "ylim",
    "xlabel",
    "ylabel",
    "legend",
    "style",
    "markers",
    "csv",
    "json",
    "png",
    "pdf",
}
unknown_keys = st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,15}", fullmatch=True).filter(lambda k: k not in KNOWN)


def set_path(doc: dict, path: str, value) -> dict:
    node = doc
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    return doc


@st.composite
def mutated(draw):
    path = draw(st.sampled_from(sorted(HOSTILE)))
    value = draw(HOSTILE[path])
    if path == "simulation.shear_rates" and draw(st.booleans()):
        value = [0.1, value]  # a bad value inside a list
    return set_path(base_document(), path, value), path


@st.composite
def with_unknown_key(draw):
    doc = base_document()
    table = draw(st.sampled_from(["", "mixture", "theory", "simulation", "plot", "outputs"]))
    key = draw(unknown_keys)
    target = doc if table == "" else doc[table]
    target[key] = draw(st.one_of(st.integers(), st.text(max_size=5), st.booleans()))
    return doc, (key if table == "" else f"{table}.{key}")


toml_scalars = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1), st.floats(), st.text(max_size=10), st.booleans()
)
toml_documents = st.dictionaries(
    st.one_of(st.sampled_from(sorted(KNOWN - {""})), st.text(min_size=1, max_size=8)),
    st.recursive(
        toml_scalars,
        lambda inner: st.one_of(
            st.lists(inner, max_size=3), st.dictionaries(st.text(min_size=1, max_size=6), inner, max_size=3)
        ),
        max_leaves=8,
    ),
    max_size=6,
)


# ----------------------------------------------------------------- tests
@SETTINGS
@given(case=mutated())
def test_a_hostile_value_is_refused_naming_its_key(workdir, case):
    doc, path = case
    assert_one_line_refusal(*run_scene_bytes(workdir, _toml.dumps(doc).encode()), field=path)


@SETTINGS
@given(case=with_unknown_key())
def test_an_unknown_key_is_refused_naming_it(workdir, case):
    doc, path = case
    status, stdout, stderr, out = run_scene_bytes(workdir, _toml.dumps(doc).encode())
    assert_one_line_refusal(status, stdout, stderr, out, field=path)
    assert "a known key" in stderr


@SETTINGS
@given(doc=toml_documents)
def test_a_random_toml_document_is_refused_in_one_line(workdir, doc):
    assert_one_line_refusal(*run_scene_bytes(workdir, _toml.dumps(doc).encode()))


@SETTINGS
@given(data=st.binary(max_size=200))
def test_random_bytes_are_refused_in_one_line(workdir, data):
    assert_one_line_refusal(*run_scene_bytes(workdir, data))


@pytest.mark.parametrize(
    "data, field",
    [
        (b"", "scene"),
        (b"\xff\xfe\x00n\x00a\x00m\x00e", "scene"),
        (b'name = "caf\xe9"\n', "scene"),
        (_toml.dumps(base_document()).replace("hostile", "../../etc/x").encode(), "name"),
        (_toml.dumps(base_document()).replace('"hostile"', '"a\\u0000b"').encode(), "name"),
        (_toml.dumps(base_document()).replace("phi = 0.2", "phi = nan").encode(), "mixture.phi"),
        (_toml.dumps(base_document()).replace("phi = 0.2", "phi = 1e400").encode(), "mixture.phi"),
        (
            _toml.dumps(base_document()).replace("particles = 400", "particles = 99999999999999999999999").encode(),
            "simulation.particles",
        ),
    ],
)
def test_named_hostile_documents(workdir, data, field):
    assert_one_line_refusal(*run_scene_bytes(workdir, data), field=field)


def test_the_base_document_itself_is_valid(workdir):
    status, _, stderr, out = run_scene_bytes(workdir, _toml.dumps(base_document()).encode())
    assert status == 0, stderr
    assert (out / "hostile.csv").is_file()


# ------------------------------------------ species, their axes, their [quick]
def species_document() -> dict:
    """A valid ternary over the axis x_1, whose [quick] replaces its species."""
    species = [{"x": [0.2, 0.5], "m": 1.0, "sigma": 1.0}, {"x": 0.3, "m": 2.0, "sigma": 1.5}]
    species.append({"x": 0.2, "m": 8.0, "sigma": 2.0})
    quick = [{"x": 0.5, "m": 1.0, "sigma": 1.0}, {"x": 0.5, "m": [2.0, 4.0], "sigma": 1.0}]
    return {
        "name": "hostile",
        "mixture": {"phi": 0.2, "alpha": 0.9},
        "species": species,
        "theory": {"names": ["gdh"]},
        "outputs": {"csv": True, "json": False, "png": False, "pdf": False},
        "quick": {"species": quick},
    }


def distribution_document() -> dict:
    """A valid lognormal whose [quick] changes its orders."""
    return {
        "name": "hostile",
        "mixture": {"phi": 0.2, "alpha": 0.9},
        "size_distribution": {"kind": "lognormal", "mean": 1.0, "sd": 0.3, "order": [2, 3, 4]},
        "theory": {"names": ["gdh"]},
        "outputs": {"csv": True, "json": False, "png": False, "pdf": False},
        "quick": {"size_distribution": {"order": [2, 3]}},
    }


not_positive = st.one_of(nan_inf, negative, wrong_types, st.just(0))
bad_orders = st.one_of(bad_numbers, st.integers(min_value=-(2**63), max_value=1), st.integers(min_value=11))
#: (document, where the hostile value goes, the key path the refusal names, the values)
SPECIES_HOSTILE = [
    (species_document, ("species", 0, "x", 1), "species[1].x", bad_numbers_or_tiny),
    (species_document, ("quick", "species", 1, "m", 0), "quick.species[2].m", bad_numbers),
    (species_document, ("quick", "species", 0, "sigma"), "quick.species[1].sigma", bad_numbers),
    (distribution_document, ("quick", "size_distribution", "order", 1), "quick.size_distribution.order", bad_orders),
    # any finite mean > 0 is a distribution's, however large
    (distribution_document, ("quick", "size_distribution", "mean"), "quick.size_distribution.mean", not_positive),
]


@st.composite
def species_mutated(draw):
    make, where, field, values = draw(st.sampled_from(SPECIES_HOSTILE))
    doc = make()
    node = doc
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = draw(values)
    return doc, field


@SETTINGS
@given(case=species_mutated())
def test_a_hostile_species_value_is_refused_naming_its_key(workdir, case):
    doc, field = case
    assert_one_line_refusal(*run_scene_bytes(workdir, _toml.dumps(doc).encode()), field=field)


@pytest.mark.parametrize("make", [species_document, distribution_document])
def test_the_species_documents_themselves_are_valid(workdir, make):
    status, _, stderr, out = run_scene_bytes(workdir, _toml.dumps(make()).encode())
    assert status == 0, stderr
    assert (out / "hostile.csv").is_file()
