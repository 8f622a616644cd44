"""The figure of a convergence study: standard error and ``|ESMC - GDH|`` against run time (matplotlib, lazily)."""

from __future__ import annotations

import numpy as np

from kinmix.analysis.convergence import STUDY_QUANTITIES
from kinmix.analysis.fits import usable_runs

_COLOURS = {"steady": "tab:blue", "transient": "tab:orange", "steady-0.1": "tab:grey"}
_MARKERS = {"steady": "o", "transient": "s", "steady-0.1": "D"}
_LABELS = {"eta": r"$\eta^*$", "eta_c": r"$\eta_c^*$"}


def plot_convergence(rows, analysis, title: str = ""):
    """A matplotlib Figure (no pyplot state): standard error and |ESMC - GDH| against wall time.

    One panel per quantity; per protocol the standard error of each run (filled
    markers) and that run's own ``|ESMC - GDH|`` (open markers); the dashed line
    is GDH's deviation from the best ESMC value (the reference of :func:`analyse`),
    the stars where each protocol's standard error falls below it; the grey line
    is a ``1/sqrt(t)`` guide.  A black cross marks the standard error of each run
    that is not converged (``converged`` false: too short for a trustworthy error).
    """
    from matplotlib.figure import Figure  # matplotlib: only when a figure is drawn
    from matplotlib.ticker import NullFormatter  # matplotlib, as above

    fig = Figure(figsize=(11, 7.2))
    axes = fig.subplots(1, 2)
    for ax, q in zip(axes, STUDY_QUANTITIES):
        t_all: list[float] = []
        c_all: list[float] = []
        crossed = False
        ref = analysis["reference"].get(q)
        for p, fits in analysis["protocols"].items():
            fit = fits[q]
            clock = analysis.get("clock", "wall_time_s")
            runs = usable_runs(rows, p, q, clock)
            if not runs or fit is None:
                continue
            t = np.array([r[clock] for r in runs])
            e = np.array([r[q + "_err"] for r in runs])
            dev = np.array([r["abs_dev_" + q] for r in runs])
            t_all.extend(t)
            c_all.append(fit["prefactor"])
            c = _COLOURS[p]
            ax.plot(t, e, "-", marker=_MARKERS[p], color=c, label=f"{p}: standard error")
            ax.plot(
                t,
                np.maximum(dev, 1e-12),
                ":",
                marker=_MARKERS[p],
                mfc="none",
                color=c,
                label=f"{p}: |ESMC - GDH| of the run",
            )
            bad = np.array([r.get("converged", True) is False for r in runs])
            if bad.any():
                ax.plot(
                    t[bad],
                    e[bad],
                    "x",
                    color="k",
                    ms=7,
                    mew=1.2,
                    zorder=4,
                    linestyle="none",
                    label=None if crossed else "x: run not converged (too short)",
                )
                crossed = True
            if fit["crossing_time_s"] is not None:
                ax.plot(
                    [fit["crossing_time_s"]],
                    [ref["deviation"]],
                    marker="*",
                    ms=16,
                    color=c,
                    mec="k",
                    zorder=5,
                    label=f"{p}: error < GDH's deviation from {fit['crossing_time_s']:.3g} s",
                )
        if ref is not None:
            ax.axhline(
                ref["deviation"],
                color="k",
                lw=1,
                ls="--",
                label=f"GDH's deviation |ESMC - GDH| = {ref['deviation']:.3g} +- {ref['err']:.2g}",
            )
        if t_all:
            tg = np.geomspace(min(t_all), max(t_all), 50)
            c0 = float(np.exp(np.mean(np.log(c_all))))
            ax.plot(tg, c0 / np.sqrt(tg), color="0.5", lw=1, label=r"guide $\propto 1/\sqrt{t}$")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(("CPU" if analysis.get("clock") == "cpu_time_s" else "wall") + " time of the run (s)")
        ax.set_ylabel(f"error of {_LABELS[q]}")
        ax.set_title(_LABELS[q])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1, frameon=False)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


__all__ = ["plot_convergence"]
