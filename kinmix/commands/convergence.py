"""``kinmix convergence``: ESMC error against run time for both protocols, and where it beats GDH's.

Its short runs are meant to be short: a run that fails the simulator's
convergence checks is marked (``converged`` in the table, the CSV and the JSON,
a cross in the plot) but the exit status stays 0.
"""

from __future__ import annotations

import sys

from kinmix.analysis import convergence as conv
from kinmix.analysis.convergence import POINTS, point_mixture
from kinmix.commands import _common, simulate, theory
from kinmix.commands._common import UsageError
from kinmix.commands.theory import mixture_line
from kinmix.errors import ParameterError
from kinmix.outputs import check_outputs
from kinmix.parameters import add_options, cli_field, finite_number, from_command_line, spelled

NAME = "convergence"
HELP = (
    "ESMC standard error of eta*, eta_c* against wall time (steady and transient protocols, doubling "
    "run lengths), compared with the first-Sonine theory's deviation; table and plot"
)

_POINTS = ("benchmark", "fig1", "fig2", "fig3", "fig4", "fig5")
#: the mixture's parameters a point's value may be overridden by, and the run settings taken
MIXTURE_OPTIONS = ("x1", "mass_ratio", "diameter_ratio", "phi", "alpha", "dim")
#: a mixture of s species instead of the point's binary (its phi, alpha and dim where not given)
SPECIES_OPTIONS = theory.SPECIES_OPTIONS
RUN_OPTIONS = ("particles", "replicas", "seed", "workers")


def add_arguments(parser) -> None:
    parser.add_argument(
        "point",
        nargs="?",
        default="benchmark",
        metavar="POINT",
        help="the mixture: benchmark (default: x1=1/2, sigma1/sigma2=1/2, m1/m2=10, phi=0.2, "
        "alpha=0.7, d=3) or fig1 ... fig5 (a representative point of that figure); "
        "the options below override single parameters",
    )

    mixture = parser.add_argument_group("mixture overrides (species 2 is the unit of mass and length)")
    add_options(mixture, MIXTURE_OPTIONS + SPECIES_OPTIONS, defaults={"dim": None}, helps={"alpha": theory.ALPHA_HELP})
    run = parser.add_argument_group("runs")
    _common.add_number(
        run,
        "--budget",
        default=f"{conv.STUDY_BUDGET_S:g}",
        metavar="SECONDS",
        help=f"total wall time of the timed runs, shared equally by the protocols (default {conv.STUDY_BUDGET_S:g})",
    )
    add_options(
        run,
        RUN_OPTIONS,
        defaults={"particles": conv.STUDY_PARTICLES, "replicas": conv.STUDY_REPLICAS, "workers": 1},
        helps={
            "particles": "particles per run",
            "replicas": "replicas per run length",
            "workers": "replicas run at once (1: wall times are single-core times)",
        },
    )
    run.add_argument(
        "--start",
        default=f"{conv.STUDY_START_COLLISIONS:g}",
        metavar="C",
        help=f"shortest run, in collisions per particle (default {conv.STUDY_START_COLLISIONS:g}); lengths double",
    )
    run.add_argument(
        "--grow",
        default="length",
        choices=("length", "replicas"),
        help="what doubles: the run length (default) or the number of replicas at --start collisions per particle",
    )
    parser.add_argument(
        "--out",
        default="out/convergence",
        metavar="DIR",
        help="folder for convergence.csv/.json/.png/.pdf (default out/convergence)",
    )
    parser.add_argument("--force", action="store_true", help="overwrite existing output files")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def build_mixture(args):
    """The named point's :class:`~kinmix.Mixture`, the options' overrides applied; errors name the option."""
    if args.point not in _POINTS:
        raise ParameterError("point", args.point, "one of: " + ", ".join(_POINTS))
    if theory.given(args, "species"):
        return theory.species_mixture(args, defaults=POINTS[args.point])
    if theory.given(args, "alpha_pair"):
        raise UsageError("argument --alpha-pair: only with --species")
    with spelled(theory.spelling(args)):
        overrides = {name: from_command_line(args, name) for name in MIXTURE_OPTIONS}
        return point_mixture(args.point, **overrides)


def check_run_sizes(args, mixture, start: float) -> dict:
    """The run settings of the command line, refused before anything runs if its first runs cannot be
    simulated (too few particles of a species, more memory than is available)."""
    from kinmix.esmc import RunConfig, Simulator  # numba: only when runs are made

    Simulator(mixture)  # a mixture the simulator refuses, refused before any output
    with spelled(cli_field):
        settings = {name: from_command_line(args, name) for name in RUN_OPTIONS}
        config = RunConfig(collisions_per_particle=start, **settings)  # the designed shear rates: the most held
    simulate.check_run_size(config, mixture)
    return settings


def _progress(quiet):
    if quiet:
        return None

    def show(row):
        err = row["eta_err"]
        sys.stderr.write(
            f"{_common.PROG}: {row['protocol']:9s} {row['collisions_per_particle']:8.0f} coll/particle "
            f"x {row['replicas']:4d} replicas "
            f"{row['wall_time_s']:8.2f} s  eta*={_common.fmt(row['eta'])} +- {_common.fmt(err)}\n"
        )
        sys.stderr.flush()

    return show


def _seconds(value):
    return "not reached" if value is None else f"{value:.3g} s"


def summary_lines(analysis) -> list[str]:
    """The analysis in a few lines of text."""
    lines = []
    for q, ref in analysis["reference"].items():
        if ref is None:
            continue
        z = f", protocols differ by {ref['protocols_z']:+.1f} sigma" if "protocols_z" in ref else ""
        sig = "" if ref["deviation_significant"] else " (not significant)"
        lines.append(
            f"{q}*: best ESMC {ref['value']:.5g} +- {ref['err']:.2g}{z}; GDH {ref['gdh']:.5g}; "
            f"|ESMC - GDH| = {ref['deviation']:.3g} ({ref['relative_deviation']:.1%}){sig}"
        )
    for p, fits in analysis["protocols"].items():
        for q, f in fits.items():
            if f is None:
                continue
            slope = "n/a" if f["slope"] is None else f"{f['slope']:.2f}"
            cons = f["consistent_from_collisions_per_particle"]
            cons = "none" if cons is None else f"{_common.fmt(cons)} coll/particle x {f['consistent_from_replicas']}"
            targets = ", ".join(f"{float(k):.0%}: {_seconds(v)}" for k, v in f["time_to_target_s"].items())
            lines.append(
                f"{p} {q}*: err*sqrt(t) = {f['prefactor']:.3g} s^0.5 (log-log slope {slope}); "
                f"unbiased from the run of {cons} replicas on; error < |ESMC - GDH| from "
                f"{_seconds(f['crossing_time_s'])} (fit {_seconds(f['crossing_time_fit_s'])}); "
                f"time to error {targets}"
            )
    for q, c in analysis["comparison"].items():
        ratios = ", ".join(
            f"{float(k):.0%}: {'n/a' if v is None else format(v, '.3g')}"
            for k, v in c["target_time_ratio_steady_over_transient"].items()
        )
        lines.append(
            f"{q}*: time steady/transient for the same error: "
            f"fit {c['time_ratio_steady_over_transient']:.3g}, "
            f"longest runs {c['efficiency_ratio_steady_over_transient']:.3g}, measured at targets {ratios}"
        )
    for q, c in analysis.get("comparison_legacy", {}).items():
        ratios = ", ".join(
            f"{float(k):.0%}: {'n/a' if v is None else format(v, '.3g')}"
            for k, v in c["target_time_ratio_legacy_over_steady"].items()
        )
        lines.append(
            f"{q}*: time kinmix 0.1's estimator / the design for the same error: "
            f"fit {c['time_ratio_legacy_over_steady']:.3g}, "
            f"longest runs {c['efficiency_ratio_legacy_over_steady']:.3g}, measured at targets {ratios}"
        )
    return lines


def run(args) -> int:
    # the study's fits and files load when it runs: the CLI imports every command module to build its parser
    from kinmix.analysis.fits import analyse
    from kinmix.commands import convergence_files as files

    mixture = build_mixture(args)
    budget = finite_number("budget", args.budget)
    if budget <= 0:
        raise ParameterError("budget", args.budget, "> 0 seconds")
    start = finite_number("start", args.start)
    if start <= 0:
        raise ParameterError("start", args.start, "> 0 collisions per particle")
    sizes = check_run_sizes(args, mixture, start)
    settings = {
        "budget_s": budget,
        "particles": sizes["particles"],
        "replicas": sizes["replicas"],
        "start_collisions": start,
        "seed": sizes["seed"],
        "workers": sizes["workers"],
        "steady_shear_rates": None if conv.STEADY_SHEAR_RATES is None else list(conv.STEADY_SHEAR_RATES),
        "legacy_shear_rates": list(conv.LEGACY_SHEAR_RATES),
        "transient_shear_rate": conv.TRANSIENT_SHEAR_RATE,
        "point": args.point,
        "grow": args.grow,
    }
    paths = check_outputs(args.out, conv.OUTPUT_FILES, force=args.force)
    rows = conv.convergence_study(
        mixture,
        budget,
        particles=settings["particles"],
        replicas=settings["replicas"],
        start_collisions=start,
        seed=settings["seed"],
        workers=settings["workers"],
        grow=args.grow,
        progress=_progress(args.quiet),
    )
    analysis = analyse(rows)
    title = mixture_line(mixture, "grundke-henderson" if mixture.dim == 3 else "jenkins-mancini", "gaussian")
    csv_path, json_path, png_path, _ = paths
    files.write_table(csv_path, rows, force=args.force)
    analysis_cpu = analyse(rows, clock="cpu_time_s")
    files.write_summary(
        json_path, mixture, rows, analysis, settings, force=args.force, extra={"analysis_cpu_time": analysis_cpu}
    )
    files.write_plot(png_path.with_suffix(""), rows, analysis, title=title.replace("mixture: ", ""), force=args.force)
    print(title)
    print(
        _common.table(
            [
                "protocol",
                "coll/particle",
                "replicas",
                "wall s",
                "cpu s",
                "eta*",
                "err",
                "eta_c*",
                "err",
                "|eta*-GDH|",
                "converged",
            ],
            [
                [
                    r["protocol"],
                    r["collisions_per_particle"],
                    r["replicas"],
                    r["wall_time_s"],
                    r["cpu_time_s"],
                    r["eta"],
                    r["eta_err"],
                    r["eta_c"],
                    r["eta_c_err"],
                    r["abs_dev_eta"],
                    "yes" if r["converged"] else "no",
                ]
                for r in rows
            ],
        )
    )
    unconverged = [r for r in rows if not r["converged"]]
    if unconverged:
        print(
            f"not converged: {len(unconverged)} of {len(rows)} runs (too short for a trustworthy error; "
            "expected of the short ones, their reasons are in the JSON's runs)"
        )
    print(f"GDH: eta*={_common.fmt(rows[0]['gdh_eta'])} eta_c*={_common.fmt(rows[0]['gdh_eta_c'])}")
    for line in summary_lines(analysis):
        print(line)
    cpu = analysis_cpu["comparison"]
    if cpu:
        print(
            "on the CPU clock: "
            + "; ".join(
                f"{q}* steady/transient fit {c['time_ratio_steady_over_transient']:.3g}, "
                f"longest runs {c['efficiency_ratio_steady_over_transient']:.3g}"
                for q, c in cpu.items()
            )
        )
    cpu = analysis_cpu.get("comparison_legacy", {})
    if cpu:
        print(
            "on the CPU clock: "
            + "; ".join(
                f"{q}* 0.1/design fit {c['time_ratio_legacy_over_steady']:.3g}, "
                f"longest runs {c['efficiency_ratio_legacy_over_steady']:.3g}"
                for q, c in cpu.items()
            )
        )
    print("wrote " + ", ".join(str(p) for p in paths))
    return _common.EXIT_OK
