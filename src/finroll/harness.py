"""Closed loop: a controller at ``Ts`` with zero-order hold, the truth plant in between.

Between samples the truth plant ``RollModel(scenario.truth_params()).truth_step(Ts)``
integrates with 20 RK4 substeps (finer than any controller model, which uses 8) and applies
the actuator's magnitude and slew limits exactly. Its wave input is the wave moment at the
41 RK4 stage times inside the sample, taken from one vectorised evaluation of the sea on the
whole fine grid per scenario (cached), so every controller sees the identical waves: the sea
is a pure function of the scenario and its seed.

The harness times each ``step`` itself with ``time.perf_counter`` (authoritative for deadline
misses) and keeps the controller's own timing too. A controller that raises ends its run: the
result keeps what was simulated and carries the exception text in ``error``.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import io
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from finroll.controllers.base import Controller, Limits, Status
from finroll.io import atomic_write_text, json_default
from finroll.plant.model import TRUTH_SUBSTEPS, RollModel
from finroll.plant.params import ShipParams
from finroll.scenario import Scenario, SeaSpec, build_sea, load_scenario

__all__ = ["SimResult", "simulate"]

_ARRAYS = ("t", "x", "x_measured", "u", "alpha_e", "tau_d", "fin_moment", "fin_rate_max",
           "wall_time", "controller_wall_time", "solver_time", "iterations")  # fmt: skip


@dataclass
class SimResult:
    """One closed-loop run; ``n`` samples simulated (fewer than planned if ``error``).

    Attributes
    ----------
    scenario, controller : str
        Names.
    t : ndarray, shape (n+1,) [s]
        Sample times.
    x : ndarray, shape (n+1, 3) [rad, rad/s, rad]
        True states ``[phi, p, alpha_m]`` at the samples.
    x_measured : ndarray, shape (n, 3)
        What the controller was given (true state plus noise on phi and p).
    u : ndarray, shape (n,) [rad]
        Commands alpha_c, held over each sample.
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
        Exception text when the run stopped early, else None.
    Ts, transient : float [s]
        Sample time; start of the "after transient" window of the scenario.
    limits : Limits
        The truth plant's fin limits.
    meta : dict
        Provenance: the scenario (file units) and the truth parameters (SI).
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

    @property
    def n_steps(self) -> int:
        """Number of controller steps simulated."""
        return int(self.u.shape[0])

    @property
    def failed(self) -> bool:
        """True when the run stopped early on an error."""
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
            out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SimResult:
        """Inverse of :meth:`to_dict`."""
        kw = dict(d)
        for name in _ARRAYS:
            kw[name] = np.array(kw[name], dtype=float)
        for name in ("x", "x_measured"):
            kw[name] = kw[name].reshape(-1, 3)
        kw["status"] = np.array(kw["status"], dtype=str)
        kw["limits"] = Limits(**kw["limits"])
        return cls(**kw)

    def to_json(self, path: str | Path | None = None) -> str:
        """JSON text of :meth:`to_dict` (NaN as null); also written atomically to ``path``."""
        text = json.dumps(self.to_dict(), default=json_default)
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

        Per-step columns are empty on the last row; floats are written with ``repr``, so they
        read back exactly.

        Columns: ``t_s, phi_rad, p_rad_s, alpha_m_rad, alpha_e_rad, tau_d_N_m,
        fin_moment_N_m, phi_meas_rad, p_meas_rad_s, alpha_m_meas_rad, alpha_c_rad,
        fin_rate_max_rad_s, wall_time_s, solver_time_s, iterations, status``.
        """
        per_sample = [self.t, *self.x.T, self.alpha_e, self.tau_d, self.fin_moment]
        per_step = [*self.x_measured.T, self.u, self.fin_rate_max, self.wall_time,
                    self.solver_time, self.iterations]  # fmt: skip
        buf = io.StringIO(newline="")
        w = csv.writer(buf)
        w.writerow(["t_s", "phi_rad", "p_rad_s", "alpha_m_rad", "alpha_e_rad", "tau_d_N_m",
                    "fin_moment_N_m", "phi_meas_rad", "p_meas_rad_s", "alpha_m_meas_rad",
                    "alpha_c_rad", "fin_rate_max_rad_s", "wall_time_s", "solver_time_s",
                    "iterations", "status"])  # fmt: skip
        n = self.n_steps
        for i in range(self.t.shape[0]):
            row = [_fmt(c[i]) for c in per_sample]
            row += [_fmt(c[i]) if i < n else "" for c in per_step]
            row.append(self.status[i] if i < n else "")
            w.writerow(row)
        atomic_write_text(Path(path), buf.getvalue())


def _fmt(v: float) -> str:
    return "" if math.isnan(v) else repr(float(v))


def _listed(a: np.ndarray) -> list[Any]:
    if a.dtype.kind == "f" and np.isnan(a).any():
        obj = a.astype(object)
        obj[np.isnan(a)] = None
        return obj.tolist()
    return a.tolist()


@functools.lru_cache(maxsize=16)
def _truth_model(params: ShipParams) -> RollModel:
    """The truth model of a parameter set, built once (its truth_step Functions are cached)."""
    return RollModel(params)


def _sample_times(Ts: float, n: int) -> np.ndarray:
    """Fine grid ``t_j = j Ts / (2 S)``, j = 0..2 S n [s] (S truth substeps per sample)."""
    fine = 2 * TRUTH_SUBSTEPS
    return np.arange(fine * n + 1) * Ts / fine


@functools.lru_cache(maxsize=8)
def _wave_grid(sea: SeaSpec, truth: ShipParams, Ts: float, n: int) -> np.ndarray:
    """Wave moment [N m] on the fine grid of :func:`_sample_times`, one vectorised call.

    Sample k spans indices ``2 S k .. 2 S (k+1)``: its 2 S + 1 RK4 stage times. The array is
    read-only and shared by every run on the same sea, truth plant and sampling.
    """
    t = _sample_times(Ts, n)
    wave = build_sea(sea, truth.speed)
    tau = np.zeros(t.shape) if wave is None else np.asarray(wave.roll_moment(t, truth), float)
    tau.flags.writeable = False
    return tau


class _TruthStep:
    """The truth step through CasADi's zero-copy ``Function.buffer`` (about 10 us a call)."""

    def __init__(self, fn: ca.Function) -> None:
        self.fn = fn
        self.args = [np.zeros(3), np.zeros(1), np.zeros(fn.size1_in(2))]
        self.res = [np.zeros(3), np.zeros(1)]
        self.trigger = None
        if hasattr(fn, "buffer"):
            self._buf, self.trigger = fn.buffer()  # the buffer must outlive the trigger
            for i, a in enumerate(self.args):
                self._buf.set_arg(i, memoryview(a))
            for i, r in enumerate(self.res):
                self._buf.set_res(i, memoryview(r))

    def __call__(self, x: np.ndarray, u: float, tau: np.ndarray, out: np.ndarray) -> float:
        """Write the state one sample later into ``out``; return the largest fin rate."""
        if self.trigger is None:  # pragma: no cover - casadi without Function.buffer
            x_next, rate = self.fn(x, u, tau)
            out[:] = np.asarray(x_next).ravel()
            return float(rate)
        self.args[0][:] = x
        self.args[1][0] = u
        self.args[2][:] = tau
        self.trigger()
        out[:] = self.res[0]
        return float(self.res[1][0])


def simulate(
    controller: Controller,
    scenario: Scenario | str,
    *,
    progress: Callable[[int, int], Any] | None = None,
) -> SimResult:
    """Run ``controller`` on ``scenario`` in closed loop.

    Parameters
    ----------
    controller : Controller
        Reset with ``reset(x0, 0.0)``, then ``step(x_measured, t)`` once per sample.
    scenario : Scenario or str
        A scenario, or a name or path for :func:`~finroll.scenario.load_scenario`.
    progress : callable, optional
        ``progress(done_steps, total_steps)``, called about 100 times per run at most.

    Returns
    -------
    SimResult
        Always returned; ``error`` is set (and the arrays end at the last good sample) when
        the controller raised or returned a non-finite command, or the state diverged.
    """
    sc = load_scenario(scenario)
    truth = sc.truth_params()
    model = _truth_model(truth)
    Ts, n, fine = sc.Ts, sc.n_steps, 2 * TRUTH_SUBSTEPS
    tau_grid = _wave_grid(sc.sea, truth, Ts, n)
    t = _sample_times(Ts, n)[::fine]
    step = _TruthStep(model.truth_step(Ts, TRUTH_SUBSTEPS))

    x = np.empty((n + 1, 3))
    x[0] = sc.x0
    x_meas, u = np.empty((n, 3)), np.empty(n)
    rate, wall, cwall = np.empty(n), np.empty(n), np.empty(n)
    solver, iters = np.full(n, np.nan), np.full(n, np.nan)
    status: list[str] = []
    info: list[dict[str, Any]] = []
    noise = _noise(sc, n)

    name = str(getattr(controller, "name", type(controller).__name__))
    error: str | None = None
    done = 0
    stride = max(1, math.ceil(n / 100))
    perf = time.perf_counter
    try:
        controller.reset(sc.x0, 0.0)
    except Exception as exc:
        error = f"{type(exc).__name__} in reset: {exc}"
    for k in range(n if error is None else 0):
        xm = x_meas[k]
        np.add(x[k], noise[k], out=xm)
        tk = float(t[k])
        start = perf()
        try:
            res = controller.step(xm.copy(), tk)
            wall[k] = perf() - start
            uk = float(res.u)
            st = res.status.value if isinstance(res.status, Status) else str(res.status)
            cwall[k] = res.wall_time
            solver_k, iters_k, info_k = res.solver_time, res.iterations, dict(res.info)
        except Exception as exc:
            error = f"{type(exc).__name__} at step {k} (t = {tk:g} s): {exc}"
            break
        if not math.isfinite(uk):
            error = f"non-finite command u = {res.u!r} at step {k} (t = {tk:g} s)"
            break
        u[k] = uk
        solver[k] = math.nan if solver_k is None else solver_k
        iters[k] = math.nan if iters_k is None else iters_k
        rate[k] = step(x[k], uk, tau_grid[fine * k : fine * (k + 1) + 1], x[k + 1])
        if not np.isfinite(x[k + 1]).all():
            error = f"the truth state became non-finite at step {k} (t = {tk:g} s)"
            break
        status.append(st)
        info.append(info_k)
        done = k + 1
        if progress is not None and (done % stride == 0 or done == n):
            progress(done, n)
    if progress is not None and done < n:
        progress(done, n)

    xs = x[: done + 1].copy()
    return SimResult(
        scenario=sc.name, controller=name, t=t[: done + 1].copy(), x=xs,
        x_measured=x_meas[:done].copy(), u=u[:done].copy(), alpha_e=model.alpha_e_of(xs),
        tau_d=tau_grid[::fine][: done + 1].copy(), fin_moment=model.fin_moment_of(xs),
        fin_rate_max=rate[:done].copy(), wall_time=wall[:done].copy(),
        controller_wall_time=cwall[:done].copy(), solver_time=solver[:done].copy(),
        iterations=iters[:done].copy(), status=np.array(status, dtype=str), info=info,
        error=error, Ts=Ts, transient=sc.transient,
        limits=Limits(truth.alpha_sat, truth.slew, truth.alpha_stall),
        meta={"scenario": sc.to_dict(), "truth_params": truth.to_dict()},
    )  # fmt: skip


def _noise(sc: Scenario, n: int) -> np.ndarray:
    """Measurement noise, shape (n, 3): seeded Gaussian on phi and p, none on alpha_m."""
    out = np.zeros((n, 3))
    std = (sc.noise.roll_std, sc.noise.rate_std)
    if any(std):
        out[:, :2] = np.random.default_rng(sc.noise.noise_seed).standard_normal((n, 2)) * std
    return out
