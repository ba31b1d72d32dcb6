"""The interactive comparison report (``finroll compare --figures html``), fully offline.

report.html then shows, in place of the static time series, roll spectrum and fronts, plotly
figures: zoomable (drag a box, the range slider under the time series, double-click to reset)
with the values under the pointer (one label per time for every run), and the fronts of
``--fronts`` linked with the equal-effort table (click a front or a row: both show that
controller). plotly's JavaScript is inlined in the page with finroll's few lines of linking
code, so the page loads nothing from another host. report.md and the figure files stay PNG.
Needs plotly (``pip install "finroll[interactive]"``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from finroll.errors import FinrollError

if TYPE_CHECKING:
    from finroll.report.document import Document
    from finroll.simulation.comparison import Comparison
    from finroll.simulation.result import SimResult

__all__ = [
    "FRONTS_ID",
    "TABLE_ID",
    "TIME_SERIES_ID",
    "add_interactive_figures",
    "have_plotly",
    "require_plotly",
]

#: Element ids of the page: the time series, the fronts plot and the equal-effort table.
TIME_SERIES_ID = "finroll-time-series"
FRONTS_ID = "finroll-fronts"
TABLE_ID = "finroll-equal-effort"
_SPECTRUM_ID = "finroll-roll-spectrum"

#: The panels: (title, unit, value of a run in that unit).
_PANELS = (
    ("roll angle", "deg", lambda r: np.rad2deg(r.x[:, 0])),
    ("roll rate", "deg/s", lambda r: np.rad2deg(r.x[:, 1])),
    ("fin angle", "deg", lambda r: np.rad2deg(r.x[:, 2])),
    ("alpha_e", "deg", lambda r: np.rad2deg(r.alpha_e)),
)

#: Click a front or a row of the equal-effort table: both show that controller.
_LINK_JS = """
document.addEventListener("DOMContentLoaded", function () {
  var table = document.getElementById("TABLE_ID");
  var plot = document.getElementById("FRONTS_ID");
  if (!table || !plot) { return; }
  function select(name) {
    table.querySelectorAll("tr[data-key]").forEach(function (tr) {
      tr.classList.toggle("selected", tr.dataset.key === name);
    });
    var opacity = plot.data.map(function (t) { return t.meta === name ? 1.0 : 0.2; });
    Plotly.restyle(plot, {opacity: opacity});
    plot.dataset.selected = name;
  }
  table.querySelectorAll("tr[data-key]").forEach(function (tr) {
    tr.addEventListener("click", function () { select(tr.dataset.key); });
  });
  (function attach() {
    if (typeof plot.on !== "function") { setTimeout(attach, 50); return; }
    plot.on("plotly_click", function (ev) { select(ev.points[0].data.meta); });
  })();
});
""".replace("TABLE_ID", TABLE_ID).replace("FRONTS_ID", FRONTS_ID)


def have_plotly() -> bool:
    """True when plotly is installed."""
    import importlib.util

    return importlib.util.find_spec("plotly") is not None


def require_plotly() -> None:
    """Raise the one-line :class:`~finroll.errors.FinrollError` of a missing plotly."""
    if not have_plotly():
        raise FinrollError(
            '--figures html needs plotly: pip install "finroll[interactive]" (or plotly)'
        )


def _div(fig: Any, div_id: str) -> str:
    html: str = fig.to_html(
        full_html=False, include_plotlyjs=False, div_id=div_id, config={"displaylogo": False}
    )
    return html


def time_series_figure(results: Mapping[str, SimResult]) -> Any:
    """The runs' roll, rate, fin angle and alpha_e on one zoomable time axis, the values of
    every run at the pointer's time in one label, the fin and stall limits drawn."""
    from plotly.subplots import make_subplots

    fig = make_subplots(
        rows=len(_PANELS),
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.03,
        subplot_titles=[f"{t} [{u}]" for t, u, _ in _PANELS],
    )
    from plotly.colors import qualitative

    for i, (name, res) in enumerate(results.items()):
        colour = qualitative.Plotly[i % len(qualitative.Plotly)]  # one per run, every panel
        for row, (_, unit, value) in enumerate(_PANELS, start=1):
            fig.add_scatter(
                x=res.t,
                y=value(res),
                name=name,
                meta=name,
                legendgroup=name,
                showlegend=row == 1,
                line={"color": colour, "width": 1.2},
                hovertemplate=f"{name}: %{{y:.3f}} {unit}<extra></extra>",
                row=row,
                col=1,
            )
    first = next(iter(results.values()))
    for row, limit in ((3, first.limits.alpha_sat), (4, first.limits.alpha_stall)):
        for sign in (1, -1):
            fig.add_hline(y=sign * math.degrees(limit), line_dash="dot", row=row, col=1)
    fig.update_xaxes(title_text="time t [s]", rangeslider={"visible": True}, row=len(_PANELS))
    fig.update_layout(
        height=900, hovermode="x unified", dragmode="zoom", margin={"l": 60, "r": 20, "t": 40}
    )
    return fig


def spectrum_figure(results: Mapping[str, SimResult]) -> Any:
    """The roll spectrum of each run after its transient (Welch), zoomable, with hover."""
    import plotly.graph_objects as go

    from finroll.simulation.spectrum import roll_spectrum

    fig = go.Figure()
    for name, res in results.items():
        phi = res.x[res.t >= res.transient - 1e-9, 0]
        if phi.size < 8:
            continue
        omega, density = roll_spectrum(np.rad2deg(phi), res.Ts)
        fig.add_scatter(
            x=omega,
            y=density,
            name=name,
            meta=name,
            hovertemplate=f"{name}: %{{y:.4g}} deg^2/(rad/s) at %{{x:.3f}} rad/s<extra></extra>",
        )
    fig.update_layout(
        xaxis_title="frequency omega [rad/s]",
        yaxis_title="roll PSD [deg^2/(rad/s)]",
        hovermode="x unified",
        height=420,
    )
    return fig


def fronts_figure(fronts: Sequence[tuple[str, dict[str, Any]]], comparison: Comparison) -> Any:
    """Each controller's front (roll reduction against RMS fin angle) from the ``--fronts``
    files, and this comparison's runs as crosses; ``meta`` names the controller."""
    import plotly.graph_objects as go

    fig = go.Figure()
    for source, data in fronts:
        for name, entry in data["controllers"].items():
            front = entry.get("front") or []
            fig.add_scatter(
                x=[p["rms_fin_deg"] for p in front],
                y=[p["roll_reduction_pct"] for p in front],
                mode="lines+markers",
                name=f"{name} front ({source})",
                meta=name,
                hovertemplate=f"{name}: %{{y:.2f}} % at %{{x:.2f}} deg RMS fin<extra></extra>",
            )
    for name, run in comparison.runs.items():
        m = run.metrics
        rr, fin = m.get("roll_reduction_pct", math.nan), m.get("rms_fin_deg", math.nan)
        if run.outcome == "ok" and math.isfinite(rr) and math.isfinite(fin):
            fig.add_scatter(
                x=[fin],
                y=[rr],
                mode="markers",
                marker={"symbol": "x", "size": 11},
                name=f"{name} (this run)",
                meta=name,
                hovertemplate=f"{name} here: %{{y:.2f}} % at %{{x:.2f}} deg<extra></extra>",
            )
    fig.update_layout(
        xaxis_title="RMS fin angle [deg]",
        yaxis_title="roll reduction [%]",
        height=460,
        hovermode="closest",
    )
    return fig


def add_interactive_figures(
    doc: Document,
    comparison: Comparison,
    fronts: Sequence[tuple[str, dict[str, Any]]] = (),
    table_index: int | None = None,
) -> None:
    """Put the interactive figures in ``doc``'s HTML page (module docstring).

    ``table_index``: the block index of the equal-effort table to link with the fronts.

    Raises
    ------
    FinrollError
        Without plotly (one line: how to install it).
    """
    require_plotly()
    import dataclasses

    import plotly.offline

    from finroll.report.document import Table

    shown = comparison.results()
    doc.make_interactive("time_series.png", _div(time_series_figure(shown), TIME_SERIES_ID))
    doc.make_interactive("roll_spectrum.png", _div(spectrum_figure(shown), _SPECTRUM_ID))
    if fronts:
        from finroll.report.tune import plot_fronts

        doc.figure(
            "fronts.png",
            plot_fronts(fronts[0][1]),
            "Fronts of --fronts: roll reduction against RMS fin angle (crosses: this "
            "comparison's runs). Click a front or a row of the equal-effort table.",
        )
        doc.make_interactive("fronts.png", _div(fronts_figure(fronts, comparison), FRONTS_ID))
        table = doc.blocks[table_index] if table_index is not None else None
        if table_index is not None and isinstance(table, Table):
            doc.blocks[table_index] = dataclasses.replace(table, html_id=TABLE_ID)
    doc.add_script(plotly.offline.get_plotlyjs())
    doc.add_script(_LINK_JS)
