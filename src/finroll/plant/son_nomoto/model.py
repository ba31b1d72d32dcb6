"""The one symbolic model of the container ship in surge, sway, roll and yaw.

State ``x = [u, v, r, x, y, psi, p, phi, delta, n]`` (+ ``alpha_m`` with fins): surge and
sway speed [m/s], yaw rate [rad/s], north and east position [m], heading [rad], roll rate
[rad/s], roll [rad], rudder angle [rad], shaft speed [rev/s] (and the mechanical fin angle
[rad]). Input ``[delta_c, n_c]`` (+ ``alpha_c``): rudder command [rad], shaft command [rev/s]
(fin command [rad]). Disturbance ``d = [Y_w, K_w, N_w]``: wave sway force [N], roll and yaw
moment [N m]. Axes as [F21]: x forward, y starboard, z down; a positive roll puts the
starboard side down, a positive rudder angle turns the ship to starboard (``r > 0``).

The equations (``docs/son-nomoto.md``): the forces of :mod:`.forces`, the fin moment
``rho u^2 A_f R_f C_L(alpha_m - atan(R_f p / u))`` (the 1-DOF model's, with the surge speed
as the flow), the constant mass matrix of ``[v, p, r]`` (:meth:`.data.SonNomotoData.mass_matrix`),
``u' = X / (m + m_x)``, and the kinematics ``x' = u cos(psi) - v sin(psi) cos(phi)``,
``y' = u sin(psi) + v cos(psi) cos(phi)``, ``psi' = r cos(phi)``, ``phi' = p`` of [F21]'s
``container``. The rudder servo ``T_R delta' + delta = delta_c``, the shaft
``n' = (n_c - n) / T_m`` with ``T_m = 5.65 / max(n, 0.3)`` s, and the fin lag
``T_e alpha_m' + alpha_m = alpha_c``.

``SonNomotoModel`` derives from them, as the 1-DOF :class:`finroll.plant.model.RollModel`:

- ``f(x, u, d)``: the smooth dynamics (servos without limits) for linearisation and NMPC;
- ``discrete(Ts)``: RK4 with ``u``, ``d`` held (the controllers' prediction map);
- ``truth_step(Ts)``: the simulator's step: the rudder's and the fins' magnitude and rate
  limits applied exactly (:func:`finroll.plant.actuator.fin_angle`, the same first-order
  servo with saturations), the shaft command clipped to ``[0.3, n_max]`` rev/s, the wave
  sampled at the RK4 stage times.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from finroll.plant.actuator import fin_angle
from finroll.plant.lift import lift_coefficient
from finroll.plant.model import _check_sampling
from finroll.plant.son_nomoto.forces import hull_forces
from finroll.plant.son_nomoto.params import SonNomotoParams

__all__ = ["DISTURBANCE_NAMES", "SonNomotoModel", "state_names"]

BASE_STATES = ("u", "v", "r", "x", "y", "psi", "p", "phi", "delta", "n")
BASE_INPUTS = ("delta_c", "n_c")
DISTURBANCE_NAMES = ("Y_w", "K_w", "N_w")
#: The states integrated by RK4 in the truth step (the servo angles are solved exactly).
_MOTION = ("u", "v", "r", "x", "y", "psi", "p", "phi", "n")
#: Default RK4 substeps of the controllers' map and of the truth step over one sample.
MODEL_SUBSTEPS = 4
TRUTH_SUBSTEPS = 20


def state_names(params: SonNomotoParams) -> tuple[str, ...]:
    """The state names of a ship (``alpha_m`` last when it has fins)."""
    return BASE_STATES + (("alpha_m",) if params.has_fins else ())


class SonNomotoModel:
    """Symbolic 4-DOF container-ship dynamics built from :class:`SonNomotoParams`.

    Attributes
    ----------
    state_names, input_names, disturbance_names : tuple of str
    x, u, d : casadi.SX
        Symbols of the state, input and disturbance.
    xdot : casadi.SX
        The smooth dynamics ``f(x, u, d)``.
    f : casadi.Function
        ``f(x, u, d) -> xdot``.
    """

    def __init__(self, params: SonNomotoParams) -> None:
        self.params = params
        self.state_names = state_names(params)
        self.input_names = BASE_INPUTS + (("alpha_c",) if params.has_fins else ())
        self.disturbance_names = DISTURBANCE_NAMES
        self.nx, self.nu, self.nd = len(self.state_names), len(self.input_names), 3
        self.x = ca.SX.sym("x", self.nx)
        self.u = ca.SX.sym("u", self.nu)
        self.d = ca.SX.sym("d", self.nd)
        self._minv = np.linalg.inv(params.data.mass_matrix())
        s = ca.vertcat(*[self.x[self.index(k)] for k in _MOTION])
        alpha = self.x[self.index("alpha_m")] if params.has_fins else ca.SX(0)
        delta = self.x[self.index("delta")]
        motion = self.motion(s, delta, alpha, self.u[1], self.d)
        rates = dict(zip(_MOTION, ca.vertsplit(motion), strict=True))
        rates["delta"] = (self.u[0] - delta) / params.rudder_time_constant
        if params.has_fins:
            rates["alpha_m"] = (self.u[2] - alpha) / params.fin_T_e
        self.xdot = ca.vertcat(*[rates[k] for k in self.state_names])
        self.f = ca.Function("f", [self.x, self.u, self.d], [self.xdot], ["x", "u", "d"], ["xdot"])
        self._discrete: dict[tuple[float, int], ca.Function] = {}
        self._truth: dict[tuple[float, int], ca.Function] = {}

    def index(self, name: str) -> int:
        """Position of a state in ``x``."""
        return self.state_names.index(name)

    # The physics, written once --------------------------------------------------------------
    def fin_moment(self, u: ca.SX, p: ca.SX, alpha_m: ca.SX) -> ca.SX:
        """Roll moment of the fin pair [N m]; zero without fins."""
        prm = self.params
        if not prm.has_fins:
            return ca.SX(0)
        alpha_e = alpha_m - ca.atan(prm.fin_lever * p / u)
        return prm.fin_moment_scale(u) * lift_coefficient(alpha_e, prm.lift_slope, prm.alpha_stall)

    def shaft_rate(self, n: ca.SX, n_c: ca.SX) -> ca.SX:
        """``n' = (n_c - n) / T_m``, ``T_m = 5.65 / max(n, 0.3)`` [rev/s^2]."""
        data = self.params.data
        return (n_c - n) * ca.fmax(n, data.shaft_n_low) / data.shaft_time_gain

    def motion(self, s: ca.SX, delta: ca.SX, alpha_m: ca.SX, n_c: ca.SX, d: ca.SX) -> ca.SX:
        """Time derivative of ``s = [u, v, r, x, y, psi, p, phi, n]`` (SI).

        Parameters
        ----------
        s : casadi.SX
            The motion and shaft states (order of the module's state without the servos).
        delta, alpha_m : casadi.SX
            Rudder and mechanical fin angle [rad].
        n_c : casadi.SX
            Shaft command [rev/s].
        d : casadi.SX
            ``[Y_w, K_w, N_w]`` [N, N m, N m].
        """
        u, v, r, _, _, psi, p, phi, n = ca.vertsplit(s)
        data = self.params.data
        hull = hull_forces(data, u, v, r, p, phi, delta, n)
        K = hull.K + self.fin_moment(u, p, alpha_m) + d[1]
        lateral = ca.mtimes(ca.DM(self._minv), ca.vertcat(hull.Y + d[0], K, hull.N + d[2]))
        v_dot, p_dot, r_dot = lateral[0], lateral[1], lateral[2]
        return ca.vertcat(
            hull.X / data.surge_mass(),
            v_dot,
            r_dot,
            u * ca.cos(psi) - v * ca.sin(psi) * ca.cos(phi),
            u * ca.sin(psi) + v * ca.cos(psi) * ca.cos(phi),
            r * ca.cos(phi),
            p_dot,
            p,
            self.shaft_rate(n, n_c),
        )

    # Discrete views -----------------------------------------------------------------------
    def discrete(self, Ts: float, substeps: int = MODEL_SUBSTEPS) -> ca.Function:
        """``F(x, u, d) -> x+`` over ``Ts`` [s]: RK4, ``substeps`` steps, ``u``, ``d`` held."""
        key = _check_sampling(Ts, substeps)
        if key not in self._discrete:
            h = Ts / substeps
            xk = self.x
            for _ in range(substeps):
                k1 = self.f(xk, self.u, self.d)
                k2 = self.f(xk + h / 2 * k1, self.u, self.d)
                k3 = self.f(xk + h / 2 * k2, self.u, self.d)
                k4 = self.f(xk + h * k3, self.u, self.d)
                xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            self._discrete[key] = ca.Function(
                "F", [self.x, self.u, self.d], [xk], ["x", "u", "d"], ["x_next"]
            )
        return self._discrete[key]

    def truth_step(self, Ts: float, substeps: int = TRUTH_SUBSTEPS) -> ca.Function:
        """The simulator's step ``(x, u, tau) -> (x_next, rates_max)``.

        ``tau`` (shape ``(3, 2 substeps + 1)``) holds ``[Y_w, K_w, N_w]`` at the RK4 stage
        times ``j Ts / (2 substeps)``. ``rates_max`` = ``[|delta'|, |alpha_m'|]`` largest over
        the sample [rad/s] (at its start: a held-command response only slows down).
        """
        key = _check_sampling(Ts, substeps)
        if key not in self._truth:
            self._truth[key] = self._build_truth(Ts, substeps)
        return self._truth[key]

    def _servo(self, angle0: ca.SX, command: ca.SX, fins: bool) -> Callable[[float], ca.SX]:
        prm = self.params
        if fins:
            kw = {"T_e": prm.fin_T_e, "alpha_sat": prm.fin_alpha_sat, "slew": prm.fin_slew}
        else:
            kw = {
                "T_e": prm.rudder_time_constant,
                "alpha_sat": prm.rudder_max,
                "slew": prm.rudder_rate_max,
            }

        def angle(t: float) -> ca.SX:
            return fin_angle(angle0, command, t, K_dc=1.0, **kw)[0]

        return angle

    def _build_truth(self, Ts: float, substeps: int) -> ca.Function:
        prm = self.params
        x0 = ca.SX.sym("x0", self.nx)
        u = ca.SX.sym("u", self.nu)
        tau = ca.SX.sym("tau", 3, 2 * substeps + 1)
        h = Ts / substeps
        rudder = self._servo(x0[self.index("delta")], u[0], fins=False)
        fin = self._servo(x0[self.index("alpha_m")], u[2], True) if prm.has_fins else None
        n_c = ca.fmin(ca.fmax(u[1], prm.data.shaft_n_low), prm.data.shaft_n_max)

        def rhs(s: ca.SX, t: float, j: int) -> ca.SX:
            alpha = fin(t) if fin is not None else ca.SX(0)
            return self.motion(s, rudder(t), alpha, n_c, tau[:, j])

        s = ca.vertcat(*[x0[self.index(k)] for k in _MOTION])
        for i in range(substeps):
            t = i * h
            k1 = rhs(s, t, 2 * i)
            k2 = rhs(s + h / 2 * k1, t + h / 2, 2 * i + 1)
            k3 = rhs(s + h / 2 * k2, t + h / 2, 2 * i + 1)
            k4 = rhs(s + h * k3, t + h, 2 * i + 2)
            s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        values = dict(zip(_MOTION, ca.vertsplit(s), strict=True))
        values["delta"] = rudder(Ts)
        rate_kw = {"K_dc": 1.0, "T_e": prm.rudder_time_constant}
        rudder_rate = fin_angle(
            x0[self.index("delta")],
            u[0],
            0.0,
            alpha_sat=prm.rudder_max,
            slew=prm.rudder_rate_max,
            **rate_kw,
        )[1]
        fin_rate: ca.SX = ca.SX(0)
        if fin is not None:
            values["alpha_m"] = fin(Ts)
            fin_rate = fin_angle(
                x0[self.index("alpha_m")],
                u[2],
                0.0,
                K_dc=1.0,
                T_e=prm.fin_T_e,
                alpha_sat=prm.fin_alpha_sat,
                slew=prm.fin_slew,
            )[1]
        x_next = ca.vertcat(*[values[k] for k in self.state_names])
        rates = ca.vertcat(ca.fabs(rudder_rate), ca.fabs(fin_rate))
        return ca.Function(
            "truth_step", [x0, u, tau], [x_next, rates], ["x", "u", "tau"], ["x_next", "rates_max"]
        )
