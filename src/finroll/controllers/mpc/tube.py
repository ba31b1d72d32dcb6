"""``mpc-tube``: tube MPC, the nominal linear MPC with constraints tightened by the error set.

Every plant ``j`` of the parameter set (option ``plants``, by default the nominal and the 16
corners of the +-20 % box) is driven by the nominal plan ``(z_k, v_k)`` and an ancillary
feedback on the deviation ``e_k = x_k - z_k``::

    u_k = v_k + K e_k,     e_{k+1} = (A + B K) e_k + w_k,     e_0 = 0

(the plan restarts at the measured state, so ``e_0 = 0`` and the applied move is ``v_0``:
the closed-loop paradigm of Chisci, Rossiter & Zappa 2001, "Systems with persistent
disturbances: predictive control with restricted constraints", Automatica 37). The one-step
error of every plant against the nominal linear prediction is bounded on a box of states and
inputs by ``|w_j(z)| <= M |z|`` (:mod:`.tube_bound`: the parameter part ``|A_j - A|,
|B_j - B|`` exact, the nonlinear remainder fitted like the Lipschitz ``W``). Because the bound
grows with the state, the error set is taken along the plan itself: with ``|x_k| <= |z_k| +
ebar_k`` the tube ``ebar_k`` and the tightening of every row are affine in the plan's
size, and the QP (:mod:`.tube_problem`) tightens the stall rows ``|c z_k| + h_k <=
alpha_stall`` (with the atan the linear ``c x`` leaves out), the fin angle and, through
``K``, the input and its rate. A plan that meets them with zero stall slack keeps the stall
and fin bounds for every plant of the set over the horizon, for the wave moment the
controller predicts (none without preview; with preview the wave's ``(E_j - E) d_k`` is part
of ``w_k``), over the stages whose tube stays inside the box (``info["tube_valid_stages"]``).
The fixed tube of the whole box (``|z| = z_max``) is a special case, 5 to 10 times wider for
the states the ship is in.

``ancillary = "none"`` (the default) is ``K = 0``: the roll is open-loop stable, the fin moves
the roll little against the model error, and a gain only moves the deviation into the fin
command (``"lqr"``, the nominal LQR gain, tightens the input and rate rows by ``|K Phi^i|``
times the error: more than the whole fin range from the first stage with Bryson's weights).
Solved by IPOPT with ``nmpc-ipopt``'s machinery (:class:`~.nmpc.NonlinearMPC`).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from finroll.controllers import options as opt
from finroll.controllers.base import ControlProblem, StepResult
from finroll.controllers.mpc.nmpc import (
    NonlinearMPC,
    NonlinearMPCOptions,
    gauss_newton_hessian,
    ipopt_solver_options,
)
from finroll.controllers.mpc.problem import MPCProblem
from finroll.controllers.mpc.tube_bound import ErrorBound, error_bound
from finroll.controllers.mpc.tube_problem import TubeProblem
from finroll.controllers.options import options_class
from finroll.controllers.plant_set import PlantSetOptions, plants_field, plants_of
from finroll.errors import ParameterError
from finroll.plant.lipschitz import Region
from finroll.plant.params import ShipParams

__all__ = ["TubeMPC", "TubeMPCOptions"]


def _region(name: str, value: Any) -> Region | None:
    if value is not None and not isinstance(value, Region):
        raise ParameterError(name, value, "a finroll.plant.lipschitz.Region or None")
    return value


@options_class
class TubeMPCOptions(NonlinearMPCOptions, PlantSetOptions):
    """Options of ``mpc-tube``: the MPC's, the parameter set, the box and the ancillary law."""

    plants: str = plants_field("corners", "the tube must contain")
    region: Region | None = opt.option(
        None,
        "Box of states and inputs on which the model error is bounded; None: the Lipschitz "
        "region's defaults (20 deg, 10 deg/s, 20 deg, 20 deg).",
        allowed="a Region or None",
        check=_region,
    )
    ancillary: str = opt.choice(
        "none", "Ancillary feedback on the deviation: 'none' (K = 0) or 'lqr'.", ("none", "lqr")
    )


@lru_cache(maxsize=32)
def _bound(
    nominal: ShipParams, plants: tuple[ShipParams, ...], Ts: float, region: Region | None
) -> ErrorBound:
    return error_bound(nominal, plants, Ts, region)


class TubeMPC(NonlinearMPC):
    """Tube MPC on the nominal linearisation (registry name ``mpc-tube``).

    Parameters
    ----------
    problem : ControlProblem
    **options
        :class:`TubeMPCOptions` (``finroll controllers mpc-tube`` lists them).

    Attributes
    ----------
    bound : ErrorBound
        The error set's bound (``bound.M``, ``bound.w_max``, ``bound.holds``).
    qp : TubeProblem

    Notes
    -----
    Status, fallback and timing as ``nmpc-ipopt``. ``info["tube_valid_stages"]``: over how
    many stages the predicted tube ``|z_k| + ebar_k``, ``|v_k|`` stays inside the box of the
    bound (:meth:`valid_stages`); ``info["tube_radius_max"]``: the largest ``ebar_k`` of roll
    [rad], roll rate [rad/s] and fin angle [rad] over the horizon.
    """

    name = "mpc-tube"
    Options = TubeMPCOptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        o = self.Options.parse(self.name, options)
        mpc = MPCProblem.build(o, problem)
        _, plants = plants_of(problem.params, o)
        self.bound = _bound(problem.params, plants, problem.Ts, o.region)
        E0 = problem.linear.E[:, 0]
        e_max = np.max(
            [np.abs(ControlProblem(p, Ts=problem.Ts).linear.E[:, 0] - E0) for p in plants], axis=0
        )
        K = -mpc.K if o.ancillary == "lqr" else np.zeros(3)
        prm, region = problem.params, self.bound.region
        y = prm.fin_lever * region.p_max / prm.speed
        self.qp = TubeProblem(problem, mpc, self.bound.M, e_max, K, float(y - np.arctan(y)))
        super().__init__(problem, **options)
        self._lbx, self._ubx, self._lbg, self._ubg = self.qp.bounds()
        self._z_shift, self._g_shift = self.qp.z_shift, self.qp.g_shift

    def _build(  # type: ignore[override]  # an instance method: it needs the tube QP
        self,
        problem: ControlProblem,
        mpc: MPCProblem,
        o: NonlinearMPCOptions,
        *,
        exact_hessian: bool = False,
    ) -> ca.Function:
        nlp, n_dynamics = self.qp.nlp()
        opts = ipopt_solver_options(o, mpc.warm_start, exact_hessian)
        if not exact_hessian:
            opts["hess_lag"] = gauss_newton_hessian(
                nlp["x"], nlp["p"], nlp["f"], nlp["g"], n_dynamics
            )
        return ca.nlpsol("mpc_tube", "ipopt", nlp, opts)

    def _cold_guess(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = self.qp.cold_guess(x)
        return w, np.zeros(w.size), np.zeros(self.qp.n_rows)

    def _shift_primal(self, w: np.ndarray) -> np.ndarray:
        return self.qp.shift_primal(w)

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        p = np.concatenate([x, [self.u_prev], self.mpc.wave_moment(t)])
        result = super()._step(x, t)
        w = self.last_solution
        if w is not None and not result.status.is_failure:
            ebar = self.qp.deviation_bound(w, p)
            X, U = w[self.mpc.x].reshape(-1, 3), w[self.mpc.u]
            result.info["tube_valid_stages"] = self.valid_stages(X, U, ebar)
            result.info["tube_radius_max"] = ebar.max(axis=0).tolist()
        return result

    def valid_stages(self, X: np.ndarray, U: np.ndarray, ebar: np.ndarray) -> int:
        """Transitions ``k = 0, 1, ...`` whose tube ``|z_k| + ebar_k``, ``|v_k| + |K| ebar_k``
        stays inside the box of the bound (where ``|w| <= M |z|`` holds): the certificate
        covers that many."""
        upper = self.bound.region.upper + 1e-6  # IPOPT meets bounds to ~1e-8
        ok_x = np.all(np.abs(X[:-1]) + ebar[:-1] <= upper[:3], axis=1)
        ok_u = np.abs(U) + ebar[:-1] @ np.abs(self.qp.K) <= upper[3]
        ok = ok_x & ok_u
        return int(np.argmin(ok)) if not np.all(ok) else self.mpc.N
