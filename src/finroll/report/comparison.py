"""The comparison report: one scenario, several controllers, the same waves.

``write_comparison_report`` writes ``report.md``, a self-contained ``report.html``,
``metrics.csv`` (tidy, :meth:`Comparison.rows`), ``timeseries.parquet`` (every run's samples;
``.csv`` without pyarrow), ``results.json`` and the PNG figures (roll angle, roll rate, fin angle,
effective angle of attack against the stall limit, the same zoomed on the largest passive
roll, the roll spectrum, wave moment, step-time distribution). Its first screen says what the
comparison shows (:mod:`finroll.report.reading`). The passive reference is a run in every
table and file (:meth:`Comparison.all_runs`). A run
that did not go to its end shows its outcome and time in the table and in "Runs that stopped
early", and its performance figures are blank (null in ``results.json``), never numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

from finroll.csvtable import csv_text
from finroll.io import dumps_strict
from finroll.report.document import Document, FigureFormat
from finroll.report.estimate_figure import plot_estimate
from finroll.report.figures import (
    plot_roll_spectrum,
    plot_step_times,
    plot_time_series,
    plot_wave_moment,
    zoom_window,
)
from finroll.simulation.comparison import Comparison
from finroll.sweep.tables import have_pyarrow

__all__ = [
    "SUMMARY_COLUMNS",
    "comparison_document",
    "metrics_csv",
    "results_json",
    "timeseries_table",
    "write_comparison_report",
]

#: (key, column title) of the summary table; keys from metrics or timing.
SUMMARY_COLUMNS = [
    ("max_roll_deg", "max roll [deg]"),
    ("max_rate_deg_s", "max rate [deg/s]"),
    ("rms_roll_deg", "RMS roll [deg]"),
    ("rms_roll_ss_deg", "RMS roll after transient [deg]"),
    ("roll_reduction_pct", "roll reduction [%]"),
    ("rms_roll_reduction_pct", "RMS-based roll reduction [%]"),
    ("rms_fin_deg", "RMS fin [deg]"),
    ("max_fin_deg", "max fin [deg]"),
    ("time_at_angle_limit_pct", "at fin limit [%]"),
    ("time_at_rate_limit_pct", "at rate limit [%]"),
    ("max_alpha_e_deg", "max alpha_e [deg]"),
    ("stall_fraction", "stall share"),
    ("failed_steps", "failed steps"),
    ("step_wall_ms_p50", "step p50 [ms]"),
    ("step_wall_ms_p95", "step p95 [ms]"),
    ("solver_ms_p50", "solver p50 [ms]"),
    ("deadline_misses", "deadline misses"),
]


def _value(run: Any, key: str) -> float:
    return run.metrics.get(key, run.timing.get(key, math.nan))


def _outcome(run: Any) -> str:
    """The outcome, with its time when the run stopped early ("capsized at 3.5 s")."""
    return run.outcome if run.event_time is None else f"{run.outcome} at {run.event_time:g} s"


def summary_rows(comparison: Comparison) -> list[list[Any]]:
    """One row per run, passive first: name, outcome, then ``SUMMARY_COLUMNS`` values."""
    return [
        [name, _outcome(run), *(_value(run, k) for k, _ in SUMMARY_COLUMNS)]
        for name, run in comparison.all_runs().items()
    ]


def metrics_csv(comparison: Comparison, plant: str | None = None) -> str:
    """Every metric and timing figure per controller as tidy CSV (:meth:`Comparison.rows`)."""
    return csv_text(comparison.rows(plant))


def timeseries_table(comparison: Comparison) -> tuple[str, bytes]:
    """``(file name, bytes)`` of every run's time series, the reference first, one table.

    Parquet (``timeseries.parquet``, the units and the provenance in the schema's metadata,
    keys ``finroll.units`` and ``finroll.provenance``) when pyarrow is installed, else CSV;
    the columns ``plant``, ``scenario``, ``seed``, ``controller`` (the key of
    ``metrics.csv``: the two join on it), then those of
    :meth:`finroll.simulation.result.SimResult.to_csv`.
    """
    from finroll.simulation.frames import SERIES, sample_columns

    key = comparison.rows()[0]  # plant, scenario, seed as metrics.csv has them
    columns = []
    for label, r in comparison.results().items():
        samples = sample_columns(r, label)
        n1 = r.t.size
        columns.append(
            {
                "plant": [key["plant"]] * n1,
                "scenario": samples.pop("scenario"),
                "seed": [key["seed"]] * n1,
                "controller": samples.pop("controller"),
                **samples,
            }
        )
    if not have_pyarrow():
        rows = [
            dict(zip(c, v, strict=True)) for c in columns for v in zip(*c.values(), strict=True)
        ]
        return "timeseries.csv", csv_text(rows).encode("utf-8")
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.concat_tables(
        [pa.table({k: list(v) if k == "status" else v for k, v in c.items()}) for c in columns]
    )
    units = {"t_s": "s", **{n: u for n, u, _, _ in SERIES if u}}
    table = table.replace_schema_metadata(
        {
            "finroll.units": dumps_strict(units),
            "finroll.provenance": dumps_strict(comparison.provenance()),
        }
    )
    buf = pa.BufferOutputStream()
    pq.write_table(table, buf)
    return "timeseries.parquet", buf.getvalue().to_pybytes()


def results_json(comparison: Comparison) -> dict[str, Any]:
    """``results.json``: the scenario, the reference's outcome, and per controller its row."""
    ref = comparison.reference
    return {
        "provenance": comparison.provenance(),
        "scenario": comparison.scenario.to_dict(),
        "reference": {
            "controller": comparison.reference_name,
            "outcome": ref.outcome,
            "event_time_s": ref.event_time,
            "error": ref.error,
        },
        "controllers": [run.to_dict() for run in comparison.all_runs().values()],
    }


def _estimators(comparison: Comparison) -> str:
    """The scenario's estimator, and each run's where it differs (a variant's)."""
    own = comparison.scenario.estimator.estimator_name
    other = [
        f"{n}: {r.result.estimator}"
        for n, r in comparison.runs.items()
        if r.result is not None and r.result.estimator != own
    ]
    return own + (f" (given per controller: {', '.join(other)})" if other else "")


def comparison_document(
    comparison: Comparison, title: str | None = None, figure_format: FigureFormat = "png"
) -> Document:
    """The comparison as a :class:`Document` (tables, figures as PNG or SVG, errors)."""
    sc = comparison.scenario
    doc = Document(title or f"finroll comparison: {sc.name}", figure_format=figure_format)
    ref = comparison.reference_name
    description = sc.description.rstrip()
    if description and description[-1] not in ".!?":
        description += "."  # "..., 30 min." then "Duration 1800 s", not "30 min Duration"
    doc.paragraph(
        f"{description} Duration {sc.duration:g} s, sample time {sc.Ts:g} s; "
        f"'after transient' means t >= {sc.transient:g} s. Roll reduction is "
        f"100 (1 - std(phi) / std(phi_{ref})) after the transient, on the same waves (the "
        f"mean roll, a list, removed); the RMS-based one is 100 (1 - rms / rms_{ref}). "
        f"Estimator: {_estimators(comparison)}; sensors: "
        f"{'as in [sensors]' if sc.sensors is not None else 'perfect'}; command delay: "
        f"{sc.controller.command_delay}."
        + "".join(f" Note: {n}." for n in comparison.resolved.notes())
    )
    from finroll.report.reading import reading_notes

    doc.first_screen(reading_notes(comparison))
    doc.heading("Summary")
    header = ["controller", "outcome", *(t for _, t in SUMMARY_COLUMNS)]
    doc.table(header, summary_rows(comparison))
    ship = comparison.resolved.family == "ship4"
    if ship:
        from finroll.report.ship import actuator_tables, rudder_limit_section

        actuator_tables(doc, comparison)
        rudder_limit_section(doc, comparison)
    problems = comparison.problems()
    if problems:
        doc.heading("Runs that stopped early")
        doc.paragraph(
            "A run that failed, capsized or diverged has no performance figures (a dash above, "
            "null in results.json): numbers from a truncated run are not comparable. When the "
            "reference stopped early, no roll reduction is defined."
        )
        doc.bullets(problems)
    results = {n: r.result for n, r in comparison.runs.items() if r.result is not None}
    if results:
        doc.heading("Time series")
        doc.figure(
            "wave_moment.png",
            plot_wave_moment(comparison.reference),
            "Wave roll moment tau_d (identical for every controller).",
        )
        if ship:
            from finroll.report.ship import plot_ship_series

            doc.figure(
                "ship_series.png",
                plot_ship_series(comparison.results()),  # type: ignore[arg-type]
                "Heading error, rudder angle (with its limit), roll and fin angle of the "
                "reference and every controller.",
            )
        shown = {comparison.reference_name: comparison.reference, **results}
        doc.figure(
            "time_series.png",
            plot_time_series(shown),
            "Roll angle, roll rate, mechanical fin angle (with its limit) and effective angle "
            "of attack (with the stall limit) of every run, on one time axis.",
        )
        t0, t1 = zoom_window(comparison.reference)
        doc.figure(
            "time_series_zoom.png",
            plot_time_series(shown, window=(t0, t1)),
            f"The same, zoomed on {t0:g}-{t1:g} s (about the reference's largest roll after the "
            "transient): the individual swings and fin strokes.",
        )
        doc.figure(
            "roll_spectrum.png",
            plot_roll_spectrum(shown),
            "Roll spectrum of every run after the transient (Welch, 128 s Hann segments): "
            "where in frequency each controller takes roll off, or adds it.",
        )
        estimated = [r for r in results.values() if r.estimator != "ideal"]
        if estimated:
            run = estimated[0]
            doc.figure(
                "estimate.png",
                plot_estimate(run),
                f"Estimate against truth for {run.controller} (estimator {run.estimator!r}): "
                "roll and roll rate (with the measurements) and the wave moment with its "
                "estimate. The controllers were given the estimate, not the truth.",
            )
        doc.heading("Step time")
        doc.figure(
            "step_times.png",
            plot_step_times(results, sc.Ts),
            "Wall time of each controller step (harness clock) against the sample time.",
        )
    if "rmpc-lmi" in comparison.runs:
        _lmi_section(doc, comparison)
    return doc


def _lmi_section(doc: Document, comparison: Comparison) -> None:
    """Where Theorem 1 is feasible, and the largest scalar w at the initial state."""
    import matplotlib.pyplot as plt
    import numpy as np

    from finroll.controllers.lmi.feasibility import (
        feasibility_region,
        largest_feasible_w,
        plot_feasibility_region,
    )
    from finroll.units import from_deg

    resolved = comparison.resolved
    problem = resolved.problem
    region = feasibility_region(
        problem, from_deg(np.linspace(-30, 30, 13)), from_deg(np.linspace(-15, 15, 11))
    )
    doc.heading("LMI robust MPC: feasibility")
    share = f"{100 * region.fraction:.0f} % of the grid states below are feasible"
    if np.any(resolved.x0):
        lw = largest_feasible_w(resolved.x0.copy(), problem, rtol=1e-2)
        doc.paragraph(
            f"rmpc-lmi defaults (W = 0.001 I4, eps = {region.eps:g}). At the initial state the "
            f"LMI is feasible for W = w I4 up to w = {lw.w:.4g} (infeasible at "
            f"{lw.w_infeasible:.4g}, {lw.n_solves} solves); {share}."
        )
    else:
        doc.paragraph(
            f"rmpc-lmi defaults (W = 0.001 I4, eps = {region.eps:g}); the run starts at rest, "
            f"so there is no largest w at x0; {share}."
        )
    fig, ax = plt.subplots(figsize=(6.5, 4.2), layout="constrained")
    plot_feasibility_region(region, ax=ax)
    doc.figure("feasibility.png", fig, "Where Theorem 1 is feasible in (phi, p), alpha_m = 0.")


def _authority_section(doc: Document, comparison: Comparison) -> None:
    """Each controller's roll reduction against the fin-authority bound (regular sea only)."""
    from finroll.simulation.authority import regular_sea_bound_pct

    if comparison.resolved.family != "roll":  # the ship's limit is its rudder's zero
        return
    bound = regular_sea_bound_pct(comparison.resolved)
    if bound is None:
        return
    doc.heading("Fin authority")
    doc.paragraph(
        f"No controller can reduce the steady roll on this regular wave by more than the "
        f"fin-authority bound (4/pi) M_fin / tau0 = {bound:.3g} % (the fins at their angle "
        "limit as a square wave in antiphase with the wave moment)."
    )
    alpha_sat_deg = math.degrees(comparison.resolved.truth.alpha_sat)
    rows = []
    for name, run in comparison.all_runs().items():
        rr, fin = _value(run, "roll_reduction_pct"), _value(run, "rms_fin_deg")
        rows.append([name, rr, 100.0 * rr / bound, fin, 100.0 * fin / alpha_sat_deg])
    doc.table(
        [
            "controller",
            "roll reduction [%]",
            "share of the bound [%]",
            "RMS fin [deg]",
            "RMS fin / fin angle limit [%]",
        ],
        rows,
    )


def write_comparison_report(
    comparison: Comparison,
    out_dir: str | Path,
    fronts: Sequence[tuple[str, dict]] = (),
    figure_format: FigureFormat | Literal["html"] = "png",
    over_seeds: Sequence[Comparison] = (),
) -> list[Path]:
    """Write the report, its data files and its figures into ``out_dir`` (atomically).

    ``fronts``: ``(source, tune JSON)`` pairs (:func:`finroll.report.equal_effort.load_fronts`),
    each adding an equal-effort table; ``figure_format``: ``"png"`` or ``"svg"``, or
    ``"html"``: PNG files and report.md, and a report.html with interactive figures
    (:mod:`finroll.report.interactive`, needs plotly); ``over_seeds``: the same comparison
    on each wave seed (``comparison`` first): the section "Over wave seeds"
    (:mod:`finroll.report.seeds`) and every seed's rows in ``metrics.csv``.
    """
    from finroll.report.document import Table
    from finroll.report.equal_effort import add_equal_effort_section
    from finroll.report.glossary import add_glossary_section
    from finroll.report.provenance import add_provenance_section
    from finroll.report.seeds import add_seeds_section

    interactive = figure_format == "html"
    if interactive:
        from finroll.report.interactive import require_plotly

        require_plotly()  # before any figure is drawn
    static: FigureFormat = "png" if figure_format == "html" else figure_format
    seeds = list(over_seeds) or [comparison]
    doc = comparison_document(comparison, figure_format=static)
    add_seeds_section(doc, seeds)
    _authority_section(doc, comparison)
    table_index = None
    for source, data in fronts:
        add_equal_effort_section(doc, data, source, comparison.runs)
        if table_index is None:
            table_index = max(i for i, b in enumerate(doc.blocks) if isinstance(b, Table))
    if interactive:
        from finroll.report.interactive import add_interactive_figures

        add_interactive_figures(doc, comparison, fronts, table_index)
    add_provenance_section(doc, comparison.provenance())
    add_glossary_section(doc)
    doc.attach("metrics.csv", csv_text([row for c in seeds for row in c.rows()]))
    doc.attach(*timeseries_table(comparison))
    doc.attach("results.json", dumps_strict(results_json(comparison), indent=2) + "\n")
    return doc.write(out_dir)
