"""Error against run time: the study, its analysis and the ``convergence`` command."""

import csv
import json
import math

import pytest

from kinmix.analysis.convergence import (
    BENCHMARK,
    COLUMNS,
    OUTPUT_FILES,
    POINTS,
    STUDY_PROTOCOLS,
    convergence_study,
    point_mixture,
)
from kinmix.analysis.fits import analyse
from kinmix.errors import ParameterError
from kinmix.limits import DEFAULT_SAMPLE_EVERY
from kinmix.outputs import write_output
from support import invoke

REQUIRED = (
    "protocol",
    "collisions_per_particle",
    "particles",
    "replicas",
    "wall_time_s",
    "eta",
    "eta_err",
    "eta_c",
    "eta_c_err",
    "gdh_eta",
    "gdh_eta_c",
    "abs_dev_eta",
)


@pytest.fixture(scope="module")
def doubling_rows():
    """Both protocols at 10 ... 160 collisions per particle (the budget never binds), fixed seed.

    With 4 replicas the standard error is itself uncertain by ~40%, so the test compares
    lengths 16x apart (1/sqrt(16) = 1/4 expected), not neighbours.
    """
    mix = point_mixture("benchmark")
    return convergence_study(mix, budget_s=1e6, particles=1000, replicas=4, start_collisions=10, seed=2, max_lengths=5)


def test_rows_have_the_table_columns(doubling_rows):
    assert [r["protocol"] for r in doubling_rows] == list(STUDY_PROTOCOLS) * 5
    for r in doubling_rows:
        assert set(COLUMNS) <= set(r)
        assert r["particles"] == 1000 and r["replicas"] == 4 and r["wall_time_s"] > 0
        assert r["abs_dev_eta"] == pytest.approx(abs(r["eta"] - r["gdh_eta"]))
        assert r["sample_every"] == DEFAULT_SAMPLE_EVERY  # no cap on the samples: the cost is linear in them
        assert isinstance(r["converged"], bool) and r["converged"] == (r["warnings"] == [])
    # the shortest steady run is far too short for a trustworthy error: it stays in the study, flagged
    assert doubling_rows[0]["converged"] is False and doubling_rows[0]["warnings"]


def test_standard_error_decreases_with_run_length(doubling_rows):
    for protocol in STUDY_PROTOCOLS:
        runs = [r for r in doubling_rows if r["protocol"] == protocol]
        assert [r["collisions_per_particle"] for r in runs] == [10, 20, 40, 80, 160]
        for q in ("eta", "eta_c"):
            assert runs[-1][q + "_err"] < runs[0][q + "_err"], (protocol, q)


def test_same_seed_same_rows():
    mix = point_mixture("benchmark")
    a = convergence_study(mix, budget_s=1e6, particles=400, replicas=2, start_collisions=4, seed=9, max_lengths=2)
    b = convergence_study(mix, budget_s=1e6, particles=400, replicas=2, start_collisions=4, seed=9, max_lengths=2)
    strip = [{k: v for k, v in r.items() if k not in ("wall_time_s", "cpu_time_s")} for r in a]
    assert strip == [{k: v for k, v in r.items() if k not in ("wall_time_s", "cpu_time_s")} for r in b]


def test_budget_stops_the_doubling():
    mix = point_mixture("fig1")
    rows = convergence_study(mix, budget_s=1e-9, particles=400, replicas=2, start_collisions=4, seed=1)
    assert [(r["protocol"], r["collisions_per_particle"]) for r in rows] == [(p, 4.0) for p in STUDY_PROTOCOLS]


def _synthetic(c_steady, c_transient, eta=2.0, gdh=2.2, c_legacy=None):
    rows = []
    pairs = (("steady", c_steady), ("transient", c_transient)) + ((("steady-0.1", c_legacy),) if c_legacy else ())
    for p, c in pairs:
        for k in range(6):
            t = 0.1 * 2**k
            err = c / math.sqrt(t)
            rows.append(
                {
                    "protocol": p,
                    "collisions_per_particle": 10.0 * 2**k,
                    "wall_time_s": t,
                    "cpu_time_s": t,
                    "eta": eta,
                    "eta_err": err,
                    "eta_c": eta / 4,
                    "eta_c_err": err / 4,
                    "gdh_eta": gdh,
                    "gdh_eta_c": gdh / 4,
                }
            )
    return rows


def test_analysis_on_exact_power_laws():
    a = analyse(_synthetic(0.2, 0.1), targets=(0.1, 0.01))
    ref = a["reference"]["eta"]
    assert ref["value"] == pytest.approx(2.0) and ref["deviation"] == pytest.approx(0.2)
    steady, transient = a["protocols"]["steady"]["eta"], a["protocols"]["transient"]["eta"]
    assert steady["prefactor"] == pytest.approx(0.2) and steady["slope"] == pytest.approx(-0.5)
    # err = c/sqrt(t) falls below 0.2 at t = (c/0.2)^2
    assert steady["crossing_time_s"] == pytest.approx(1.0)
    assert steady["crossing_time_fit_s"] == pytest.approx(1.0)
    assert transient["crossing_time_s"] == pytest.approx(0.25)
    assert a["comparison"]["eta"]["time_ratio_steady_over_transient"] == pytest.approx(4.0)
    assert a["comparison"]["eta"]["efficiency_ratio_steady_over_transient"] == pytest.approx(4.0)
    # a standard error of 10% of GDH (0.22): t = (c/0.22)^2, measured by interpolation between runs
    assert steady["time_to_target_s"]["0.1"] == pytest.approx((0.2 / 0.22) ** 2)
    assert a["comparison"]["eta"]["target_time_ratio_steady_over_transient"]["0.1"] == pytest.approx(4.0)
    assert steady["time_to_target_s"]["0.01"] is None  # not reached by the longest run
    assert "comparison_legacy" not in a


def test_analysis_compares_the_design_with_the_estimator_of_0_1():
    a = analyse(_synthetic(0.1, 0.2, c_legacy=0.3), targets=(0.1,))
    legacy = a["comparison_legacy"]["eta"]
    assert legacy["time_ratio_legacy_over_steady"] == pytest.approx(9.0)
    assert legacy["efficiency_ratio_legacy_over_steady"] == pytest.approx(9.0)
    assert legacy["target_time_ratio_legacy_over_steady"]["0.1"] == pytest.approx(9.0)


def test_command_writes_table_and_plot_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "conv"
    args = [
        "convergence",
        "--budget",
        "0.3",
        "--particles",
        "400",
        "--replicas",
        "3",
        "--start",
        "5",
        "--out",
        out,
        "--quiet",
    ]
    status, stdout, stderr = invoke(*args)
    assert status == 0, stderr  # unconverged short runs are the point of the study: still exit 0
    assert stderr == ""  # --quiet: no progress lines
    assert "steady" in stdout and "transient" in stdout
    with open(out / "convergence.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[: len(REQUIRED)] == list(REQUIRED)
    assert {r["protocol"] for r in rows} == set(STUDY_PROTOCOLS)
    assert {r["converged"] for r in rows} <= {"true", "false"}
    assert rows[0]["protocol"] == "steady" and rows[0]["converged"] == "false"  # 5 collisions per particle
    assert "not converged: " in stdout
    assert (out / "convergence.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "convergence.pdf").read_bytes()[:4] == b"%PDF"
    summary = json.loads((out / "convergence.json").read_text())
    assert summary["mixture"]["mass_ratio"] == BENCHMARK["mass_ratio"]
    assert set(summary["analysis"]["protocols"]) == set(STUDY_PROTOCOLS)
    runs = summary["runs"]
    assert [r["converged"] for r in runs] == [r["converged"] == "true" for r in rows]
    assert all(bool(r["warnings"]) == (not r["converged"]) for r in runs)
    before = {n: (out / n).read_bytes() for n in OUTPUT_FILES}
    status, stdout, stderr = invoke(*args)
    assert status == 2 and stdout == "" and "--force" in stderr and len(stderr.splitlines()) == 1
    assert {n: (out / n).read_bytes() for n in OUTPUT_FILES} == before


def test_points_and_overrides():
    assert set(POINTS) == {"benchmark", "fig1", "fig2", "fig3", "fig4", "fig5"}
    mix = point_mixture("fig1", phi=0.05)
    assert float(mix.mass_ratio) == 4.0 and float(mix.diameter_ratio) == 2.0 and float(mix.phi) == 0.05
    with pytest.raises(ParameterError):
        point_mixture("fig9")
    status, stdout, stderr = invoke("convergence", "fig9", "--budget", "1")
    assert status == 2 and stderr.startswith("kinmix: error: point:")
    status, _, stderr = invoke("convergence", "--budget", "-1")
    assert status == 2 and "budget" in stderr
    status, _, stderr = invoke("convergence", "--x1", "2")
    assert status == 2 and stderr.startswith("kinmix: error: x1:")


def test_write_output_never_overwrites_without_force(tmp_path):
    path = tmp_path / "a.csv"
    write_output(path, "one\n")
    with pytest.raises(ParameterError):
        write_output(path, "two\n")
    assert path.read_text() == "one\n"
    write_output(path, "two\n", force=True)
    assert path.read_text() == "two\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]


def test_growing_replicas_stops_at_the_largest_run_allowed():
    """Doubling the replicas ends the study before a run of more than MAX_REPLICAS (it was refused mid-study)."""
    from kinmix.limits import MAX_REPLICAS

    rows = convergence_study(
        point_mixture("benchmark"),
        budget_s=1e6,
        protocols=("transient",),
        particles=250,
        replicas=300,
        start_collisions=2,
        grow="replicas",
        max_lengths=4,
    )
    assert [r["replicas"] for r in rows] == [300, 600]
    assert 2 * rows[-1]["replicas"] > MAX_REPLICAS
