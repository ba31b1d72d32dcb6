"""``rrd-rmpc-offline``: the paper's LMI robust MPC (Theorem 1) with the rudder, scheduled.

Theorem 1 for ``n`` states and ``m`` inputs (:mod:`finroll.controllers.lmi.general`) on the
rudder's model of the container ship
(:func:`~finroll.controllers.ship4.lmi_design.ship_lmi_design`: states
``[u, v, r, psi, p, phi, delta]``, command ``delta_c``, ``rrd-mpc``'s weights on the states
themselves, the rudder's angle and its step from the servo's angle ``T_R delta'_max`` as
bound rows on the invariant ellipsoid), in the scheduled form of ``rmpc-offline`` (Wan &
Kothare 2003): offline, the program is solved at roll angles ``schedule`` (states
``[0, .., phi, 0]``) from large to small with the nesting ``Q_{i+1} <= Q_i``; online (numpy,
microseconds) the gain of the smallest ellipsoid that contains the measured deviations,
interpolated between neighbours as ``rmpc-offline`` does, ``delta_c = F x`` clipped to the
rudder's angle and step (the fins, if any, held at zero). Outside the largest ellipsoid no
guarantee exists: ``F_1 x``, status INACCURATE (``info["outside"]``); without any ellipsoid the
LQ gain of the same weights, status INFEASIBLE.

Why offline: on the ship the program needs Clarabel's presolve (solver errors at some states
without it, :data:`~finroll.controllers.lmi.general.SETTINGS`), which rules out the in-place
data updates of the 1-DOF direct backend; through cvxpy each solve pays the canonicalisation
and a solver set-up, and a failed one is retried with other settings.

The remainder weight ``W`` is an option, as on the 1-DOF plant (``rmpc-lmi``'s ``W`` is the
paper's design value, which the model does not back): the default ``w = 1e-4`` (``w I``, SI)
is a design value for which the program is feasible; with the ship's own Lipschitz bound
(``"lipschitz"``, ``"lipschitz-scalar"``) it is infeasible at every state
(``python -m finroll.studies.ship_lmi``, docs/son-nomoto.md), and the controller runs on the
LQ fallback. No guarantee holds against the waves either: an additive load, ``f~(0) != 0``.
"""

from __future__ import annotations

import copy
import dataclasses
from collections import OrderedDict
from typing import Any

import numpy as np

from finroll import validate
from finroll.cache import content_key
from finroll.controllers import options as opt
from finroll.controllers.base import Status, StepResult
from finroll.controllers.lmi.general import GeneralLMI
from finroll.controllers.options import Options, options_class
from finroll.controllers.ship4.base import ShipControllerBase
from finroll.controllers.ship4.common import dlqr
from finroll.controllers.ship4.lmi_design import R_RUDDER, ship_lmi_design
from finroll.controllers.ship4.problem import ShipControlProblem
from finroll.errors import ParameterError
from finroll.units import from_deg
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = ["DEFAULT_ROLL_SCHEDULE", "RRDScheduledRobustMPC", "RRDScheduledRobustMPCOptions"]

#: Default roll angles of the schedule [rad]: 8 levels, geometric from 10 deg to 0.25 deg.
DEFAULT_ROLL_SCHEDULE = tuple(np.geomspace(from_deg(10.0), from_deg(0.25), 8).tolist())
_INSIDE_TOL = 1e-9
_Sequence = tuple[list[np.ndarray], list[np.ndarray], list[dict[str, Any]]]
#: Offline sequences kept per process, by content.
_SEQUENCES: OrderedDict[str, _Sequence] = OrderedDict()
_SEQUENCES_KEPT = 8


def _check_W(name: str, value: Any) -> str | float:
    if isinstance(value, str):
        return validate.choice(name, value, ("lipschitz", "lipschitz-scalar"))
    return validate.real(name, value, NON_NEGATIVE)


def _check_schedule(name: str, value: Any) -> tuple[float, ...] | None:
    if value is None:
        return None
    try:
        levels = tuple(float(v) for v in np.ravel(np.asarray(value, dtype=float)))
    except (TypeError, ValueError):
        raise ParameterError(name, value, "roll angles [rad], positive, decreasing") from None
    if not levels or any(not (0 < v < 1.0) for v in levels) or any(np.diff(levels) >= 0):
        raise ParameterError(name, list(levels), "roll angles in (0, 1) rad, decreasing")
    return levels


@options_class
class RRDScheduledRobustMPCOptions(Options):
    """Options of ``rrd-rmpc-offline``."""

    W: Any = opt.option(
        1e-4,
        "Remainder weight: a design value w (w I, SI; the default is feasible), or the "
        "ship's Lipschitz bound 'lipschitz' (diagonal) / 'lipschitz-scalar' (infeasible).",
        allowed="'lipschitz', 'lipschitz-scalar' or a number >= 0 (w I)",
        check=_check_W,
    )
    eps: float = opt.real(
        5e-3,
        "Lemma-2 parameter; with the surge state below 1/lambda_u^2 - 1 = 0.009.",
        within=Interval(0.0, 1.0, lo_open=True),
    )
    surge: bool = opt.flag(True, "Keep the surge deviation in the model (it carries f~).")
    box: bool = opt.flag(False, "Keep the ellipsoids inside the Lipschitz bound's box.")
    schedule: tuple[float, ...] | None = opt.option(
        None,
        "Roll angles of the schedule, decreasing; None: 8 from 10 deg to 0.25 deg.",
        allowed="roll angles in (0, 1) rad, decreasing, or None",
        check=_check_schedule,
    )
    q_psi: float = opt.real(
        1.0, "Weight on the heading error.", unit="1/rad^2", within=Interval(0.0, lo_open=True)
    )
    q_r: float = opt.real(1000.0, "Weight on the yaw rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    q_p: float = opt.real(1000.0, "Weight on the roll rate.", unit="s^2/rad^2", within=NON_NEGATIVE)
    q_phi: float = opt.real(10.0, "Weight on the roll angle.", unit="1/rad^2", within=NON_NEGATIVE)
    r_rudder: float = opt.real(
        R_RUDDER, "Weight on the rudder command.", unit="1/rad^2", within=POSITIVE
    )
    rho: float = opt.real(
        1.0, "Multiplies r_rudder: the effort knob (smaller: more rudder).", within=POSITIVE
    )


class RRDScheduledRobustMPC(ShipControllerBase):
    """Theorem 1 on the rudder's model, scheduled offline (module docstring).

    Attributes
    ----------
    design : ShipLMIDesign
    schedule : tuple of float
        The roll angles solved at [rad].
    ellipsoids, P : ndarray (M, n, n)
        The nested ellipsoids and their inverses.
    F : ndarray (M, n)
        Their gains (``delta_c = F_i x``).
    table : list of dict
        One row per schedule level: roll [deg], status, gamma, kept.
    K_lqr : ndarray (1, n)
        The LQ fallback's gain (``delta_c = -K x``).
    """

    name = "rrd-rmpc-offline"
    actuators = "rudder"
    Options = RRDScheduledRobustMPCOptions

    def __init__(self, problem: ShipControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        super().__init__(problem)
        weights = {"r": o.q_r, "psi": o.q_psi, "p": o.q_p, "phi": o.q_phi}
        self.design = design = ship_lmi_design(
            problem,
            W=o.W,
            eps=o.eps,
            surge=o.surge,
            box=o.box,
            rho=o.rho,
            weights=weights,
            r_rudder=o.r_rudder,
        )
        d = design.data
        reg = 1e-9 * np.eye(d.n)  # the unweighted states (u, v, delta) stay detectable
        self.K_lqr, _ = dlqr(d.A, d.B, d.Qx + reg, d.Ru)
        self.schedule = DEFAULT_ROLL_SCHEDULE if o.schedule is None else o.schedule
        Qs, Fs, self.table = self._schedule(self.schedule)
        self.ellipsoids = np.array(Qs).reshape(-1, d.n, d.n)
        self.P = np.array([np.linalg.inv(Q) for Q in Qs]).reshape(-1, d.n, d.n)
        self.P = 0.5 * (self.P + self.P.transpose(0, 2, 1))
        self.F = np.array(Fs).reshape(-1, d.n)
        lat = problem.lateral
        self._rows = [lat.index(k) for k in design.states if k != "u"]
        self._u = problem.model.index("u")
        self._servo = design.states.index("delta")
        self._step_max = problem.limits.rudder_step

    def _schedule(self, levels: tuple[float, ...]) -> _Sequence:
        """The nested solutions along ``levels``, solved once per data and levels in this
        process (a sweep or a test builds the controller many times on the same ship)."""
        d = self.design.data
        parts: list[str | bytes] = [repr(levels), repr(self.design.states)]
        for f in dataclasses.fields(d):
            v = getattr(d, f.name)
            parts.append(np.asarray(v, dtype=float).tobytes() if v is not None else b"none")
        key = content_key(parts)
        if key not in _SEQUENCES:
            _SEQUENCES[key] = self._solve_schedule(levels)
            while len(_SEQUENCES) > _SEQUENCES_KEPT:
                _SEQUENCES.popitem(last=False)
        _SEQUENCES.move_to_end(key)
        return copy.deepcopy(_SEQUENCES[key])

    def _solve_schedule(self, levels: tuple[float, ...]) -> _Sequence:
        d = self.design.data
        first, nested = GeneralLMI(d), GeneralLMI(d, nested=True)
        Qs: list[np.ndarray] = []
        Fs: list[np.ndarray] = []
        table: list[dict[str, Any]] = []
        i_phi = self.design.states.index("phi")
        for phi in levels:
            x = np.zeros(d.n)
            x[i_phi] = phi
            sol = first.solve(x) if not Qs else nested.solve(x, Q_outer=Qs[-1])
            row = {"roll_deg": float(np.degrees(phi)), "status": sol.cvxpy_status}
            row |= {"gamma": sol.gamma, "kept": sol.has_solution}
            table.append(row)
            if sol.has_solution:
                assert sol.Q is not None and sol.F is not None
                Qs.append(sol.Q)
                Fs.append(sol.F.ravel())
        return Qs, Fs, table

    @property
    def n_ellipsoids(self) -> int:
        """Number of stored ellipsoids M."""
        return int(self.F.shape[0])

    def design_state(self, x: np.ndarray) -> np.ndarray:
        """The design model's state: deviations from straight running (SI)."""
        lateral = self.problem.lateral_state(x)[self._rows]
        if not self.options.surge:
            return lateral
        du = float(x[self._u] - self.problem.operating_point[0][self._u])
        return np.concatenate([[du], lateral])

    def gain(self, z: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        """The scheduled gain at the design state ``z`` and the lookup (``rmpc-offline``'s
        interpolation between the two ellipsoids about ``z``)."""
        if self.n_ellipsoids == 0:
            return -self.K_lqr.ravel(), {"index": None, "lam": None, "outside": True}
        a = np.einsum("i,kij,j->k", z, self.P, z)
        inside = np.flatnonzero(a <= 1.0 + _INSIDE_TOL)
        if inside.size == 0:
            return self.F[0], {"index": 0, "lam": 1.0, "outside": True}
        i = int(inside[-1])
        if i == a.size - 1:
            return self.F[i], {"index": i, "lam": 1.0, "outside": False}
        lam = min(max((a[i + 1] - 1.0) / (a[i + 1] - a[i]), 0.0), 1.0)
        F = lam * self.F[i] + (1.0 - lam) * self.F[i + 1]
        return F, {"index": i, "lam": float(lam), "outside": False}

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        z = self.design_state(x)
        F, info = self.gain(z)
        if self.n_ellipsoids == 0:
            status, info["fallback"] = Status.INFEASIBLE, "lq"
        else:
            status = Status.INACCURATE if info["outside"] else Status.OK
            info["fallback"] = None
        servo = float(z[self._servo])
        rudder = min(max(float(F @ z), servo - self._step_max), servo + self._step_max)
        info["F"] = F.tolist()
        return StepResult(self.clip(rudder), status, info=info)  # type: ignore[arg-type]
