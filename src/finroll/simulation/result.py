"""The record of one closed-loop run, :class:`SimResult`, and its export.

Made by :func:`finroll.simulation.harness.simulate`; arrays per sample (``n + 1``) and per step
(``n``),
the outcome, the truth plant the run was made on, and provenance. ``to_dict``/``from_dict``
and ``to_json``/``from_json`` round-trip exactly (strict JSON: NaN and inf as null);
``to_csv``, ``to_dataframe`` and ``to_xarray`` give one row (or time) per sample
(:mod:`finroll.simulation.frames`), and a notebook shows a run as a small table.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from finroll.controllers.base import Limits
from finroll.csvtable import csv_text
from finroll.io import atomic_write_text, dumps_strict
from finroll.plant.params import ShipParams
from finroll.simulation.outcome import FAILED, OK, OUTCOMES

__all__ = ["SimResult"]

#: The float array fields, restored as arrays by :meth:`SimResult.from_dict`.
_ARRAYS = (
    "t",
    "x",
    "x_measured",
    "u",
    "alpha_e",
    "tau_d",
    "fin_moment",
    "fin_rate_max",
    "wall_time",
    "controller_wall_time",
    "solver_time",
    "iterations",
    "y",
    "d_estimated",
    "estimator_wall_time",
    "command_delay",
)


@dataclass
class SimResult:
    """One closed-loop run; ``n`` samples simulated (fewer than planned unless ``ok``).

    Attributes
    ----------
    scenario, controller : str
        Names.
    t : ndarray, shape (n+1,) [s]
        Sample times.
    x : ndarray, shape (n+1, 3) [rad, rad/s, rad]
        True states ``[phi, p, alpha_m]`` at the samples.
    x_measured : ndarray, shape (n, 3)
        What the controller was given: the estimator's state (for ``ideal`` the true state,
        plus the ``[noise]`` of older scenarios).
    u : ndarray, shape (n,) or (n, m) [rad]
        Commands, held over each sample: the fin command alpha_c for a plant with the fin as
        its only input, else one column per entry of ``inputs`` (:meth:`command`).
    alpha_e : ndarray, shape (n+1,) [rad]
        Effective angle of attack of the truth model at the samples.
    tau_d : ndarray, shape (n+1,) [N m]
        Wave roll moment at the samples.
    fin_moment : ndarray, shape (n+1,) [N m]
        Fin roll moment of the truth model at the samples.
    fin_rate_max : ndarray, shape (n,) [rad/s]
        Largest fin rate inside each sample (the truth step's ``alpha_m_rate_max``).
    wall_time : ndarray, shape (n,) [s]
        The harness's own ``perf_counter`` time of each ``step`` call (authoritative).
    controller_wall_time : ndarray, shape (n,) [s]
        ``StepResult.wall_time`` as the controller reported it.
    solver_time : ndarray, shape (n,) [s]
        The solver's own time; NaN where there is none.
    iterations : ndarray, shape (n,)
        Solver iterations (float); NaN where there is none.
    status : ndarray of str, shape (n,)
        :class:`~finroll.controllers.base.Status` values ("ok", "infeasible", ...).
    info : list of dict, length n
        ``StepResult.info`` of each step.
    error : str or None
        Why the run stopped early (set for every outcome but "ok"), else None.
    outcome : {"ok", "failed", "capsized", "diverged"}
        How the run ended (:mod:`finroll.simulation.outcome`); an ``error`` without one means
        "failed".
    event_time : float or None [s]
        When the run stopped early: the time of the failing step, or of the first sample
        past the capsize angle or non-finite; None when it ran to the end.
    Ts, transient : float [s]
        Sample time; start of the "after transient" window of the scenario.
    limits : Limits
        The truth plant's fin limits.
    meta : dict
        Provenance: the scenario (file units, key ``"scenario"``).
    truth : ShipParams or None
        The truth plant the run was made on (its beam places the MSI point of
        :func:`~finroll.simulation.metrics.compute_metrics`); None for a record built by hand.
    estimator : str
        The estimator's registry name.
    y : ndarray, shape (n, 3)
        The measurements ``[phi_m, p_m, alpha_m_m]`` (NaN for an absent fin channel).
    d_estimated : ndarray, shape (n,) [N m]
        The estimated wave moment at each sample; NaN without a wave estimate.
    estimator_wall_time : ndarray, shape (n,) [s]
        ``perf_counter`` time of each estimator update.
    command_delay : ndarray, shape (n,) [s]
        When each command reached the fin after its sample instant
        (``[controller] command_delay``); a value ``>= Ts`` is a deadline miss.
    inputs : tuple of str
        Names of the command vector's entries (``("fin",)``: ``u`` is the fin command).
    """

    scenario: str
    controller: str
    t: np.ndarray
    x: np.ndarray
    x_measured: np.ndarray
    u: np.ndarray
    alpha_e: np.ndarray
    tau_d: np.ndarray
    fin_moment: np.ndarray
    fin_rate_max: np.ndarray
    wall_time: np.ndarray
    solver_time: np.ndarray
    iterations: np.ndarray
    status: np.ndarray
    info: list[dict[str, Any]]
    error: str | None
    Ts: float
    limits: Limits
    transient: float = 0.0
    controller_wall_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    meta: dict[str, Any] = field(default_factory=dict)
    outcome: str = OK
    event_time: float | None = None
    truth: ShipParams | None = None
    estimator: str = "ideal"
    y: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    d_estimated: np.ndarray = field(default_factory=lambda: np.zeros(0))
    estimator_wall_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    command_delay: np.ndarray = field(default_factory=lambda: np.zeros(0))
    inputs: tuple[str, ...] = ("fin",)

    def __post_init__(self) -> None:
        self.inputs = tuple(self.inputs)
        if self.outcome == OK and self.error is not None:
            self.outcome = FAILED
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome = {self.outcome!r}: must be one of {OUTCOMES}")
        if self.outcome != OK and self.error is None:
            raise ValueError(f"a {self.outcome} run needs its reason in error")

    @property
    def n_steps(self) -> int:
        """Number of controller steps simulated."""
        return int(self.u.shape[0])

    def command(self, name: str) -> np.ndarray:
        """The commands of input ``name`` (one of :attr:`inputs`), shape (n,) [rad]."""
        if name not in self.inputs:
            raise KeyError(f"no input {name!r}: the run's inputs are {', '.join(self.inputs)}")
        return self.u if self.u.ndim == 1 else self.u[:, self.inputs.index(name)]

    @property
    def ok(self) -> bool:
        """True when the run went to its end."""
        return self.outcome == OK

    @property
    def failed(self) -> bool:
        """True when the run stopped early (any outcome but "ok"; ``error`` says why)."""
        return self.error is not None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (arrays as lists, NaN as None); :meth:`from_dict` inverts."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value = _listed(value)
            elif isinstance(value, Limits):
                value = dataclasses.asdict(value)
            elif isinstance(value, ShipParams):
                value = value.to_dict()
            out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SimResult:
        """Inverse of :meth:`to_dict` (a record without ``truth`` takes ``meta``'s, if any)."""
        kw = dict(d)
        truth = kw.get("truth", kw.get("meta", {}).get("truth_params"))  # the older layout
        kw["truth"] = None if truth is None else ShipParams(**truth)
        for name in _ARRAYS:
            if name in kw:  # records written before estimators keep the defaults
                kw[name] = np.array(kw[name], dtype=float)
        for name in ("x", "x_measured", "y"):
            if name not in kw:
                continue
            kw[name] = kw[name].reshape(-1, 3)
        kw["status"] = np.array(kw["status"], dtype=str)
        kw["limits"] = Limits(**kw["limits"])
        return cls(**kw)

    def to_json(self, path: str | Path | None = None) -> str:
        """Standard JSON of :meth:`to_dict` (NaN and inf as null); also written to ``path``."""
        text = dumps_strict(self.to_dict())
        if path is not None:
            atomic_write_text(Path(path), text)
        return text

    @classmethod
    def from_json(cls, source: str | Path) -> SimResult:
        """Read :meth:`to_json` output from a path, or from the JSON text itself."""
        text = str(source)
        if isinstance(source, Path) or not text.lstrip().startswith("{"):
            text = Path(source).read_text(encoding="utf-8")
        return cls.from_dict(json.loads(text))

    def to_csv(self, path: str | Path) -> None:
        """Write the run as CSV, one row per sample (n+1 rows), atomically.

        The tidy layout of :func:`finroll.simulation.frames.sample_columns`: ``scenario,
        controller, t_s``, then ``phi_rad, p_rad_s, alpha_m_rad, alpha_e_rad, tau_d_N_m,
        fin_moment_N_m`` per sample and ``phi_meas_rad, p_meas_rad_s, alpha_m_meas_rad,
        alpha_c_rad, fin_rate_max_rad_s, wall_time_s, solver_time_s, iterations, status``
        per step (empty on the last row). Floats are written with ``repr``, so they read back
        exactly; a NaN is an empty cell.
        """
        from finroll.simulation.frames import sample_columns

        cols = sample_columns(self)
        rows = (dict(zip(cols, values, strict=True)) for values in zip(*cols.values(), strict=True))
        atomic_write_text(Path(path), csv_text(rows, list(cols)))

    def to_dataframe(self) -> Any:
        """The run as a pandas DataFrame, one row per sample, the columns of :meth:`to_csv`.

        ``df.attrs`` holds the units per column, the outcome, the error and ``Ts_s``. Needs
        pandas (``pip install "finroll[data]"``).
        """
        from finroll.simulation.frames import to_dataframe

        return to_dataframe(self)

    def to_xarray(self) -> Any:
        """The run as an xarray Dataset over ``(controller, time)`` (one controller).

        Time [s] and controller are coordinates; each variable (``phi``, ``p``, ``alpha_c``,
        ...) has its unit in ``attrs["units"]``; per-step variables are NaN at the last
        sample. ``xarray.concat`` of several runs along ``controller`` compares them. Needs
        xarray (``pip install "finroll[data]"``).
        """
        from finroll.simulation.frames import to_xarray

        return to_xarray(self)

    def _repr_html_(self) -> str:
        from finroll.simulation.frames import result_html

        return result_html(self)


def _listed(a: np.ndarray) -> list[Any]:
    if a.dtype.kind == "f" and np.isnan(a).any():
        obj = a.astype(object)
        obj[np.isnan(a)] = None
        return obj.tolist()
    return a.tolist()
