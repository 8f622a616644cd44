"""The stability map: every theory over an extreme grid, nothing silently non-finite."""

import warnings

import numpy as np
import pytest

from kinmix import registry
from kinmix.analysis.stability import AXES, OUTPUT_FILES, evaluate_grid, grid_axes, markdown_summary, stability_map
from kinmix.theory.cooling import _MAX_ITER
from support import invoke

OUTPUTS = ("eta", "eta_k", "eta_c", "eta_k_species", "temperature_ratio", "zeta")
THEORIES = {3: ("gdh", "sm", "maxwellian", "sonine"), 2: ("gdh", "maxwellian", "sonine")}


@pytest.fixture(scope="module")
def modest():
    """6 points per axis, all 5 axes: 7776 mixtures per theory, d = 3 and d = 2."""
    return stability_map(6)


def test_grid_spans_the_extremes():
    for dim in (3, 2):
        phi_max = registry.get("chi", registry.default_chi(dim)).phi_max(dim)
        axes = grid_axes(6, phi_max)
        assert axes["mass_ratio"][0] == pytest.approx(1e-4) and axes["mass_ratio"][-1] == pytest.approx(1e4)
        assert axes["diameter_ratio"][0] == pytest.approx(0.1) and axes["diameter_ratio"][-1] == pytest.approx(10)
        assert axes["alpha"][0] == pytest.approx(0.05) and axes["alpha"][-1] == 1.0
        assert axes["phi"][0] == pytest.approx(1e-6) and phi_max * 0.99 < axes["phi"][-1] < phi_max
        assert axes["x1"][0] == pytest.approx(1e-3) and axes["x1"][-1] == pytest.approx(1 - 1e-3)
        assert all(np.all(np.diff(axes[a]) > 0) for a in AXES)


def test_every_output_is_finite_over_the_whole_grid(modest):
    for dim, grid in modest["grids"].items():
        assert grid["shape"] == (6,) * 5
        assert set(grid["theories"]) == set(THEORIES[dim])
        for name, t in grid["theories"].items():
            for key in OUTPUTS:
                assert np.all(np.isfinite(t[key])), (dim, name, key)
            assert t["finite"].all()
    for row in modest["summary"]:
        assert row["points"] == 7776 and row["nonfinite_points"] == 0 and row["finite_fraction"] == 1.0


def test_unphysical_points_are_flagged_not_hidden(modest):
    for dim, grid in modest["grids"].items():
        gdh = grid["theories"]["gdh"]
        assert np.array_equal(gdh["eta_k_negative"], gdh["eta_k"] < 0)
        assert np.array_equal(gdh["species_negative"], np.any(gdh["eta_k_species"] < 0, axis=0))
        assert np.array_equal(gdh["unphysical"], gdh["eta_k_negative"] | gdh["species_negative"])
        assert gdh["unphysical"].any()  # the first-Sonine truncation fails somewhere on this grid ...
        dense = grid["axes"]["phi"] > 0.2
        assert not gdh["unphysical"][:, :, :, ~dense, :].any()  # ... only at high density
        for name in THEORIES[dim]:
            if name not in ("gdh", "sonine"):  # the Sonine truncations can fail too, and warn
                assert not grid["theories"][name]["unphysical"].any()
                assert np.all(grid["theories"][name]["eta_c"] >= 0)
        assert any("eta_k is negative" in w for w in grid["theories"]["gdh"]["warnings"])


def test_temperature_ratio_solve_is_bounded_and_accurate(modest):
    for grid in modest["grids"].values():
        assert grid["iterations"].min() >= 1 and grid["iterations"].max() < _MAX_ITER
        assert np.max(grid["residual"]) < 1e-10
        gdh = grid["theories"]["gdh"]
        assert np.all(gdh["rel_det"] > 1e-10) and np.all(np.isfinite(gdh["cond2"]))
    for row in modest["summary"]:
        assert row["iterations_max"] < _MAX_ITER


def test_freezing_is_recorded_not_raised():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning that escaped would now be an exception
        grid = evaluate_grid(3, 3)
    assert grid["above_freezing"].any()
    assert any("freezing" in w for w in grid["warnings"])


def test_markdown_summary_has_one_row_per_theory(modest):
    theories, polydisperse = markdown_summary(modest).split("\n## The temperature solve of s species")
    rows = lambda text: [line for line in text.splitlines() if line.startswith(("| 3 |", "| 2 |"))]  # noqa: E731
    assert len(rows(theories)) == 7
    assert len(rows(polydisperse.split("\n## ")[0])) == 6  # s = 3, 5, 10 in each dimension


def test_command_writes_its_files_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "st"
    status, stdout, _ = invoke("stability", "--points", "3", "--no-esmc", "--out", out)
    assert status == 0
    assert "| d | theory |" in stdout
    for name in OUTPUT_FILES:
        assert (out / name).stat().st_size > 0
    assert (out / "stability_d3.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "stability_d3.pdf").read_bytes()[:4] == b"%PDF"
    header = (out / "stability.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["dim", "theory", "chi", "points"]
    before = {n: (out / n).read_bytes() for n in OUTPUT_FILES}
    status, stdout, stderr = invoke("stability", "--points", "3", "--no-esmc", "--out", out)
    assert status == 2 and stdout == ""
    assert stderr.startswith("kinmix: error:") and "--force" in stderr and len(stderr.splitlines()) == 1
    assert {n: (out / n).read_bytes() for n in OUTPUT_FILES} == before
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]  # no temporary files left
    status, _, _ = invoke("stability", "--points", "2", "--no-esmc", "--out", out, "--force")
    assert status == 0
    assert (out / "stability.md").read_bytes() != before["stability.md"]


def test_bad_points_are_one_line_errors(tmp_path):
    for bad in ("1", "2.5", "abc", "100"):
        status, stdout, stderr = invoke("stability", "--points", bad, "--no-esmc", "--out", tmp_path)
        assert status == 2 and stdout == "" and stderr.startswith("kinmix: error: points:")


def test_esmc_probe_records_its_outcome():
    from kinmix.analysis.stability import esmc_probes

    rows = esmc_probes(
        particles=200, replicas=1, collisions_per_particle=2, mass_ratios=(100.0,), protocols=("steady",)
    )
    (row,) = rows
    assert row["mass_ratio"] == 100.0 and row["alpha"] == 0.3 and row["phi"] == 0.4
    assert isinstance(row["finite"], bool) and row["wall_time_s"] >= 0
    if row["finite"]:
        assert np.isfinite(row["eta"])
    else:
        assert row["error"]
    # 2 collisions per particle: flagged, with the run's own warnings, as every ESMC output is
    assert row["converged"] is False and "production too short" in row["warnings"]
    summary = markdown_summary(dict(stability_map(2), probes=rows))
    (line,) = [x for x in summary.splitlines() if x.startswith("| 100 |")]
    assert "| no |" in line and "production too short" in line


def test_an_unconverged_esmc_probe_is_flagged_by_the_command(tmp_path, monkeypatch):
    """The command writes one warning line per unconverged probe and exits 3 (converged probes: 0)."""
    import kinmix.analysis.stability as st

    probe = dict(st.PROBE_POINT, mass_ratio=100.0, protocol="steady", warnings="drift at a* = 0.1", error="")
    for converged, status_wanted in ((False, 3), (True, 0)):
        monkeypatch.setattr(st, "esmc_probes", lambda converged=converged, **kw: [dict(probe, converged=converged)])
        monkeypatch.setattr(st, "markdown_summary", lambda result: "summary\n")
        out = tmp_path / str(converged)
        status, _, stderr = invoke("stability", "--points", "2", "--out", out)
        assert status == status_wanted, stderr
        flagged = [x for x in stderr.splitlines() if x.startswith("kinmix: warning: ESMC probe")]
        assert flagged == (
            [] if converged else ["kinmix: warning: ESMC probe m1/m2 = 100, steady: not converged: drift at a* = 0.1"]
        )


def test_the_figure_title_is_above_the_top_row_of_panels():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from kinmix.analysis.stability import plot_grid

    fig = plot_grid(stability_map(2)["grids"][3])
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    title = fig._suptitle.get_window_extent(renderer)
    for ax in fig.axes:
        top = max(ax.get_window_extent(renderer).y1, ax.title.get_window_extent(renderer).y1)
        assert title.y0 >= top, (title, ax.title.get_text())


def test_any_theory_is_mapped_with_its_declared_diagnostics():
    from kinmix.analysis.stability import summarise
    from kinmix.errors import PluginError
    from kinmix.theory.interfaces import Diagnostic, KineticTheory, ShearViscosity

    class Flat(KineticTheory):
        name = "flat"

        def evaluate(self, state):
            return ShearViscosity(eta_c=np.ones(state.mixture.shape))

        def diagnostics(self, state):
            return (Diagnostic("spread", np.full(state.mixture.shape, 10.0), "spread"),)

    grid = evaluate_grid(3, 2, theories=["sm", Flat()])
    assert list(grid["theories"]) == ["sm", "flat"]
    flat, sm = grid["theories"]["flat"], grid["theories"]["sm"]
    assert np.all(flat["spread"] == 10.0) and "spread" not in sm and sm["diagnostics"] == ()
    rows = {r["theory"]: r for r in summarise(grid)}
    assert rows["flat"]["log10_spread_max"] == pytest.approx(1.0) and rows["sm"]["log10_spread_max"] is None
    assert "rel_det_min" not in rows["flat"]  # no theory here declares it

    class Clash(Flat):
        name = "clash"

        def diagnostics(self, state):
            return (Diagnostic("eta", np.ones(state.mixture.shape), "eta"),)

    with pytest.raises(PluginError, match="'clash'.*'eta'"):
        evaluate_grid(3, 2, theories=[Clash()])


def test_the_temperature_solve_of_s_species_converges_on_extreme_mixtures():
    """Random extreme mixtures of 3, 5 and 10 species: every solve finite, and its partial cooling
    rates, recomputed from eq. (3.7) at the solution, equal to 1e-9 (independently of the solver's own test)."""
    from kinmix.analysis.stability import polydisperse_solve
    from kinmix.theory.cooling import _MAX_NEWTON

    for dim in (3, 2):
        rows = polydisperse_solve(dim, species_counts=(3, 5, 10), mixtures=500, seed=1)
        assert [r["species"] for r in rows] == [3, 5, 10]
        for r in rows:
            assert r["finite_fraction"] == 1.0, r
            assert r["rate_spread_max"] < 1e-9, r
            assert 1 <= r["iterations_median"] <= r["iterations_max"] < _MAX_NEWTON, r
