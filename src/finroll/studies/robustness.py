"""What robustness costs: every formulation on the robustness study's 12 truth plants.

The robustness study of :mod:`finroll.studies.at_sea` (the truth plant's inertia, damping, GM
and fin lift each changed by up to +-20 %, seed 2016, the nominal plant first, the
controllers on the nominal model), here on ``ss6-fins4`` (fins that can act: x4 the
paper's), for every formulation at two settings of its effort knob
(:mod:`finroll.studies.tuning.knobs`), found in two campaigns:

1. **the nominal sweep** (``OUT/nominal``): the knob's irregular-sea grid, thinned to
   ``points``, on the nominal plant only. From it, the knob value of **equal RMS fin
   angle** (``rms_fin_deg``, 10 deg by default): interpolated linearly in the logarithm of
   the knob between the first two grid values (in the knob's order of effort) whose nominal
   RMS fin angles bracket it (none when the grid does not reach it); and the knob value of
   **its best**: the grid value of the largest nominal roll reduction;
2. **the plants** (``OUT/plants``): both knob values on every truth plant. Per value, over
   the plants: the nominal plant's RMS fin angle (which shows how close the interpolation
   came), the worst-case and the mean roll reduction, the stall-bound violations (plants
   whose effective angle exceeded ``alpha_stall`` at any sample, and the worst excess
   [deg]), the time at the fin limit and the median step time.

The targets of the robust formulations (``mpc-multistage``, ``mpc-tube``, ``rmpc-sat``): no
violation on any plant, and a worst-case reduction at equal RMS fin within 10 % (relative)
of ``mpc-qp``'s.

``finroll robustness`` (:mod:`finroll.cli.robustness`) runs it (resumable: both campaigns
are stored by the sweep engine), prints the two tables (:func:`format_tables`) and writes
``OUT/robustness.json`` and ``OUT/robustness.md``.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from finroll.scenario import load_scenario
from finroll.studies.tuning.knobs import KNOBS, knob_for
from finroll.studies.tuning.tune import SLOWEST_FIRST
from finroll.sweep import SweepConfig, read_results, run_campaign, sweep_config_from_dict
from finroll.sweep.tables import as_float

__all__ = [
    "ROBUST",
    "campaign",
    "failed_runs",
    "format_tables",
    "knob_at_fin",
    "point_stats",
    "run_robustness",
    "targets",
]

#: The robust formulations whose targets the table checks.
ROBUST = ("mpc-multistage", "mpc-tube", "rmpc-sat")
#: The reference of the worst-case target, and the share of its worst case to reach [-].
REFERENCE, WORST_CASE_SHARE = "mpc-qp", 0.9


def _label(name: str, knob: str, value: float) -> str:
    return f"{name}@{knob}={value:.6g}"


def campaign(
    name: str,
    entries: dict[str, tuple[str, dict[str, Any]]],
    *,
    scenario: str,
    samples: int,
    duration: float,
    seed: int = 2016,
    half_width: float = 0.2,
) -> SweepConfig:
    """A campaign of labelled controllers (label -> (controller, options)) on the truth
    plants of the robustness study (``samples``, the nominal first)."""
    raw = {
        "campaign": {
            "name": name,
            "base": scenario,
            "duration_s": duration,
            "transient_s": min(120.0, duration / 4),
        },
        "axes": {
            "controllers": list(entries),
            "uncertainty": {
                "samples": samples,
                "seed": seed,
                "include_nominal": True,
                **{f: half_width for f in ("inertia_rel", "damping_rel", "GM_rel", "fin_lift_rel")},
            },
        },
        "controllers": {k: {"controller": c, "options": o} for k, (c, o) in entries.items()},
    }
    return sweep_config_from_dict(raw, source=f"<robustness cost: {name}>")


def knob_at_fin(points: list[tuple[float, float]], rms_fin_deg: float) -> float | None:
    """The knob value of a nominal RMS fin angle: ``points`` are (knob value, nominal RMS fin
    [deg]) in the knob's order of effort; log-linear between the first bracketing pair."""
    for (ka, fa), (kb, fb) in itertools.pairwise(points):
        if not (math.isfinite(fa) and math.isfinite(fb)):
            continue
        if min(fa, fb) <= rms_fin_deg <= max(fa, fb):
            s = 0.0 if fa == fb else (rms_fin_deg - fa) / (fb - fa)
            return float(math.exp(math.log(ka) + s * (math.log(kb) - math.log(ka))))
    return None


def point_stats(rows: list[dict[str, Any]], stall_deg: float) -> dict[str, Any]:
    """The statistics of one knob value over its truth plants (module docstring)."""
    ok = [r for r in rows if r.get("status") == "ok"]
    nominal = [r for r in ok if int(as_float(r.get("uncertainty"))) == 0]

    def col(name: str) -> np.ndarray:
        v = np.array([as_float(r.get(name)) for r in ok], dtype=float)
        return v[np.isfinite(v)]

    rr, ae = col("roll_reduction_pct"), col("max_alpha_e_deg")
    nan = math.nan
    return {
        "plants": len(rows),
        "failed": len(rows) - len(ok),
        "nominal_rms_fin_deg": as_float(nominal[0].get("rms_fin_deg")) if nominal else nan,
        "nominal_roll_reduction_pct": (
            as_float(nominal[0].get("roll_reduction_pct")) if nominal else nan
        ),
        "worst_roll_reduction_pct": float(rr.min()) if rr.size else nan,
        "mean_roll_reduction_pct": float(rr.mean()) if rr.size else nan,
        "stall_violations": int(np.sum(ae > stall_deg)),
        "stall_worst_excess_deg": float(max(ae.max() - stall_deg, 0.0)) if ae.size else nan,
        "max_alpha_e_over_stall": float(ae.max() / stall_deg) if ae.size else nan,
        "time_at_fin_limit_pct": float(col("time_at_angle_limit_pct").mean()) if ok else nan,
        "step_ms_p50": float(np.median(col("step_wall_ms_p50"))) if ok else nan,
    }


def targets(table: dict[str, Any]) -> list[dict[str, Any]]:
    """The robust formulations' targets (module docstring), each pass or miss with the figure."""
    ref = table.get(REFERENCE, {}).get("equal_fin")
    out = []
    for name in ROBUST:
        entry = table.get(name)
        if entry is None:
            continue
        eq = entry["equal_fin"]
        readings = [r for r in (eq, entry["best"]) if r is not None]
        violations = sum(r["stall_violations"] for r in readings)
        out.append(
            {
                "target": f"{name}: no stall violation on any plant (both readings)",
                "value": violations,
                "passed": violations == 0,
            }
        )
        ratio = math.nan
        if eq is not None and ref is not None and ref["worst_roll_reduction_pct"] > 0:
            ratio = eq["worst_roll_reduction_pct"] / ref["worst_roll_reduction_pct"]
        what = f"worst case at equal RMS fin >= {WORST_CASE_SHARE:g} x {REFERENCE}'s"
        out.append(
            {
                "target": f"{name}: {what}",
                "value": ratio,
                "passed": bool(ratio >= WORST_CASE_SHARE),
            }
        )
    return out


def _rows_by_label(cfg: SweepConfig, out: Path, run: dict[str, Any]) -> dict[str, list]:
    # one run per work unit (each with its own passive reference), slowest first: the
    # nominal sweep is a single scenario point, which would otherwise be one unit on one worker
    run_campaign(cfg, out, task_runs=1, **run)
    by_label: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in read_results(out, cfg):
        by_label[row["controller"]].append(row)
    return by_label


def run_robustness(
    out: str | Path,
    controllers: Sequence[str] | None = None,
    *,
    scenario: str = "ss6-fins4",
    points: int | None = 6,
    samples: int = 12,
    duration: float = 1800.0,
    rms_fin_deg: float = 10.0,
    workers: int | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) both campaigns in ``out`` and return the table (strict-JSON ready)."""
    out = Path(out)
    names = list(controllers or KNOBS)
    knobs = {n: knob_for(n) for n in names}
    run = {"workers": workers, "progress": progress}
    grid = {
        n: sorted(k.grid(True, points), reverse=k.more_effort == "smaller")  # rising effort
        for n, k in knobs.items()
    }
    slowest = sorted(names, key=lambda n: (*SLOWEST_FIRST, n).index(n))  # started first
    sweep = {
        _label(n, knobs[n].name, v): (n, knobs[n].options(v)) for n in slowest for v in grid[n]
    }
    nominal_cfg = campaign("nominal", sweep, scenario=scenario, samples=1, duration=duration)
    nominal = _rows_by_label(nominal_cfg, out / "nominal", run)
    chosen: dict[str, dict[str, float | None]] = {}
    entries: dict[str, tuple[str, dict[str, Any]]] = {}
    for n in slowest:
        pts = []
        for v in grid[n]:
            rows = [r for r in nominal[_label(n, knobs[n].name, v)] if r.get("status") == "ok"]
            rr = as_float(rows[0].get("roll_reduction_pct")) if rows else math.nan
            pts.append((v, as_float(rows[0].get("rms_fin_deg")) if rows else math.nan, rr))
        finite = [p for p in pts if math.isfinite(p[2])]
        best = max(finite, key=lambda p: p[2])[0] if finite else None
        chosen[n] = {
            "equal_fin": knob_at_fin([(v, f) for v, f, _ in pts], rms_fin_deg),
            "best": best,
        }
        for value in chosen[n].values():
            if value is not None:
                entries[_label(n, knobs[n].name, value)] = (n, knobs[n].options(value))
    plants_cfg = campaign("plants", entries, scenario=scenario, samples=samples, duration=duration)
    plants = _rows_by_label(plants_cfg, out / "plants", run)
    stall_deg = math.degrees(load_scenario(scenario).resolve().problem.limits.alpha_stall)
    table: dict[str, Any] = {}
    for n in names:
        entry: dict[str, Any] = {"knob": knobs[n].name}
        for reading, value in chosen[n].items():
            rows = plants[_label(n, knobs[n].name, value)] if value is not None else []
            entry[reading] = {"value": value, **point_stats(rows, stall_deg)} if rows else None
        table[n] = entry
    return {
        "scenario": scenario,
        "samples": samples,
        "duration_s": duration,
        "rms_fin_deg": rms_fin_deg,
        "alpha_stall_deg": stall_deg,
        "controllers": table,
        "targets": targets(table),
    }


def failed_runs(result: dict[str, Any]) -> int:
    """Runs of both readings that did not end ok."""
    readings = (r for e in result["controllers"].values() for r in (e["equal_fin"], e["best"]))
    return sum(r["failed"] for r in readings if r)


def _cell(v: Any, fmt: str = ".1f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:{fmt}}" if isinstance(v, float) else str(v)


#: The columns of both tables: (heading, key, format).
_COLUMNS = (
    ("worst RR %", "worst_roll_reduction_pct", ".1f"),
    ("mean RR %", "mean_roll_reduction_pct", ".1f"),
    ("stall violations", "stall_violations", "d"),
    ("worst excess deg", "stall_worst_excess_deg", ".2f"),
    ("at fin limit %", "time_at_fin_limit_pct", ".1f"),
    ("step ms", "step_ms_p50", ".2f"),
)


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return [
        "| " + " | ".join(head) + " |",
        "|---" * len(head) + "|",
        *("| " + " | ".join(r) + " |" for r in rows),
    ]


def format_tables(result: dict[str, Any]) -> str:
    """Markdown: the reading at equal RMS fin, at each one's best, and the targets."""
    heads = ["controller", "knob", "nominal RMS fin deg", *(h for h, _, _ in _COLUMNS)]
    tables: dict[str, list[list[str]]] = {"equal_fin": [], "best": []}
    for name, e in result["controllers"].items():
        for reading, rows in tables.items():
            q = e[reading] or {}
            knob = f"{e['knob']} {_cell(q.get('value'), '.3g')}"
            fin = _cell(q.get("nominal_rms_fin_deg"))
            rows.append([name, knob, fin, *(_cell(q.get(k), f) for _, k, f in _COLUMNS)])
    x = result["rms_fin_deg"]
    lines = [f"At equal nominal RMS fin angle, {x:g} deg:", "", *_table(heads, tables["equal_fin"])]
    lines += ["", "At each one's best (largest nominal roll reduction of the knob grid):", ""]
    lines += _table(heads, tables["best"])
    lines += ["", "Targets:"]
    for t in result["targets"]:
        lines.append(
            f"- {'pass' if t['passed'] else 'MISS'}: {t['target']} ({_cell(t['value'], '.3g')})"
        )
    return "\n".join(lines) + "\n"
