"""``kinmix simulate``: ESMC solution of the Enskog equation for one mixture in simple shear flow."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from kinmix.commands import _common, theory
from kinmix.errors import Interrupted, ParameterError
from kinmix.esmc import RunConfig
from kinmix.outputs import probe
from kinmix.parameters import add_options, cli_field, finite_number, from_command_line, spelled

NAME = "simulate"
HELP = "ESMC simulation of the heated simple shear flow: measured eta*, eta_k*, eta_c*, T1/T2, zeta* with errors"

#: the run settings this command takes, as declared in kinmix.parameters
RUN_OPTIONS = (
    "particles",
    "replicas",
    "seed",
    "protocol",
    "shear_rates",
    "weissenberg",
    "collisions_per_particle",
    "target_error",
    "target_quantity",
    "max_time",
    "warmup",
    "time_step",
    "sample_every",
    "majorant",
    "workers",
)


def add_arguments(parser) -> None:
    theory.add_arguments(parser)
    run = parser.add_argument_group("simulation (run lengths in collisions per particle, never seconds)")
    add_options(
        run, RUN_OPTIONS, defaults={"workers": None}, helps={"workers": "replicas run at once (default: every core)"}
    )
    safety = parser.add_argument_group("checkpoints")
    safety.add_argument(
        "--checkpoint", metavar="FILE", help="save the full state here periodically and on SIGINT/SIGTERM"
    )
    safety.add_argument("--checkpoint-interval", default="30", metavar="SECONDS", help="seconds between checkpoints")
    safety.add_argument("--resume", metavar="FILE", help="continue the run saved in FILE")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def build_config(args):
    """The :class:`~kinmix.esmc.RunConfig` of the command line; errors name the command-line option."""
    with spelled(cli_field):
        given = {name: from_command_line(args, name) for name in RUN_OPTIONS}
        if given["workers"] is None:
            given["workers"] = os.cpu_count() or 1
        return RunConfig(**{k: v for k, v in given.items() if v is not None})  # None: RunConfig's default


def check_run_size(config, mixture) -> None:
    """Refuse now a run too big for memory or, in a binary, with too few particles of a species
    (the simulator counts the species of a larger mixture itself)."""
    with spelled(cli_field):
        if mixture.n_species == 2:
            config.species_counts(float(mixture.x1))
        config.check_fits_in_memory(mixture.dim)


def _writable_file(field, path) -> Path:
    """Fail now, before any simulation time is spent, if ``path`` cannot be written."""
    p = Path(path)
    if p.exists() and p.is_dir():
        raise ParameterError(field, str(path), "a file path, not a directory")
    directory = p.parent if str(p.parent) else Path(".")
    if not directory.is_dir():
        raise ParameterError(field, str(path), "a path in an existing directory")

    try:
        probe(directory)
    except OSError as exc:
        raise ParameterError(field, str(path), f"in a writable directory with free space ({exc.strerror})") from None
    return p


def run(args) -> int:
    from kinmix.esmc import Simulator  # numba: after the arguments are checked
    from kinmix.esmc.estimate import QUANTITIES  # scipy, with the simulator

    mixture = theory.build_mixture(args)
    config = build_config(args)
    thermostat = theory.configured_thermostat(args)
    names = _common.unique(args.theories or theory.theories_for(thermostat, theory.default_theories(mixture.dim)))
    theories = [_common.plugin("theory", n) for n in names]
    chi = _common.plugin("chi", args.chi) if args.chi is not None else None
    interval = finite_number("checkpoint-interval", args.checkpoint_interval)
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
        from kinmix.esmc import checkpoint as ckpt  # numba, as the simulator

        ckpt.check_compatible(ckpt.read_metadata(resume), sim.metadata(config), resume)
    check_run_size(config, mixture)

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
        "mixture": theory.mixture_record(mixture),
        "chi": sim.pair_correlation.name,
        "thermostat": sim.thermostat.spec(),
        "config": sim.metadata(config)["config"],
        **out,
    }
    if args.json:
        _common.emit_json(payload)
    else:
        print(theory.mixture_line(mixture, sim.pair_correlation.name, sim.thermostat.spec()))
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
        print(_common.table(["species", "T_i/T", "+-", "eta_k_i*", "+-"], _species_rows(out)))
        if not result.converged:
            print(
                f"NOT CONVERGED: {len(result.warnings)} warning(s) on stderr; the values and errors above "
                "are not trustworthy"
            )
    return finish(result)


def _species_rows(out) -> list:
    """One row per species: the measured ``T_i/T`` and ``eta_k_i*`` with their errors (``-`` where a run
    resumed from old binary sample tables has no ``eta_k_i*``)."""
    rows = []
    for i, (t, t_err) in enumerate(zip(out["temperatures"], out["temperatures_err"])):
        k, k_err = (out["eta_k_species"][i], out["eta_k_species_err"][i]) if "eta_k_species" in out else (None, None)
        rows.append([i + 1] + ["-" if v is None else v for v in (t, t_err, k, k_err)])
    return rows


def finish(result) -> int:
    """The warnings of an unconverged result on stderr, and the exit status: 0, or 3 if not converged."""
    if result.converged:
        return _common.EXIT_OK
    _common.write_warnings(result.warnings or ["not converged"])
    return _common.EXIT_UNCONVERGED
