"""Figures of a scene run, drawn like the paper's: theory lines, ESMC symbols with error bars.

matplotlib is imported only here, and only when a figure is drawn; the figure
is built on the Agg canvas directly (no pyplot, no global backend switch).
Everything is drawn from the tidy rows of :class:`kinmix.scenes.study.StudyResult`,
the same rows the CSV holds.

Styles (``plot.style`` of the scene): theories are told apart by line style
(GDH solid, SM dashed, Maxwellian dotted) and series (e.g. the mass ratios) by
colour and marker; ``series_dash`` swaps the roles (series by line style,
theories by colour: GDH black, SM red), as in the paper's Fig. 4; ``auto``
uses line styles for the series when there is a single theory.

ESMC points are filled symbols; a point whose run is not converged (``converged``
false in its row) is an open symbol, and the legend (or, without a legend, a note
in the corner) says "open symbols: not converged".
"""

from __future__ import annotations

import io
import math
from typing import Any

from kinmix import registry
from kinmix.registry import theory_style  # each theory's label, colour and dash, as its plugin declares them
from kinmix.scenes.labels import axis_label
from kinmix.scenes.rows import series_key
from kinmix.scenes.scene import THERMOSTAT_AXIS

SERIES_COLORS = ("black", "#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")
SERIES_DASHES: tuple[Any, ...] = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))
DEFAULT_MARKERS = ("s", "^", "o", "D", "v", "p", "h", "<", ">")

RC: dict = {
    "font.size": 9,
    "axes.labelsize": 10,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "mathtext.fontset": "stix",
    "font.family": "STIXGeneral",
    "axes.linewidth": 0.8,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "legend.frameon": False,
    "lines.linewidth": 1.2,
    "savefig.dpi": 300,
    "pdf.fonttype": 42,
}
SIZE = (3.4, 2.7)  # inches: one column of a two-column journal
#: the legend entry (or corner note) of a figure with unconverged ESMC points
UNCONVERGED_NOTE = "open symbols: not converged"


def number_text(x) -> str:
    return f"{x:g}"


def y_label(scene) -> str:
    """The y-axis label of the scene's figure: its quantity's (:meth:`kinmix.scenes.quantity.Quantity.y_label`)."""
    return scene.quantity.y_label(scene)


def series_label(scene, key: tuple) -> str:
    """The legend's text of one series: each series axis and its value (a thermostat by its own legend)."""
    return ", ".join(
        registry.get("thermostat", v).legend() if a == THERMOSTAT_AXIS else f"{axis_label(a)}$\\,=\\,${number_text(v)}"
        for a, v in zip(scene.series_axes, key)
    )


def _series_of(scene, row) -> tuple:
    return tuple(row[a] for a in scene.series_axes)


def _series_keys(scene) -> list:
    keys = []
    for point in scene.grid():
        key = series_key(scene, point)
        if key not in keys:
            keys.append(key)
    return keys


def _x_of(scene, row):
    return row[scene.plot.x]


def _styles(scene):
    style = scene.plot.style
    if style == "auto":
        style = "series_dash" if len(scene.theories) == 1 else "theory_dash"
    return style


def draw(result):
    """The :class:`matplotlib.figure.Figure` of a study result."""
    import matplotlib  # matplotlib: only when a figure is drawn
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # matplotlib, as above
    from matplotlib.figure import Figure  # matplotlib, as above

    with matplotlib.rc_context(RC):
        fig = Figure(figsize=SIZE, layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        quantity = result.scene.quantity
        if quantity.draw is None:
            draw_grid(ax, result, quantity)
        else:
            quantity.draw(ax, result)
        _finish_axes(ax, result.scene)
    return fig


def _finish_axes(ax, scene):
    plot = scene.plot
    ax.set_xscale(plot.xscale)
    ax.set_yscale(plot.yscale)
    if plot.xlim is not None:
        ax.set_xlim(*plot.xlim)
    if plot.ylim is not None:
        ax.set_ylim(*plot.ylim)
    if plot.xscale == "log":
        from matplotlib.ticker import FuncFormatter  # matplotlib, as above

        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.set_xlabel(plot.xlabel or scene.quantity.x_label(scene))
    ax.set_ylabel(plot.ylabel or y_label(scene))
    ax.minorticks_on()
    ax.tick_params(which="both", direction="in", top=True, right=True)


def is_unconverged(row) -> bool:
    return row.get("converged") is False


def errorbars(ax, points, marker, color, **style):
    """ESMC ``(x, value, err, converged)`` points: filled symbols, open where not converged."""
    for converged in (True, False):
        pts = [p for p in points if bool(p[3]) is converged]
        if not pts:
            continue
        ax.errorbar(
            [p[0] for p in pts],
            [p[1] for p in pts],
            yerr=[p[2] if p[2] is not None and math.isfinite(p[2]) else 0.0 for p in pts],
            fmt=marker,
            color=color,
            mfc=color if converged else "white",
            mec=color,
            **style,
        )


def _note_handle(color="gray"):
    from matplotlib.lines import Line2D  # matplotlib, as above

    return Line2D([], [], color=color, marker="o", mfc="white", linestyle="none", ms=4.5, label=UNCONVERGED_NOTE)


def legend(ax, scene, handles, title=None, unconverged=False):
    loc = scene.plot.legend
    if unconverged:
        if loc != "none":
            handles = list(handles) + [_note_handle()]
        else:
            ax.text(
                0.02,
                0.02,
                UNCONVERGED_NOTE,
                transform=ax.transAxes,
                ha="left",
                va="bottom",
                fontsize=RC["legend.fontsize"],
                color="dimgray",
            )
    if loc != "none" and handles:
        ax.legend(
            handles=handles,
            loc=loc,
            handlelength=2.4,
            borderaxespad=0.4,
            labelspacing=0.3,
            title=title,
            title_fontsize=RC["legend.fontsize"],
        )


def draw_grid(ax, result, quantity):
    """Theory lines and ESMC symbols of ``quantity`` (a :class:`~kinmix.scenes.quantity.Quantity`) against ``plot.x``.

    One series (colour or line style, and marker) per combination of the other
    varied parameters; ESMC rows that ``quantity.shown`` refuses are not drawn.
    """
    from matplotlib.lines import Line2D  # matplotlib, as above

    scene = result.scene
    name = quantity.name
    style = _styles(scene)
    keys = _series_keys(scene)
    markers = scene.plot.markers or DEFAULT_MARKERS

    def series_style(i):
        return {
            "color": SERIES_COLORS[i % len(SERIES_COLORS)],
            "dash": SERIES_DASHES[i % len(SERIES_DASHES)],
            "marker": markers[i % len(markers)],
        }

    def line_style(theory, i):
        s = series_style(i)
        if style == "series_dash":
            return {"color": theory_style(theory).color, "linestyle": s["dash"]}
        return {"color": s["color"], "linestyle": theory_style(theory).dash}

    line_kind = "curve" if scene.curve is not None else "point"  # the rows the theory lines are drawn from
    any_unconverged = False
    for i, key in enumerate(keys):
        for theory in scene.theories:
            pts = sorted(
                (_x_of(scene, r), r["value"])
                for r in result.rows
                if r["kind"] == line_kind
                and r["source"] == theory
                and r["quantity"] == name
                and _series_of(scene, r) == key
            )
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], **line_style(theory, i), zorder=2)
        esmc = sorted(
            (_x_of(scene, r), r["value"], r["err"], not is_unconverged(r))
            for r in result.rows
            if r["kind"] == "point"
            and r["source"] == "esmc"
            and r["quantity"] == name
            and _series_of(scene, r) == key
            and quantity.shown(r)
        )
        if esmc:
            s = series_style(i)
            color = "black" if style == "series_dash" else s["color"]
            errorbars(
                ax, esmc, s["marker"], color, ms=4.5, mew=1.0, elinewidth=0.9, capsize=2.0, zorder=3, linestyle="none"
            )
            any_unconverged = any_unconverged or not all(p[3] for p in esmc)

    handles = []
    if len(keys) > 1 or scene.series_axes:
        for i, key in enumerate(keys):
            s = series_style(i)
            if style == "series_dash":
                h = Line2D(
                    [],
                    [],
                    color="black",
                    linestyle=s["dash"],
                    marker=s["marker"] if result.simulated else None,
                    mfc="black",
                    ms=4.5,
                )
            else:
                h = Line2D(
                    [],
                    [],
                    color=s["color"],
                    linestyle="-",
                    marker=s["marker"] if result.simulated else None,
                    mfc=s["color"],
                    ms=4.5,
                )
            h.set_label(series_label(scene, key))
            handles.append(h)
    if len(scene.theories) > 1 or not handles:
        for theory in scene.theories:
            if style == "series_dash":
                h = Line2D([], [], color=theory_style(theory).color, linestyle="-")
            else:
                h = Line2D(
                    [],
                    [],
                    color="dimgray" if len(keys) > 1 else SERIES_COLORS[0],
                    linestyle=theory_style(theory).dash,  # type: ignore[arg-type]  # a matplotlib dash (PlotStyle checks it)
                )
            h.set_label(theory_style(theory).label)
            handles.append(h)
    title = None
    if len(scene.theories) == 1 and handles and (len(keys) > 1 or scene.series_axes):
        # the series take the line styles: say once what lines and symbols are
        name = theory_style(scene.theories[0]).label
        title = f"lines: {name}" + ("; symbols: ESMC" if result.simulated else "")
    elif result.simulated and len(keys) == 1:
        # the symbol drawn: the one series' marker, in its colour
        s = series_style(0)
        color = "black" if style == "series_dash" else s["color"]
        h = Line2D([], [], color=color, marker=s["marker"], mfc=color, linestyle="none", ms=4.5)
        h.set_label("ESMC")
        handles.append(h)
    elif result.simulated:
        title = "symbols: ESMC"  # each series' entry shows its own marker
    legend(ax, scene, handles, title, any_unconverged)


def render(result, formats=("png", "pdf")) -> dict:
    """``{format: bytes}`` of the figure in each of ``formats`` (``png``, ``pdf``)."""
    fig = draw(result)
    out = {}
    import matplotlib  # matplotlib: only when a figure is drawn

    with matplotlib.rc_context(RC):
        for fmt in formats:
            buffer = io.BytesIO()
            metadata: dict[str, str | None] = {"Creator": "kinmix"}
            if fmt == "pdf":
                metadata["CreationDate"] = None
            fig.savefig(buffer, format=fmt, metadata=metadata)
            out[fmt] = buffer.getvalue()
    return out


__all__ = ["draw", "render", "y_label", "draw_grid", "errorbars", "legend", "is_unconverged", "number_text"]
