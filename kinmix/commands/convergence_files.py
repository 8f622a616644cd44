"""The files of the ``convergence`` command: the runs' table (CSV), the summary (JSON), the figure (PNG, PDF).

Each is written atomically through :mod:`kinmix.outputs` (temporary file,
fsync, rename), and an existing file is never replaced unless asked
(``force=True``).
"""

from __future__ import annotations

from pathlib import Path

from kinmix.analysis.convergence import COLUMNS
from kinmix.outputs import csv_text, figure_bytes, json_bytes, write_output
from kinmix.plot.convergence import plot_convergence


def write_table(path, rows, force: bool = False) -> Path:
    """The rows as CSV (columns :data:`COLUMNS`), written atomically."""
    return write_output(path, csv_text(rows, COLUMNS), force=force)


def write_plot(stem, rows, analysis, title: str = "", force: bool = False) -> list[Path]:
    """PNG and PDF of :func:`plot_convergence` at ``stem.png`` and ``stem.pdf``."""
    fig = plot_convergence(rows, analysis, title)
    stem = Path(stem)
    return [write_output(stem.with_suffix("." + fmt), figure_bytes(fig, fmt), force=force) for fmt in ("png", "pdf")]


def run_flags(rows) -> list[dict]:
    """Per run: which one it is, whether it converged and, if not, why (the simulator's warnings)."""
    return [
        {
            "protocol": r["protocol"],
            "collisions_per_particle": r["collisions_per_particle"],
            "replicas": r["replicas"],
            "seed": r["seed"],
            "converged": bool(r.get("converged", True)),
            "warnings": list(r.get("warnings") or []),
        }
        for r in rows
    ]


def write_summary(path, mixture, rows, analysis, settings: dict, force: bool = False, extra=None) -> Path:
    """A JSON summary: the mixture, the settings, the analysis (crossings, fits, comparison),
    each run's convergence flag and warnings (``runs``) and whatever ``extra`` holds (e.g.
    the analysis on the CPU clock)."""
    payload = {
        "mixture": mixture.as_dict(),
        "settings": settings,
        "analysis": analysis,
        "runs": run_flags(rows),
        "total_wall_time_s": sum(r["wall_time_s"] for r in rows),
        "total_cpu_time_s": sum(r["cpu_time_s"] for r in rows),
        **(extra or {}),
    }
    return write_output(path, json_bytes(payload, indent=2), force=force)


__all__ = ["write_table", "write_plot", "write_summary", "run_flags"]
