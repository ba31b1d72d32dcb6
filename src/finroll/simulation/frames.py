"""Runs and comparisons as tables: CSV rows, pandas DataFrames, xarray Datasets, HTML.

A run's time series (:func:`sample_columns`) is one row per sample, the unit in each column
name (the CSV's and the DataFrame's layout) and in each variable's ``units`` attribute (the
Dataset's, whose variables are named without it). Per-step values (commands, measurements,
timings) are missing on the last sample, which ends the last step. A comparison's metrics
(:func:`comparison_rows`) are one row per controller, told apart by ``plant``, ``scenario``,
``seed`` and ``controller`` alone, never by the order of the rows. pandas and xarray are
imported only here and only when asked for (``pip install "finroll[data]"``).
"""

from __future__ import annotations

import html
import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from finroll.simulation.comparison import Comparison
    from finroll.simulation.result import SimResult

__all__ = [
    "SERIES",
    "comparison_html",
    "comparison_rows",
    "result_html",
    "sample_columns",
    "to_dataframe",
    "to_xarray",
]

#: Time-series variables: (name, unit, what it is, per step rather than per sample).
SERIES: tuple[tuple[str, str, str, bool], ...] = (
    ("phi", "rad", "roll angle", False),
    ("p", "rad/s", "roll rate", False),
    ("alpha_m", "rad", "mechanical fin angle", False),
    ("alpha_e", "rad", "effective angle of attack", False),
    ("tau_d", "N m", "wave roll moment", False),
    ("fin_moment", "N m", "fin roll moment", False),
    ("phi_meas", "rad", "measured roll angle", True),
    ("p_meas", "rad/s", "measured roll rate", True),
    ("alpha_m_meas", "rad", "measured fin angle", True),
    ("alpha_c", "rad", "fin command", True),
    ("fin_rate_max", "rad/s", "largest fin rate in the step", True),
    ("wall_time", "s", "step wall time (harness clock)", True),
    ("solver_time", "s", "solver time", True),
    ("iterations", "", "solver iterations", True),
    ("status", "", "step status", True),
)


def _column(name: str, unit: str) -> str:
    return f"{name}_{unit.replace(' ', '_').replace('/', '_')}" if unit else name


def _arrays(result: SimResult) -> dict[str, np.ndarray]:
    """Every SERIES variable of a run, per-step ones padded to n + 1 samples (NaN, "")."""
    n1 = result.t.shape[0]
    raw = {
        "phi": result.x[:, 0],
        "p": result.x[:, 1],
        "alpha_m": result.x[:, 2],
        "alpha_e": result.alpha_e,
        "tau_d": result.tau_d,
        "fin_moment": result.fin_moment,
        "phi_meas": result.x_measured[:, 0],
        "p_meas": result.x_measured[:, 1],
        "alpha_m_meas": result.x_measured[:, 2],
        "alpha_c": _fin_command(result),
        "fin_rate_max": result.fin_rate_max,
        "wall_time": result.wall_time,
        "solver_time": result.solver_time,
        "iterations": result.iterations,
        "status": result.status,
    }
    out = {}
    for name, _unit, _what, per_step in SERIES:
        a = np.asarray(raw[name])
        if per_step and a.shape[0] < n1:
            pad = np.full(n1 - a.shape[0], "" if a.dtype.kind in "US" else math.nan)
            a = np.concatenate([a.astype(object if a.dtype.kind in "US" else float), pad])
        out[name] = a
    return out


def _fin_command(result: SimResult) -> np.ndarray:
    """The fin commands (NaN for a plant without fins)."""
    if "fin" in result.inputs:
        return result.command("fin")
    return np.full(result.n_steps, math.nan)


def sample_columns(result: SimResult, label: str | None = None) -> dict[str, Any]:
    """The run as columns of n + 1 samples: scenario, controller (``label``, default the
    controller's name), ``t_s``, then SERIES (and, for a run of the container ship, its
    states and rudder: ``ShipSimResult.ship_series``)."""
    n1 = result.t.shape[0]
    cols: dict[str, Any] = {
        "scenario": [result.scenario] * n1,
        "controller": [label or result.controller] * n1,
        "t_s": result.t,
    }
    units = {name: unit for name, unit, _, _ in SERIES}
    for name, a in _arrays(result).items():
        cols[_column(name, units[name])] = a
    extra = getattr(result, "ship_series", None)
    for name, unit, a in extra() if extra is not None else ():
        pad = np.full(n1 - a.shape[0], math.nan)
        cols[_column(name, unit)] = np.concatenate([np.asarray(a, dtype=float), pad])
    return cols


def to_dataframe(result: SimResult) -> Any:
    """:meth:`SimResult.to_dataframe`: one row per sample; ``attrs`` holds units and outcome."""
    import pandas as pd

    df = pd.DataFrame(sample_columns(result))
    df.attrs.update(
        units={_column(n, u): u for n, u, _, _ in SERIES if u} | {"t_s": "s"},
        outcome=result.outcome,
        error=result.error,
        Ts_s=result.Ts,
    )
    return df


def to_xarray(result: SimResult) -> Any:
    """:meth:`SimResult.to_xarray`: variables over (controller, time), units as attributes."""
    import xarray as xr

    data = {
        name: (
            ("controller", "time"),
            a[np.newaxis, :],
            {"units": unit, "long_name": what} if unit else {"long_name": what},
        )
        for (name, unit, what, _), a in zip(SERIES, _arrays(result).values(), strict=True)
    }
    coords = {
        "time": ("time", result.t, {"units": "s", "long_name": "time"}),
        "controller": ("controller", [result.controller]),
    }
    attrs = {
        "scenario": result.scenario,
        "outcome": result.outcome,
        "error": result.error or "",
        "Ts_s": result.Ts,
        "transient_s": result.transient,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def comparison_rows(comparison: Comparison, plant: str | None = None) -> list[dict[str, Any]]:
    """One tidy row per run, the passive reference first: who, where, how it ended, every
    metric and timing.

    Columns: ``plant`` (default: the scenario's preset), ``scenario``, ``seed`` (``[sea] seed``;
    0 for a regular or no sea, which draw nothing), ``controller``, ``outcome``,
    ``event_time_s``, the metrics and timing figures (units in their names),
    ``error_message`` (why it stopped early), then the provenance: ``finroll_version`` and
    ``options_json`` (the run's resolved options,
    :func:`finroll.provenance.controller_options`, as JSON text) and ``command`` (the
    ``finroll`` command line; empty from Python).
    """
    from finroll import __version__
    from finroll.io import dumps_strict
    from finroll.provenance import command_line

    rs = comparison.resolved
    who = {"plant": plant or rs.plant_preset, "scenario": rs.name, "seed": rs.sea_seed}
    return [
        {
            **who,
            "controller": name,
            "outcome": run.outcome,
            "event_time_s": run.event_time,
            **run.metrics,
            **run.timing,
            "error_message": run.error or "",
            "finroll_version": __version__,
            "options_json": dumps_strict(run.options),
            "command": command_line() or "",
        }
        for name, run in comparison.all_runs().items()
    ]


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.4g}"
    return html.escape(str(v))


def _table(header: list[str], rows: list[list[Any]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{_cell(v)}</td>" for v in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


#: (metric key, column title) of the notebook views.
_SHOWN = (
    ("rms_roll_ss_deg", "RMS roll after transient [deg]"),
    ("roll_reduction_pct", "roll reduction [%]"),
    ("max_roll_deg", "max roll [deg]"),
    ("max_fin_deg", "max fin [deg]"),
)


def result_html(result: SimResult) -> str:
    """The notebook view of a run: what ran, how it ended, its own roll figures."""
    from finroll.simulation.metrics import compute_metrics

    m = compute_metrics(result)
    rows: list[list[Any]] = [
        ["scenario", result.scenario],
        ["controller", result.controller],
        ["outcome", result.outcome + (f" ({result.error})" if result.error else "")],
        ["simulated", f"{result.t[-1]:g} s in {result.n_steps} steps of {result.Ts:g} s"],
        *([title, m.get(key, math.nan)] for key, title in _SHOWN if key != "roll_reduction_pct"),
    ]
    return f"<b>SimResult</b>{_table(['', ''], rows)}"


def comparison_html(comparison: Comparison) -> str:
    """The notebook view of a comparison: one row per run, passive (the reference) first."""
    rs = comparison.resolved
    rows: list[list[Any]] = [
        [name, run.outcome, *(run.metrics.get(k, math.nan) for k, _ in _SHOWN)]
        for name, run in comparison.all_runs().items()
    ]
    title = html.escape(f"Comparison on {rs.name} ({rs.duration:g} s, plant {rs.plant_preset})")
    return f"<b>{title}</b>{_table(['controller', 'outcome', *(t for _, t in _SHOWN)], rows)}"
