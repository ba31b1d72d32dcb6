"""What a comparison shows, in a few sentences a new user reads before any table.

:func:`reading_notes` gives the lines that :mod:`finroll.report.comparison` puts at the top
of the report (before the contents) and that ``finroll compare`` ends with:

- the fin-authority bound that applies (:func:`finroll.simulation.authority.authority_bound`)
  and, when it is below :data:`LOW_AUTHORITY_PCT`, that the fins lack the authority to
  matter here, with the sized presets to compare on instead;
- the runs that sit at the fin angle limit much of the time (:data:`AT_LIMIT_PCT`);
- why ``lqr`` and ``mpc-qp`` agree when they do: below the fin limits the MPC's first move
  is the LQR gain (its QP has the LQR's weights and the Riccati solution as terminal cost,
  so while no constraint binds its solution is ``u = -K x``); they part only while a limit
  binds, and the note gives how long and from when that was.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from finroll.simulation.authority import AuthorityBound
    from finroll.simulation.comparison import Comparison, ControllerRun

__all__ = [
    "AT_LIMIT_PCT",
    "LOW_AUTHORITY_PCT",
    "authority_note",
    "compare_line",
    "reading_notes",
    "run_line",
]

#: A bound below this [%]: no controller can take even a quarter of the roll off, so the
#: fins "lack authority" and the report points to the sized presets.
LOW_AUTHORITY_PCT = 25.0
#: A run at the fin angle limit more than this share of the time [%] is named as saturated.
AT_LIMIT_PCT = 10.0
#: lqr and mpc-qp "agree" when their roll reductions differ by less than this [pct-pt].
_AGREE_PCT_PT = 0.05


def _sized_presets(name: str) -> list[str]:
    """Shipped scenarios that are ``name`` on a ship with bigger fins (``NAME-fins4``...)."""
    from finroll.scenario import list_scenarios

    return sorted(n for n in list_scenarios() if n.startswith(f"{name}-fins"))


def _best(comparison: Comparison) -> tuple[str, float] | None:
    ok = [
        (n, r.metrics.get("roll_reduction_pct", math.nan))
        for n, r in comparison.runs.items()
        if r.outcome == "ok" and n != comparison.reference_name
    ]
    ok = [(n, v) for n, v in ok if math.isfinite(v)]
    return max(ok, key=lambda item: item[1]) if ok else None


def authority_note(comparison: Comparison, bound: AuthorityBound | None) -> str | None:
    """The sentence on fin authority (None when no bound applies)."""
    if bound is None:
        return None
    sat = math.degrees(comparison.resolved.truth.alpha_sat)
    how = (
        "on this regular wave (the fins at their angle limit as a square wave against the "
        "wave moment)"
        if bound.kind == "regular"
        else f"on any sea (the most roll the fin moment drives, {bound.fin_roll_deg:.2g} deg, "
        "against the passive roll's standard deviation)"
    )
    best = _best(comparison)
    got = f" The best run here, {best[0]}, reduced it by {best[1]:.1f} %." if best else ""
    text = (
        f"Fin authority: the fins at their {sat:g} deg limit give "
        f"{bound.fin_moment_N_m / 1e6:.3g} MN m, a static heel of "
        f"{bound.static_heel_deg:.2g} deg; no controller can reduce the roll by more than "
        f"{bound.bound_pct:.3g} % {how}.{got}"
    )
    if bound.bound_pct < LOW_AUTHORITY_PCT:
        sized = _sized_presets(comparison.scenario.name)
        where = (
            f"compare on {' or '.join(sized)} (the same sea, bigger fins)"
            if sized
            else "compare on a ship with bigger fins (the presets paper-consistent-fins4 and "
            "-fins8; shipped as ss6-fins4 and ss6-fins8)"
        )
        text += (
            " The fins lack the authority to matter on this ship in this sea: the "
            f"differences between controllers are small by construction; {where}."
        )
    return text


def _first_at_limit(run: ControllerRun) -> float | None:
    """The first time [s] the fin sat at its angle limit, None if never."""
    res = run.result
    if res is None:
        return None
    at = np.abs(res.x[:, 2]) >= res.limits.alpha_sat * (1.0 - 1e-6)
    return float(res.t[np.argmax(at)]) if at.any() else None


def _saturation_note(comparison: Comparison) -> str | None:
    limited = [
        (n, r.metrics["time_at_angle_limit_pct"])
        for n, r in comparison.runs.items()
        if r.outcome == "ok" and r.metrics.get("time_at_angle_limit_pct", 0.0) > AT_LIMIT_PCT
    ]
    if not limited:
        return None
    names = ", ".join(f"{n} ({v:.0f} %)" for n, v in limited)
    return (
        f"At the fin angle limit much of the time: {names} of the samples: these laws ask "
        "for more fin than there is."
    )


def _lqr_mpc_note(comparison: Comparison) -> str | None:
    runs = comparison.runs
    lqr, mpc = runs.get("lqr"), runs.get("mpc-qp")
    if lqr is None or mpc is None or lqr.outcome != "ok" or mpc.outcome != "ok":
        return None
    a, b = lqr.metrics["roll_reduction_pct"], mpc.metrics["roll_reduction_pct"]
    if not (math.isfinite(a) and math.isfinite(b)) or abs(a - b) >= _AGREE_PCT_PT:
        return None
    share = mpc.metrics["time_at_angle_limit_pct"]
    first = _first_at_limit(mpc)
    when = (
        "it never reached the fin limit"
        if first is None
        else f"it was at the fin limit {share:.2g} % of the time, first at t = {first:g} s"
    )
    return (
        f"lqr and mpc-qp agree ({a:.3f} % and {b:.3f} % roll reduction): below the fin "
        "limits the MPC's first move is the LQR gain (the same weights, the Riccati "
        "solution as terminal cost: with no constraint active its QP gives u = -K x). "
        f"They part only while a limit binds: {when}."
    )


def reading_notes(comparison: Comparison) -> list[str]:
    """The lines at the top of the report: authority, saturation, lqr against mpc-qp."""
    from finroll.simulation.authority import authority_bound

    bound = authority_bound(comparison.resolved, comparison.reference)
    notes: list[Any] = [
        authority_note(comparison, bound),
        _saturation_note(comparison),
        _lqr_mpc_note(comparison),
    ]
    return [n for n in notes if n]


def _pct(value: float) -> str:
    return f"{value:.1f} %" if math.isfinite(value) else "-"


def compare_line(comparison: Comparison) -> str:
    """One line on what a comparison found: each run's roll reduction, the bound, the
    passive roll (``finroll compare`` ends with it)."""
    from finroll.simulation.authority import authority_bound

    sc = comparison.scenario
    parts = [
        f"{n} {_pct(r.metrics.get('roll_reduction_pct', math.nan))}"
        if r.outcome == "ok"
        else f"{n} {r.outcome}"
        for n, r in comparison.runs.items()
        if n != comparison.reference_name
    ]
    text = f"{sc.name} ({sc.duration:g} s): roll reduction " + (", ".join(parts) or "-")
    bound = authority_bound(comparison.resolved, comparison.reference)
    if bound is not None:
        text += f"; at most {bound.bound_pct:.3g} % possible"
        if bound.bound_pct < LOW_AUTHORITY_PCT:
            sized = _sized_presets(sc.name)
            text += " (the fins lack authority" + (f": try {sized[0]})" if sized else ")")
    rms = comparison.reference_run.metrics.get("rms_roll_ss_deg", math.nan)
    return text + f"; {comparison.reference_name} RMS roll {rms:.3g} deg after the transient"


def run_line(comparison: Comparison, name: str) -> str:
    """One line on one run: how it ended, its roll and fin figures against passive."""
    run = comparison.runs[name]
    sc = comparison.scenario
    head = f"{name} on {sc.name} ({sc.duration:g} s)"
    if run.outcome != "ok":
        return f"{head}: {run.error or run.outcome}"
    m = run.metrics
    ref = comparison.reference_run.metrics.get("rms_roll_ss_deg", math.nan)
    return (
        f"{head}: RMS roll {m['rms_roll_ss_deg']:.3g} deg after the transient "
        f"({comparison.reference_name} "
        f"{ref:.3g} deg), roll reduction {_pct(m['roll_reduction_pct'])}, max fin "
        f"{m['max_fin_deg']:.3g} deg, at the fin limit {m['time_at_angle_limit_pct']:.2g} % "
        "of the time"
    )
