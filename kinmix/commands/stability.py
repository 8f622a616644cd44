"""``kinmix stability``: where the theories stay finite, physical and well conditioned, over an extreme grid."""

from __future__ import annotations

import sys

from kinmix.commands import _common
from kinmix.errors import ParameterError
from kinmix.outputs import check_outputs
from kinmix.parameters import finite_number

NAME = "stability"
HELP = (
    "stability map of every theory over an extreme grid of mass ratio, diameter ratio, alpha, phi and x1 "
    "(finite, unphysical, conditioning, iterations), plus short ESMC probes at the stiff corners"
)


def add_arguments(parser) -> None:
    parser.add_argument(
        "--points",
        default="10",
        metavar="N",
        help="points per axis (default 10: 10^5 mixtures per theory and dimension)",
    )
    parser.add_argument(
        "--no-esmc", dest="esmc", action="store_false", help="skip the ESMC probes at the stiff corners"
    )
    parser.add_argument(
        "--probe-particles", default="400", metavar="N", help="particles of each ESMC probe (default 400)"
    )
    parser.add_argument(
        "--probe-collisions", default="20", metavar="C", help="collisions per particle of each ESMC probe (default 20)"
    )
    parser.add_argument(
        "--out",
        default="out/stability",
        metavar="DIR",
        help="folder for stability.csv/.md, stability_d3/d2.png/.pdf, stability_esmc.csv (default out/stability)",
    )
    parser.add_argument("--force", action="store_true", help="overwrite existing output files")


def _positive_integer(field, text, minimum=1):
    value = finite_number(field, text)
    if not value.is_integer() or value < minimum:
        raise ParameterError(field, text, f"an integer >= {minimum}")
    return int(value)


def run(args) -> int:
    # the command's own layer loads when it runs: the CLI imports every command module to build its parser
    from kinmix.analysis import stability as st

    points = _positive_integer("points", args.points, 2)
    if points > 24:
        raise ParameterError("points", args.points, "<= 24 (24^5 = 8e6 mixtures per theory already)")
    probe_particles = _positive_integer("probe-particles", args.probe_particles, 200)
    probe_collisions = finite_number("probe-collisions", args.probe_collisions)
    if probe_collisions <= 0:
        raise ParameterError("probe-collisions", args.probe_collisions, "> 0 collisions per particle")
    names = st.OUTPUT_FILES + ((st.PROBE_FILE,) if args.esmc else ())
    check_outputs(args.out, names, force=args.force)
    if args.esmc:
        sys.stderr.write(f"{_common.PROG}: theories over the grid, then {2 * len(st.PROBE_MASS_RATIOS)} ESMC probes\n")
    result = st.stability_map(
        points, esmc=args.esmc, probe_kwargs={"particles": probe_particles, "collisions_per_particle": probe_collisions}
    )
    written = st.write_outputs(result, args.out, force=args.force)
    sys.stdout.write(st.markdown_summary(result))
    print("\nwrote " + ", ".join(str(p) for p in written))
    # an ESMC probe that did not converge is flagged as every unconverged run is
    unconverged = [
        f"ESMC probe m1/m2 = {r['mass_ratio']:g}, {r['protocol']}: not converged: "
        + (r["warnings"] or r["error"] or "no estimate")
        for r in result.get("probes") or ()
        if not r["converged"]
    ]
    if _common.write_warnings(unconverged):
        return _common.EXIT_UNCONVERGED
    return _common.EXIT_OK
