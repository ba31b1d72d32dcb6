"""What robustness costs: every formulation on the robustness study's 12 truth plants.

The robustness study of :mod:`finroll.studies.at_sea` (the truth plant's inertia, damping, GM
and fin lift each changed by up to +-20 %, seed 2016, the nominal plant first, the
controllers on the nominal model), here on ``ss6-fins4`` (fins that can act: x4 the paper's)
and for every formulation along its effort knob (:mod:`finroll.studies.tuning.knobs`, the
irregular-sea grid thinned to ``points``). Per knob value, over the plants: the nominal
plant's RMS fin angle, the worst-case and the mean roll reduction, the stall-bound violations
(plants whose effective angle exceeded ``alpha_stall`` at any sample, and the worst excess
[deg]), the time at the fin limit and the median step time. Two readings per formulation:

- **at equal RMS fin angle** (``rms_fin_deg``, by default 10 deg, on the nominal plant): the
  worst-case and mean reductions interpolated linearly between the two knob values whose
  nominal RMS fin angles bracket it (none when the knob does not reach it), the violations
  and the worst excess the larger of the two;
- **at its best**: the knob value with the largest worst-case reduction among those with no
  violation (any knob value when every one has some).

The targets of the robust formulations (``mpc-multistage``, ``mpc-tube``, ``rmpc-sat``): no
violation on any plant, and a worst-case reduction at equal RMS fin within 10 % (relative)
of ``mpc-qp``'s.

Run as a tool (resumable: the runs are stored in ``OUT/runs`` by the sweep engine)::

    python -m finroll.studies.robustness --out DIR [--controllers a,b,...] [--points 4]
        [--scenario ss6-fins4] [--samples 12] [--duration 1800] [--rms-fin-deg 10]
        [--workers N] [--no-progress]

It prints the two tables and writes ``OUT/robustness.json`` and ``OUT/robustness.md``.
"""

from __future__ import annotations

import itertools
import math
import sys
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from finroll.studies.tuning.knobs import KNOBS, knob_for
from finroll.sweep import SweepConfig, read_results, run_campaign, sweep_config_from_dict
from finroll.sweep.tables import as_float

__all__ = [
    "ROBUST",
    "at_equal_fin",
    "best_point",
    "point_stats",
    "robustness_campaign",
    "run_robustness",
    "targets",
]

#: The robust formulations whose targets the table checks.
ROBUST = ("mpc-multistage", "mpc-tube", "rmpc-sat")
#: The reference of the worst-case target, and the share of its worst case to reach [-].
REFERENCE, WORST_CASE_SHARE = "mpc-qp", 0.9


def _label(name: str, knob: str, value: float) -> str:
    return f"{name}@{knob}={value:g}"


def robustness_campaign(
    controllers: Sequence[str],
    *,
    scenario: str = "ss6-fins4",
    points: int | None = 4,
    samples: int = 12,
    duration: float = 1800.0,
    seed: int = 2016,
    half_width: float = 0.2,
) -> tuple[SweepConfig, dict[str, tuple[str, float]]]:
    """The campaign (every knob value on every truth plant) and label -> (controller, value)."""
    entries: dict[str, Any] = {}
    value_of: dict[str, tuple[str, float]] = {}
    for name in controllers:
        knob = knob_for(name)
        for v in knob.grid(True, points):
            label = _label(name, knob.name, v)
            entries[label] = {"controller": name, "options": knob.options(v)}
            value_of[label] = (name, v)
    raw = {
        "campaign": {
            "name": "robustness-cost",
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
        "controllers": entries,
    }
    return sweep_config_from_dict(raw, source="<robustness cost>"), value_of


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


#: The statistics interpolated at equal RMS fin angle.
_MIXED = (
    "worst_roll_reduction_pct",
    "mean_roll_reduction_pct",
    "time_at_fin_limit_pct",
    "step_ms_p50",
)


def at_equal_fin(points: list[dict[str, Any]], rms_fin_deg: float) -> dict[str, Any] | None:
    """The reading at a nominal RMS fin angle, between the first two knob values (in the
    knob's order of effort) that bracket it; None when none do."""
    for a, b in itertools.pairwise(points):
        fa, fb = a["nominal_rms_fin_deg"], b["nominal_rms_fin_deg"]
        if a["failed"] or b["failed"] or not (min(fa, fb) <= rms_fin_deg <= max(fa, fb)):
            continue
        s = 0.0 if fa == fb else (rms_fin_deg - fa) / (fb - fa)
        mix = {k: float(a[k] + s * (b[k] - a[k])) for k in _MIXED}
        return {
            "rms_fin_deg": rms_fin_deg,
            "knob_between": [a["value"], b["value"]],
            **mix,
            "stall_violations": max(a["stall_violations"], b["stall_violations"]),
            "stall_worst_excess_deg": max(a["stall_worst_excess_deg"], b["stall_worst_excess_deg"]),
        }
    return None


def best_point(points: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The knob value with the largest worst-case reduction, among those without a stall
    violation when there are any (every run ok)."""
    ok = [p for p in points if not p["failed"] and math.isfinite(p["worst_roll_reduction_pct"])]
    clean = [p for p in ok if p["stall_violations"] == 0]
    pool = clean or ok
    return max(pool, key=lambda p: p["worst_roll_reduction_pct"]) if pool else None


def targets(table: dict[str, Any]) -> list[dict[str, Any]]:
    """The robust formulations' targets (module docstring), each pass or miss with the figure."""
    ref = table.get(REFERENCE, {}).get("equal_fin")
    out = []
    for name in ROBUST:
        entry = table.get(name)
        if entry is None:
            continue
        eq = entry["equal_fin"]
        violations = sum(p["stall_violations"] for p in entry["points"])
        out.append(
            {
                "target": f"{name}: no stall violation on any plant (every knob value)",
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


def run_robustness(
    out: str | Path,
    controllers: Sequence[str] | None = None,
    *,
    scenario: str = "ss6-fins4",
    points: int | None = 4,
    samples: int = 12,
    duration: float = 1800.0,
    rms_fin_deg: float = 10.0,
    workers: int | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) the campaign in ``out`` and return the table (strict-JSON ready)."""
    names = list(controllers or KNOBS)
    cfg, value_of = robustness_campaign(
        names, scenario=scenario, points=points, samples=samples, duration=duration
    )
    run_campaign(cfg, Path(out), workers=workers, progress=progress)
    rows = read_results(Path(out), cfg)
    stall_deg = math.degrees(cfg.base.resolve().problem.limits.alpha_stall)
    by_label: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        by_label[row["controller"]].append(row)
    table: dict[str, Any] = {}
    for name in names:
        knob = knob_for(name)
        labels = [lab for lab, (n, _) in value_of.items() if n == name]
        order = sorted(
            labels, key=lambda lab: value_of[lab][1], reverse=knob.more_effort == "smaller"
        )
        pts = [
            {"value": value_of[lab][1], **point_stats(by_label[lab], stall_deg)} for lab in order
        ]
        table[name] = {
            "knob": knob.name,
            "points": pts,
            "equal_fin": at_equal_fin(pts, rms_fin_deg),
            "best": best_point(pts),
        }
    return {
        "scenario": scenario,
        "samples": samples,
        "duration_s": duration,
        "rms_fin_deg": rms_fin_deg,
        "alpha_stall_deg": stall_deg,
        "controllers": table,
        "targets": targets(table),
    }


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
    heads = [h for h, _, _ in _COLUMNS]
    equal, best = [], []
    for name, e in result["controllers"].items():
        q, b = e["equal_fin"] or {}, e["best"] or {}
        equal.append([name, *(_cell(q.get(k), f) for _, k, f in _COLUMNS)])
        knob = f"{e['knob']} {_cell(b.get('value'), 'g')}"
        fin = _cell(b.get("nominal_rms_fin_deg"))
        best.append([name, knob, fin, *(_cell(b.get(k), f) for _, k, f in _COLUMNS)])
    x = result["rms_fin_deg"]
    lines = [f"At equal nominal RMS fin angle, {x:g} deg:", ""]
    lines += _table(["controller", *heads], equal)
    lines += ["", "At each one's best (largest worst case without a violation):", ""]
    lines += _table(["controller", "knob", "nominal RMS fin deg", *heads], best)
    lines += ["", "Targets:"]
    for t in result["targets"]:
        lines.append(
            f"- {'pass' if t['passed'] else 'MISS'}: {t['target']} ({_cell(t['value'], '.3g')})"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """The tool: run the study, print the tables, write ``OUT/robustness.json`` and ``.md``."""
    from finroll.cli.checks import (
        OneLineParser,
        controller_list,
        finite_positive_float,
        integer_at_least,
    )
    from finroll.errors import FinrollError
    from finroll.io import atomic_write_text, dumps_strict

    p = OneLineParser(prog="python -m finroll.studies.robustness")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument(
        "--controllers",
        type=controller_list,
        default=None,
        help="controllers with an effort knob (default: all of them)",
    )
    p.add_argument("--scenario", default="ss6-fins4", help="base scenario (an irregular sea)")
    p.add_argument("--points", type=integer_at_least(2), default=4, help="knob values each")
    p.add_argument("--samples", type=integer_at_least(1), default=12, help="truth plants")
    p.add_argument("--duration", type=finite_positive_float, default=1800.0, help="[s] per run")
    p.add_argument(
        "--rms-fin-deg",
        type=finite_positive_float,
        default=10.0,
        help="the nominal RMS fin angle of the equal-effort reading [deg]",
    )
    p.add_argument("--workers", type=integer_at_least(0), default=None)
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    try:
        result = run_robustness(
            args.out,
            args.controllers,
            scenario=args.scenario,
            points=args.points,
            samples=args.samples,
            duration=args.duration,
            rms_fin_deg=args.rms_fin_deg,
            workers=args.workers,
            progress=not args.no_progress,
        )
    except FinrollError as exc:
        print(f"robustness: error: {exc}", file=sys.stderr)
        return 2
    text = format_tables(result)
    atomic_write_text(Path(args.out) / "robustness.json", dumps_strict(result, indent=2) + "\n")
    atomic_write_text(Path(args.out) / "robustness.md", text)
    print(text, end="")
    failed = sum(pt["failed"] for e in result["controllers"].values() for pt in e["points"])
    if failed:
        print(f"robustness: {failed} runs did not end ok", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
