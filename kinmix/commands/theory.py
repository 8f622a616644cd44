"""``kinmix theory``: the reduced shear viscosity of one mixture from the kinetic theories."""

from __future__ import annotations

from ..parameters import add_options, cli_field, from_command_line, spelled
from ..registry import DEFAULT_CHI, DEFAULT_THERMOSTAT
from . import _common
from ._common import UsageError

NAME = "theory"
HELP = "shear viscosity of one mixture from the kinetic theories (every registered one, see 'kinmix plugins')"

ALPHAS = ("alpha11", "alpha22", "alpha12")
#: the mixture's options, as declared in kinmix.parameters
MIXTURE_OPTIONS = ("x1", "mass_ratio", "diameter_ratio", "phi", "alpha") + ALPHAS + ("dim",)
RATIOS = ("x1", "mass_ratio", "diameter_ratio", "phi")


def default_theories(dim: int) -> list[str]:
    """Theories shown when no ``--theory`` is given: every registered one for ``dim``
    (:func:`kinmix.registry.default_theories`; SM exists for spheres only)."""
    from .. import registry

    return registry.default_theories(dim)


def add_arguments(parser) -> None:
    mixture = parser.add_argument_group("mixture (species 2 is the unit of mass and length)")
    add_options(mixture, MIXTURE_OPTIONS, required=RATIOS)

    models = parser.add_argument_group("models (registered plugins, see 'kinmix plugins')")
    models.add_argument(
        "--theory",
        dest="theories",
        action="append",
        metavar="NAME",
        help="kinetic theory, repeatable (default: every registered theory of the dimension)",
    )
    models.add_argument(
        "--chi",
        metavar="NAME",
        help=f"pair correlation at contact (default: {DEFAULT_CHI[3]} for d=3, {DEFAULT_CHI[2]} for d=2)",
    )
    models.add_argument(
        "--thermostat",
        default=DEFAULT_THERMOSTAT,
        metavar="NAME",
        help=f"driving of the homogeneous state (default: {DEFAULT_THERMOSTAT})",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")


def restitution(args) -> dict:
    """``alpha11, alpha22, alpha12``: ``--alpha`` for all three, each overridable."""
    common = from_command_line(args, "alpha")
    given = {name: from_command_line(args, name) for name in ALPHAS if getattr(args, name) is not None}
    missing = [name for name in ALPHAS if name not in given]
    if common is None and missing:
        raise UsageError(
            "alpha: not given; use --alpha, or all of --alpha11, --alpha22 and --alpha12 "
            "(missing: " + ", ".join(f"--{m}" for m in missing) + ")"
        )
    return {name: given.get(name, common) for name in ALPHAS}


def spelling(args):
    """How this command line names a library field: its option; a coefficient set through ``--alpha`` as that."""
    individual = {name for name in ALPHAS if getattr(args, name, None) is not None}

    def spell(field: str) -> str:
        if field in ALPHAS and field not in individual:
            return "alpha"
        return cli_field(field)

    return spell


def build_mixture(args):
    """The :class:`~kinmix.Mixture` of the command line; errors name the command-line option."""
    from ..mixture import Mixture

    with spelled(spelling(args)):
        dim = from_command_line(args, "dim")
        numbers = {name: from_command_line(args, name) for name in RATIOS}
        alphas = restitution(args)
        return Mixture.from_ratios(dim=dim, **numbers, **alphas)


def compute(args):
    """``(mixture, chi name, thermostat name, result rows)`` for the parsed arguments."""
    from .. import registry
    from ..theory import evaluate

    mixture = build_mixture(args)
    names = _common.unique(args.theories or default_theories(mixture.dim))
    theories = [_common.plugin("theory", name) for name in names]
    chi_name = args.chi if args.chi is not None else registry.default_chi(mixture.dim)
    pair_correlation = _common.plugin("chi", chi_name)
    thermostat = _common.plugin("thermostat", args.thermostat)
    try:
        results = evaluate(mixture, theories=theories, chi=pair_correlation, thermostat=thermostat)
    except (ArithmeticError, FloatingPointError) as exc:
        raise _common.CommandFailed(f"theory evaluation failed: {exc}") from None
    rows = []
    for name, result in zip(names, results):
        row = result.as_dict()
        row["theory"] = name
        _common.require_finite(f"theory {name!r}", row)
        rows.append(row)
    return mixture, chi_name, args.thermostat, rows


def mixture_line(mixture, chi_name: str, thermostat: str) -> str:
    m = mixture.as_dict()
    f = _common.fmt
    return (
        f"mixture: d={m['dim']} x1={f(m['x1'])} m1/m2={f(m['mass_ratio'])} "
        f"sigma1/sigma2={f(m['diameter_ratio'])} phi={f(m['phi'])} alpha11={f(m['alpha11'])} "
        f"alpha22={f(m['alpha22'])} alpha12={f(m['alpha12'])} chi={chi_name} thermostat={thermostat}"
    )


def run(args) -> int:
    mixture, chi_name, thermostat, rows = compute(args)
    if args.json:
        _common.emit_json({"mixture": mixture.as_dict(), "thermostat": thermostat, "chi": chi_name, "results": rows})
        return _common.EXIT_OK
    print(mixture_line(mixture, chi_name, thermostat))
    print(
        _common.table(
            ["theory", "eta*", "eta_k*", "eta_c*", "T1/T2", "zeta*"],
            [[r["theory"], r["eta"], r["eta_k"], r["eta_c"], r["temperature_ratio"], r["zeta"]] for r in rows],
        )
    )
    return _common.EXIT_OK
