"""Figures of closed-loop runs: time series and step-time distributions (matplotlib).

Every axis is labelled with its unit (degrees at this edge) and every figure has a legend,
placed outside the axes so that it never covers data. Each function takes ``ax=`` (or
``axes=``) to draw into axes the caller made, and then returns those axes; without them it
makes and returns a new ``matplotlib.figure.Figure``. No function calls ``show``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple, overload

import matplotlib

matplotlib.use("Agg")  # files only: the report is written on machines without a screen
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from finroll.simulation.harness import SimResult

__all__ = [
    "SERIES",
    "STACKED",
    "Series",
    "plot_roll_spectrum",
    "plot_series",
    "plot_step_times",
    "plot_time_series",
    "plot_wave_moment",
    "zoom_window",
]


class Series(NamedTuple):
    """A time series of a run: what it is, its axis label with unit, how to get it."""

    title: str
    ylabel: str
    get: Callable[[SimResult], tuple[np.ndarray, np.ndarray]]


SERIES: dict[str, Series] = {
    "roll": Series("roll angle", "phi [deg]", lambda r: (r.t, np.rad2deg(r.x[:, 0]))),
    "roll_rate": Series("roll rate", "p [deg/s]", lambda r: (r.t, np.rad2deg(r.x[:, 1]))),
    "fin": Series("fin angle", "alpha_m [deg]", lambda r: (r.t, np.rad2deg(r.x[:, 2]))),
    "alpha_e": Series(
        "effective angle of attack", "alpha_e [deg]", lambda r: (r.t, np.rad2deg(r.alpha_e))
    ),
}
#: The panels of :func:`plot_time_series`, top to bottom.
STACKED = ("roll", "roll_rate", "fin", "alpha_e")
_WIDTH = 9.0  # in: 990 px at the report's 110 dpi
_LINE_STYLES = ("-", "--", "-.", (0, (1, 1)))
_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": "small"}


def _new_axes(height: float) -> tuple[Figure, Axes]:
    fig, ax = plt.subplots(figsize=(_WIDTH, height), layout="constrained")
    return fig, ax


def _draw_series(
    ax: Axes,
    results: Mapping[str, SimResult],
    what: str,
    window: tuple[float, float] | None = None,
) -> None:
    """The runs' ``what`` series on ``ax`` (within ``window`` [s] when given), the limit it
    is held to, the axis labels."""
    series = SERIES[what]
    for i, (name, res) in enumerate(results.items()):
        t, y = series.get(res)
        if window is not None:
            keep = (t >= window[0]) & (t <= window[1])
            t, y = t[keep], y[keep]
        # colour and line style both change, so a run that lies on another stays visible
        ax.plot(t, y, label=name, lw=1.2, color=f"C{i % 10}", ls=_LINE_STYLES[i % 4])
    first = next(iter(results.values()))
    limit = {"alpha_e": first.limits.alpha_stall, "fin": first.limits.alpha_sat}.get(what)
    if limit is not None:
        label, ls = ("stall limit", ":") if what == "alpha_e" else ("fin angle limit", "--")
        for sign in (1, -1):
            ax.axhline(
                sign * np.rad2deg(limit),
                color="k",
                ls=ls,
                lw=0.9,
                label=label if sign > 0 else None,
            )
    ax.set_ylabel(series.ylabel)
    ax.grid(alpha=0.3)


@overload
def plot_series(
    results: Mapping[str, SimResult], what: str, title: str = "", *, ax: None = None
) -> Figure: ...
@overload
def plot_series(
    results: Mapping[str, SimResult], what: str, title: str = "", *, ax: Axes
) -> Axes: ...
def plot_series(
    results: Mapping[str, SimResult], what: str, title: str = "", *, ax: Axes | None = None
) -> Figure | Axes:
    """One time series (a :data:`SERIES` key) for several controllers on one axis.

    For ``alpha_e`` the stall limit is drawn; for ``fin`` the fin angle limit.

    Parameters
    ----------
    results : mapping of str to SimResult
        Controller name to run, drawn in this order.
    what : {"roll", "roll_rate", "fin", "alpha_e"}
    title : str
        Axes title (the series' name when empty).
    ax : matplotlib Axes, optional
        Draw here; a new figure when None.

    Returns
    -------
    Figure (new) or the given Axes
    """
    fig, target = _new_axes(3.6) if ax is None else (None, ax)
    _draw_series(target, results, what)
    series = SERIES[what]
    target.set_ylabel(f"{series.title} {series.ylabel}")
    target.set_xlabel("time t [s]")
    target.legend(**_OUTSIDE)
    target.set_title(title or series.title)
    return target if fig is None else fig


@overload
def plot_time_series(
    results: Mapping[str, SimResult],
    what: Sequence[str] = STACKED,
    title: str = "",
    *,
    axes: None = None,
    window: tuple[float, float] | None = None,
) -> Figure: ...
@overload
def plot_time_series(
    results: Mapping[str, SimResult],
    what: Sequence[str] = STACKED,
    title: str = "",
    *,
    axes: Sequence[Axes],
    window: tuple[float, float] | None = None,
) -> list[Axes]: ...
def plot_time_series(
    results: Mapping[str, SimResult],
    what: Sequence[str] = STACKED,
    title: str = "",
    *,
    axes: Sequence[Axes] | None = None,
    window: tuple[float, float] | None = None,
) -> Figure | list[Axes]:
    """Several time series stacked on one shared time axis, one panel each, one legend.

    Parameters
    ----------
    results : mapping of str to SimResult
        Controller name to run; every one is drawn in every panel, in the same colour.
    what : sequence of :data:`SERIES` keys
        The panels, top to bottom (roll angle, roll rate, fin angle, alpha_e by default).
    title : str
        Figure title.
    axes : sequence of matplotlib Axes, optional
        One per panel, to draw into (sharing their x axis is the caller's choice then); a new
        figure when None.
    window : (float, float), optional
        Draw only ``t0 <= t <= t1`` [s] (a zoom: :func:`zoom_window`).

    Returns
    -------
    Figure (new) or the given list of Axes
    """
    if axes is None:
        fig, made = plt.subplots(
            len(what), 1, sharex=True, figsize=(_WIDTH, 1.2 + 1.9 * len(what)), layout="constrained"
        )
        panels = list(np.atleast_1d(made))
    else:
        fig, panels = None, list(axes)
        if len(panels) != len(what):
            raise ValueError(f"axes: {len(panels)} given for {len(what)} panels")
    for panel, key in zip(panels, what, strict=True):
        _draw_series(panel, results, key, window)
        panel.set_title(SERIES[key].title, loc="left", fontsize="medium")
    panels[-1].set_xlabel("time t [s]")
    handles: dict[str, Any] = {}
    for panel in panels:
        for handle, label in zip(*panel.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    if fig is None:
        panels[0].legend(handles.values(), handles.keys(), **_OUTSIDE)
        if title:
            panels[0].set_title(title)
        return panels
    fig.legend(handles.values(), handles.keys(), loc="outside right upper", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


@overload
def plot_wave_moment(result: SimResult, title: str = ..., *, ax: None = None) -> Figure: ...
@overload
def plot_wave_moment(result: SimResult, title: str = ..., *, ax: Axes) -> Axes: ...
def plot_wave_moment(
    result: SimResult, title: str = "wave roll moment", *, ax: Axes | None = None
) -> Figure | Axes:
    """The wave roll moment tau_d of a run [MN m] against time.

    Returns
    -------
    Figure (new) or the given Axes
    """
    fig, target = _new_axes(3.0) if ax is None else (None, ax)
    target.plot(result.t, result.tau_d / 1e6, color="tab:blue", lw=1.0, label="tau_d")
    target.set_xlabel("time t [s]")
    target.set_ylabel("wave roll moment [MN m]")
    target.grid(alpha=0.3)
    target.legend(**_OUTSIDE)
    target.set_title(title)
    return target if fig is None else fig


@overload
def plot_step_times(results: Mapping[str, SimResult], Ts: float, *, ax: None = None) -> Figure: ...
@overload
def plot_step_times(results: Mapping[str, SimResult], Ts: float, *, ax: Axes) -> Axes: ...
def plot_step_times(
    results: Mapping[str, SimResult], Ts: float, *, ax: Axes | None = None
) -> Figure | Axes:
    """Distribution of the per-step wall time per controller (log scale) against Ts [s].

    Returns
    -------
    Figure (new) or the given Axes
    """
    fig, target = _new_axes(3.6) if ax is None else (None, ax)
    names = list(results)
    data = [np.maximum(results[n].wall_time * 1e3, 1e-4) for n in names]
    target.boxplot(data, tick_labels=names, whis=(1, 99), showfliers=True)
    target.axhline(Ts * 1e3, color="tab:red", ls="--", lw=1.0, label=f"sample time Ts = {Ts:g} s")
    target.set_yscale("log")
    target.set_ylabel("step wall time [ms]")
    target.set_xlabel("controller (box: quartiles, whiskers: p1-p99)")
    target.grid(alpha=0.3, which="both", axis="y")
    target.legend(**_OUTSIDE)
    target.set_title("controller step time")
    return target if fig is None else fig


def zoom_window(reference: SimResult, span: float = 120.0) -> tuple[float, float]:
    """A ``span`` [s] long window centred on the passive run's largest roll after the
    transient (inside the run): where the controllers' differences show."""
    t, phi = reference.t, np.abs(reference.x[:, 0])
    after = t >= reference.transient - 1e-9
    if not after.any():
        after = np.ones_like(t, dtype=bool)
    centre = float(t[after][np.argmax(phi[after])])
    start = min(max(centre - span / 2.0, float(t[0])), max(float(t[-1]) - span, float(t[0])))
    return start, min(start + span, float(t[-1]))


@overload
def plot_roll_spectrum(results: Mapping[str, SimResult], *, ax: None = None) -> Figure: ...
@overload
def plot_roll_spectrum(results: Mapping[str, SimResult], *, ax: Axes) -> Axes: ...
def plot_roll_spectrum(
    results: Mapping[str, SimResult], *, ax: Axes | None = None
) -> Figure | Axes:
    """The roll spectrum of each run after its transient [deg^2/(rad/s)] against frequency
    [rad/s] up to four times the highest peak (:func:`finroll.simulation.spectrum.roll_spectrum`,
    Welch): the area under each curve is the roll variance.

    Returns
    -------
    Figure (new) or the given Axes
    """
    from finroll.simulation.spectrum import roll_spectrum

    fig, target = _new_axes(3.6) if ax is None else (None, ax)
    top = 0.0
    for i, (name, res) in enumerate(results.items()):
        phi = res.x[res.t >= res.transient - 1e-9, 0]
        if phi.size < 8:
            continue
        omega, density = roll_spectrum(np.rad2deg(phi), res.Ts)
        top = max(top, float(omega[np.argmax(density)]))
        target.plot(omega, density, label=name, lw=1.2, color=f"C{i % 10}", ls=_LINE_STYLES[i % 4])
    if top > 0:
        target.set_xlim(0.0, min(4.0 * top, float(np.pi / next(iter(results.values())).Ts)))
    target.set_xlabel("frequency omega [rad/s]")
    target.set_ylabel("roll PSD [deg^2/(rad/s)]")
    target.set_ylim(bottom=0.0)
    target.grid(alpha=0.3)
    target.legend(**_OUTSIDE)
    target.set_title("roll spectrum after the transient (Welch)")
    return target if fig is None else fig
