"""``kinmix reproduce`` and ``kinmix run``: outputs, overwrite policy, preflight, interrupt, restart.

The ESMC runs here are tiny (400 particles, a few tens of collisions per
particle); the statistics of the shipped figures are documented in
docs/figures/, not tested.
"""

import csv
import errno
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from kinmix import outputs, registry
from kinmix.cli import main

from . import _toml

FIGURES = ["fig1", "fig2", "fig3", "fig4", "fig5"]
REQUIRED = ["x1", "mass_ratio", "diameter_ratio", "phi", "alpha", "source", "quantity", "value", "err"]


def tiny_scene(tmp_path, name="tiny", **sections) -> Path:
    doc = {
        "name": name,
        "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1.5, "phi": 0.2, "alpha": [0.7]},
        "theory": {"names": ["gdh", "sm"]},
        "simulation": {
            "protocol": "steady",
            "particles": 400,
            "replicas": 2,
            "shear_rates": [0.1, 0.2],
            "collisions_per_particle": 30,
            "warmup": 5,
            "seed": 3,
        },
        "plot": {"quantity": "eta_c_ratio", "x": "alpha"},
    }
    doc.update(sections)
    path = tmp_path / f"{name}.toml"
    path.write_text(_toml.dumps(doc))
    return path


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def run_cli(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("kinmix: error: ") and "Traceback" not in err
    return lines[0]


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if any simulation is started."""
    import kinmix.sweep.run

    calls = []

    def refuse(*args, **kwargs):
        calls.append(args)
        raise AssertionError("the simulation was started")

    monkeypatch.setattr(kinmix.sweep.run, "run_sweep", refuse)
    return calls


# ----------------------------------------------------------- theory only
@pytest.mark.parametrize("figure", FIGURES)
def test_theory_only_run_of_each_figure_writes_every_output(figure, tmp_path, capsys):
    out = tmp_path / figure
    status, stdout, err = run_cli(capsys, "reproduce", figure, "--theory-only", "--out", out, "--quiet")
    assert status == 0, err
    for suffix in ("csv", "json", "png", "pdf"):
        assert (out / f"{figure}.{suffix}").stat().st_size > 0
    assert (out / f"{figure}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / f"{figure}.pdf").read_bytes()[:5] == b"%PDF-"
    rows = read_csv(out / f"{figure}.csv")
    assert rows and all(c in rows[0] for c in REQUIRED)
    for row in rows:
        assert math.isfinite(float(row["value"])) and row["err"] == ""
        assert row["source"] in ("gdh", "sm", "sonine")
        for c in ("x1", "mass_ratio", "diameter_ratio", "phi", "alpha"):
            assert math.isfinite(float(row[c]))
    if figure == "fig1":
        assert {"a0", "astar2"} <= set(rows[0])
        assert any(r["quantity"] == "eta_ratio" and float(r["value"]) == 1.0 for r in rows)
    else:
        quantity = {"fig2": "eta_c_ratio", "fig3": "eta_c_ratio", "fig4": "eta_c", "fig5": "eta"}[figure]
        assert sum(r["kind"] == "curve" and r["quantity"] == quantity for r in rows) >= 97
    meta = json.loads((out / f"{figure}.json").read_text())
    assert meta["scene"]["name"] == figure and meta["simulated"] is False and meta["quick"] is False
    assert meta["kinmix_version"] and meta["command_line"] and "total_wall_time_s" in meta
    assert not (out / ".store").exists()
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_theory_only_values_are_the_theory(tmp_path, capsys):
    from kinmix import Mixture, evaluate

    status, _, err = run_cli(capsys, "reproduce", "fig2", "--theory-only", "--out", tmp_path, "--quiet")
    assert status == 0, err
    rows = read_csv(tmp_path / "fig2.csv")
    row = next(
        r
        for r in rows
        if r["kind"] == "point"
        and r["source"] == "sm"
        and r["quantity"] == "eta_c_ratio"
        and float(r["mass_ratio"]) == 10
        and float(r["alpha"]) == 0.5
    )
    sm = [
        evaluate(Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=a), theories=["sm"])[0]
        for a in (0.5, 1.0)
    ]
    assert float(row["value"]) == pytest.approx(float(sm[0].eta_c / sm[1].eta_c), rel=1e-12)


def test_theory_only_path_never_imports_numba_and_figures_only_when_asked(tmp_path):
    scene = tiny_scene(tmp_path, outputs={"png": False, "pdf": False})
    code = f"""
import sys
from kinmix.cli import main
assert main(["run", {str(scene)!r}, "--theory-only", "--out", {str(tmp_path / 'a')!r}, "--quiet"]) == 0
heavy = [m for m in ("numba", "kinmix.esmc.simulator", "kinmix.esmc.kernel") if m in sys.modules]
assert not heavy, "simulator imported: " + ", ".join(heavy)
assert "matplotlib" not in sys.modules, "matplotlib imported without a figure"
assert main(["reproduce", "fig4", "--theory-only", "--out", {str(tmp_path / 'b')!r}, "--quiet"]) == 0
assert "numba" not in sys.modules, "numba imported by a theory-only reproduce"
print("ok")
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["tiny.csv", "tiny.json"]


def test_kinmix_run_of_a_theory_only_scene_never_imports_numba(tmp_path):
    """No [simulation], no [plot], a CSV alone; and the derived quantities' theory-only runs."""
    doc = {
        "name": "csv-only",
        "mixture": {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1.5, "phi": [0.1, 0.2], "alpha": [0.7, 0.9]},
        "outputs": {"csv": True, "json": False, "png": False, "pdf": False},
    }
    scene = tmp_path / "csv-only.toml"
    scene.write_text(_toml.dumps(doc))
    ratio = tiny_scene(tmp_path, name="ratio", outputs={"png": False, "pdf": False})
    code = f"""
import sys
from kinmix.cli import main
assert main(["run", {str(scene)!r}, "--out", {str(tmp_path / 'a')!r}, "--quiet"]) == 0
assert main(["run", {str(ratio)!r}, "--theory-only", "--out", {str(tmp_path / 'b')!r}, "--quiet"]) == 0
assert main(["reproduce", "fig1", "--theory-only", "--out", {str(tmp_path / 'c')!r}, "--quiet"]) == 0
heavy = [m for m in ("numba", "kinmix.esmc.simulator", "kinmix.esmc.kernel", "kinmix.sweep.run") if m in sys.modules]
assert not heavy, heavy
print("ok")
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["csv-only.csv"]
    rows = read_csv(tmp_path / "a" / "csv-only.csv")
    theories = registry.default_theories(3)  # a scene without [theory] names: every registered theory
    assert {r["source"] for r in rows} == set(theories)
    assert len(rows) == 4 * 5 * len(theories) and {r["quantity"] for r in rows} == {
        "eta",
        "eta_k",
        "eta_c",
        "temperature_ratio",
        "zeta",
    }


def test_default_out_directory_is_kinmix_out_name(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, _, err = run_cli(capsys, "reproduce", "fig5", "--theory-only", "--quiet")
    assert status == 0, err
    assert (tmp_path / "kinmix-out" / "fig5" / "fig5.csv").is_file()


# --------------------------------------------------------- overwriting
def test_existing_outputs_are_not_overwritten_without_force(tmp_path, capsys):
    args = ("reproduce", "fig4", "--theory-only", "--out", tmp_path, "--quiet")
    assert run_cli(capsys, *args)[0] == 0
    csv_path = tmp_path / "fig4.csv"
    csv_path.write_text("sentinel\n")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    status, out, err = run_cli(capsys, *args)
    assert status == 2 and out == ""
    line = one_error_line(err)
    assert str(csv_path) in line and "--force" in line
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before


def test_force_overwrites(tmp_path, capsys):
    args = ("reproduce", "fig4", "--theory-only", "--out", tmp_path, "--quiet")
    assert run_cli(capsys, *args)[0] == 0
    (tmp_path / "fig4.csv").write_text("sentinel\n")
    (tmp_path / "fig4.png").write_bytes(b"old")
    status, _, err = run_cli(capsys, *args, "--force")
    assert status == 0, err
    assert read_csv(tmp_path / "fig4.csv")[0]["source"] == "gdh"
    assert (tmp_path / "fig4.png").read_bytes()[:4] == b"\x89PNG"


# ----------------------------------------------------------- preflight
def test_output_under_a_regular_file_fails_before_simulating(tmp_path, capsys, no_simulation):
    scene = tiny_scene(tmp_path)
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a directory")
    status, out, err = run_cli(capsys, "run", scene, "--out", blocker / "sub", "--quiet")
    assert status == 2 and out == ""
    line = one_error_line(err)
    assert str(blocker / "sub") in line and "cannot create" in line
    assert no_simulation == []


def test_full_disk_fails_before_simulating(tmp_path, capsys, monkeypatch, no_simulation):
    scene = tiny_scene(tmp_path)

    def full(directory, size=outputs.PROBE_BYTES):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(outputs, "probe", full)
    status, _, err = run_cli(capsys, "run", scene, "--out", tmp_path / "out", "--quiet")
    assert status == 2
    line = one_error_line(err)
    assert "no space left" in line and str(tmp_path / "out") in line
    assert no_simulation == []
    assert not list((tmp_path / "out").glob("tiny.*"))


def test_too_little_free_space_fails_before_simulating(tmp_path, capsys, monkeypatch, no_simulation):
    scene = tiny_scene(tmp_path)
    monkeypatch.setattr(outputs, "free_bytes", lambda directory: 1024)
    status, _, err = run_cli(capsys, "run", scene, "--out", tmp_path / "out", "--quiet")
    assert status == 2 and "not enough free space" in one_error_line(err)
    assert no_simulation == []


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root ignores directory permissions")
def test_read_only_output_directory_fails_before_simulating(tmp_path, capsys, no_simulation):
    scene = tiny_scene(tmp_path)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        status, _, err = run_cli(capsys, "run", scene, "--out", locked, "--quiet")
    finally:
        locked.chmod(0o700)
    assert status == 2 and str(locked) in one_error_line(err)
    assert no_simulation == []


def test_bad_workers_and_scheduler_are_one_line_usage_errors(tmp_path, capsys, no_simulation):
    scene = tiny_scene(tmp_path)
    for option, value, field in (
        ("--workers", "0", "workers"),
        ("--workers", "two", "workers"),
        ("--scheduler", "localhost:8786", "scheduler"),
    ):
        status, _, err = run_cli(capsys, "run", scene, "--out", tmp_path / "o", option, value)
        assert status == 2 and one_error_line(err).startswith(f"kinmix: error: {field}: ")
    assert no_simulation == []


def test_unknown_figure_is_a_usage_error(capsys):
    status, _, err = run_cli(capsys, "reproduce", "fig9")
    assert status == 2 and "fig9" in one_error_line(err)


# ----------------------------------------------------------- interrupt
def test_interrupt_exits_130_and_says_the_store_is_kept(tmp_path, capsys, monkeypatch):
    import kinmix.sweep.run

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(kinmix.sweep.run, "run_sweep", interrupted)
    scene = tiny_scene(tmp_path)
    status, _, err = run_cli(capsys, "run", scene, "--out", tmp_path / "out", "--quiet")
    assert status == 130
    line = one_error_line(err)
    assert "interrupted" in line and str(tmp_path / "out" / ".store") in line and "again" in line
    assert not list((tmp_path / "out").glob("tiny.*"))


# --------------------------------------------------------- simulations
def test_quick_sized_esmc_run_end_to_end_and_restart(tmp_path, capsys, monkeypatch):
    pytest.importorskip("kinmix.sweep.run")
    import kinmix.sweep.run

    # 400 collisions per particle: long enough to pass the convergence checks (exit 0), about a second
    scene = tiny_scene(
        tmp_path,
        mixture={"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1.5, "phi": 0.2, "alpha": [0.7, 0.9]},
        simulation={
            "protocol": "steady",
            "particles": 400,
            "replicas": 2,
            "shear_rates": [0.1, 0.2],
            "collisions_per_particle": 1000,
            "warmup": 5,
            "seed": 3,
        },
        quick={"simulation": {"collisions_per_particle": 400}},
    )
    out = tmp_path / "out"
    status, stdout, err = run_cli(capsys, "run", scene, "--quick", "--out", out, "--workers", "1")
    assert status == 0, err
    assert err == ""
    assert "wrote" in stdout and "ESMC eta_c_ratio" in stdout
    rows = read_csv(out / "tiny.csv")
    esmc = [r for r in rows if r["source"] == "esmc"]
    ratios = [r for r in esmc if r["quantity"] == "eta_c_ratio"]
    assert len(ratios) == 2
    for r in esmc:
        assert math.isfinite(float(r["value"])) and math.isfinite(float(r["err"])) and float(r["err"]) >= 0
        assert r["converged"] == "true"
    assert all(r["converged"] == "" for r in rows if r["source"] != "esmc")
    meta = json.loads((out / "tiny.json").read_text())
    reference = next(p for p in meta["points"] if p["role"] == "reference")["estimates"]["eta_c"]
    for r in ratios:  # eta_c(alpha)/eta_c(1), independent errors added in quadrature
        grid = next(
            p for p in meta["points"] if p["role"] == "grid" and p["parameters"]["alpha11"] == float(r["alpha"])
        )["estimates"]["eta_c"]
        ratio = grid["value"] / reference["value"]
        assert float(r["value"]) == pytest.approx(ratio, rel=1e-12)
        assert float(r["err"]) == pytest.approx(
            abs(ratio) * math.hypot(grid["err"] / grid["value"], reference["err"] / reference["value"]), rel=1e-9
        )
    assert meta["quick"] is True and meta["simulated"] is True
    assert meta["scene"]["simulation"]["collisions_per_particle"] == 400
    assert meta["converged"] is True and meta["unconverged_points"] == []
    assert all(p["converged"] is True and p["warnings"] == [] for p in meta["points"])
    assert all(c["converged"] is True for c in meta["comparison"])
    roles = sorted(p["role"] for p in meta["points"])
    assert roles == ["grid", "grid", "reference"]
    assert len({p["seed"] for p in meta["points"]}) == 3
    for p in meta["points"]:
        assert p["collisions"] > 0 and p["wall_time_s"] > 0 and p["config"]["particles"] == 400
    assert meta["total_collisions"] == sum(p["collisions"] for p in meta["points"])
    assert (out / ".store").is_dir()

    # a rerun finds every point in the store: nothing is simulated again, results are identical
    def refuse(*args, **kwargs):
        raise AssertionError("a stored task was run again")

    monkeypatch.setattr(kinmix.sweep.run, "run_task", refuse)
    status, _, err = run_cli(capsys, "run", scene, "--quick", "--out", out, "--workers", "1", "--force", "--quiet")
    assert status == 0, err
    assert read_csv(out / "tiny.csv") == rows


def _figure_marks(scene_path, store):
    """(legend texts, face colours of the ESMC symbols) of the scene's figure, from the stored run."""
    from matplotlib.colors import to_rgba

    from kinmix.plot import figures
    from kinmix.scenes import scene as scenes
    from kinmix.scenes import study

    result = study.run(scenes.load(scene_path), store, workers=1)
    ax = figures.draw(result).axes[0]
    legend = ax.get_legend()
    texts = [t.get_text() for t in legend.get_texts()] if legend is not None else []
    faces = [
        to_rgba(line.get_markerfacecolor())
        for line in ax.get_lines()
        if line.get_marker() not in (None, "None", "", " ") and len(line.get_xdata())
    ]
    return texts, faces


def test_unconverged_scene_point_is_written_marked_and_exits_3(tmp_path, capsys, monkeypatch):
    pytest.importorskip("kinmix.sweep.run")
    import kinmix.sweep.run

    scene = tiny_scene(tmp_path)  # 30 collisions per particle: too short on purpose
    out = tmp_path / "out"
    status, stdout, err = run_cli(capsys, "run", scene, "--out", out, "--workers", "1")
    assert status == 3, err
    assert "Traceback" not in err and "kinmix: error" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith("kinmix: warning: ESMC point ") for line in lines), err
    assert all("not converged: " in line for line in lines)
    assert "NOT CONVERGED" in stdout and "wrote" in stdout
    for suffix in ("csv", "json", "png", "pdf"):  # every output is still written
        assert (out / f"tiny.{suffix}").stat().st_size > 0
    rows = read_csv(out / "tiny.csv")
    esmc = [r for r in rows if r["source"] == "esmc"]
    assert esmc and all(r["converged"] == "false" for r in esmc)
    assert all(r["converged"] == "" for r in rows if r["source"] != "esmc")
    meta = json.loads((out / "tiny.json").read_text())
    assert meta["converged"] is False and len(meta["points"]) == 2  # alpha = 0.7 and its elastic reference
    assert sorted(meta["unconverged_points"]) == sorted(p["key"] for p in meta["points"])
    for p in meta["points"]:
        assert p["converged"] is False and p["warnings"] and all(isinstance(w, str) for w in p["warnings"])
        assert any(p["key"] in line and p["warnings"][0] in line for line in lines)
    assert all(c["converged"] is False for c in meta["comparison"])

    # the figure: open symbols, and the legend says what they mean
    from kinmix.plot.figures import UNCONVERGED_NOTE

    texts, faces = _figure_marks(scene, out / ".store")
    assert UNCONVERGED_NOTE in texts
    assert faces and (1.0, 1.0, 1.0, 1.0) in faces

    # a rerun from the store says the same without simulating
    def refuse(*args, **kwargs):
        raise AssertionError("a stored task was run again")

    monkeypatch.setattr(kinmix.sweep.run, "run_task", refuse)
    status, _, err2 = run_cli(capsys, "run", scene, "--out", out, "--workers", "1", "--force", "--quiet")
    assert status == 3 and err2 == err
    assert read_csv(out / "tiny.csv") == rows


def test_converged_scene_figure_has_filled_symbols_and_no_note(tmp_path, capsys):
    pytest.importorskip("kinmix.sweep.run")
    scene = tiny_scene(
        tmp_path,
        simulation={
            "protocol": "steady",
            "particles": 400,
            "replicas": 2,
            "shear_rates": [0.1, 0.2],
            "collisions_per_particle": 400,
            "warmup": 5,
            "seed": 3,
        },
        outputs={"png": False, "pdf": False},
    )
    out = tmp_path / "out"
    status, _, err = run_cli(capsys, "run", scene, "--out", out, "--workers", "1", "--quiet")
    assert status == 0 and err == "", err
    from kinmix.plot.figures import UNCONVERGED_NOTE

    texts, faces = _figure_marks(scene, out / ".store")
    assert UNCONVERGED_NOTE not in texts
    assert faces and (1.0, 1.0, 1.0, 1.0) not in faces


def test_transient_series_scene_end_to_end(tmp_path, capsys):
    pytest.importorskip("kinmix.sweep.run")
    scene = tiny_scene(
        tmp_path,
        name="series",
        mixture={"x1": 0.5, "mass_ratio": 4, "diameter_ratio": 2, "phi": 0.1, "alpha": 0.8},
        theory={"names": ["gdh"]},
        simulation={
            "protocol": "transient",
            "particles": 400,
            "replicas": 2,
            "seed": 1,
            "shear_rates": [0.3, 0.4],
            "collisions_per_particle": 20,
            "sample_every": 0.5,
            "bin_collisions": 2,
        },
        plot={"quantity": "eta_ratio_vs_astar2"},
    )
    out = tmp_path / "out"
    status, _, err = run_cli(capsys, "run", scene, "--out", out, "--workers", "1", "--quiet")
    assert status == 0, err
    rows = read_csv(out / "series.csv")
    series = [r for r in rows if r["kind"] == "series"]
    assert {r["a0"] for r in series} == {"0.3", "0.4"}
    for a0 in ("0.3", "0.4"):
        mine = [r for r in series if r["a0"] == a0]
        assert len(mine) == 10
        a2 = [float(r["astar2"]) for r in mine]
        assert a2[0] < float(a0) ** 2 * 1.2 and a2[-1] < 0.9 * a2[0]  # a* decays as T grows
        assert all(math.isfinite(float(r["value"])) and float(r["err"]) >= 0 for r in mine)
    ns = [r for r in rows if r["quantity"] == "eta_ns_ratio"]
    assert len(ns) == 2 and all(float(r["astar2"]) == 0 for r in ns)
    assert (out / "series.png").is_file() and (out / "series.pdf").is_file()


def test_scene_with_a_target_error_runs_each_point_to_it(tmp_path, capsys):
    """``target_error`` in [simulation]: each point runs whole (one task) until the error is reached."""
    pytest.importorskip("kinmix.sweep.run")
    sim = {"protocol": "steady", "particles": 1000, "replicas": 4, "seed": 3, "target_error": 0.05}
    scene = tiny_scene(
        tmp_path, simulation=sim, plot={"quantity": "eta", "x": "alpha"}, outputs={"png": False, "pdf": False}
    )
    out = tmp_path / "out"
    status, _, err = run_cli(capsys, "run", scene, "--out", out, "--workers", "1", "--quiet")
    assert status == 0, err
    rows = [r for r in read_csv(out / "tiny.csv") if r["source"] == "esmc"]
    assert rows and all(float(r["err"]) <= 0.05 * float(r["value"]) for r in rows)
    results = list((out / ".store").glob("*/result.json"))
    assert results and all(json.loads(p.read_text())["target"]["met"] for p in results)
    # a second run finds every point stored and runs nothing
    status, _, err = run_cli(capsys, "run", scene, "--out", out, "--workers", "1", "--quiet", "--force")
    assert status == 0, err


@pytest.mark.parametrize(
    "extra, path",
    [
        ({"target_error": 1.5}, "simulation.target_error"),
        ({"target_quantity": "eta"}, "simulation.target_quantity"),  # without target_error
        ({"target_error": 0.01, "target_quantity": "p"}, "simulation.target_quantity"),
        ({"target_error": 0.01, "protocol": "transient", "shear_rates": [0.2]}, "simulation.target_error"),
    ],
)
def test_bad_target_keys_in_a_scene_name_their_path(tmp_path, capsys, extra, path):
    sim = {"protocol": "steady", "particles": 400, "replicas": 2, "seed": 3, **extra}
    scene = tiny_scene(tmp_path, simulation=sim, plot={"quantity": "eta", "x": "alpha"})
    status, _, err = run_cli(capsys, "run", scene, "--out", tmp_path / "out", "--quiet")
    assert status == 2 and path in err and "Traceback" not in err


def _drawn_figure(tmp_path, mixture):
    from kinmix.plot import figures
    from kinmix.scenes import scene as scenes
    from kinmix.scenes import study
    from kinmix.scenes.plan import StudyResult
    from kinmix.scenes.rows import parameters, row

    scene = scenes.load(tiny_scene(tmp_path, mixture=mixture, plot={"quantity": "eta", "x": "alpha"}))
    esmc = [row(scene, parameters(p), "point", "esmc", "eta", 1.0, 0.01, converged=True) for p in scene.grid()]
    result = StudyResult(scene, study.theory_rows(scene) + esmc, points=[], timings={}, simulated=True)
    return figures.draw(result).axes[0]


def test_the_legend_shows_the_esmc_symbol_that_is_drawn(tmp_path):
    mixture = {"x1": 0.5, "mass_ratio": 2, "diameter_ratio": 1.5, "phi": 0.2, "alpha": [0.7, 0.8]}
    ax = _drawn_figure(tmp_path, mixture)
    marks = [line for line in ax.get_lines() if line.get_marker() not in ("None", "_", "|")]  # not the error caps
    symbols = {(line.get_marker(), line.get_markerfacecolor()) for line in marks}
    legend = ax.get_legend()
    handle = dict(zip((t.get_text() for t in legend.get_texts()), legend.legend_handles))["ESMC"]
    assert len(symbols) == 1 and symbols == {(handle.get_marker(), handle.get_markerfacecolor())}


def test_several_series_say_their_symbols_are_esmc_without_a_symbol_of_their_own(tmp_path):
    mixture = {"x1": 0.5, "mass_ratio": [2, 4], "diameter_ratio": 1.5, "phi": 0.2, "alpha": [0.7, 0.8]}
    legend = _drawn_figure(tmp_path, mixture).get_legend()
    assert "ESMC" not in [t.get_text() for t in legend.get_texts()]
    assert legend.get_title().get_text() == "symbols: ESMC"
