"""``--species``, ``--alpha`` and ``--alpha-pair``: mixtures of s species on the command line."""

import json
import warnings

import numpy as np
import pytest

from kinmix import Mixture, evaluate
from support import invoke

TERNARY = [(0.5, 1.0, 1.0), (0.3, 2.0, 1.5), (0.2, 8.0, 2.0)]
THEORIES = ["gdh", "sm", "maxwellian", "sonine"]
PER_SPECIES = ("eta_k_species", "temperatures")


def species_args(species):
    args = []
    for x, m, sigma in species:
        args += ["--species", f"x={x!r},m={m!r},sigma={sigma!r}"]
    return args


def run_json(*args):
    status, out, err = invoke("theory", *args, "--json")
    assert status == 0, err
    return json.loads(out)


def assert_close(row, result, keys=("eta", "eta_k", "eta_c", "zeta")):
    for key in keys:
        assert row[key] == pytest.approx(float(getattr(result, key)), rel=1e-12, abs=1e-300), key
    for key in PER_SPECIES:
        want = np.asarray(getattr(result, key), dtype=float)
        np.testing.assert_allclose(row[key], want, rtol=1e-12, atol=1e-300, err_msg=key)


def assert_one_error_line(status, out, err, mentions=()):
    assert status == 2, err
    assert out == "" and "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("kinmix: error: "), err
    for word in mentions:
        assert word in lines[0], (word, lines[0])
    return lines[0]


# ------------------------------------------------------------------- results
def test_a_ternary_equals_the_library():
    payload = run_json(*species_args(TERNARY), "--phi", "0.2", "--alpha", "0.9")
    mixture = Mixture.from_species(TERNARY, phi=0.2, alpha=0.9)
    expected = evaluate(mixture, theories=THEORIES)
    assert [r["theory"] for r in payload["results"]] == THEORIES
    for row, result in zip(payload["results"], expected):
        assert set(row) == {"theory", "eta", "eta_k", "eta_c", "eta_k_species", "temperatures", "zeta", "parameters"}
        assert len(row["eta_k_species"]) == len(row["temperatures"]) == 3
        assert_close(row, result)
    assert payload["mixture"]["species"] == [{"x": x, "m": m, "sigma": s} for x, m, s in TERNARY]
    assert payload["mixture"]["alpha"] == [[0.9] * 3] * 3


@pytest.mark.parametrize("dim", [2, 3])
def test_a_binary_as_two_species_equals_the_ratios(dim):
    ratios = ["--x1", "0.3", "--mass-ratio", "4", "--diameter-ratio", "2"]
    common = ["--phi", "0.15", "--alpha", "0.8", "--dim", str(dim)]
    by_ratios = run_json(*ratios, *common)
    by_species = run_json(*species_args([(0.3, 4.0, 2.0), (0.7, 1.0, 1.0)]), *common)
    assert by_species["mixture"]["species"] == by_ratios["mixture"]["species"]
    assert by_species["mixture"]["alpha"] == by_ratios["mixture"]["alpha"]
    for a, b in zip(by_species["results"], by_ratios["results"]):
        assert set(a) == set(b) and "temperature_ratio" in a
        for key in ("eta", "eta_k", "eta_c", "zeta", "temperature_ratio"):
            assert a[key] == pytest.approx(b[key], rel=1e-12), key
        for key in PER_SPECIES:
            np.testing.assert_allclose(a[key], b[key], rtol=1e-12, err_msg=key)


def test_alpha_pair_overrides_the_common_value_symmetrically():
    payload = run_json(
        *species_args(TERNARY), "--phi", "0.2", "--alpha", "0.9", "--alpha-pair", "3,1=0.7", "--alpha-pair", "2,2=0.8"
    )
    matrix = [[0.9, 0.9, 0.7], [0.9, 0.8, 0.9], [0.7, 0.9, 0.9]]
    assert payload["mixture"]["alpha"] == matrix
    expected = evaluate(Mixture.from_species(TERNARY, phi=0.2, alpha=matrix), theories=THEORIES)
    for row, result in zip(payload["results"], expected):
        assert_close(row, result)
    uniform = evaluate(Mixture.from_species(TERNARY, phi=0.2, alpha=0.9), theories=["gdh"])[0]
    assert payload["results"][0]["eta"] != pytest.approx(float(uniform.eta), rel=1e-6)


def test_every_pair_given_needs_no_common_alpha():
    pairs = ["1,1=0.7", "1,2=0.8", "2,2=0.9"]
    binary = [(0.4, 1.0, 1.0), (0.6, 3.0, 1.2)]
    payload = run_json(*species_args(binary), "--phi", "0.1", *[a for p in pairs for a in ("--alpha-pair", p)])
    assert payload["mixture"]["alpha"] == [[0.7, 0.8], [0.8, 0.9]]
    (gdh,) = evaluate(Mixture.from_species(binary, phi=0.1, alpha=[[0.7, 0.8], [0.8, 0.9]]), theories=["gdh"])
    assert_close(payload["results"][0], gdh)


# ---------------------------------------------------------------- bad input
GOOD = species_args(TERNARY)
BAD = [
    ([*GOOD, "--x1", "0.5", "--alpha", "0.9"], ["--species", "--x1"]),
    ([*GOOD, "--alpha11", "0.5", "--alpha", "0.9"], ["--species", "--alpha11"]),
    ([*GOOD[:2], "--alpha", "0.9"], ["species:", "at least twice"]),
    ([*GOOD[:4], "--species", "x=abc,m=1,sigma=1", "--alpha", "0.9"], ["species: 'x=abc'", "finite number"]),
    ([*GOOD[:4], "--species", "x=0.2,m=1", "--alpha", "0.9"], ["species: 'x=0.2,m=1'", "x=X,m=M,sigma=S"]),
    ([*GOOD[:4], "--species", "x=0.2,m=1,sigma=1,x=0.2", "--alpha", "0.9"], ["species:"]),
    ([*GOOD[:4], "--species", "x=0.2,m=-1,sigma=1", "--alpha", "0.9"], ["species:", "m of species 3"]),
    ([*GOOD[:4], "--species", "x=0.3,m=1,sigma=1", "--alpha", "0.9"], ["species:", "summing to 1"]),
    ([*GOOD, "--alpha", "0.9", "--alpha-pair", "1,4=0.5"], ["alpha-pair: '1,4=0.5'", "1..3"]),
    ([*GOOD, "--alpha", "0.9", "--alpha-pair", "0,1=0.5"], ["alpha-pair: '0,1=0.5'"]),
    ([*GOOD, "--alpha", "0.9", "--alpha-pair", "1,2=1.5"], ["alpha-pair: '1,2=1.5'", "(0, 1]"]),
    ([*GOOD, "--alpha", "0.9", "--alpha-pair", "1,2=0.5", "--alpha-pair", "2,1=0.6"], ["alpha-pair:", "once"]),
    ([*GOOD, "--alpha-pair", "1,2=0.5"], ["alpha:", "missing"]),
    (["--x1", "0.5", "--mass-ratio", "2", "--diameter-ratio", "1", "--alpha-pair", "1,2=0.5"], ["--alpha-pair"]),
]


@pytest.mark.parametrize("args, mentions", BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_species_input_is_one_line_exit_2(args, mentions):
    assert_one_error_line(*invoke("theory", *args, "--phi", "0.2"), mentions=mentions)


def test_a_bad_record_names_the_option_and_the_entry():
    _, _, err = invoke("theory", *GOOD[:4], "--species", "x=abc,m=1,sigma=1", "--phi", "0.2", "--alpha", "0.9")
    assert err.strip() == "kinmix: error: species: 'x=abc' is not allowed; must be x=NUMBER with a finite number"


# --------------------------------------------------------------------- table
def test_the_table_of_ten_species_stays_narrow():
    sizes = np.linspace(1.0, 3.0, 10)
    species = [(0.1, float(s**3), float(s)) for s in sizes]
    pairs = ["--alpha-pair", "1,10=0.6", "--alpha-pair", "5,5=0.75"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status, out, err = invoke("theory", *species_args(species), "--phi", "0.2", "--alpha", "0.9", *pairs)
    assert status == 0, err
    lines = out.splitlines()
    assert max(len(line) for line in lines) <= 120, max(lines, key=len)
    assert lines[0].startswith("mixture: d=3 species=10 phi=0.2")
    assert lines[1].split() == ["theory", "eta*", "eta_k*", "eta_c*", "zeta*"]
    rows = {line.split()[0]: line.split() for line in lines if line and line.split()[0].isdigit()}
    assert sorted(rows, key=int) == [str(i) for i in range(1, 11)]
    alpha = np.full((10, 10), 0.9)
    alpha[0, 9] = alpha[9, 0] = 0.6
    alpha[4, 4] = 0.75
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        (gdh,) = evaluate(Mixture.from_species(species, phi=0.2, alpha=alpha), theories=["gdh"])
    assert float(rows["10"][4]) == pytest.approx(float(gdh.temperatures[9]), rel=1e-5)
    assert float(rows["10"][5]) == pytest.approx(float(gdh.eta_k_species[9]), rel=1e-5)
    assert "alpha_10j" in out


# ---------------------------------------------------------------- simulate
def test_simulate_a_ternary_is_refused_in_one_line_or_runs():
    """The ESMC refuses s > 2 species until it simulates them; then the run is tiny and must finish."""
    args = ["simulate", *GOOD, "--phi", "0.1", "--alpha", "0.9", "--particles", "600", "--replicas", "2"]
    args += ["--collisions-per-particle", "20", "--workers", "1", "--quiet", "--json"]
    status, out, err = invoke(*args)
    assert "Traceback" not in err
    if status == 2:
        line = assert_one_error_line(status, out, err)
        assert "species" in line or "mixture" in line, line
        return
    assert status in (0, 3), err  # a finished run (20 collisions per particle may be flagged unconverged)
    payload = json.loads(out)
    assert payload["mixture"]["species"] == [{"x": x, "m": m, "sigma": s} for x, m, s in TERNARY]
    assert payload["eta"] is not None


def test_convergence_takes_species_with_the_points_phi_alpha_and_dim(tmp_path):
    from kinmix.analysis.convergence import POINTS
    from kinmix.cli import build_parser
    from kinmix.commands import convergence

    args = build_parser().parse_args(["convergence", "fig1", *GOOD, "--alpha-pair", "1,2=0.6"])
    mixture = convergence.build_mixture(args)
    point = POINTS["fig1"]
    alpha = np.full((3, 3), point["alpha"])
    alpha[0, 1] = alpha[1, 0] = 0.6
    assert mixture.n_species == 3 and mixture.dim == point["dim"] and float(mixture.phi) == point["phi"]
    np.testing.assert_array_equal(mixture.alpha_ij, alpha)
    from kinmix.errors import ParameterError
    from kinmix.esmc import Simulator

    try:
        Simulator(mixture)
    except ParameterError:  # the ESMC of s > 2 species, not there yet: refused before any output
        out = tmp_path / "out"
        line = assert_one_error_line(*invoke("convergence", *GOOD, "--out", str(out), "--quiet"))
        assert "species" in line or "mixture" in line, line
        assert not out.exists()


def test_simulate_json_of_a_ternary_lists_each_species_with_its_error():
    """``temperatures`` and ``eta_k_species`` (lists of s) with their ``_err`` lists, and the theories' lists."""
    argv = ["simulate", "--phi", "0.1", "--alpha", "0.9", "--particles", "1500", "--replicas", "2"]
    argv += ["--collisions-per-particle", "60", "--theory", "gdh", "--json", "--seed", "3"]
    for spec in ("x=0.5,m=1,sigma=1", "x=0.3,m=2,sigma=1.3", "x=0.2,m=4,sigma=1.6"):
        argv += ["--species", spec]
    status, out, _ = invoke(*argv)
    assert status in (0, 3)  # 60 collisions per particle is short, and flagged so
    doc = json.loads(out)
    for name in ("temperatures", "eta_k_species"):
        assert len(doc[name]) == len(doc[name + "_err"]) == 3
        assert all(e > 0 for e in doc[name + "_err"])
    assert abs(sum(doc["eta_k_species"]) - doc["eta_k"]) < 1e-9 * abs(doc["eta_k"])
    assert abs(sum(x * t for x, t in zip((0.5, 0.3, 0.2), doc["temperatures"])) - 1) < 1e-9
    assert len(doc["theory"]["gdh"]["temperatures"]) == len(doc["theory"]["gdh"]["eta_k_species"]) == 3
