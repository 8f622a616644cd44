"""``kinmix theory``: the reduced shear viscosity of one mixture from the kinetic theories."""

from __future__ import annotations

from ..errors import ParameterError
from ..registry import DEFAULT_CHI, DEFAULT_THERMOSTAT
from . import _common
from ._common import UsageError, finite_float

NAME = "theory"
HELP = "shear viscosity of one mixture from the kinetic theories (every registered one, see 'kinmix plugins')"

ALPHAS = ("alpha11", "alpha22", "alpha12")

#: the mixture's parameter names as the command line spells them
_CLI_FIELDS = {
    "mass_ratio": "mass-ratio",
    "m1": "mass-ratio",
    "m2": "mass-ratio",
    "diameter_ratio": "diameter-ratio",
    "sigma1": "diameter-ratio",
    "sigma2": "diameter-ratio",
}


def default_theories(dim: int) -> list[str]:
    """Theories shown when no ``--theory`` is given: every registered one for ``dim``
    (:func:`kinmix.registry.default_theories`; SM exists for spheres only)."""
    from .. import registry

    return registry.default_theories(dim)


def add_arguments(parser) -> None:
    mixture = parser.add_argument_group("mixture (species 2 is the unit of mass and length)")
    _common.add_number(mixture, "--x1", required=True, help="mole fraction of species 1, in (0, 1)")
    _common.add_number(mixture, "--mass-ratio", required=True, help="m1/m2, > 0")
    _common.add_number(mixture, "--diameter-ratio", required=True, help="sigma1/sigma2, > 0")
    _common.add_number(
        mixture,
        "--phi",
        required=True,
        help="total solid volume fraction, in (0, 1) and below the pair correlation's limit",
    )
    _common.add_number(mixture, "--alpha", help="all three restitution coefficients, in (0, 1]")
    for name in ALPHAS:
        _common.add_number(mixture, f"--{name}", help=f"{name}, overrides --alpha")
    mixture.add_argument("--dim", type=str, default="3", metavar="D", help="dimension: 3 spheres (default), 2 disks")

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
    common = finite_float("alpha", args.alpha) if args.alpha is not None else None
    given = {name: finite_float(name, getattr(args, name)) for name in ALPHAS if getattr(args, name) is not None}
    missing = [name for name in ALPHAS if name not in given]
    if common is None and missing:
        raise UsageError(
            "alpha: not given; use --alpha, or all of --alpha11, --alpha22 and --alpha12 "
            "(missing: " + ", ".join(f"--{m}" for m in missing) + ")"
        )
    return {name: given.get(name, common) for name in ALPHAS}


def build_mixture(args):
    """The :class:`~kinmix.Mixture` of the command line; errors name the command-line option."""
    from ..mixture import Mixture

    dim = _common.dimension(args.dim)
    numbers = {
        field: finite_float(_common.field_name(flag), getattr(args, field))
        for field, flag in (
            ("x1", "--x1"),
            ("mass_ratio", "--mass-ratio"),
            ("diameter_ratio", "--diameter-ratio"),
            ("phi", "--phi"),
        )
    }
    alphas = restitution(args)
    individual = {name for name in ALPHAS if getattr(args, name) is not None}
    try:
        return Mixture.from_ratios(dim=dim, **numbers, **alphas)
    except ParameterError as exc:
        field = _CLI_FIELDS.get(exc.field, exc.field)
        if field in ALPHAS and field not in individual:
            field = "alpha"
        raise ParameterError(field, exc.value, exc.allowed) from None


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
