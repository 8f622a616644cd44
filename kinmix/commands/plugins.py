"""``kinmix plugins``: every registered theory, pair correlation, thermostat and quantity."""

from __future__ import annotations

from kinmix import registry
from kinmix.commands import _common

NAME = "plugins"
HELP = "list the registered plugins (theories, pair correlations, thermostats, quantities)"


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")


def rows() -> list[dict]:
    """The registry's catalogue with one-line texts; a plugin that fails to load is a warning."""
    out = []
    for row in registry.catalogue():
        out.append(
            {
                "kind": row["kind"],
                "name": row["name"],
                "dims": [int(d) for d in row["dims"]],
                "description": _common.one_line(row["description"]),
                "reference": _common.one_line(row["reference"]),
            }
        )
    return out


def format_rows(found) -> str:
    """Columns kind, name, dims, description; each reference on the line below its description."""
    cells = [["kind", "name", "dims"]] + [[r["kind"], r["name"], ",".join(str(d) for d in r["dims"])] for r in found]
    widths = [max(len(row[i]) for row in cells) for i in range(3)]

    def lead(row):
        return "  ".join(c.ljust(w) for c, w in zip(row, widths)) + "  "

    indent = " " * len(lead(cells[0]))
    lines = [lead(cells[0]) + "description / reference"]
    for row, r in zip(cells[1:], found):
        lines.append((lead(row) + r["description"]).rstrip())
        if r["reference"]:
            lines.append(indent + r["reference"])
    return "\n".join(lines)


def run(args) -> int:
    found = rows()
    if args.json:
        _common.emit_json({"plugins": found})
    else:
        print(format_rows(found))
    return _common.EXIT_OK
