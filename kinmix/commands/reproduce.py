"""``kinmix reproduce figN``: run one of the shipped scenes, the figures of the paper.

``fig1`` ... ``fig5`` are the scenes in ``kinmix/scenes/`` (see
``docs/figures/``), beside ``lognormal``, the example study of
``docs/polydisperse.md``, and ``bath``, eta*(alpha) for the Gaussian thermostat and the
stochastic bath (``docs/figures/bath.md``); the options are those of ``kinmix run``.
"""

from __future__ import annotations

from kinmix.commands import run as run_command

NAME = "reproduce"
HELP = "reproduce a figure of the paper (fig1 ... fig5) or a shipped study (lognormal, bath): CSV, JSON, PNG and PDF"

#: the shipped scenes (kinmix/scenes/<name>.toml)
FIGURES = ("fig1", "fig2", "fig3", "fig4", "fig5", "lognormal", "bath")


def add_arguments(parser) -> None:
    parser.add_argument("figure", choices=FIGURES, metavar="FIGURE", help="which figure: " + ", ".join(FIGURES))
    run_command.add_run_options(parser)


def run(args) -> int:
    # the command's own layer loads when it runs: the CLI imports every command module to build its parser
    from kinmix.scenes import scene as scenes

    loaded = scenes.load_builtin(args.figure, quick=args.quick)
    return run_command.execute(loaded, args)
