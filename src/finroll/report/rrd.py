"""The report of the rudder-roll study (:mod:`finroll.studies.rrd`): fronts and comparisons.

``write_rrd_report`` writes ``rrd.json`` (strict JSON: the study's data), ``report.md`` and a
self-contained ``report.html``: per sea, the held-out fronts of every controller, RRD-MPC
against LQ RRD at equal RMS rudder and heading error, fins + rudder against each alone at the
same budgets, and the figure of roll reduction against RMS rudder and heading error.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from finroll.io import dumps_strict
from finroll.report.document import Document

__all__ = ["plot_rrd_fronts", "rrd_document", "write_rrd_report"]

_FRONT = [
    ("roll_reduction_pct", "roll reduction [%]"),
    ("roll_reduction_std_pct", "std over seeds [pp]"),
    ("rms_rudder_ss_deg", "RMS rudder [deg]"),
    ("rms_heading_error_ss_deg", "RMS heading error [deg]"),
    ("rms_fin_deg", "RMS fin [deg]"),
    ("rudder_time_at_angle_limit_pct", "rudder at limit [%]"),
    ("rudder_time_at_rate_limit_pct", "rudder at rate limit [%]"),
    ("octave_roll_reduction_pct", "reduction in the octave [%]"),
    ("octave_sensitivity_peak", "peak |S| outside"),
]


def _params(p: dict[str, Any]) -> str:
    return ", ".join(f"{k} {v:g}" for k, v in p.items())


def _num(v: Any) -> float:
    return math.nan if v is None else float(v)


def rrd_document(data: dict[str, Any]) -> Document:
    """The study as a :class:`Document`."""
    doc = Document("finroll rudder-roll damping study")
    doc.paragraph(
        "Fronts over seeds on the container ship (finroll rrd-study): each "
        "controller's grid on the training seeds, the points no other point of the same "
        "controller beats on roll reduction and every effort run again on the held-out seeds; "
        "every number below is a held-out mean. Roll reduction against the heading autopilot "
        "alone (heading-pid) on the same waves."
    )
    for sea, d in data.items():
        doc.heading(f"{sea} ({d['rudder']} rudder)")
        doc.paragraph(f"Training seeds {d['seeds']}, held-out seeds {d['held_out_seeds']}.")
        for name, front in d["fronts"].items():
            doc.heading(f"{name}: held-out front", level=3)
            rows = [
                [_params(p["params"]), *(_num(p.get(k)) for k, _ in _FRONT)]
                for p in sorted(front, key=lambda p: p["rms_rudder_ss_deg"])
            ]
            doc.table(["options", *(t for _, t in _FRONT)], rows)
        _mpc_section(doc, d)
        _pairs_section(doc, d)
        _combined_section(doc, d)
        doc.figure(f"{sea}-fronts.png", plot_rrd_fronts(d), f"{sea}: held-out fronts.")
    return doc


def _mpc_section(doc: Document, d: dict[str, Any]) -> None:
    cmp = d.get("mpc_vs_lq")
    if not cmp:
        return
    doc.heading("RRD-MPC against LQ RRD at equal RMS rudder and heading error", level=3)
    back = d.get("lq_vs_mpc", {})
    doc.paragraph(
        f"At {cmp['n']} rrd-mpc points inside the LQ front's (RMS rudder, RMS heading error) "
        f"hull, rrd-mpc reduces roll by {cmp['mean_pp']:.1f} pp more on average "
        f"({cmp['min_pp']:.1f} to {cmp['max_pp']:.1f}; more at {cmp['wins']} of {cmp['n']}). "
        f"Read the other way, at {back.get('n', 0)} rrd-lq points inside the MPC's hull, "
        f"rrd-lq reduces roll by {_num(back.get('mean_pp')):.1f} pp more on average."
    )
    rows = [
        [
            _params(m["params"]),
            m["rms_rudder_ss_deg"],
            m["rms_heading_error_ss_deg"],
            m["roll_reduction_pct"],
            m["other_roll_reduction_pct"],
            m["difference_pp"],
        ]
        for m in cmp["matches"]
    ]
    doc.table(
        [
            "rrd-mpc options",
            "RMS rudder [deg]",
            "RMS heading error [deg]",
            "rrd-mpc [%]",
            "rrd-lq there [%]",
            "difference [pp]",
        ],
        rows,
    )


def _pairs_section(doc: Document, d: dict[str, Any]) -> None:
    pairs = d.get("rudder_pairs") or {}
    if not pairs:
        return
    doc.heading("Rudder-only entries pairwise, at equal RMS rudder and heading error", level=3)
    variants = d.get("variants", {})
    if variants:
        doc.paragraph(
            "Entries: "
            + "; ".join(f"{k} = {v}" for k, v in variants.items())
            + f". Sensors: {d.get('sensors', 'none')}."
        )
    keys = ("mean_pp", "paired_se_pp", "min_pp", "max_pp")
    rows = [[pair, c["n"], c["wins"], *(_num(c.get(k)) for k in keys)] for pair, c in pairs.items()]
    head = ["A - B", "points of A in B's hull", "A more", "mean [pp]", "paired SE [pp]"]
    doc.table([*head, "min", "max"], rows)
    doc.paragraph(
        "Paired SE: the mean difference taken seed by seed (both fronts ran on the same "
        "held-out waves), its standard error over the seeds; a difference within 2 of them is "
        "not resolved."
    )


def _combined_section(doc: Document, d: dict[str, Any]) -> None:
    cmp = d.get("combined_vs_alone")
    if not cmp:
        return
    doc.heading("Fins and rudder together against each alone at the same budgets", level=3)
    doc.paragraph(
        f"At {cmp['n']} rrd-fins-mpc points whose RMS rudder lies on the rudder-alone front "
        "(the better of rrd-mpc and rrd-lq) and whose RMS fin lies on the fins-alone front "
        f"(fins-lq), fins and rudder together beat both at {cmp['beats_both']}, by "
        f"{cmp['mean_pp_over_better']:.1f} pp over the better one on average "
        f"(at least {cmp['min_pp_over_better']:.1f} pp)."
    )
    rows = [
        [
            _params(m["params"]),
            m["rms_rudder_ss_deg"],
            m["rms_fin_deg"],
            m["roll_reduction_pct"],
            m["rudder_alone_pct"],
            m["fins_alone_pct"],
            m["over_better_pp"],
        ]
        for m in cmp["matches"]
    ]
    doc.table(
        [
            "rrd-fins-mpc options",
            "RMS rudder [deg]",
            "RMS fin [deg]",
            "together [%]",
            "rudder alone [%]",
            "fins alone [%]",
            "over the better [pp]",
        ],
        rows,
    )


def plot_rrd_fronts(d: dict[str, Any]) -> Any:
    """Roll reduction against RMS rudder and against RMS heading error, held-out fronts."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.0), layout="constrained")
    for i, (name, front) in enumerate(d["fronts"].items()):
        for ax, key in zip(axes, ("rms_rudder_ss_deg", "rms_heading_error_ss_deg"), strict=True):
            pts = sorted(front, key=lambda p: p[key])
            ax.plot(
                [p[key] for p in pts],
                [p["roll_reduction_pct"] for p in pts],
                "o",
                color=f"C{i}",
                label=name,
                ms=4,
            )
    axes[0].set_xlabel("RMS rudder [deg]")
    axes[1].set_xlabel("RMS heading error [deg]")
    for ax in axes:
        ax.set_ylabel("roll reduction [%]")
        ax.grid(alpha=0.3)
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return fig


def write_rrd_report(data: dict[str, Any], out: str | Path, metrics: Sequence[str]) -> list[Path]:
    """Write ``rrd.json`` and the report into ``out`` (beside the campaigns it keeps)."""
    out = Path(out)
    doc = rrd_document(data)
    doc.attach("rrd.json", dumps_strict({"metrics": list(metrics), "seas": data}, indent=2) + "\n")
    keep = [p.name for p in out.iterdir() if p.is_dir()] if out.is_dir() else []
    return doc.write(out, keep=keep)
