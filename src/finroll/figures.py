"""Figures of closed-loop runs: time series and step-time distributions (matplotlib).

Every axis is labelled with its unit (degrees at this edge), every figure has a legend.
Functions return a ``matplotlib.figure.Figure``; they never call ``show``.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib

matplotlib.use("Agg")  # files only: the report is written on machines without a screen
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from finroll.harness import SimResult

__all__ = ["SERIES", "plot_series", "plot_step_times", "plot_wave_moment"]

#: name -> (y label, function of a SimResult returning (t, y))
SERIES = {
    "roll": ("roll angle phi [deg]", lambda r: (r.t, np.rad2deg(r.x[:, 0]))),
    "roll_rate": ("roll rate p [deg/s]", lambda r: (r.t, np.rad2deg(r.x[:, 1]))),
    "fin": ("fin angle alpha_m [deg]", lambda r: (r.t, np.rad2deg(r.x[:, 2]))),
    "alpha_e": ("effective angle of attack alpha_e [deg]", lambda r: (r.t, np.rad2deg(r.alpha_e))),
}


def plot_series(results: Mapping[str, SimResult], what: str, title: str = "") -> Figure:
    """One time series (``SERIES`` key) for several controllers on one axis.

    For ``alpha_e`` the stall limit is drawn; for ``fin`` the fin angle limit.
    """
    label, get = SERIES[what]
    fig, ax = plt.subplots(figsize=(9, 3.6), layout="constrained")
    for name, res in results.items():
        t, y = get(res)
        ax.plot(t, y, label=name, lw=1.1)
    first = next(iter(results.values()))
    limit = {"alpha_e": first.limits.alpha_stall, "fin": first.limits.alpha_sat}.get(what)
    if limit is not None:
        name = "stall limit" if what == "alpha_e" else "fin angle limit"
        for sign in (1, -1):
            ax.axhline(
                sign * np.rad2deg(limit),
                color="k",
                ls="--",
                lw=0.8,
                label=name if sign > 0 else None,
            )
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(label)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax.set_title(title or label)
    return fig


def plot_wave_moment(result: SimResult, title: str = "wave roll moment") -> Figure:
    """The wave roll moment tau_d of a run [MN m] against time."""
    fig, ax = plt.subplots(figsize=(9, 3.0), layout="constrained")
    ax.plot(result.t, result.tau_d / 1e6, color="tab:blue", lw=1.0, label="tau_d")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("wave roll moment [MN m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    ax.set_title(title)
    return fig


def plot_step_times(results: Mapping[str, SimResult], Ts: float) -> Figure:
    """Distribution of the per-step wall time per controller (log scale) against Ts."""
    fig, ax = plt.subplots(figsize=(9, 3.6), layout="constrained")
    names = list(results)
    data = [np.maximum(results[n].wall_time * 1e3, 1e-4) for n in names]
    ax.boxplot(data, tick_labels=names, whis=(1, 99), showfliers=True)
    ax.axhline(Ts * 1e3, color="tab:red", ls="--", lw=1.0, label=f"sample time Ts = {Ts:g} s")
    ax.set_yscale("log")
    ax.set_ylabel("step wall time [ms]")
    ax.set_xlabel("controller (box: quartiles, whiskers: p1-p99)")
    ax.grid(alpha=0.3, which="both", axis="y")
    ax.legend(loc="upper left", fontsize="small")
    ax.set_title("controller step time")
    return fig
