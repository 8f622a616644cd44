"""The analysis of a convergence study: fits of the error against run time, crossings, protocol comparisons.

:func:`analyse` fits ``err = c t^(-1/2)`` to the longer runs of each protocol
(the rows of :func:`kinmix.analysis.convergence.convergence_study`), locates where the
standard error falls below the first-Sonine theory's own deviation
``|ESMC - GDH|`` (the crossing), and compares the protocols: the ratio of the
times they need for the same standard error is ``(c_1/c_2)^2``.  Pure numpy on
the rows: nothing runs here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinmix.analysis.convergence import STUDY_PROTOCOLS, STUDY_QUANTITIES
from kinmix.errors import ParameterError

#: a run agrees with the reference if within this many combined standard errors
CONSISTENT_SIGMA = 3.5
#: a run meets an error target if its standard error is below it and its value within this many targets
TARGET_BAND = 1.5


def usable_runs(rows, protocol, quantity, clock="wall_time_s"):
    """The runs of ``protocol`` with a value and a positive error of ``quantity``, by cost (length x replicas)."""
    out = [
        r
        for r in rows
        if r["protocol"] == protocol
        and r[quantity] is not None
        and r[quantity + "_err"] is not None
        and r[quantity + "_err"] > 0
        and r[clock] > 0
    ]
    # by cost: length x replicas (either doubles, see ``grow``)
    return sorted(
        out, key=lambda r: (r["collisions_per_particle"] * r.get("replicas", 1), r["collisions_per_particle"])
    )


def _interpolate_crossing(t0, e0, t1, e1, level):
    """Wall time where the log-log segment (t0, e0)-(t1, e1) reaches ``level``."""
    if e0 == e1 or t0 == t1:
        return t1
    s = (math.log(level) - math.log(e0)) / (math.log(e1) - math.log(e0))
    s = min(max(s, 0.0), 1.0)
    return math.exp(math.log(t0) + s * (math.log(t1) - math.log(t0)))


def first_time_below(times, errors, level):
    """``(time, index)``: where ``errors`` falls below ``level`` for good, interpolated in log-log
    between the last run above and the first run below; ``(None, None)`` if the last run is above."""
    if not len(errors) or not errors[-1] < level:
        return None, None
    i = len(errors) - 1
    while i > 0 and errors[i - 1] < level:
        i -= 1
    if i == 0:
        return float(times[0]), 0
    return _interpolate_crossing(times[i - 1], errors[i - 1], times[i], errors[i], level), i


def _reference(rows, protocols, quantity):
    """Inverse-variance mean of the longest run of each protocol: the best ESMC value."""
    finals = {p: usable_runs(rows, p, quantity)[-1] for p in protocols if usable_runs(rows, p, quantity)}
    if not finals:
        return None
    v = np.array([f[quantity] for f in finals.values()], dtype=float)
    e = np.array([f[quantity + "_err"] for f in finals.values()], dtype=float)
    w = 1 / e**2
    value, err = float(np.sum(w * v) / np.sum(w)), float(1 / np.sqrt(np.sum(w)))
    gdh = float(next(iter(finals.values()))["gdh_" + quantity])
    out = {
        "value": value,
        "err": err,
        "gdh": gdh,
        "deviation": abs(value - gdh),
        "deviation_err": err,
        "deviation_significant": bool(abs(value - gdh) > 2 * err),
        "relative_deviation": abs(value - gdh) / abs(gdh),
        "from": {
            p: {
                "value": float(f[quantity]),
                "err": float(f[quantity + "_err"]),
                "collisions_per_particle": float(f["collisions_per_particle"]),
            }
            for p, f in finals.items()
        },
    }
    if len(finals) == 2:
        (a, b) = finals.values()
        out["protocols_z"] = float((a[quantity] - b[quantity]) / math.hypot(a[quantity + "_err"], b[quantity + "_err"]))
    return out


def _protocol_fit(runs, quantity, ref, targets, clock="wall_time_s"):
    t = np.array([r[clock] for r in runs])
    e = np.array([r[quantity + "_err"] for r in runs])
    v = np.array([r[quantity] for r in runs], dtype=float)
    n_fit = max(2, int(math.ceil(len(runs) / 2))) if len(runs) >= 2 else len(runs)
    tf, ef = t[-n_fit:], e[-n_fit:]
    c = float(np.exp(np.mean(np.log(ef) + 0.5 * np.log(tf))))
    slope = float(np.polyfit(np.log(tf), np.log(ef), 1)[0]) if n_fit >= 3 else None
    dev = ref["deviation"]
    # runs whose value agrees with the reference within 3.5 combined standard errors, from some length on
    # (3.5, not 3: with a few replicas the standard error is itself uncertain, t-distributed)
    consistent = np.abs(v - ref["value"]) <= CONSISTENT_SIGMA * np.sqrt(e**2 + ref["err"] ** 2)
    first = len(runs)
    while first > 0 and consistent[first - 1]:
        first -= 1
    cross, ci = first_time_below(t, e, dev) if dev > 0 else (None, None)
    out: dict = {
        "prefactor": c,
        "slope": slope,
        "fit_runs": n_fit,
        "efficiency_longest": float(e[-1] ** 2 * t[-1]),
        "final_value": float(v[-1]),
        "final_err": float(e[-1]),
        "final_wall_time_s": float(t[-1]),
        "final_collisions_per_particle": float(runs[-1]["collisions_per_particle"]),
        "consistent_from_collisions_per_particle": float(runs[first]["collisions_per_particle"])
        if first < len(runs)
        else None,
        "consistent_from_replicas": int(runs[first].get("replicas", 0)) if first < len(runs) else None,
        "consistent_runs": int(np.count_nonzero(consistent)),
        "runs": len(runs),
        "crossing_time_s": cross,
        "crossing_collisions_per_particle": None if ci is None else float(runs[ci]["collisions_per_particle"]),
        "crossing_time_fit_s": (c / dev) ** 2 if dev > 0 else None,
        "time_to_target_s": {},
    }
    for target in targets:
        level = target * abs(ref["gdh"])
        # a run meets the target if its standard error is at most the target and its value lies
        # within TARGET_BAND targets of the best value (a short run's small error can hide a bias)
        meets = (e <= level) & (np.abs(v - ref["value"]) <= TARGET_BAND * level) & consistent
        tt = None
        if meets[-1]:
            i = len(runs) - 1
            while i > 0 and meets[i - 1]:
                i -= 1
            # interpolate only across a run that failed on its standard error alone
            if i > 0 and consistent[i - 1] and abs(v[i - 1] - ref["value"]) <= TARGET_BAND * level:
                tt = _interpolate_crossing(t[i - 1], e[i - 1], t[i], e[i], level)
            else:
                tt = float(t[i])
        out["time_to_target_s"][f"{target:g}"] = tt
    return out


def analyse(rows, targets=(0.05, 0.02, 0.01), clock: str = "wall_time_s") -> dict:
    """Reference, fits, crossings and the protocol comparison for :func:`convergence_study`'s rows.

    ``reference[q]`` (``q`` in ``eta``, ``eta_c``): the inverse-variance mean of
    the longest run of each protocol, its standard error, and the deviation
    ``|ESMC - GDH|`` of the first-Sonine theory from it (``protocols_z``: how many
    standard errors the two longest runs differ).

    ``protocols[p][q]``:

    * ``prefactor`` ``c`` of ``err = c t^(-1/2)`` (geometric mean of ``err sqrt(t)``
      over the longer half of the runs) and the free log-log ``slope`` there;
    * ``crossing_time_s``: the wall time at which the standard error falls below
      the deviation for good (interpolated in log-log between runs; ``None`` if it
      never does), ``crossing_time_fit_s = (c/deviation)^2``;
    * ``consistent_from_collisions_per_particle``: the length from which every run
      agrees with the reference within :data:`CONSISTENT_SIGMA` standard errors
      (shorter runs are biased);
    * ``time_to_target_s[target]``: the wall time from which every run meets the
      target ``eps = target |GDH|``: standard error at most ``eps``, value within
      :data:`TARGET_BAND` ``eps`` of the reference (and consistent with it);
      interpolated in log-log where the run before failed on its standard error only;
    * ``efficiency_longest``: ``err^2 t`` of the longest run (the time for a unit
      error at that length, adding replicas).

    ``comparison[q]``: ``time_ratio_steady_over_transient = (c_steady/c_transient)^2``,
    ``target_time_ratio_steady_over_transient`` (measured, per target) and
    ``efficiency_ratio_steady_over_transient``; ``comparison_legacy[q]`` the same
    for kinmix 0.1's estimator against the design (``..._legacy_over_steady``: how
    many times longer 0.1 takes for the same error), when both ran.

    ``clock``: ``"wall_time_s"`` (default) or ``"cpu_time_s"`` (the process's CPU
    time, which other load on the machine does not inflate).  Times in the result
    are on that clock.
    """
    if clock not in ("wall_time_s", "cpu_time_s"):
        raise ParameterError("clock", clock, "wall_time_s or cpu_time_s")
    protocols = [p for p in STUDY_PROTOCOLS if any(r["protocol"] == p for r in rows)]
    out: dict[str, Any] = {
        "clock": clock,
        "reference": {},
        "protocols": {p: {} for p in protocols},
        "comparison": {},
        "targets": [float(t) for t in targets],
    }
    for q in STUDY_QUANTITIES:
        ref = _reference(rows, protocols, q)
        out["reference"][q] = ref
        for p in protocols:
            runs = usable_runs(rows, p, q, clock)
            out["protocols"][p][q] = _protocol_fit(runs, q, ref, targets, clock) if runs and ref else None
        fits = {p: out["protocols"][p][q] for p in protocols if out["protocols"][p][q] is not None}
        if "steady" in fits and "transient" in fits:
            s, tr = fits["steady"], fits["transient"]
            comp = {
                "time_ratio_steady_over_transient": (s["prefactor"] / tr["prefactor"]) ** 2,
                "efficiency_ratio_steady_over_transient": s["efficiency_longest"] / tr["efficiency_longest"],
                "target_time_ratio_steady_over_transient": {},
            }
            for key in s["time_to_target_s"]:
                a, b = s["time_to_target_s"][key], tr["time_to_target_s"][key]
                comp["target_time_ratio_steady_over_transient"][key] = a / b if a and b else None
            out["comparison"][q] = comp
        if "steady" in fits and "steady-0.1" in fits:
            s, old = fits["steady"], fits["steady-0.1"]
            comp = {
                "time_ratio_legacy_over_steady": (old["prefactor"] / s["prefactor"]) ** 2,
                "efficiency_ratio_legacy_over_steady": old["efficiency_longest"] / s["efficiency_longest"],
                "target_time_ratio_legacy_over_steady": {},
            }
            for key in s["time_to_target_s"]:
                a, b = old["time_to_target_s"][key], s["time_to_target_s"][key]
                comp["target_time_ratio_legacy_over_steady"][key] = a / b if a and b else None
            out.setdefault("comparison_legacy", {})[q] = comp
    return out


__all__ = ["analyse", "first_time_below", "usable_runs", "CONSISTENT_SIGMA", "TARGET_BAND"]
