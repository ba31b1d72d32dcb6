"""What ``finroll tune`` writes: the fronts plot, the table, ``tuned.toml`` and the JSON.

``OUT/report.md`` and ``OUT/report.html`` (the table and the plot, on the report template of
:class:`finroll.report.document.Document`), ``OUT/fronts.png``, ``OUT/tune.json`` (strict JSON, the
layout of :func:`finroll.studies.tuning.tune.run_tune`) and ``OUT/tuned.toml``: one
``[controllers.NAME]`` table of options per controller, the options of its chosen point
(the point within ``--budget-rms-fin-deg`` when given, else the best), which
``finroll compare`` and ``finroll at-sea`` read back with ``--weights tuned.toml``.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path
from typing import Any

from finroll.io import dumps_strict
from finroll.report.document import Document
from finroll.report.paired import SE_NOTE, add_paired_section, dropped_notes
from finroll.studies.tuning.tune import CAMPAIGNS, TuneResult

__all__ = [
    "front_table_rows",
    "plot_fronts",
    "ship_front_rows",
    "tune_provenance",
    "tuned_toml",
    "write_tune_outputs",
]


def tuned_toml(tuned: dict[str, dict[str, Any]], header: str = "") -> str:
    """``[controllers.NAME]`` tables of options, written by ``tomli_w`` (exact TOML strings,
    escapes and numbers) and read back identical by ``tomllib``.

    Raises
    ------
    ValueError
        For a value TOML cannot hold (a non-finite number, None, an object).
    """
    import tomli_w

    for name, options in tuned.items():
        for key, value in options.items():
            _check_value(f"{name}.{key}", value)
    body = tomli_w.dumps({"controllers": tuned})
    lines = [f"# {line}" for line in header.splitlines()]
    text = "\n".join(lines) + ("\n\n" if lines else "") + body
    back = tomllib.loads(text).get("controllers", {})
    expected = json.loads(json.dumps(tuned))
    if back != expected:  # a writer bug, never a user's error
        raise AssertionError(f"tuned.toml does not read back: {back} != {expected}")
    return text


def _check_value(where: str, value: Any) -> None:
    """A TOML value: a finite number, a bool, a string, a list or table of them."""
    if isinstance(value, bool | str):
        return
    if isinstance(value, int | float):
        if not math.isfinite(value):
            raise ValueError(f"tuned.toml: {where} = {value!r} is not a finite number")
        return
    if isinstance(value, list | tuple):
        for v in value:
            _check_value(where, v)
        return
    if isinstance(value, dict):
        for k, v in value.items():
            _check_value(f"{where}.{k}", v)
        return
    raise ValueError(f"tuned.toml: cannot write {where} = {type(value).__name__} {value!r}")


def _efforts(data: dict[str, Any]) -> list[str]:
    """The effort axes of a tune's fronts, in the order of their first controller."""
    axes = [e.get("effort", "rms_fin_deg") for e in data["controllers"].values()]
    return list(dict.fromkeys(axes)) or ["rms_fin_deg"]


def plot_fronts(data: dict[str, Any]) -> Any:
    """Roll reduction against each front's effort (one panel per effort axis: RMS fin
    angle; on the container ship RMS rudder angle too), one curve per controller, the
    fin-authority bound as a line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from finroll.studies.tuning.knobs import EFFORT_LABELS

    axes_of = _efforts(data)
    width = 9.0 if len(axes_of) == 1 else 12.0
    fig, axs = plt.subplots(1, len(axes_of), figsize=(width, 4.5), layout="constrained")
    axs = [axs] if len(axes_of) == 1 else list(axs)
    for ax, effort in zip(axs, axes_of, strict=True):
        for name, entry in data["controllers"].items():
            front = entry["front"]
            if front and entry.get("effort", "rms_fin_deg") == effort:
                ax.plot(
                    [p[effort] for p in front],
                    [p["roll_reduction_pct"] for p in front],
                    marker="o",
                    label=name,
                )
        bound = data["authority_bound_pct"]
        if bound is not None:
            ax.axhline(bound, color="k", linestyle="--", label=f"authority bound {bound:.3g} %")
        ax.set_xlabel(EFFORT_LABELS[effort])
        ax.set_ylabel("roll reduction [%]")
        ax.grid(True, alpha=0.3)
        if len(axs) == 1:
            ax.set_title(f"Fronts: {data['scenario']}")
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
        else:
            ax.legend(loc="best", fontsize="small")
    if len(axs) > 1:
        fig.suptitle(f"Fronts: {data['scenario']}")
    return fig


def ship_front_rows(data: dict[str, Any]) -> list[list[Any]]:
    """One row per front point of a container-ship tune: controller, knob, value, the
    effort axis, roll reduction, its SE, RMS rudder, RMS fin, RMS heading error (and its
    SE), RMS rudder rate, time at the rudder's angle limit, speed loss, chosen."""
    rows = []
    for name, entry in data["controllers"].items():
        best = (entry["best"] or {}).get("params")
        for p in entry["front"]:
            ((knob, value),) = p["params"].items()
            rows.append(
                [
                    name,
                    knob,
                    value,
                    entry["effort"],
                    p["roll_reduction_pct"],
                    p.get("roll_reduction_se_pct"),
                    p["rms_rudder_ss_deg"],
                    p["rms_fin_deg"],
                    p["rms_heading_error_ss_deg"],
                    p.get("rms_heading_error_se_deg"),
                    p["rms_rudder_rate_ss_deg_s"],
                    p["rudder_time_at_angle_limit_pct"],
                    p["speed_loss_pct"],
                    "best" if p["params"] == best else "",
                ]
            )
    return rows


def front_table_rows(data: dict[str, Any]) -> list[list[Any]]:
    """One row per front point: controller, knob, value and the front metrics."""
    rows = []
    for name, entry in data["controllers"].items():
        best = (entry["best"] or {}).get("params")
        for p in entry["front"]:
            ((knob, value),) = p["params"].items()
            rows.append(
                [
                    name,
                    knob,
                    value,
                    p["roll_reduction_pct"],
                    p["rms_fin_deg"],
                    p["rms_fin_rate_deg_s"],
                    p["time_at_angle_limit_pct"],
                    p["stall_fraction"],
                    "best" if p["params"] == best else "",
                ]
            )
    return rows


def _ship_fronts(doc: Document, data: dict[str, Any]) -> None:
    """The fronts section of a container-ship tune."""
    limit = data.get("max_heading_error_deg")
    doc.paragraph(
        "Container ship: roll reduction against the heading autopilot heading-pid on the same "
        "waves. Each front is drawn against its controller's effort axis (the column "
        "'front against': RMS rudder angle for the rudder controllers and for fins + rudder "
        "in one MPC, RMS fin angle for fins-lq, whose rudder only keeps the heading); every "
        "point carries its RMS heading error."
        + (
            f" Points over {limit:g} deg RMS heading error on the training seeds are left "
            "out of the fronts."
            if limit is not None
            else ""
        )
    )
    doc.heading("Fronts")
    doc.table(
        [
            "controller",
            "knob",
            "value",
            "front against",
            "roll reduction [%]",
            "± SE",
            "RMS rudder [deg]",
            "RMS fin [deg]",
            "RMS heading error [deg]",
            "± SE",
            "RMS rudder rate [deg/s]",
            "rudder at angle limit [%]",
            "speed loss [%]",
            "chosen",
        ],
        ship_front_rows(data),
        formats=[None, None, ".3g", None, *(".2f",) * 4, ".3f", ".3f", ".2f", ".1f", ".3f", None],
    )
    doc.figure("fronts.png", plot_fronts(data), "Roll reduction against each front's effort.")
    for effort in _efforts(data):
        group = {n: e for n, e in data["controllers"].items() if e["effort"] == effort}
        levels = (4.0, 8.0)  # deg RMS rudder or fin: inside every measured ship front
        add_paired_section(doc, {**data, "controllers": group}, levels, effort)


def _document(result: TuneResult) -> Document:
    data = result.data
    doc = Document(f"finroll tune: {data['scenario']}")
    if data.get("plant") == "ship4":
        _ship_fronts(doc, data)
        doc.paragraph(SE_NOTE)
        return _notes(doc, result)
    bound = data["authority_bound_pct"]
    doc.paragraph(
        "Each controller's effort knob swept on the training seeds; the points no other "
        "point beats on roll reduction and RMS fin angle form its front, reported on the "
        "held-out seeds. "
        + (
            f"The fin-authority bound (4/pi) M_fin / tau0 is {bound:.3g} %."
            if bound is not None
            else "The fin-authority bound is defined for a regular wave only."
        )
    )
    doc.heading("Fronts")
    doc.table(
        [
            "controller",
            "knob",
            "value",
            "roll reduction [%]",
            "RMS fin [deg]",
            "RMS fin rate [deg/s]",
            "time at angle limit [%]",
            "stall fraction",
            "chosen",
        ],
        front_table_rows(data),
        formats=[None, None, ".3g", ".2f", ".2f", ".2f", ".1f", ".3f", None],
    )
    doc.figure("fronts.png", plot_fronts(data), "Roll reduction against RMS fin angle.")
    doc.heading("Best point of each controller")
    rows = []
    for name, entry in data["controllers"].items():
        b = entry["best"]
        if b is not None:
            ((knob, value),) = b["params"].items()
            rows.append(
                [
                    name,
                    f"{knob} = {value:g}",
                    b["roll_reduction_pct"],
                    b.get("roll_reduction_se_pct"),
                    b.get("rms_roll_reduction_pct"),
                    b["rms_fin_deg"],
                    b["share_of_bound_pct"],
                    b["training"]["roll_reduction_pct"],
                ]
            )
    doc.table(
        [
            "controller",
            "chosen",
            "roll reduction [%]",
            "± SE [pct-pt]",
            "RMS-based roll reduction [%]",
            "RMS fin [deg]",
            "share of the bound [%]",
            "training roll reduction [%]",
        ],
        rows,
    )
    doc.paragraph(SE_NOTE)
    add_paired_section(doc, data)
    return _notes(doc, result)


def _notes(doc: Document, result: TuneResult) -> Document:
    """The dropped, failed, over-budget and over-heading lines, as bullets."""
    notes = [
        f"{name}: the Pareto filter dropped {text}" for name, text in dropped_notes(result).items()
    ]
    notes += [f"not ok, left out: {line}" for line in result.failed]
    notes += [f"over the budget: {line}" for line in result.over_budget]
    notes += [f"heading not held: {line}" for line in result.heading]
    if notes:
        doc.bullets(notes)
    return doc


def tune_provenance(result: TuneResult, spec: Any = None) -> dict[str, Any]:
    """Where a tune came from (:func:`finroll.provenance.provenance`): version, command, the
    training and held-out seeds (``spec``, a :class:`~finroll.studies.tuning.TuneSpec`;
    None for the defaults of :func:`~finroll.studies.tuning.run_tune`) and the chosen
    options of each controller."""
    from finroll.provenance import provenance

    seeds = {
        "training": list(getattr(spec, "seeds", None) or (1, 2, 3)),
        "held_out": list(getattr(spec, "held_out_seeds", None) or (11, 12, 13)),
    }
    chosen = {name: {"options": options} for name, options in result.tuned.items()}
    return provenance(controllers=chosen, scenario=result.data["scenario"], seeds=seeds)


def write_tune_outputs(result: TuneResult, out: str | Path, spec: Any = None) -> list[Path]:
    """Write the report, ``fronts.png``, ``tune.json`` and ``tuned.toml`` into ``out``;
    ``tune.json`` and the report carry :func:`tune_provenance`.

    ``tuned.toml`` holds the controllers with a chosen point; with none (no front point of
    any controller within the budget, or every point failed) it is not written, since a file
    without a ``[controllers.NAME]`` table is not a tuned.toml that ``--weights`` reads.
    """
    from finroll.report.provenance import add_provenance_section

    record = tune_provenance(result, spec)
    result.data["provenance"] = record
    doc = _document(result)
    add_provenance_section(doc, record)
    doc.attach("tune.json", dumps_strict(result.data, indent=2) + "\n")
    header = (
        f"finroll tune on {result.data['scenario']}: the chosen point of each controller.\n"
        "Run with: finroll compare --tuned tuned.toml ... (or at-sea --tuned tuned.toml)"
    )
    if result.tuned:
        doc.attach("tuned.toml", tuned_toml(result.tuned, header))
    return doc.write(out, keep=CAMPAIGNS)
