"""``kinmix run SCENE.toml``: run a scene file and write its CSV, JSON and figures.

The options shared with ``kinmix reproduce`` and the whole run (preflight,
study, outputs, interrupt) live here; ``reproduce`` only picks a shipped scene.

A simulated point whose result is not converged is still written (``converged``
false in its CSV rows and JSON provenance, an open symbol in the figures); the
command then prints one ``kinmix: warning:`` line per such point and exits with
status 3 (:data:`~kinmix.commands._common.EXIT_UNCONVERGED`).
"""

from __future__ import annotations

import os
import platform
import re
import shlex
import signal
import sys
import time
from pathlib import Path

import numpy

from kinmix import __version__, outputs
from kinmix.commands import _common
from kinmix.errors import Interrupted, ParameterError
from kinmix.parameters import finite_number

NAME = "run"
HELP = "run a scene file (TOML): theory curves, ESMC points, CSV, JSON and figures"

#: a Dask scheduler address
SCHEDULER = re.compile(r"(tcp|tls|ucx|inproc|ws|wss)://[^\s]+")


def add_arguments(parser) -> None:
    parser.add_argument("scene", metavar="SCENE.toml", help="the scene file (see docs/scenes.md)")
    add_run_options(parser)


def add_run_options(parser) -> None:
    """The options of ``kinmix run`` and ``kinmix reproduce``."""
    parser.add_argument(
        "--quick",
        action="store_true",
        help="apply the scene's [quick] overrides (a short run: about two minutes per figure on two cores)",
    )
    parser.add_argument("--out", metavar="DIR", help="output directory (default ./kinmix-out/<scene name>/)")
    parser.add_argument("--force", action="store_true", help="overwrite existing output files")
    parser.add_argument("--workers", metavar="N", help="simulation processes on this machine (default: every CPU)")
    parser.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="run the simulation tasks on this Dask scheduler's workers"
    )
    parser.add_argument(
        "--theory-only", action="store_true", help="evaluate the theories only; no simulation even if the scene has one"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no summary table")


# ---------------------------------------------------------------- options
def _workers(text):
    if text is None:
        return None
    value = finite_number("workers", text)
    if not value.is_integer() or value < 1 or value > 4096:
        raise ParameterError("workers", text, "an integer in [1, 4096]")
    return int(value)


def _scheduler(text):
    if text is None:
        return None
    if not SCHEDULER.fullmatch(text):
        raise ParameterError("scheduler", text, "a Dask scheduler address such as tcp://HOST:PORT")
    return text


def default_out(name: str) -> Path:
    return Path("kinmix-out") / name


# -------------------------------------------------------------------- run
def _stored(store) -> str:
    try:
        from kinmix.sweep.run import count_stored  # the sweep layer loads only when a scene simulates

        tasks, points = count_stored(store)
        return f"{points} finished points ({tasks} tasks)"
    except Exception:  # noqa: BLE001 - only a message
        return "the finished points"


def _interrupted(store) -> int:
    where = f" are kept in {store}" if store is not None else ""
    sys.stderr.write(
        _common.error_line(
            f"interrupted; {_stored(store) if store else 'finished points'}{where}; "
            "run the same command again to continue"
        )
        + "\n"
    )
    sys.stderr.flush()
    return _common.EXIT_INTERRUPTED


def provenance(scene, result, args, paths, wall: float) -> dict:

    return {
        "kinmix_version": __version__,
        "command_line": " ".join(shlex.quote(a) for a in getattr(args, "_argv", None) or sys.argv),
        "command": args.command,
        "options": {
            "quick": bool(args.quick),
            "out": str(paths["out"]),
            "force": bool(args.force),
            "workers": args.workers,
            "scheduler": args.scheduler,
            "theory_only": bool(args.theory_only),
        },
        "quick": bool(args.quick),
        "scene": scene.as_dict(),
        "scene_document": scene.document,
        "simulated": result.simulated,
        "store": result.store,
        "columns": list(result.columns),
        "converged": not result.unconverged,
        "unconverged_points": [p["key"] for p in result.unconverged],
        "points": result.points,
        "comparison": _comparison(result),
        "timings": {**result.timings, "wall_s": wall},
        "total_wall_time_s": wall,
        "total_collisions": sum(int(p.get("collisions") or 0) for p in result.points),
        "platform": {
            "python": platform.python_version(),
            "numpy": numpy.__version__,
            "machine": platform.machine(),
            "system": platform.system(),
            "cpus": os.cpu_count(),
        },
        "files": {k: str(v) for k, v in paths.items() if k != "out"},
    }


def _comparison(result):
    # the command's own layer loads when it runs: the CLI imports every command module to build its parser
    from kinmix.scenes.study import comparison

    return comparison(result) if result.simulated else []


def _summary(result) -> str:
    """A table of the plotted quantity at every ESMC point: ESMC +- err, the theories, deviations."""
    rows = _comparison(result)
    if not rows:
        return ""
    scene = result.scene
    axes = list(scene.varied) or ["phi"]
    if scene.thermostats:  # one series per thermostat: say which
        axes = ["thermostat"] + axes
    if "a0" in rows[0]:  # a quantity with one run per initial shear rate
        axes = ["a0"]
    theories = [t for t in scene.theories if any(t in r["theories"] for r in rows)]
    headers = (
        axes + [f"ESMC {rows[0]['quantity']}", "+-"] + [h for t in theories for h in (t, f"{t} dev%")] + ["converged"]
    )
    body = []
    for r in rows:
        line = [r.get(a) if a != "alpha" else r["alpha"] for a in axes] + [r["esmc"], r["esmc_err"] or "-"]
        for t in theories:
            th = r["theories"].get(t)
            line += [th["value"], f"{100 * th['deviation']:+.1f}"] if th and th["deviation"] is not None else ["-", "-"]
        line.append("yes" if r.get("converged") is not False else "NO")
        body.append(line)
    return _common.table(headers, body)


def _point_label(point) -> str:
    """A simulated point in a few words: its key, its role and its parameters."""
    p = point.get("parameters") or {}
    if "n_species" in p:  # a scene of [[species]] or [size_distribution]
        words = [f"s={p['n_species']}", f"phi={_common.fmt(p.get('phi'))}", f"alpha={_common.fmt(p.get('alpha'))}"]
        role = "" if point.get("role") == "grid" else f"{point.get('role')} run, "
        return f"ESMC point {point.get('key')} ({role}{' '.join(words)})"
    alphas = [p.get(a) for a in ("alpha11", "alpha22", "alpha12")]
    alpha = (
        f"alpha={_common.fmt(alphas[0])}"
        if alphas.count(alphas[0]) == 3
        else " ".join(f"{a}={_common.fmt(v)}" for a, v in zip(("alpha11", "alpha22", "alpha12"), alphas))
    )
    words = [
        f"x1={_common.fmt(p.get('x1'))}",
        f"m1/m2={_common.fmt(p.get('mass_ratio'))}",
        f"sigma1/sigma2={_common.fmt(p.get('diameter_ratio'))}",
        f"phi={_common.fmt(p.get('phi'))}",
        alpha,
    ]
    if point.get("a0") is not None:
        words.append(f"a0*={_common.fmt(point['a0'])}")
    role = "" if point.get("role") == "grid" else f"{point.get('role')} run, "
    return f"ESMC point {point.get('key')} ({role}{' '.join(words)})"


def unconverged_lines(result, json_path=None) -> list[str]:
    """One line per simulated point that is not converged: the point and its first reason."""
    lines = []
    for point in result.unconverged:
        reasons = list(point.get("warnings") or []) or ["no reason given"]
        more = ""
        if len(reasons) > 1:
            where = f" in {json_path}" if json_path is not None else ""
            more = f" (and {len(reasons) - 1} more reason{'s' if len(reasons) > 2 else ''}{where})"
        lines.append(f"{_point_label(point)} not converged: {reasons[0]}{more}")
    return lines


def execute(scene, args) -> int:
    """Run ``scene`` with the options of :func:`add_run_options`; write the outputs."""
    # the command's own layer loads when it runs: the CLI imports every command module to build its parser
    from kinmix.plot import figures as fig
    from kinmix.scenes import study

    start = time.perf_counter()
    workers = _workers(args.workers)
    scheduler = _scheduler(args.scheduler)
    out_dir = Path(args.out) if args.out is not None else default_out(scene.name)
    simulate = scene.simulates and not args.theory_only
    store = out_dir / ".store" if simulate else None
    formats = [k for k in outputs.SUFFIXES if k in scene.outputs.written]
    paths = outputs.planned(out_dir, scene.name, formats)

    # everything that can fail on the outputs fails here, before any simulation time is spent
    outputs.check_overwrite(paths.values(), args.force)
    outputs.preflight(out_dir, store, study.estimated_store_bytes(scene) if simulate else 0)
    if "png" in formats or "pdf" in formats:
        try:
            import matplotlib  # noqa: F401  (only whether it is there)
        except ImportError:
            raise ParameterError(
                "outputs",
                "png/pdf",
                "possible: install matplotlib (pip install 'kinmix[plot]'),"
                " or set png = false and pdf = false in [outputs]",
            ) from None

    # SIGTERM stops between tasks; Ctrl-C raises KeyboardInterrupt, which the sweep handles
    stop = _common.StopFlag(signals=(signal.SIGTERM,))
    previous = stop.install() if simulate else {}
    bar, update = _common.progress_bar(args.quiet, total=0, unit="task", desc=scene.name) if simulate else (None, None)
    try:
        result = study.run(
            scene, store, simulate=simulate, scheduler=scheduler, workers=workers, progress=update, should_stop=stop
        )
    except (KeyboardInterrupt, Interrupted):
        if bar is not None:
            bar.close()
        return _interrupted(store)
    finally:
        if bar is not None:
            bar.close()
        stop.restore(previous)

    blobs = {}
    if "csv" in formats:
        blobs["csv"] = outputs.csv_bytes(result.rows, result.columns)
    figures = [k for k in ("png", "pdf") if k in formats]
    if figures:
        blobs.update(fig.render(result, figures))
    wall = time.perf_counter() - start
    if "json" in formats:
        blobs["json"] = outputs.json_bytes(provenance(scene, result, args, {"out": out_dir, **paths}, wall))
    for fmt in formats:  # CSV, JSON, PNG, PDF: each one atomically
        outputs.write_file(paths[fmt], blobs[fmt])
    if not args.quiet:
        table = _summary(result)
        if table:
            print(table)
        for fmt in formats:
            print(f"wrote {paths[fmt]}")
        print(
            f"{scene.name}: {'quick, ' if scene.quick else ''}{'theory only' if not result.simulated else ''}"
            f"{'' if not result.simulated else str(len(result.points)) + ' simulated points'}"
            f"{', ' + str(len(result.unconverged)) + ' NOT CONVERGED' if result.unconverged else ''}, "
            f"{wall:.1f} s"
        )
    if result.unconverged:  # the outputs are written; they mark these points (converged = false)
        _common.write_warnings(unconverged_lines(result, paths.get("json")))
        return _common.EXIT_UNCONVERGED
    return _common.EXIT_OK


def run(args) -> int:
    # the command's own layer loads when it runs: the CLI imports every command module to build its parser
    from kinmix.scenes import scene as scenes

    loaded = scenes.load(args.scene, quick=args.quick)
    return execute(loaded, args)
