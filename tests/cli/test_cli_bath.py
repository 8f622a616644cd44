"""``kinmix theory`` and ``kinmix simulate`` with the stochastic bath: its options, its JSON, its refusals."""

import json

import pytest

from kinmix import Mixture, evaluate, registry
from support import invoke

MIXTURE = ["--x1", "0.5", "--mass-ratio", "4", "--diameter-ratio", "2", "--phi", "0.1", "--alpha", "0.8"]


def test_theory_with_the_bath_and_a_friction_per_species():
    status, out, err = invoke("theory", *MIXTURE, "--thermostat", "bath", "--friction", "0.3,2", "--json")
    assert status == 0, err
    payload = json.loads(out)
    assert payload["thermostat"] == "bath(friction=0.3,2;bath_temperature=1)"
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    bath = registry.get("thermostat", "bath").configured(friction=(0.3, 2.0))
    expected = {r.theory: r.as_dict() for r in evaluate(mix, ["gdh", "maxwellian"], thermostat=bath)}
    for row in payload["results"]:
        assert row["eta"] == pytest.approx(expected[row["theory"]]["eta"], rel=1e-14)


@pytest.mark.parametrize(
    "args, line",
    [
        (["--thermostat", "bath", "--friction", "-0.5"], "kinmix: error: friction: -0.5 is not allowed"),
        (["--thermostat", "bath", "--friction", "1,2,3"], "kinmix: error: friction: '1,2,3' is not allowed"),
        (["--thermostat", "bath", "--bath-temperature", "0"], "kinmix: error: bath-temperature: 0.0 is not allowed"),
        (["--thermostat", "bath", "--bath-temperature", "nan"], "kinmix: error: bath-temperature:"),
        (
            ["--friction", "0.5"],
            "kinmix: error: friction: 0.5 is not allowed; must be not given: thermostat 'gaussian'",
        ),
        (["--thermostat", "free-cooling", "--bath-temperature", "2"], "kinmix: error: bath-temperature: 2.0"),
        (["--thermostat", "bath", "--theory", "sm"], "kinmix: error: theory: 'sm' is not allowed"),
    ],
)
@pytest.mark.parametrize("command", ["theory", "simulate"])
def test_bad_bath_input_is_one_line_and_exit_status_2(command, args, line):
    status, out, err = invoke(command, *MIXTURE, *args)
    assert status == 2 and out == ""
    assert err.startswith(line) and len(err.strip().splitlines()) == 1, err


def test_simulate_refuses_the_transient_protocol_with_the_bath():
    status, out, err = invoke("simulate", *MIXTURE, "--thermostat", "bath", "--protocol", "transient")
    assert status == 2 and out == "" and err.startswith("kinmix: error: protocol: 'transient'"), err


def test_simulate_with_the_bath(tmp_path):
    status, out, err = invoke(
        "simulate", *MIXTURE, "--thermostat", "bath", "--friction", "1", "--bath-temperature", "2.5",
        "--particles", "600", "--replicas", "2", "--shear-rate", "0.2", "--shear-rate", "0.4",
        "--collisions-per-particle", "40", "--workers", "1", "--quiet", "--json",
    )  # fmt: skip
    assert status in (0, 3), err
    payload = json.loads(out)
    assert payload["thermostat"] == "bath(friction=1;bath_temperature=2.5)"
    assert payload["theory"]["gdh"]["eta"] == pytest.approx(
        float(
            evaluate(
                Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8),
                ["gdh"],
                thermostat=registry.get("thermostat", "bath").configured(friction=1.0),
            )[0].eta
        ),
        rel=1e-12,
    )
