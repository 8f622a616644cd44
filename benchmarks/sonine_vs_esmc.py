"""The Sonine theory, GDH and the ESMC side by side, for every ESMC point of docs/figures/fig*.md.

Reads the ESMC values (mean ± calibrated 68 % error) from the result tables of the figure pages and
evaluates, at the same mixtures, GDH (N = 1) and the Sonine theory at orders N - 1 and N (--order,
default the plugin's).  Prints a markdown table: the quantity of the figure (eta* for Figs. 1 and 5,
eta_c* for Fig. 4, eta_c*(alpha)/eta_c*(1) for Figs. 2 and 3, both at the same order), the two
theories' deviations from the ESMC in its errors, the share of GDH's deviation the Sonine theory
removes (1 - dev_Sonine/dev_GDH; noisy where GDH is close), and the Sonine theory's own change from N - 1 to N; then the
mean squared deviations in sigma of both theories and the share of GDH's deviation removed where
GDH is off by more than 2 sigma.

Usage::

    python benchmarks/sonine_vs_esmc.py [--order 5] [--zeroth-order 0]

``--zeroth-order 1`` evaluates the Sonine theory with the fourth cumulants in its zeroth order.
"""

from __future__ import annotations

import argparse
import re
import warnings
from pathlib import Path

from kinmix import Mixture, evaluate
from kinmix_plugins.sonine import DEFAULT_ORDER, Sonine

FIGURES = Path(__file__).resolve().parents[1] / "docs" / "figures"
# figure: fixed fields, the varied columns of its table, the quantity
SETUP = {
    "fig1": ({"x1": 0.5, "mass_ratio": 4, "diameter_ratio": 2, "phi": 0.1, "alpha": 0.8}, (), "eta"),
    "fig2": ({"x1": 0.5, "diameter_ratio": 0.5, "phi": 0.2}, ("mass_ratio", "alpha"), "eta_c_ratio"),
    "fig3": ({"x1": 0.5, "mass_ratio": 10, "diameter_ratio": 2}, ("phi", "alpha"), "eta_c_ratio"),
    "fig4": ({"x1": 0.5, "mass_ratio": 4, "diameter_ratio": 1}, ("phi", "alpha"), "eta_c"),
    "fig5": ({"x1": 0.5, "diameter_ratio": 1, "phi": 0.1}, ("mass_ratio", "alpha"), "eta"),
}
VALUE = re.compile(r"([-\d.]+) ± ([\d.]+)")


def esmc_rows(name):
    """``(fields, mean, error, gdh_in_page)`` of each result row of the figure's page."""
    fixed, varied, _ = SETUP[name]
    for line in (FIGURES / f"{name}.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 4:
            continue
        k = len(varied) if varied else 1  # fig1: the first column is a0*
        found = VALUE.fullmatch(cells[k]) if k < len(cells) else None
        if not found:
            continue
        try:
            fields = {**fixed, **{v: float(c) for v, c in zip(varied, cells[:k])}}
            gdh = float(cells[k + 1])
        except ValueError:
            continue
        yield fields, float(found.group(1)), float(found.group(2)), gdh, cells[:k]


def quantity(name, fields, theory):
    _, _, q = SETUP[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        (r,) = evaluate(Mixture.from_ratios(**fields), [theory])
        if q != "eta_c_ratio":
            return float(getattr(r, q))
        (r1,) = evaluate(Mixture.from_ratios(**{**fields, "alpha": 1.0}), [theory])
    return float(r.eta_c / r1.eta_c)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--order", type=int, default=DEFAULT_ORDER)
    ap.add_argument("--zeroth-order", type=int, default=0)
    args = ap.parse_args(argv)
    N, K = args.order, args.zeroth_order
    print(
        f"| fig | point | quantity | ESMC | GDH | Sonine N={N} | GDH - ESMC | Sonine - ESMC | share removed "
        f"| Sonine N={N - 1} -> {N} |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    pulls = {"gdh": [], "sonine": []}
    for name in SETUP:
        for fields, mean, err, gdh_page, point in esmc_rows(name):
            gdh = quantity(name, fields, "gdh")
            assert abs(gdh / gdh_page - 1) < 1e-3, (name, point, gdh, gdh_page)  # the page's GDH column
            top = quantity(name, fields, Sonine(N, K))
            below = quantity(name, fields, Sonine(N - 1, K)) if N > 1 else top  # order 1 has no order below
            dg, ds = gdh - mean, top - mean
            pulls["gdh"].append(dg / err)
            pulls["sonine"].append(ds / err)
            share = 1 - ds / dg if abs(dg) > 1e-12 else float("nan")
            label = ", ".join(f"{k}={v:g}" for k, v in fields.items() if k in SETUP[name][1]) or f"a0*={point[0]}"
            print(
                f"| {name} | {label} | {SETUP[name][2]} | {mean:.4f} ± {err:.4f} | {gdh:.4f} | {top:.4f} | "
                f"{dg / mean:+.1%} ({dg / err:+.1f}σ) | {ds / mean:+.1%} ({ds / err:+.1f}σ) | {share:.0%} | "
                f"{top / below - 1:+.1e} |"
            )
    print()
    for key, values in pulls.items():
        chi2 = sum(v * v for v in values) / len(values)
        worst = max(values, key=abs)
        beyond = sum(abs(v) > 2 for v in values)
        print(
            f"{key}: {len(values)} points, mean squared deviation {chi2:.2f} sigma^2, worst {worst:+.1f} sigma, "
            f"{beyond} beyond 2 sigma"
        )
    big = [(g, s) for g, s in zip(pulls["gdh"], pulls["sonine"]) if abs(g) > 2]
    removed = 1 - sum(abs(s) for _, s in big) / sum(abs(g) for g, _ in big)
    print(
        f"where GDH is off by more than 2 sigma ({len(big)} points): the Sonine theory removes {removed:.0%} "
        "of its summed absolute deviation"
    )


if __name__ == "__main__":
    main()
