"""Campaign summary: RMS roll and roll reduction against Hs per controller, spread over seeds.

Rows are grouped by controller, Hs, Tp, heading and speed; the seeds and the uncertainty
samples of a group are its spread. RMS roll is ``rms_roll_ss_deg`` (after the transient, the
window the roll reduction uses). Standard deviations are sample ones (``ddof = 1``), NaN for a
group of one run. Failed runs are counted, not averaged.
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from finroll.io import atomic_write_bytes, atomic_write_text
from finroll.sweep.tables import as_float

__all__ = [
    "GROUP_COLUMNS",
    "SUMMARY_FILES",
    "format_markdown",
    "plot_summary",
    "summarize",
    "write_summary",
]

#: The files :func:`write_summary` writes.
SUMMARY_FILES = ("summary.csv", "summary.md", "summary.png")

#: The columns a summary row is grouped by.
GROUP_COLUMNS = ("controller", "Hs_m", "Tp_s", "heading_deg", "speed_kn")
_STATS = (("rms_roll_ss_deg", "rms_roll_deg"), ("roll_reduction_pct", "roll_reduction_pct"))
_STYLES = ("-", "--", ":", "-.")
#: Up to this many series the legend sits inside the first panel; more go below the panels
#: (the figure grows with them): a legend of a training campaign's 60 grid points inside a
#: panel collapsed the axes.
_LEGEND_INSIDE = 12


def _order(v: Any) -> tuple[int, Any]:
    return (1, 0) if v is None or (isinstance(v, float) and math.isnan(v)) else (0, v)


def summarize(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One summary row per (controller, Hs, Tp, heading, speed), in a stable order.

    Returns
    -------
    list of dict
        The :data:`GROUP_COLUMNS`, ``n_runs``, ``n_failed``, and ``rms_roll_deg_mean``,
        ``rms_roll_deg_std`` [deg], ``roll_reduction_pct_mean``, ``roll_reduction_pct_std``
        [%] over the runs that did not fail.
    """
    groups: dict[tuple, list[dict[str, Any]]] = {}
    labels: list[str] = []
    for r in rows:
        if r["controller"] not in labels:
            labels.append(r["controller"])
        groups.setdefault(tuple(r.get(c) for c in GROUP_COLUMNS), []).append(r)
    out = []
    key = lambda g: (labels.index(g[0]), *(_order(v) for v in g[1:]))  # noqa: E731
    for g in sorted(groups, key=key):
        members = groups[g]
        ok = [r for r in members if r.get("status") == "ok"]
        row: dict[str, Any] = dict(zip(GROUP_COLUMNS, g, strict=True))
        row.update(n_runs=len(members), n_failed=len(members) - len(ok))
        for src, name in _STATS:
            values = np.array([as_float(r.get(src)) for r in ok], dtype=float)
            row[f"{name}_mean"] = float(np.mean(values)) if values.size else math.nan
            row[f"{name}_std"] = float(np.std(values, ddof=1)) if values.size > 1 else math.nan
        out.append(row)
    return out


def _num(v: Any, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{digits}g}" if isinstance(v, float) else str(v)


def format_markdown(summary: Sequence[dict[str, Any]]) -> str:
    """The summary as a Markdown table (mean +- std)."""
    head = (
        "| controller | Hs [m] | Tp [s] | heading [deg] | speed [kn] | runs | failed "
        "| RMS roll [deg] | roll reduction [%] |"
    )
    lines = [head, "|" + "---|" * 9]
    for s in summary:
        rms = f"{_num(s['rms_roll_deg_mean'])} ± {_num(s['rms_roll_deg_std'], 2)}"
        rr = f"{_num(s['roll_reduction_pct_mean'])} ± {_num(s['roll_reduction_pct_std'], 2)}"
        cells = [
            s["controller"],
            *(_num(s[c]) for c in GROUP_COLUMNS[1:]),
            str(s["n_runs"]),
            str(s["n_failed"]),
            rms,
            rr,
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_summary(
    summary: Sequence[dict[str, Any]],
    path: Path | None = None,
    title: str = "",
    *,
    axes: Sequence[Any] | None = None,
) -> Any:
    """RMS roll [deg] and roll reduction [%] against Hs [m], a line per controller.

    A colour per controller; groups that differ in Tp, heading or speed at the same Hs get
    lines of their own (line style and marker), labelled by what differs (a sea state's Tp,
    which follows its Hs, does not split lines). Error bars: one standard deviation.
    With ``axes`` (two matplotlib Axes) it draws into them and returns them; else it writes
    the PNG to ``path`` and returns the path. Returns None (and draws nothing) when no row
    has an Hs (a campaign on regular waves).
    """
    from matplotlib.figure import Figure  # no pyplot: no global backend state

    rows = [s for s in summary if s["Hs_m"] is not None and not math.isnan(s["Hs_m"])]
    if not rows or (axes is None and path is None):
        return None
    # A column splits lines only where it varies at one Hs: a sea state's Tp follows its Hs.
    at_hs: dict[tuple, set[tuple]] = {}
    for s in rows:
        at_hs.setdefault((s["controller"], s["Hs_m"]), set()).add(
            tuple(s[c] for c in GROUP_COLUMNS[2:])
        )
    extra = [
        c
        for i, c in enumerate(GROUP_COLUMNS[2:])
        if any(len({v[i] for v in vs}) > 1 for vs in at_hs.values())
    ]
    units = {"Tp_s": "Tp {} s", "heading_deg": "{} deg", "speed_kn": "{} kn"}
    series: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for s in rows:
        rest = ", ".join(units[c].format(_num(s[c])) for c in extra)
        series.setdefault((s["controller"], rest), []).append(s)
    controllers = list(dict.fromkeys(c for c, _ in series))
    rests = list(dict.fromkeys(r for _, r in series))
    many = axes is None and len(series) > _LEGEND_INSIDE  # the legend goes below the panels
    rows_below = math.ceil(len(series) / 3) if many else 0
    fig = Figure(figsize=(10, 4.2 + 0.2 * rows_below), layout="constrained")
    panels_axes = list(axes) if axes is not None else list(fig.subplots(1, 2))
    panels = (
        ("rms_roll_deg", "RMS roll after transient [deg]"),
        ("roll_reduction_pct", "roll reduction [%]"),
    )
    for ax, (stat, ylabel) in zip(panels_axes, panels, strict=True):
        for (ctrl, rest), ss in series.items():
            ss = sorted(ss, key=lambda s: s["Hs_m"])
            std = [0.0 if math.isnan(s[f"{stat}_std"]) else s[f"{stat}_std"] for s in ss]
            k = rests.index(rest)
            ax.errorbar(
                [s["Hs_m"] for s in ss],
                [s[f"{stat}_mean"] for s in ss],
                yerr=std,
                color=f"C{controllers.index(ctrl) % 10}",
                linestyle=_STYLES[k % 4],
                marker="osD^v"[k % 5],
                capsize=3,
                label=f"{ctrl}, {rest}" if rest else ctrl,
            )
        ax.set_xlabel("significant wave height Hs [m]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    if many:
        handles, labels = panels_axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize="small")
    else:
        panels_axes[0].legend(fontsize="small")
    if axes is not None or path is None:
        return panels_axes
    if title:
        fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    atomic_write_bytes(path, buf.getvalue(), follow_symlinks=False)
    return path


def write_summary(rows: Iterable[dict[str, Any]], out_dir: Path, title: str = "") -> list[Path]:
    """Write ``summary.csv``, ``summary.md`` and ``summary.png`` (if any Hs) to ``out_dir``."""
    from finroll.sweep.store import write_table

    summary = summarize(rows)
    paths = [write_table(out_dir / "summary.csv", summary, "csv")] if summary else []
    md = out_dir / "summary.md"
    text = (f"# {title}\n\n" if title else "") + format_markdown(summary)
    atomic_write_text(md, text, follow_symlinks=False)
    paths.append(md)
    png = plot_summary(summary, out_dir / "summary.png", title) if summary else None
    if png is None and (out_dir / "summary.png").is_file():  # of an earlier config: stale
        (out_dir / "summary.png").unlink()
    return [*paths, *([png] if png else [])]
