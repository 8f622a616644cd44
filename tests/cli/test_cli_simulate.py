"""``kinmix simulate``: an unconverged run is flagged (JSON, stderr warnings, exit status 3).

The runs are small (2000 particles) and short: a second or two each.
"""

import json
import subprocess
import sys

from kinmix.commands._common import EXIT_UNCONVERGED
from support import invoke

#: Fig. 2's mixture at alpha = 0.7 (the convergence benchmark): slow to relax, m1/m2 = 10
HEAVY = ["--x1", "0.5", "--mass-ratio", "10", "--diameter-ratio", "0.5", "--phi", "0.2", "--alpha", "0.7"]
#: Fig. 1's mixture: converges within a few hundred collisions per particle
LIGHT = ["--x1", "0.5", "--mass-ratio", "4", "--diameter-ratio", "2", "--phi", "0.1", "--alpha", "0.8"]
SHORT = ["simulate", *HEAVY, "--particles", "2000", "--collisions-per-particle", "10", "--workers", "1", "--quiet"]
LONG = [
    "simulate",
    *LIGHT,
    "--particles",
    "2000",
    "--collisions-per-particle",
    "400",
    "--replicas",
    "2",
    "--workers",
    "1",
    "--quiet",
]
PREFIX = "kinmix: warning: "


def warning_lines(err: str) -> list[str]:
    lines = err.splitlines()
    assert all(line.startswith(PREFIX) for line in lines), err
    return [line[len(PREFIX) :] for line in lines]


def test_exit_status_3_is_its_own():
    assert EXIT_UNCONVERGED == 3


def test_too_short_run_is_flagged_in_json_and_on_stderr_exit_3():
    status, out, err = invoke(*SHORT, "--json")
    assert status == 3, err
    assert "Traceback" not in err and "kinmix: error" not in err
    payload = json.loads(out)  # the result is still printed, whole
    assert payload["converged"] is False
    assert payload["warnings"] and all(isinstance(w, str) and w for w in payload["warnings"])
    assert any("production too short" in w for w in payload["warnings"])
    # one stderr line per reason, the same text as in the JSON
    assert warning_lines(err) == payload["warnings"]
    # the designed a* (three by default), 4 replicas each
    assert len(payload["warmup"]) == len(payload["shear_rates"]) == 3 and all(len(w) == 4 for w in payload["warmup"])
    assert payload["eta"] is not None and payload["eta_err"] is not None


def test_too_short_run_table_says_not_converged():
    status, out, err = invoke(*SHORT)
    assert status == 3, err
    assert warning_lines(err)
    assert "NOT CONVERGED" in out.splitlines()[-1]
    assert out.splitlines()[2].split()[0] == "quantity"  # the table itself is still there


def test_converged_run_exits_0_with_no_warnings():
    status, out, err = invoke(*LONG, "--json")
    assert status == 0, err
    assert err == ""
    payload = json.loads(out)
    assert payload["converged"] is True and payload["warnings"] == []
    # a binary's species too: T_i/T and the kinetic parts eta_k_i*, each with its error
    for name in ("temperatures", "eta_k_species"):
        assert len(payload[name]) == len(payload[name + "_err"]) == 2 and all(e > 0 for e in payload[name + "_err"])
    assert abs(sum(payload["eta_k_species"]) - payload["eta_k"]) < 1e-9 * payload["eta_k"]
    assert [payload[f"eta_k_{i}"] for i in (1, 2)] == payload["eta_k_species"]
    status, out, err = invoke(*LONG)
    assert status == 0 and err == "" and "NOT CONVERGED" not in out
    lines = out.splitlines()
    header = next(k for k, line in enumerate(lines) if line.split()[:1] == ["species"])
    assert lines[header].split() == ["species", "T_i/T", "+-", "eta_k_i*", "+-"]
    assert [line.split()[0] for line in lines[header + 1 :]] == ["1", "2"]
    assert all("-" not in line.split()[1:] for line in lines[header + 1 :])


def test_process_exit_status_is_3():
    proc = subprocess.run(
        [sys.executable, "-m", "kinmix.cli", *SHORT, "--json"], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr
    assert warning_lines(proc.stderr) == json.loads(proc.stdout)["warnings"]


import pytest  # noqa: E402


@pytest.mark.parametrize(
    "sizes, field, words",
    [
        (["--particles", "1e99"], "particles", "[200, 5000000]"),
        (["--replicas", "5000"], "replicas", "[1, 1000]"),
        # 2 shear rates x 1000 replicas x 4e6 particles x 3 x 8 bytes = 192 GB
        (["--particles", "4000000", "--replicas", "1000"], "particles", "fits in memory"),
    ],
)
def test_a_run_too_big_is_refused_before_anything_is_allocated(sizes, field, words):
    import time

    t = time.perf_counter()
    status, out, err = invoke("simulate", *LIGHT, *sizes, "--quiet")
    assert time.perf_counter() - t < 5.0
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"kinmix: error: {field}: ") and words in err, err


@pytest.mark.parametrize(
    "extra, flag",
    [
        (["--target-error", "2"], "target-error:"),
        (["--target-error", "nan"], "target-error:"),
        (["--max-time", "5"], "max-time:"),  # without a target
        (["--target-error", "0.01", "--quantity", "pressure_k"], "quantity:"),
        (["--target-error", "0.01", "--protocol", "transient"], "target-error:"),
    ],
)
def test_bad_target_settings_are_one_line_exit_2(extra, flag):
    status, out, err = invoke("simulate", *LIGHT, "--particles", "1000", *extra, "--quiet")
    assert status == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kinmix: error: " + flag) and "Traceback" not in err


def test_target_error_is_reported_and_an_unmet_target_exits_3():
    status, out, err = invoke(
        "simulate", *LIGHT, "--particles", "1000", "--workers", "1", "--target-error", "0.05", "--json", "--quiet"
    )
    assert status == 0, err
    payload = json.loads(out)
    assert payload["target"]["met"] and payload["target"]["relative_error"] <= 0.05
    assert abs(payload["eta_err"] / payload["eta"]) <= 0.05
    status, out, err = invoke(
        "simulate",
        *LIGHT,
        "--particles",
        "1000",
        "--workers",
        "1",
        "--target-error",
        "0.001",
        "--max-time",
        "1",
        "--json",
        "--quiet",
    )
    assert status == EXIT_UNCONVERGED
    payload = json.loads(out)
    assert not payload["target"]["met"] and payload["target"]["stopped"] == "time limit"
    assert any(w.startswith("target error not met") for w in warning_lines(err))
