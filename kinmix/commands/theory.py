"""``kinmix theory``: the reduced shear viscosity of one mixture from the kinetic theories."""

from __future__ import annotations

import contextlib
import re

from kinmix import fields, registry
from kinmix.commands import _common
from kinmix.commands._common import UsageError
from kinmix.errors import ParameterError
from kinmix.parameters import add_options, cli_field, from_command_line, spelled
from kinmix.registry import DEFAULT_CHI, DEFAULT_THERMOSTAT
from kinmix.theory.evaluation import evaluate
from kinmix.theory.mixture import Mixture

NAME = "theory"
HELP = "shear viscosity of one mixture from the kinetic theories (every registered one, see 'kinmix plugins')"

ALPHAS = ("alpha11", "alpha22", "alpha12")
#: a mixture of s species: one --species each, --alpha-pair for single pairs
SPECIES_OPTIONS = ("species", "alpha_pair")
#: the thermostats' parameters (kinmix.parameters.THERMOSTAT), for the thermostat that has them
THERMOSTAT_OPTIONS = ("friction", "bath_temperature")
#: the mixture's options, as declared in kinmix.parameters
MIXTURE_OPTIONS = ("x1", "mass_ratio", "diameter_ratio", "phi", "alpha") + ALPHAS + ("dim",) + SPECIES_OPTIONS
RATIOS = ("x1", "mass_ratio", "diameter_ratio", "phi")
ALPHA_HELP = "the coefficient of normal restitution of every pair (a binary's three; with --species, all s(s+1)/2)"
#: the binary's options that --species replaces
BINARY_OPTIONS = ("x1", "mass_ratio", "diameter_ratio") + ALPHAS


def default_theories(dim: int) -> list[str]:
    """Theories shown when no ``--theory`` is given: every registered one for ``dim``
    (:func:`kinmix.registry.default_theories`; SM exists for spheres only)."""
    return registry.default_theories(dim)


def add_arguments(parser) -> None:
    mixture = parser.add_argument_group(
        "mixture (species 2 is the unit of mass and length; or --species, once per species)"
    )
    add_options(mixture, MIXTURE_OPTIONS, required=("phi",), helps={"alpha": ALPHA_HELP})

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
    add_options(models, THERMOSTAT_OPTIONS, defaults={name: None for name in THERMOSTAT_OPTIONS})
    add_theory_options(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")


#: the attribute of the parsed arguments that holds a theory parameter's text
THEORY_DEST = "theory_parameter_{}"


def add_theory_options(parser) -> None:
    """An option for each parameter the registered theories declare (``KineticTheory.parameters``,
    :func:`kinmix.registry.theory_parameters`), e.g. ``--order``; kept as text until the theories are known."""
    declared = registry.theory_parameters()
    if not declared:
        return
    group = parser.add_argument_group("theory parameters (each for the theories that declare it)")
    for name, (p, owners) in declared.items():
        if p.flag is None:
            continue
        text = f"{p.help}; {p.allowed()} (default {p.shown_default().replace('`', '')}; theories: {', '.join(owners)})"
        group.add_argument(
            p.flag, dest=THEORY_DEST.format(name), metavar=p.metavar, type=str, help=text.replace("%", "%%")
        )


def configured_theories(args, names):
    """The theories ``names``, each with the theory options given that it declares; an option that no
    theory of ``names`` declares is a ``ParameterError`` naming it."""
    declared = registry.theory_parameters()
    given = {name: getattr(args, THEORY_DEST.format(name), None) for name in declared}
    given = {name: text for name, text in given.items() if text is not None}
    theories = [_common.plugin("theory", name) for name in names]
    for name, text in given.items():
        p, owners = declared[name]
        field = p.flag.lstrip("-") if p.flag else name
        if not any(name in {q.name for q in t.parameters} for t in theories):
            raise ParameterError(field, text, f"given with a theory that has it ({', '.join(owners)})")
    out = []
    for theory in theories:
        own = {p.name: p for p in theory.parameters}
        values = {}
        for name, text in given.items():
            if name in own:
                p = own[name]
                values[name] = p.parse(text, p.flag.lstrip("-") if p.flag else name)
        out.append(theory.configured(**values))
    return out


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


def given(args, name: str) -> bool:
    return getattr(args, name, None) is not None


def build_mixture(args):
    """The :class:`~kinmix.Mixture` of the command line; errors name the command-line option."""
    if given(args, "species"):
        return species_mixture(args)
    if given(args, "alpha_pair"):
        raise UsageError("argument --alpha-pair: only with --species (for a binary: --alpha11, --alpha22, --alpha12)")
    missing = [f"--{cli_field(name)}" for name in RATIOS if not given(args, name)]
    if missing:
        raise UsageError("the following arguments are required: " + ", ".join(missing) + " (or --species)")
    with spelled(spelling(args)):
        dim = from_command_line(args, "dim")
        numbers = {name: from_command_line(args, name) for name in RATIOS}
        alphas = restitution(args)
        return Mixture.from_ratios(dim=dim, **numbers, **alphas)


def species_mixture(args, defaults=None):
    """The mixture of the ``--species`` options, ``--alpha`` and ``--alpha-pair`` its restitution matrix;
    ``defaults`` (``phi``, ``alpha``, ``dim``) stand for those options where not given."""
    clash = [f"--{cli_field(name)}" for name in BINARY_OPTIONS if given(args, name)]
    if clash:
        raise UsageError(f"argument --species: not allowed with argument {clash[0]}")
    with spelled(cli_field):
        species = from_command_line(args, "species")
        if len(species) < 2:
            raise ParameterError("species", args.species[0], "given at least twice, once per species")
        pairs = from_command_line(args, "alpha_pair") or ()
        common, phi, dim = (option_or(args, name, defaults) for name in ("alpha", "phi", "dim"))
    alpha = restitution_matrix(common, pairs, args.alpha_pair or (), len(species))
    with spelled_species(args.species):
        return Mixture.from_species(species, phi=phi, alpha=alpha, dim=dim)


def option_or(args, name: str, defaults):
    """The option ``name`` as given, else its value in ``defaults`` (``None``: not there either)."""
    value = from_command_line(args, name)
    return value if value is not None or defaults is None else defaults.get(name)


def restitution_matrix(common, pairs, texts, s: int) -> list[list[float]]:
    """``alpha_ij``: ``common`` everywhere, then each ``(I, J, A)`` of ``pairs`` (typed as ``texts``)
    at (I, J) and (J, I)."""
    matrix: list[list[float | None]] = [[common] * s for _ in range(s)]
    seen: set[tuple[int, int]] = set()
    for (i, j, a), text in zip(pairs, texts):
        if max(i, j) > s:
            raise ParameterError("alpha-pair", text, f"I,J=A with I and J in 1..{s} (the species given)")
        if (min(i, j), max(i, j)) in seen:
            raise ParameterError("alpha-pair", text, "each pair once (I,J and J,I are the same pair)")
        seen.add((min(i, j), max(i, j)))
        matrix[i - 1][j - 1] = matrix[j - 1][i - 1] = a
    missing = [f"{i + 1},{j + 1}" for i in range(s) for j in range(i, s) if matrix[i][j] is None]
    if missing:
        raise UsageError(
            "alpha: not given; use --alpha, or --alpha-pair for every pair (missing: " + " ".join(missing) + ")"
        )
    return [[float(a) for a in row if a is not None] for row in matrix]


_SPECIES_FIELD = re.compile(r"species\[(\d+)\]\.(x|m|sigma)")


@contextlib.contextmanager
def spelled_species(texts):
    """A library error on ``species[k].x`` (and the like) as the ``--species`` option typed, ``species.x``
    (their sum) as the mole fractions; the others as their options name them."""
    try:
        yield
    except ParameterError as exc:
        entry = _SPECIES_FIELD.fullmatch(exc.field)
        if entry is not None:
            k, name = int(entry.group(1)), entry.group(2)
            raise ParameterError("species", texts[k], f"{exc.allowed} ({name} of species {k + 1})") from None
        if exc.field == "species.x":
            raise ParameterError("species", f"x summing to {exc.value!r}", exc.allowed) from None
        raise ParameterError(cli_field(exc.field.split("[")[0]), exc.value, exc.allowed) from None


def compute(args):
    """``(mixture, chi name, thermostat name, result rows)`` for the parsed arguments."""
    mixture = build_mixture(args)
    thermostat = configured_thermostat(args)
    names = _common.unique(args.theories or theories_for(thermostat, default_theories(mixture.dim)))
    theories = configured_theories(args, names)
    chi_name = args.chi if args.chi is not None else registry.default_chi(mixture.dim)
    pair_correlation = _common.plugin("chi", chi_name)
    try:
        results = evaluate(mixture, theories=theories, chi=pair_correlation, thermostat=thermostat)
    except (ArithmeticError, FloatingPointError) as exc:
        raise _common.CommandFailed(f"theory evaluation failed: {exc}") from None
    rows = []
    for name, result in zip(names, results):
        row = result_row(result, mixture.n_species)
        row["theory"] = name
        _common.require_finite(f"theory {name!r}", row)
        rows.append(row)
    return mixture, chi_name, thermostat.spec(), rows


def configured_thermostat(args):
    """The ``--thermostat`` plugin with the thermostat options given (``--friction``, ...); an option
    the thermostat has not is a ``ParameterError`` naming it."""
    thermostat = _common.plugin("thermostat", args.thermostat)
    with spelled(cli_field):
        given = {name: from_command_line(args, name) for name in THERMOSTAT_OPTIONS if given_option(args, name)}
        return thermostat.configured(**given)


def given_option(args, name: str) -> bool:
    return getattr(args, name, None) is not None


def theories_for(thermostat, names) -> list[str]:
    """The default theories that include ``thermostat`` (``Thermostat.theories``; ``None``: all)."""
    return list(names) if thermostat.theories is None else [n for n in names if n in thermostat.theories]


def result_row(result, n_species: int) -> dict:
    """``TheoryResult.as_dict()``; ``temperature_ratio`` (T1/T2) for a binary only."""
    row = result.as_dict()
    if n_species != 2:
        del row["temperature_ratio"]
    return row


def mixture_record(mixture) -> dict:
    """``Mixture.as_dict()`` with ``species`` (a list of ``{x, m, sigma}``) and ``alpha`` (``alpha_ij``)
    for any number of species: a binary's from its fields."""
    out = mixture.as_dict()
    if mixture.species is None:
        out["species"] = [
            {"x": float(x), "m": float(m), "sigma": float(sigma)}
            for x, m, sigma in zip(mixture.x, mixture.masses, mixture.diameters)
        ]
        out["alpha"] = mixture.alpha_ij.tolist()
    return out


def mixture_line(mixture, chi_name: str, thermostat: str) -> str:
    f = _common.fmt
    if mixture.n_species != 2:
        return (
            f"mixture: d={mixture.dim} species={mixture.n_species} phi={f(float(mixture.phi))} "
            f"alpha={common_alpha(mixture)} chi={chi_name} thermostat={thermostat}"
        )
    m = mixture.as_dict()
    return (
        f"mixture: d={m['dim']} x1={f(m['x1'])} m1/m2={f(m['mass_ratio'])} "
        f"sigma1/sigma2={f(m['diameter_ratio'])} phi={f(m['phi'])} alpha11={f(m['alpha11'])} "
        f"alpha22={f(m['alpha22'])} alpha12={f(m['alpha12'])} chi={chi_name} thermostat={thermostat}"
    )


def common_alpha(mixture) -> str:
    """The restitution coefficient of every pair, or ``alpha_ij`` when they differ (their table follows)."""
    values = set(mixture.alpha_ij.ravel().tolist())
    return _common.fmt(values.pop()) if len(values) == 1 else "alpha_ij"


def species_lines(mixture, rows) -> list[str]:
    """For s > 2: one row per species (x_i, m_i, sigma_i, T_i/T, each theory's eta_k_i*), and ``alpha_ij``
    as a table when the pairs differ."""
    theories = [r["theory"] for r in rows]
    body = [
        [str(i + 1), float(x), float(m), float(sigma), rows[0]["temperatures"][i]]
        + [r["eta_k_species"][i] for r in rows]
        for i, (x, m, sigma) in enumerate(zip(mixture.x, mixture.masses, mixture.diameters))
    ]
    headers = ["species", "x", "m", "sigma", "T_i/T"] + [f"eta_k_i*:{t}" for t in theories]
    lines = ["", _common.table(headers, body)]
    if common_alpha(mixture) == "alpha_ij":
        alpha = mixture.alpha_ij
        n = mixture.n_species
        pairs = [[f"alpha_{i + 1}j"] + [float(a) for a in alpha[i]] for i in range(n)]
        lines += ["", _common.table(["alpha_ij"] + [str(j + 1) for j in range(n)], pairs)]
    return lines


def run(args) -> int:
    mixture, chi_name, thermostat, rows = compute(args)
    if args.json:
        _common.emit_json(
            {"mixture": mixture_record(mixture), "thermostat": thermostat, "chi": chi_name, "results": rows}
        )
        return _common.EXIT_OK
    print(mixture_line(mixture, chi_name, thermostat))
    if mixture.n_species == 2:
        headers = ["theory", "eta*", "eta_k*", "eta_c*", "T1/T2", "zeta*"]
        keys = list(fields.SCALARS)
    else:
        headers = ["theory", "eta*", "eta_k*", "eta_c*", "zeta*"]
        keys = [k for k in fields.SCALARS if k != "temperature_ratio"]
    print(_common.table(headers, [[r["theory"]] + [r[k] for k in keys] for r in rows]))
    if mixture.n_species != 2:
        print("\n".join(species_lines(mixture, rows)))
    return _common.EXIT_OK
