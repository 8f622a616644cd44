"""The documentation's parameter tables, written from the declarations of :mod:`kinmix.parameters`.

``python -m kinmix.parameter_tables --markdown`` prints every table after a
``<!-- parameters: NAME -->`` line; the pages hold each between that line and
``<!-- parameters: end -->``, and ``tests/scenes/test_parameters.py`` keeps them
equal to what is printed here.  ``--write PAGE...`` rewrites those tables in
the pages after a declaration changed.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from kinmix.parameters import MIXTURE, RUN, SIZE_DISTRIBUTION, SPECIES, THERMOSTAT, Parameter

#: the mixture's keys a scene must give
REQUIRED = ("x1", "mass_ratio", "diameter_ratio", "phi")


def _row(*cells: str) -> str:
    return "| " + " | ".join(cells) + " |"


def _header(*names: str) -> list[str]:
    return [_row(*names), _row(*("---" for _ in names))]


def _help(p: Parameter, same_as: str) -> str:
    return p.help or f"as {same_as}"


def scene_mixture() -> str:
    lines = _header("key", "type", "range")
    for p in MIXTURE.values():
        if p.key is None:
            continue
        if p.name == "dim":
            lines.append(_row("`dim`", "integer", "3 (spheres, default) or 2 (disks)"))
            continue
        if p.value_type == "pair":
            lines.append(
                _row(
                    f"`{p.key}`",
                    "list of `[i, j, a]`",
                    "with `[[species]]` or `[size_distribution]`: alpha_ij of the species i and j (numbered "
                    f"from 1; alpha_ji the same), overriding alpha; a {p.interval().removeprefix('in ')}",
                )
            )
            continue
        described = "number or list" + (", *required*" if p.name in REQUIRED else "")
        lines.append(_row(f"`{p.key}`", described, f"{_help(p, '`alpha11`')}, {p.allowed()}"))
    return "\n".join(lines)


def scene_simulation() -> str:
    lines = _header("key", "type", "default", "unit", "meaning")
    for p in RUN.values():
        if p.key is not None:
            lines.append(_row(f"`{p.key}`", _scene_type(p), p.shown_default(), p.unit, p.help))
    return "\n".join(lines)


def scene_species() -> str:
    lines = _header("key", "type", "range")
    for p in SPECIES.values():
        lines.append(_row(f"`{p.key}`", "number or list, *required*", f"{p.help}, {p.allowed()}"))
    return "\n".join(lines)


def scene_size_distribution() -> str:
    lines = _header("key", "type", "default", "meaning")
    for p in SIZE_DISTRIBUTION.values():
        kind = f"integer or list in [{p.low}, {p.high}]" if p.many else _scene_type(p)
        kind += ", *required*" if p.name in ("kind", "mean", "order") else ""
        lines.append(_row(f"`{p.key}`", kind, p.shown_default(), p.help))
    return "\n".join(lines)


def cli_mixture() -> str:
    lines = _header("option", "value", "meaning")
    for p in MIXTURE.values():
        value = "3 (default) or 2" if p.name == "dim" else p.allowed()
        if p.name == "phi":
            value += ", required"
        elif p.name in REQUIRED:
            value += ", required without `--species`"
        lines.append(_row(f"`{p.flag} {p.metavar}`", value, _help(p, "`--alpha11`")))
    return "\n".join(lines)


def cli_run() -> str:
    lines = _header("option", "value", "default", "unit", "meaning")
    for p in RUN.values():
        if p.flag is not None:
            lines.append(_row(f"`{p.flag} {p.metavar}`", p.allowed(), p.shown_default(), p.unit, p.help))
    return "\n".join(lines)


def cli_thermostat() -> str:
    lines = _header("option", "value", "default", "unit", "meaning")
    for p in THERMOSTAT.values():
        lines.append(_row(f"`{p.flag} {p.metavar}`", p.allowed(), p.shown_default(), p.unit, p.help))
    return "\n".join(lines)


def _scene_type(p: Parameter) -> str:
    if p.value_type == "boolean":
        return "boolean"
    if p.value_type == "choice":
        return ", ".join(f'`"{c}"`' for c in p.choices)
    if p.value_type == "integer":
        return p.allowed()
    return ("number or list " if p.many else "number ") + p.interval()


#: every table, by the name the pages mark it with
TABLES = {
    "scene-mixture": scene_mixture,
    "scene-species": scene_species,
    "scene-size-distribution": scene_size_distribution,
    "scene-simulation": scene_simulation,
    "cli-mixture": cli_mixture,
    "cli-run": cli_run,
    "cli-thermostat": cli_thermostat,
}


def markdown() -> str:
    """Every table after its ``<!-- parameters: NAME -->`` line."""
    return "\n\n".join(f"<!-- parameters: {name} -->\n{table()}" for name, table in TABLES.items()) + "\n"


_SECTION = re.compile(r"(<!-- parameters: ([a-z-]+) -->\n)(.*?)(\n<!-- parameters: end -->)", re.S)


def rewrite(text: str) -> str:
    """``text`` with each table between its markers replaced by the generated one."""
    return _SECTION.sub(lambda m: m.group(1) + TABLES[m.group(2)]() + m.group(4), text)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--markdown"]:
        sys.stdout.write(markdown())
        return 0
    if len(argv) > 1 and argv[0] == "--write":
        for page in argv[1:]:
            path = Path(page)
            path.write_text(rewrite(path.read_text()))
        return 0
    sys.stderr.write("usage: python -m kinmix.parameter_tables --markdown | --write PAGE...\n")
    return 2


if __name__ == "__main__":
    sys.exit(main())
