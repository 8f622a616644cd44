"""Hostile command lines: exit 2 with one line naming the field, or a valid result; never a traceback."""

import json
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinmix.cli import main
from kinmix.esmc import Simulator

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
    st.sampled_from(
        [
            "nan",
            "inf",
            "-inf",
            "1e308",
            "1e-320",
            "-0",
            "0x10",
            "",
            " ",
            "1,5",
            "abc",
            "½",
            "\x00",
            "--",
            "1e999",
            "0.5\n",
            "١",
        ]
    ),
    st.text(max_size=12),
)
FIELDS = [
    "--x1",
    "--mass-ratio",
    "--diameter-ratio",
    "--phi",
    "--alpha",
    "--alpha11",
    "--alpha22",
    "--alpha12",
    "--dim",
]
BASE = {"--x1": "0.5", "--mass-ratio": "4", "--diameter-ratio": "2", "--phi": "0.1", "--alpha": "0.8"}


def _argv(overrides):
    values = dict(BASE)
    values.update(overrides)
    argv = []
    for flag, value in values.items():
        argv += [flag, value] if not value.startswith("-") else [f"{flag}={value}"]
    return argv


def _check(capsys, status, fields):
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    if status == 0:
        return out
    assert status == 2, (status, err)
    lines = err.strip("\n").split("\n")
    error_lines = [line for line in lines if line.startswith("kinmix: error:")]
    assert len(error_lines) == 1, err
    named = error_lines[0][len("kinmix: error: ") :]
    # the line names a field it was given: as the field the error is on, or as the value that
    # decided it ("particles: ... at x1=0.0039": too few particles of species 1 at that x1)
    assert any(
        named.startswith(f.lstrip("-") + ":")
        or f.lstrip("-") in named.split(":")[0]
        or f"{f.lstrip('-').replace('-', '_')}=" in named
        for f in fields
    ) or named.startswith(("alpha", "dim", "unrecognized", "argument", "the following")), named
    assert out == ""
    return None


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(st.sampled_from(FIELDS), NUMBERS, min_size=1, max_size=3), st.booleans())
def test_theory_never_tracebacks(capsys, overrides, as_json):
    argv = ["theory", *_argv(overrides)] + (["--json"] if as_json else [])
    status = main(argv)
    out = _check(capsys, status, list(overrides))
    if out is not None and as_json:
        payload = json.loads(out)  # valid JSON, no NaN
        assert payload["results"]


SIM_FIELDS = [
    "--particles",
    "--replicas",
    "--seed",
    "--shear-rate",
    "--collisions-per-particle",
    "--warmup",
    "--time-step",
    "--sample-every",
    "--workers",
    "--protocol",
    "--checkpoint-interval",
]


class _Reached(BaseException):
    pass


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(st.sampled_from(SIM_FIELDS + FIELDS), NUMBERS, min_size=1, max_size=3))
def test_simulate_validation_never_tracebacks(capsys, monkeypatch, overrides):
    def reached(self, *a, **k):
        raise _Reached

    monkeypatch.setattr(Simulator, "run", reached)
    argv = ["simulate", *_argv(overrides), "--quiet"]
    try:
        status = main(argv)
    except _Reached:
        capsys.readouterr()
        return  # every input was valid: the run would start
    _check(capsys, status, list(overrides))


@pytest.mark.parametrize("name", ["../../etc/passwd", "/dev/null/x", "a\x00b", "nonexistent-plugin"])
def test_hostile_plugin_names(capsys, name):
    status = main(["theory", *_argv({}), "--theory", name])
    assert status == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and "Traceback" not in err


# ------------------------------------------------------------------ species
SPECIES_VALUES = st.one_of(
    st.floats(min_value=1e-13, max_value=1.0).map(repr),
    st.floats(min_value=1e-7, max_value=1e7).map(repr),
    NUMBERS,
)
SPECIES_KEYS = st.sampled_from(["x", "m", "sigma", "X", "", "alpha", "x "])


@st.composite
def species_option(draw):
    """One --species value: mostly well-formed records (shuffled keys, odd numbers), some malformed."""
    keys = draw(st.one_of(st.permutations(["x", "m", "sigma"]), st.lists(SPECIES_KEYS, max_size=4)))
    entries = [f"{key}={draw(SPECIES_VALUES)}" for key in keys]
    if draw(st.booleans()) and entries:
        entries[0] = draw(st.text(max_size=8))  # a damaged entry
    return ",".join(entries)


@st.composite
def species_argv(draw):
    """``--species`` once per species (0 to 4 of them; mostly valid mixtures, their x summing to 1, some
    entries hostile), with ``--alpha`` and ``--alpha-pair`` or not, and at times a clashing ``--x1``."""
    n = draw(st.sampled_from([3, 2, 4, 1, 0]))  # hypothesis leans to the first
    weights = draw(st.lists(st.floats(0.01, 1.0), min_size=n, max_size=n))
    hostile = draw(st.booleans())
    argv = []
    for weight in weights:
        if hostile and draw(st.booleans()):
            value = draw(species_option())
        else:
            m, sigma = draw(st.floats(1e-3, 1e3)), draw(st.floats(0.1, 10.0))
            value = f"x={weight / sum(weights)!r},m={m!r},sigma={sigma!r}"
        argv.append(f"--species={value}")
    if not draw(st.booleans()):  # mostly given
        argv.append(f"--alpha={draw(st.sampled_from(['0.9', '1', '0.3', '0', 'abc']))}")
    for _ in range(draw(st.integers(0, 2))):
        i, j = (draw(st.sampled_from([1, 2, 3, 4, 0, 5, -1])) for _ in range(2))
        argv.append(f"--alpha-pair={i},{j}={draw(st.sampled_from(['0.8', '1', '0']) | SPECIES_VALUES)}")
    if draw(st.integers(0, 5)) == 5:
        argv.append(f"--x1={draw(NUMBERS)}")
    return argv


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(species_argv(), st.booleans())
def test_species_lists_never_traceback(capsys, argv, as_json):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = main(["theory", *argv, "--phi", "0.1", "--theory", "gdh"] + (["--json"] if as_json else []))
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    if status == 0:
        if as_json:
            assert len(json.loads(out)["results"][0]["temperatures"]) == argv_species(argv)
        return
    assert status in (1, 2), (status, err)  # 1: a valid mixture without a finite result
    errors = [line for line in err.splitlines() if line.startswith("kinmix: error: ")]
    assert len(errors) == 1 and out == "", err
    named = errors[0][len("kinmix: error: ") :]
    expected = ("species", "alpha", "x1", "argument", "the following", "unrecognized")
    assert status == 1 or named.startswith(expected), named


def argv_species(argv) -> int:
    return sum(arg.startswith("--species=") for arg in argv)
