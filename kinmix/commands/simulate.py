"""``kinmix simulate``: ESMC solution of the Enskog equation for one mixture in simple shear flow."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from .. import limits as L
from ..errors import Interrupted, ParameterError
from . import _common, theory
from ._common import finite_float

NAME = "simulate"
HELP = "ESMC simulation of the heated simple shear flow: measured eta*, eta_k*, eta_c*, T1/T2, zeta* with errors"

QUANTITIES = ("eta", "eta_k", "eta_c", "temperature_ratio", "zeta", "pressure_k", "pressure_c")


def add_arguments(parser) -> None:
    theory.add_arguments(parser)
    run = parser.add_argument_group("simulation (run lengths in collisions per particle, never seconds)")
    run.add_argument(
        "--particles",
        default=str(L.DEFAULT_PARTICLES),
        metavar="N",
        help=f"total particles N1 + N2 (>= {L.MIN_PER_SPECIES} of each; default {L.DEFAULT_PARTICLES})",
    )
    run.add_argument(
        "--replicas",
        default=str(L.DEFAULT_REPLICAS),
        metavar="R",
        help=f"independent replicas (default {L.DEFAULT_REPLICAS})",
    )
    run.add_argument("--seed", default=str(L.DEFAULT_SEED), metavar="S", help=f"root seed (default {L.DEFAULT_SEED})")
    run.add_argument(
        "--protocol",
        default=L.DEFAULT_PROTOCOL,
        metavar="P",
        help="steady (a* held, extrapolated in a*^2) or transient (the paper's: a* decays)",
    )
    run.add_argument(
        "--shear-rate",
        dest="shear_rates",
        action="append",
        metavar="A",
        help="reduced shear rate a*; repeatable for steady, extrapolated linearly in a*^2 (default: "
        "designed from the Weissenberg numbers Wi = a* eta_k* = "
        f"{', '.join(f'{w:g}' for w in L.DEFAULT_WEISSENBERG)} and a quadratic in a*^2); the "
        f"initial a* for transient (default {L.DEFAULT_TRANSIENT_SHEAR_RATE:g}); 0 runs the "
        "unsheared state",
    )
    run.add_argument(
        "--weissenberg",
        default=None,
        metavar="W1,W2,...",
        help="steady without --shear-rate: the Weissenberg numbers Wi = a* eta_k* of the designed "
        f"shear rates (default {','.join(f'{w:g}' for w in L.DEFAULT_WEISSENBERG)}; larger: "
        "smaller errors for the same run, a larger a*^6 bias; docs/simulation.md)",
    )
    run.add_argument(
        "--collisions-per-particle",
        default=None,
        metavar="C",
        help="run length per replica and shear rate, on average over the shear rates (default "
        f"{L.DEFAULT_COLLISIONS_PER_PARTICLE:g}; with --target-error the most it may reach, "
        f"default {L.MAX_TARGET_COLLISIONS_PER_PARTICLE:g})",
    )
    run.add_argument(
        "--target-error",
        default=None,
        metavar="E",
        help="run (steady) until the calibrated relative error of --quantity is at most E, e.g. 0.01; "
        "exit status 3 if it is not reached",
    )
    run.add_argument(
        "--quantity",
        default=L.DEFAULT_TARGET_QUANTITY,
        metavar="Q",
        help=f"the quantity of --target-error: one of {', '.join(L.TARGET_QUANTITIES)} "
        f"(default {L.DEFAULT_TARGET_QUANTITY})",
    )
    run.add_argument(
        "--max-time",
        default=None,
        metavar="SECONDS",
        help="with --target-error: stop after this many seconds (the result is then flagged)",
    )
    run.add_argument(
        "--warmup",
        default=None,
        metavar="C",
        help="collisions per particle discarded at least (steady; beyond it the warm-up is detected from the data)",
    )
    run.add_argument(
        "--time-step",
        default=f"{L.DEFAULT_TIME_STEP:g}",
        metavar="F",
        help=f"time step / shortest mean free time (default {L.DEFAULT_TIME_STEP:g})",
    )
    run.add_argument(
        "--sample-every",
        default=f"{L.DEFAULT_SAMPLE_EVERY:g}",
        metavar="C",
        help=f"collisions per particle per sample (default {L.DEFAULT_SAMPLE_EVERY:g})",
    )
    run.add_argument("--workers", default=None, metavar="N", help="replicas run at once (default: all cores)")
    safety = parser.add_argument_group("checkpoints")
    safety.add_argument(
        "--checkpoint", metavar="FILE", help="save the full state here periodically and on SIGINT/SIGTERM"
    )
    safety.add_argument("--checkpoint-interval", default="30", metavar="SECONDS", help="seconds between checkpoints")
    safety.add_argument("--resume", metavar="FILE", help="continue the run saved in FILE")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def build_config(args):
    from ..esmc import RunConfig

    protocol = args.protocol
    rates = args.shear_rates
    cpp = args.collisions_per_particle
    try:
        return RunConfig(
            particles=_common.integer("particles", args.particles),
            replicas=_common.integer("replicas", args.replicas),
            seed=_common.integer("seed", args.seed),
            protocol=protocol,
            shear_rates=None if rates is None else tuple(finite_float("shear-rate", r) for r in rates),
            collisions_per_particle=None if cpp is None else finite_float("collisions-per-particle", cpp),
            target_error=None if args.target_error is None else finite_float("target-error", args.target_error),
            target_quantity=args.quantity,
            **(
                {}
                if args.weissenberg is None
                else {"weissenberg": tuple(finite_float("weissenberg", w) for w in args.weissenberg.split(","))}
            ),
            max_time=None if args.max_time is None else finite_float("max-time", args.max_time),
            warmup=None if args.warmup is None else finite_float("warmup", args.warmup),
            time_step=finite_float("time-step", args.time_step),
            sample_every=finite_float("sample-every", args.sample_every),
            workers=_common.integer("workers", args.workers) if args.workers is not None else (os.cpu_count() or 1),
        )
    except ParameterError as exc:
        flag = {"shear_rates": "shear-rate", "target_quantity": "quantity"}.get(exc.field, exc.field.replace("_", "-"))
        raise ParameterError(flag, exc.value, exc.allowed) from None


def _writable_file(field, path) -> Path:
    """Fail now, before any simulation time is spent, if ``path`` cannot be written."""
    p = Path(path)
    if p.exists() and p.is_dir():
        raise ParameterError(field, str(path), "a file path, not a directory")
    directory = p.parent if str(p.parent) else Path(".")
    if not directory.is_dir():
        raise ParameterError(field, str(path), "a path in an existing directory")
    from ..outputs import probe

    try:
        probe(directory)
    except OSError as exc:
        raise ParameterError(field, str(path), f"in a writable directory with free space ({exc.strerror})") from None
    return p


def run(args) -> int:
    from ..esmc import Simulator

    mixture = theory.build_mixture(args)
    config = build_config(args)
    names = _common.unique(args.theories or theory.default_theories(mixture.dim))
    theories = [_common.plugin("theory", n) for n in names]
    chi = _common.plugin("chi", args.chi) if args.chi is not None else None
    thermostat = _common.plugin("thermostat", args.thermostat)
    interval = finite_float("checkpoint-interval", args.checkpoint_interval)
    if interval <= 0:
        raise ParameterError("checkpoint-interval", args.checkpoint_interval, "> 0 seconds")
    resume = args.resume
    if resume is not None and not Path(resume).is_file():
        raise ParameterError("resume", resume, "an existing checkpoint file")
    checkpoint = args.checkpoint if args.checkpoint is not None else resume
    if checkpoint is not None:
        checkpoint = _writable_file("checkpoint", checkpoint)
    sim = Simulator(mixture, chi=chi, thermostat=thermostat, theories=theories)
    config = sim.resolve(config)
    if resume is not None:
        from ..esmc import checkpoint as ckpt

        ckpt.check_compatible(ckpt.read_metadata(resume), sim.metadata(config), resume)
    config.species_counts(float(mixture.x1))
    config.check_fits_in_memory(mixture.dim)

    stop = _common.StopFlag()
    previous = stop.install()
    bar, update = _common.progress_bar(
        args.quiet,
        total=1.0,
        unit="coll/particle",
        delay=2.0,
        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} collisions per particle [{elapsed}<{remaining}]",
    )
    try:
        result = sim.run(
            config,
            progress=update,
            checkpoint=checkpoint,
            checkpoint_interval=interval,
            resume=resume,
            should_stop=stop,
        )
    except Interrupted as exc:
        sys.stderr.write(_common.error_line(f"interrupted: {exc}") + "\n")
        return _common.EXIT_INTERRUPTED
    finally:
        if bar is not None:
            bar.close()
        stop.restore(previous)

    out = result.as_dict()
    payload = {
        "mixture": mixture.as_dict(),
        "chi": sim.pair_correlation.name,
        "thermostat": sim.thermostat.name,
        "config": sim.metadata(config)["config"],
        **out,
    }
    if args.json:
        _common.emit_json(payload)
    else:
        print(theory.mixture_line(mixture, sim.pair_correlation.name, sim.thermostat.name))
        lengths = ", ".join(f"{c:.0f}" for c in result.lengths)
        print(
            f"ESMC: {config.protocol}, a* = {', '.join(_common.fmt(a) for a in config.shear_rates)} "
            f"({lengths} collisions per particle), {config.particles} particles x {config.replicas} replicas, "
            f"{out['collisions']} collisions, {out['wall_time_s']:.1f} s"
        )
        if result.target is not None:
            t = result.target
            reached = "-" if t.relative_error is None else f"{100 * t.relative_error:.3g} %"
            print(
                f"target: {t.quantity} to {100 * t.target_error:g} %: reached {reached} in {t.rounds} round(s), "
                f"{'met' if t.met else 'NOT MET (' + t.stopped + ')'}"
            )
        headers = ["quantity", "ESMC", "+-"] + list(out["theory"])
        rows = []
        for q in QUANTITIES:
            rows.append(
                [q, "-" if out[q] is None else out[q], "-" if out[q + "_err"] is None else out[q + "_err"]]
                + [out["theory"][t].get(q, "-") for t in out["theory"]]
            )
        print(_common.table(headers, rows))
        if not result.converged:
            print(
                f"NOT CONVERGED: {len(result.warnings)} warning(s) on stderr; the values and errors above "
                "are not trustworthy"
            )
    return finish(result)


def finish(result) -> int:
    """The warnings of an unconverged result on stderr, and the exit status: 0, or 3 if not converged."""
    if result.converged:
        return _common.EXIT_OK
    _common.write_warnings(result.warnings or ["not converged"])
    return _common.EXIT_UNCONVERGED
