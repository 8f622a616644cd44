"""Hostile command lines: exit 2 with one line naming the field, or a valid result; never a traceback."""

import json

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
    assert any(
        named.startswith(f.lstrip("-") + ":") or f.lstrip("-") in named.split(":")[0] for f in fields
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
