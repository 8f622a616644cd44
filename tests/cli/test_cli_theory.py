"""The ``kinmix`` command line: ``theory``, ``plugins``, exit codes, errors and warnings."""

import io
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import kinmix
from kinmix import Mixture, evaluate
from kinmix.cli import COMMANDS, load_command
from kinmix.commands import _common
from kinmix.errors import PhysicsWarning
from support import invoke

BASE = ["theory", "--x1", "0.5", "--mass-ratio", "4", "--diameter-ratio", "2", "--phi", "0.1"]
VALUES = {"--x1": "0.5", "--mass-ratio": "4", "--diameter-ratio": "2", "--phi": "0.1", "--alpha": "0.8"}


def theory_args(**overrides):
    """``theory`` arguments with options replaced (``mass_ratio="0"``) or dropped (``alpha=None``)."""
    values = dict(VALUES)
    for key, value in overrides.items():
        flag = "--" + key.replace("_", "-")
        if value is None:
            values.pop(flag, None)
        else:
            values[flag] = value
    args = ["theory"]
    for flag, value in values.items():
        args.append(f"{flag}={value}")
    return args


def assert_one_error_line(status, out, err, expected_status=2, mentions=()):
    assert status == expected_status, err
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("kinmix: error: "), err
    assert "Traceback" not in err
    for word in mentions:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def run_python(code_or_args, env=None, **kwargs):
    args = [sys.executable] + (["-c", code_or_args] if isinstance(code_or_args, str) else list(code_or_args))
    return subprocess.run(args, capture_output=True, text=True, env=env, timeout=120, **kwargs)


# ------------------------------------------------------------------- results
def test_json_equals_evaluate_d3():
    status, out, err = invoke(*BASE, "--alpha", "0.8", "--json")
    assert status == 0, err
    payload = json.loads(out)
    assert set(payload) == {"mixture", "thermostat", "chi", "results"}
    mixture = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    species = [{"x": 0.5, "m": 4.0, "sigma": 2.0}, {"x": 0.5, "m": 1.0, "sigma": 1.0}]
    assert payload["mixture"] == {**mixture.as_dict(), "species": species, "alpha": [[0.8, 0.8], [0.8, 0.8]]}
    assert payload["chi"] == "grundke-henderson"
    assert payload["thermostat"] == "gaussian"
    expected = [r.as_dict() for r in evaluate(mixture, theories=["gdh", "sm", "maxwellian", "sonine"])]
    # each theory's declared parameters, as used
    assert [row["parameters"] for row in payload["results"]] == [{}, {}, {}, {"order": 5, "zeroth_order": 0}]
    assert payload["results"] == expected
    for row in payload["results"]:
        assert set(row) == {
            "theory",
            "eta",
            "eta_k",
            "eta_c",
            "eta_k_species",
            "temperatures",
            "temperature_ratio",
            "zeta",
            "parameters",
        }
        assert len(row["eta_k_species"]) == len(row["temperatures"]) == 2


def test_json_defaults_d2_use_disk_models():
    status, out, err = invoke(*BASE, "--alpha", "0.9", "--dim", "2", "--json")
    assert status == 0, err
    payload = json.loads(out)
    assert payload["chi"] == "jenkins-mancini"
    assert [r["theory"] for r in payload["results"]] == ["gdh", "maxwellian", "sonine"]
    assert [r["parameters"] for r in payload["results"]] == [{}, {}, {"order": 5, "zeroth_order": 0}]
    mixture = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.9, dim=2)
    assert payload["results"] == [r.as_dict() for r in evaluate(mixture, theories=["gdh", "maxwellian", "sonine"])]


def test_individual_restitution_coefficients_override_alpha():
    status, out, err = invoke(*BASE, "--alpha", "0.8", "--alpha22", "0.7", "--theory", "gdh", "--json")
    assert status == 0, err
    payload = json.loads(out)
    alphas = (payload["mixture"]["alpha11"], payload["mixture"]["alpha22"], payload["mixture"]["alpha12"])
    assert alphas == (0.8, 0.7, 0.8)
    mixture = Mixture.from_ratios(
        x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha11=0.8, alpha22=0.7, alpha12=0.8
    )
    assert payload["results"] == [evaluate(mixture)[0].as_dict()]


def test_three_individual_coefficients_without_alpha():
    status, out, err = invoke(*BASE, "--alpha11", "0.9", "--alpha22", "0.8", "--alpha12", "0.7", "--json")
    assert status == 0, err
    assert json.loads(out)["mixture"]["alpha12"] == 0.7


def test_theory_chi_thermostat_options():
    status, out, err = invoke(
        *BASE,
        "--alpha",
        "0.8",
        "--theory",
        "maxwellian",
        "--theory",
        "gdh",
        "--theory",
        "gdh",
        "--thermostat",
        "free-cooling",
        "--chi",
        "grundke-henderson",
        "--json",
    )
    assert status == 0, err
    payload = json.loads(out)
    assert [r["theory"] for r in payload["results"]] == ["maxwellian", "gdh"]
    assert payload["thermostat"] == "free-cooling"
    mixture = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    expected = evaluate(mixture, theories=["maxwellian", "gdh"], thermostat="free-cooling")
    assert payload["results"] == [r.as_dict() for r in expected]
    gaussian = evaluate(mixture)[0]
    assert payload["results"][1]["eta_k"] != pytest.approx(float(gaussian.eta_k))


def test_table_names_each_theory():
    status, out, err = invoke(*BASE, "--alpha", "0.8")
    assert status == 0, err
    assert err == ""
    lines = out.splitlines()
    assert lines[0].startswith("mixture: d=3 x1=0.5 m1/m2=4 sigma1/sigma2=2 phi=0.1")
    assert "chi=grundke-henderson" in lines[0] and "thermostat=gaussian" in lines[0]
    assert lines[1].split() == ["theory", "eta*", "eta_k*", "eta_c*", "T1/T2", "zeta*"]
    assert [line.split()[0] for line in lines[2:]] == ["gdh", "sm", "maxwellian", "sonine"]
    gdh = evaluate(Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8))[0]
    assert float(lines[2].split()[1]) == pytest.approx(float(gdh.eta), rel=1e-5)


def test_plugins_lists_the_catalogue():
    status, out, err = invoke("plugins", "--json")
    assert status == 0, err
    found = {(p["kind"], p["name"]): p for p in json.loads(out)["plugins"]}
    for key in [
        ("theory", "gdh"),
        ("theory", "sm"),
        ("theory", "maxwellian"),
        ("chi", "grundke-henderson"),
        ("chi", "jenkins-mancini"),
        ("thermostat", "gaussian"),
        ("thermostat", "free-cooling"),
    ]:
        assert key in found
        assert set(found[key]) == {"kind", "name", "dims", "description", "reference"}
        assert found[key]["description"] and found[key]["reference"]
    assert found[("theory", "sm")]["dims"] == [3]
    status, table, err = invoke("plugins")
    assert status == 0, err
    for kind, name in found:
        assert any(line.split()[:2] == [kind, name] for line in table.splitlines())
    assert found[("theory", "gdh")]["reference"] in table


def test_version_and_help():
    status, out, _ = invoke("--version")
    assert status == 0 and out.strip() == f"kinmix {kinmix.__version__}"
    status, out, _ = invoke("--help")
    assert status == 0
    for name in COMMANDS:
        assert name in out
    status, out, _ = invoke("theory", "--help")
    assert status == 0 and "--mass-ratio" in out and "--thermostat" in out


# ---------------------------------------------------------------- bad input
BAD = [
    (dict(phi="0"), "phi"),
    (dict(phi="-0.1"), "phi"),
    (dict(phi="0.64"), "phi"),
    (dict(phi="0.7"), "phi"),
    (dict(phi="1.5"), "phi"),
    (dict(phi="abc"), "phi"),
    (dict(phi="nan"), "phi"),
    (dict(phi="inf"), "phi"),
    (dict(x1="0"), "x1"),
    (dict(x1="1"), "x1"),
    (dict(x1="-0.1"), "x1"),
    (dict(x1="1.5"), "x1"),
    (dict(x1="nan"), "x1"),
    (dict(alpha="0"), "alpha"),
    (dict(alpha="1.2"), "alpha"),
    (dict(alpha="-inf"), "alpha"),
    (dict(alpha22="1.2"), "alpha22"),
    (dict(alpha12="nan"), "alpha12"),
    (dict(mass_ratio="0"), "mass-ratio"),
    (dict(mass_ratio="-1"), "mass-ratio"),
    (dict(mass_ratio="inf"), "mass-ratio"),
    (dict(mass_ratio="nan"), "mass-ratio"),
    (dict(mass_ratio=""), "mass-ratio"),
    (dict(diameter_ratio="0"), "diameter-ratio"),
    (dict(diameter_ratio="1e400"), "diameter-ratio"),
    (dict(dim="4"), "dim"),
    (dict(dim="1"), "dim"),
    (dict(dim="2.5"), "dim"),
    (dict(dim="three"), "dim"),
    (dict(alpha=None), "alpha"),
    (dict(alpha=None, alpha11="0.9", alpha22="0.9"), "alpha"),
    (dict(phi=None), "--phi"),
    (dict(x1=None), "--x1"),
]


@pytest.mark.parametrize("overrides, field", BAD, ids=[",".join(f"{k}={v}" for k, v in o.items()) for o, _ in BAD])
def test_bad_input_is_one_line_exit_2(overrides, field):
    line = assert_one_error_line(*invoke(*theory_args(**overrides)), mentions=[field])
    assert line.startswith(f"kinmix: error: {field}") or field.startswith("--")


def test_error_uses_the_parameter_error_format():
    _, _, err = invoke(*theory_args(phi="abc"))
    assert err.strip() == "kinmix: error: phi: 'abc' is not allowed; must be a finite number"
    _, _, err = invoke(*theory_args(x1="1.5"))
    assert err.strip() == "kinmix: error: x1: 1.5 is not allowed; must be in (0, 1), at least 1e-12 from either end"


@pytest.mark.parametrize(
    "option, name, available",
    [
        ("--theory", "foo", ["gdh", "sm", "maxwellian"]),
        ("--chi", "carnahan", ["grundke-henderson", "jenkins-mancini"]),
        ("--thermostat", "nose-hoover", ["gaussian", "free-cooling"]),
    ],
)
def test_unknown_plugin_lists_available_names(option, name, available):
    line = assert_one_error_line(*invoke(*theory_args(), option, name), mentions=[option, repr(name)])
    for known in available:
        assert known in line


@pytest.mark.parametrize(
    "extra, mentions",
    [
        (["--dim", "2", "--theory", "sm"], ["dim", "sm"]),
        (["--dim", "2", "--chi", "grundke-henderson"], ["dim", "grundke-henderson"]),
        (["--dim", "3", "--chi", "jenkins-mancini"], ["dim", "jenkins-mancini"]),
    ],
)
def test_model_not_defined_in_this_dimension(extra, mentions):
    assert_one_error_line(*invoke(*theory_args(), *extra), mentions=mentions)


@pytest.mark.parametrize(
    "args",
    [
        [],
        ["simulate-everything"],
        ["theory", "--bogus"],
        ["theory", "--x1"],
        [
            "theory",
            "--x1",
            "0.5",
            "--mass-ratio",
            "4",
            "--diameter-ratio",
            "2",
            "--phi",
            "0.1",
            "--alpha",
            "0.8",
            "stray",
        ],
        ["plugins", "--json", "--x1", "0.5"],
    ],
)
def test_malformed_command_line_exit_2(args):
    assert_one_error_line(*invoke(*args))


def test_non_finite_result_is_exit_1():
    with pytest.raises(_common.CommandFailed, match="eta"):
        _common.require_finite("theory 'x'", {"theory": "x", "eta": float("nan")})
    with pytest.raises(_common.CommandFailed, match="eta_k_species"):
        _common.require_finite("theory 'x'", {"eta_k_species": [1.0, float("inf")]})
    _common.require_finite("theory 'x'", {"theory": "x", "eta": 1.0, "eta_k_species": [0.0, 2.0]})
    with pytest.raises(_common.CommandFailed):
        _common.emit_json({"eta": float("nan")}, stream=io.StringIO())


def test_keyboard_interrupt_is_exit_130(monkeypatch):
    module = load_command("plugins")

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(module, "run", interrupted)
    line = assert_one_error_line(*invoke("plugins"), expected_status=130)
    assert "interrupted" in line


def test_failed_run_is_exit_1_and_internal_errors_one_line(monkeypatch):
    module = load_command("plugins")

    def fails(args):
        raise _common.CommandFailed("the run went wrong")

    monkeypatch.setattr(module, "run", fails)
    assert assert_one_error_line(*invoke("plugins"), expected_status=1) == "kinmix: error: the run went wrong"

    def buggy(args):
        raise ZeroDivisionError("division by zero\nsecond line")

    monkeypatch.setattr(module, "run", buggy)
    monkeypatch.delenv("KINMIX_TRACEBACK", raising=False)
    line = assert_one_error_line(*invoke("plugins"), expected_status=1)
    assert "ZeroDivisionError" in line


# ------------------------------------------------------------------ warnings
def negative_eta_k_mixture():
    """A mixture where first-Sonine GDH gives eta_k < 0, found by scanning with kinmix.evaluate."""
    grid = np.meshgrid([0.01, 0.05, 0.1, 0.2], [0.1, 10.0], [0.5, 2.0], [0.2, 0.45], [0.05, 0.5, 0.95], indexing="ij")
    alpha, mass, diameter, phi, x1 = (g.ravel() for g in grid)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        eta_k = np.asarray(
            evaluate(Mixture.from_ratios(x1=x1, mass_ratio=mass, diameter_ratio=diameter, phi=phi, alpha=alpha))[
                0
            ].eta_k
        )
    bad = np.flatnonzero(eta_k < 0)
    if bad.size == 0:
        return None
    i = bad[0]
    return {"x1": x1[i], "mass_ratio": mass[i], "diameter_ratio": diameter[i], "phi": phi[i], "alpha": alpha[i]}


def test_physics_warning_is_one_line():
    found = negative_eta_k_mixture()
    if found is None:
        pytest.skip("no mixture with eta_k < 0 in the scanned range (the formatter is tested below)")
    args = theory_args(**{k: repr(float(v)) for k, v in found.items()}) + ["--theory", "gdh", "--json"]
    status, out, err = invoke(*args)
    assert status == 0, err
    assert json.loads(out)["results"][0]["eta_k"] < 0
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("kinmix: warning: ") and "negative" in lines[0]


def test_freezing_warning_is_one_line():
    status, out, err = invoke(*theory_args(phi="0.55"))
    assert status == 0
    assert "gdh" in out
    assert err.splitlines() == [err.strip()]
    assert err.startswith("kinmix: warning: phi above 0.494")


def test_warning_formatter_makes_one_line():
    stream = io.StringIO()
    _common.show_warning(PhysicsWarning("first line\n  second line"), PhysicsWarning, "x.py", 1, file=stream)
    assert stream.getvalue() == "kinmix: warning: first line second line\n"


def test_warning_filter_error_is_reported_not_raised():
    found = negative_eta_k_mixture()
    if found is None:
        pytest.skip("no mixture with eta_k < 0 in the scanned range")
    args = theory_args(**{k: repr(float(v)) for k, v in found.items()}) + ["--theory", "gdh"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", PhysicsWarning)
        line = assert_one_error_line(*invoke(*args), expected_status=1)
    assert "PhysicsWarning" in line


# ---------------------------------------------------------------- properties
finite_in = st.floats(allow_nan=False, allow_infinity=False)


@given(
    x1=st.floats(0.01, 0.99),
    mass=st.floats(0.05, 20.0),
    diameter=st.floats(0.2, 5.0),
    phi=st.floats(0.001, 0.45),
    alpha=st.floats(0.3, 1.0),
    dim=st.sampled_from([2, 3]),
)
def test_json_equals_evaluate_everywhere(x1, mass, diameter, phi, alpha, dim):
    args = [
        "theory",
        f"--x1={x1!r}",
        f"--mass-ratio={mass!r}",
        f"--diameter-ratio={diameter!r}",
        f"--phi={phi!r}",
        f"--alpha={alpha!r}",
        f"--dim={dim}",
        "--json",
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status, out, err = invoke(*args)
        mixture = Mixture.from_ratios(x1=x1, mass_ratio=mass, diameter_ratio=diameter, phi=phi, alpha=alpha, dim=dim)
        names = ["gdh", "sm", "maxwellian", "sonine"] if dim == 3 else ["gdh", "maxwellian", "sonine"]
        expected = [r.as_dict() for r in evaluate(mixture, theories=names)]
    assert status == 0, err
    assert json.loads(out)["results"] == expected


@given(
    text=st.text(max_size=12) | st.sampled_from(["nan", "-nan", "inf", "-inf", "Infinity", "1e999", "0x10"]),
    field=st.sampled_from(["x1", "mass-ratio", "diameter-ratio", "phi", "alpha", "alpha12", "dim"]),
)
def test_any_string_gives_result_or_one_line_error(text, field):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status, out, err = invoke(*theory_args(**{field.replace("-", "_"): text}), "--json")
    assert "Traceback" not in err
    if status == 0:
        payload = json.loads(out)
        assert payload["results"]
    else:
        assert_one_error_line(status, out, err, expected_status=status)
        assert status in (1, 2)


# ------------------------------------------------------------- command table
def test_every_command_module_has_the_protocol():
    for name in COMMANDS:
        module = load_command(name)
        assert module.NAME == name
        assert isinstance(module.HELP, str) and module.HELP and "\n" not in module.HELP
        assert callable(module.add_arguments) and callable(module.run)


# ---------------------------------------------------------------- end to end
def test_theory_does_not_import_heavy_modules():
    code = (
        "import sys; from kinmix.cli import main; "
        f"status = main({BASE + ['--alpha', '0.8']!r}); assert status == 0, status; "
        "import kinmix.cli as c; [c.load_command(n) for n in c.COMMANDS]; "
        "heavy = [m for m in ('numba', 'scipy', 'matplotlib') if m in sys.modules]; "
        "assert not heavy, heavy"
    )
    proc = run_python(code)
    assert proc.returncode == 0, proc.stderr
    assert "gdh" in proc.stdout


def test_module_entry_point_json():
    proc = run_python(["-m", "kinmix.cli", *BASE, "--alpha", "0.8", "--json"])
    assert proc.returncode == 0, proc.stderr
    payload = json.loads(proc.stdout)
    mixture = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8)
    assert payload["results"][0] == evaluate(mixture)[0].as_dict()


@pytest.mark.parametrize(
    "args, status",
    [
        ([*BASE, "--alpha", "abc"], 2),
        ([*BASE, "--alpha", "0.8", "--dim", "2", "--theory", "sm"], 2),
        ([], 2),
    ],
)
def test_module_entry_point_errors(args, status):
    proc = run_python(["-m", "kinmix.cli", *args])
    assert proc.returncode == status
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.splitlines()) == 1 and proc.stderr.startswith("kinmix: error: ")


def test_console_script():
    script = Path(sys.executable).with_name("kinmix")
    if not script.exists():
        pytest.skip("no kinmix console script next to this interpreter")
    proc = subprocess.run([str(script), *BASE, "--alpha", "0.8"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "maxwellian" in proc.stdout
    proc = subprocess.run([str(script), "--version"], capture_output=True, text=True, timeout=120)
    assert proc.stdout.strip() == f"kinmix {kinmix.__version__}"
    proc = subprocess.run(
        [str(script), *BASE, "--alpha", "0"], capture_output=True, text=True, timeout=120, env={**os.environ}
    )
    assert proc.returncode == 2 and proc.stderr.startswith("kinmix: error: alpha")


def test_a_failed_temperature_solve_is_a_kinmix_error_not_an_internal_one(monkeypatch):
    from kinmix.errors import ConvergenceError, KinmixError
    from kinmix.theory import evaluation

    def unsolved(*args, **kwargs):
        raise ConvergenceError("the temperature solve did not converge at {count} mixture(s)", 1)

    assert issubclass(ConvergenceError, KinmixError) and issubclass(ConvergenceError, ArithmeticError)
    monkeypatch.setattr(evaluation, "homogeneous_state", unsolved)
    status, out, err = invoke(*theory_args())
    assert status == _common.EXIT_FAILED and out == ""
    assert err.startswith("kinmix: error: ") and err.count("\n") == 1 and "internal error" not in err
    assert err.rstrip().endswith("the temperature solve did not converge at 1 mixture(s)")
