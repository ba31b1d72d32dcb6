"""The problem the model predictive controllers (``mpc-qp``, ``nmpc-ipopt``, ``nmpc-rti``) solve.

All three optimise the same problem over ``N`` samples from the measured state ``x_0``::

    min  sum_{k<N} x_k' Q x_k + R u_k^2  +  x_N' P x_N  +  sum_{k=1..N} (w1 s_k + w2 s_k^2)
    s.t. x_{k+1} = F(x_k, u_k, d_k)                  (linear: A x_k + B u_k + E d_k)
         |u_k| <= alpha_sat,  |u_k - u_{k-1}| <= slew Ts,  u_{-1} = the last applied command
         |alpha_m,k| <= alpha_sat                       (k = 1..N, a hard state bound)
         |alpha_e(x_k)| <= alpha_stall + s_k,  s_k >= 0   (k = 1..N, soft: exact L1 penalty)

``P`` solves the discrete algebraic Riccati equation of the linearisation at the origin, so
without active constraints the first move is the LQR move ``-K x_0`` for every ``N``. The
slack makes every problem feasible; with ``w1`` larger than the stall constraint's multiplier
the penalty is exact (the slack is zero whenever the hard problem is feasible), and the small
quadratic ``w2`` only regularises the solver. ``d_k`` is the wave moment preview [N m] when the
controller was asked for it and the problem offers it, else zero.

:class:`MPCProblem` describes this problem once: weights, terminal cost, limits, the layout of
the decision vector ``z = [x_0, ..., x_N, u_0, ..., u_{N-1}, s_1, ..., s_N]`` with named
slices, the variable and row bounds, the shift of a solution by one stage (a gather with
:func:`shift_index`, the new tail from the LQR law) and the common end of a step
(:meth:`MPCProblem.finish`). Each controller only translates it for its solver.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import solve_discrete_are

from finroll.controllers import options as opt
from finroll.controllers.base import ControlProblem, Limits, Status, StepResult
from finroll.controllers.estimate import EstimatedWave
from finroll.controllers.options import WaveSourceOptions, options_class
from finroll.controllers.weights import WeightOptions, resolve_weights
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = [
    "MPCOptions",
    "MPCProblem",
    "Plan",
    "clip_command",
    "shift_index",
    "terminal_cost",
]


@options_class
class MPCOptions(WeightOptions, WaveSourceOptions):
    """Options every MPC accepts: the weight set, the wave source over the horizon, its own."""

    N: int = opt.integer(
        20, "Prediction horizon (10 s at Ts = 0.5 s).", unit="samples", within=Interval(1)
    )
    warm_start: bool = opt.flag(
        True, "Start each solve from the shifted previous primal and dual solution."
    )
    slack_weight: float = opt.real(
        10.0, "L1 (exact) penalty weight on the stall slack.", unit="1/rad", within=POSITIVE
    )
    slack_quadratic: float = opt.real(
        1.0, "Quadratic regularisation of the stall slack.", unit="1/rad^2", within=NON_NEGATIVE
    )


def terminal_cost(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: float
) -> tuple[np.ndarray, np.ndarray]:
    """Terminal weight and LQR gain from the discrete algebraic Riccati equation.

    Parameters
    ----------
    A : ndarray, shape (3, 3)
        Discrete state matrix [-].
    B : ndarray, shape (3, 1)
        Discrete input matrix [state unit per rad].
    Q : ndarray, shape (3, 3)
        State weight.
    R : float
        Input weight [1/rad^2].

    Returns
    -------
    P : ndarray, shape (3, 3)
        ``P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q``.
    K : ndarray, shape (3,)
        ``K = (R + B'PB)^-1 B'PA``; the LQR law is ``u = -K x``.
    """
    Rm = np.array([[R]])
    P = solve_discrete_are(A, B, Q, Rm)
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(Rm + B.T @ P @ B, B.T @ P @ A).ravel()
    return P, K


def clip_command(u: float, u_prev: float, limits: Limits, Ts: float) -> float:
    """Clip a command to the magnitude limit and to the rate limit from ``u_prev`` [rad]."""
    du = limits.command_step(Ts)
    lo = max(-limits.alpha_sat, u_prev - du)
    hi = min(limits.alpha_sat, u_prev + du)
    if lo > hi:  # u_prev outside the magnitude limit: move towards it as fast as allowed
        return float(np.clip(u_prev, -limits.alpha_sat, limits.alpha_sat))
    return float(min(max(u, lo), hi))


class Plan:
    """The last successful input plan, for the failure fallback.

    On a failed solve the controller applies the next input of the last successful plan
    (shifted once per failed step), clipped to the magnitude and rate limits; with no plan left
    (or none yet) it applies 0, clipped the same way.
    """

    def __init__(self) -> None:
        self.inputs = np.zeros(0)
        self.age = 0

    def clear(self) -> None:
        """Forget the plan (on reset)."""
        self.inputs = np.zeros(0)
        self.age = 0

    def store(self, inputs: np.ndarray) -> None:
        """Remember a successful plan ``u_0, ..., u_{N-1}`` [rad]."""
        self.inputs = np.array(inputs, dtype=float, copy=True)
        self.age = 0

    def fallback(self, u_prev: float, limits: Limits, Ts: float) -> float:
        """The fallback command [rad] for a failed step."""
        self.age += 1
        u = self.inputs[self.age] if self.age < self.inputs.size else 0.0
        return clip_command(float(u), u_prev, limits, Ts)


def shift_index(blocks: list[tuple[int, int]]) -> np.ndarray:
    """Gather index that shifts stage-wise stacked blocks by one stage.

    Parameters
    ----------
    blocks : list of (n_stages, dim)
        Consecutive blocks; block ``b`` holds ``n_stages`` stages of ``dim`` entries each.

    Returns
    -------
    ndarray of int
        ``v[idx]`` moves stage ``k + 1`` of every block to stage ``k`` and repeats the last
        stage.
    """
    parts = []
    offset = 0
    for n_stages, dim in blocks:
        stages = np.minimum(np.arange(n_stages) + 1, n_stages - 1)
        parts.append(offset + (stages[:, None] * dim + np.arange(dim)[None, :]).ravel())
        offset += n_stages * dim
    return np.concatenate(parts).astype(np.intp) if parts else np.zeros(0, dtype=np.intp)


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=a.dtype, copy=True)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class MPCProblem:
    """The MPC problem of the module docstring, described once for every solver.

    Build it with :meth:`build`; the other fields follow from those.

    Attributes
    ----------
    N : int
        Horizon [samples].
    Q, P : ndarray, shape (3, 3)
        Stage and terminal (Riccati) state weights.
    R : float
        Input weight [1/rad^2].
    K : ndarray, shape (3,)
        The LQR gain of ``(A, B, Q, R)``, ``u = -K x``: the tail of a shifted solution.
    slack_weight, slack_quadratic : float
        L1 [1/rad] and quadratic [1/rad^2] weights of the stall slack.
    limits : Limits
    Ts : float
        Sample time [s].
    A, B, E : ndarray
        Discrete linearisation at the origin: (3, 3), (3, 1) and the wave column (3,).
    c_alpha_e : ndarray, shape (3,)
        ``alpha_e ~ c x`` near the origin.
    preview : callable or None
        The wave moment over the horizon: the problem's preview when the options ask for it
        and the problem offers it, or an :class:`EstimatedWave` fed by the estimates
        (``wave_estimate``).
    warm_start : bool
    n, n_x : int
        Number of variables and of state variables ``3 (N + 1)``.
    x, u, s, x_N, alpha_m : slice
        Named parts of ``z``: the states, inputs, slacks, ``x_N`` and the fin angles
        ``alpha_m`` of ``x_1..x_N``.
    iu, i_s : ndarray of int
        Indices of the inputs and the slacks.
    lbx, ubx : ndarray, shape (n,)
        Variable bounds: input magnitude, ``|alpha_m| <= alpha_sat`` (k >= 1), ``s >= 0``.
    du, alpha_stall : float
        Rate row bound ``slew Ts`` and stall row bound [rad].
    z_shift : ndarray of int
        Gather index shifting ``z`` (or its bound multipliers) by one stage.
    """

    N: int
    Q: np.ndarray
    R: float
    P: np.ndarray
    K: np.ndarray
    slack_weight: float
    slack_quadratic: float
    limits: Limits
    Ts: float
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    c_alpha_e: np.ndarray
    preview: Callable[[float, int], Any] | None
    warm_start: bool
    n: int = field(init=False)
    n_x: int = field(init=False)
    x: slice = field(init=False)
    u: slice = field(init=False)
    s: slice = field(init=False)
    x_N: slice = field(init=False)
    alpha_m: slice = field(init=False)
    iu: np.ndarray = field(init=False)
    i_s: np.ndarray = field(init=False)
    lbx: np.ndarray = field(init=False)
    ubx: np.ndarray = field(init=False)
    du: float = field(init=False)
    alpha_stall: float = field(init=False)
    z_shift: np.ndarray = field(init=False)

    @classmethod
    def build(cls, options: MPCOptions, problem: ControlProblem) -> MPCProblem:
        """The problem of ``options`` on ``problem``'s discrete linearisation."""
        o, lin = options, problem.linear
        w = resolve_weights(problem, o.weights, o.rho)
        P, K = terminal_cost(lin.A, lin.B, w.Q, w.R)
        preview = problem.preview if o.preview else None
        return cls(
            N=o.N,
            Q=w.Q,
            R=w.R,
            P=P,
            K=K,
            slack_weight=o.slack_weight,
            slack_quadratic=o.slack_quadratic,
            limits=problem.limits,
            Ts=problem.Ts,
            A=lin.A,
            B=lin.B,
            E=lin.E[:, 0].copy(),
            c_alpha_e=problem.c_alpha_e,
            preview=EstimatedWave() if o.wave_estimate else preview,
            warm_start=o.warm_start,
        )

    def __post_init__(self) -> None:
        N, set_ = self.N, object.__setattr__
        n_x = 3 * (N + 1)
        n = n_x + 2 * N
        for name, value in {
            "n": n,
            "n_x": n_x,
            "x": slice(0, n_x),
            "u": slice(n_x, n_x + N),
            "s": slice(n_x + N, n),
            "x_N": slice(3 * N, n_x),
            "alpha_m": slice(5, n_x, 3),
            "iu": _read_only(n_x + np.arange(N)),
            "i_s": _read_only(n_x + N + np.arange(N)),
            "du": self.limits.command_step(self.Ts),
            "alpha_stall": self.limits.alpha_stall,
            "z_shift": _read_only(shift_index([(N + 1, 3), (N, 1), (N, 1)])),
        }.items():
            set_(self, name, value)
        sat = self.limits.alpha_sat
        lbx, ubx = np.full(n, -np.inf), np.full(n, np.inf)
        lbx[self.alpha_m], ubx[self.alpha_m] = -sat, sat
        lbx[self.u], ubx[self.u] = -sat, sat
        lbx[self.s] = 0.0
        set_(self, "lbx", _read_only(lbx))
        set_(self, "ubx", _read_only(ubx))

    @property
    def wave_source(self) -> EstimatedWave | None:
        """The :class:`EstimatedWave` the controller's ``observe`` feeds, or None."""
        return self.preview if isinstance(self.preview, EstimatedWave) else None

    def row_shift(self, n_stage_rows: int) -> np.ndarray:
        """Gather index shifting the multipliers of the dynamics rows (``3 (N + 1)``) and of
        ``n_stage_rows`` further blocks of ``N`` rows by one stage."""
        return shift_index([(self.N + 1, 3)] + [(self.N, 1)] * n_stage_rows)

    def wave_moment(self, t: float) -> np.ndarray:
        """Wave moment assumed over the horizon [N m], shape (N,): the preview, or zeros."""
        N = self.N
        if self.preview is None:
            return np.zeros(N)
        d = np.asarray(self.preview(t, N), dtype=float).reshape(-1)
        if d.shape != (N,) or not np.all(np.isfinite(d)):
            raise ValueError(
                f"problem.preview(t, {N}) must return {N} finite values, got {d.shape}"
            )
        return d

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """States ``(N + 1, 3)``, inputs ``(N,)`` and slacks ``(N,)`` of a primal vector."""
        return z[self.x].reshape(self.N + 1, 3), z[self.u], z[self.s]

    def shift_primal(self, z: np.ndarray) -> np.ndarray:
        """Shift a primal solution one stage; the new tail follows the LQR law on (A, B)."""
        zs = z[self.z_shift]
        xN = z[self.x_N]
        sat = self.limits.alpha_sat
        uN = float(np.clip(-self.K @ xN, -sat, sat))
        zs[self.x_N] = self.A @ xN + self.B[:, 0] * uN
        zs[self.iu[-1]] = uN
        return zs

    def finish(
        self,
        plan: Plan,
        status: Status,
        z: np.ndarray,
        u_prev: float,
        info: dict[str, Any],
        *,
        solver_time: float,
        iterations: int,
        cost: float,
        alpha_e: Callable[[np.ndarray], np.ndarray],
    ) -> StepResult:
        """The common end of a step: the fallback on failure, else the plan and the clipped move.

        Parameters
        ----------
        plan : Plan
            Stores the inputs of a successful solve; gives the fallback of a failed one.
        status : Status
            The solver's outcome; a failure (INFEASIBLE, FAILED) applies the fallback and sets
            ``info["slack_max"] = nan``, ``info["fallback"] = True``.
        z : ndarray, shape (n,)
            The solution (read only on success).
        u_prev : float
            The last applied command [rad].
        info : dict
            The controller's diagnostics, completed here with ``slack_max``,
            ``slack_first``, ``alpha_e_pred_max`` [rad], ``cost`` and ``fallback``.
        solver_time : float
            The solver's time [s].
        iterations : int
        cost : float
            The solver's objective value.
        alpha_e : callable
            ``alpha_e(X)``: the predicted effective angles [rad] of the states ``X``
            (``x_1..x_N``, shape (N, 3)); called on success only.
        """
        lim, Ts = self.limits, self.Ts
        if status.is_failure:
            u = plan.fallback(u_prev, lim, Ts)
            info.update(slack_max=math.nan, fallback=True)
            return StepResult(u, status, solver_time=solver_time, iterations=iterations, info=info)
        X, U, S = self.split(z)
        plan.store(U)
        info.update(
            slack_max=float(max(S.max(), 0.0)),
            slack_first=float(max(S[0], 0.0)),
            alpha_e_pred_max=float(np.abs(alpha_e(X[1:])).max()),
            cost=cost,
            fallback=False,
        )
        u = clip_command(float(U[0]), u_prev, lim, Ts)
        return StepResult(u, status, solver_time=solver_time, iterations=iterations, info=info)
