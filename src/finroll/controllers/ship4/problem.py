"""What a controller of the container ship may know: :class:`ShipControlProblem`.

The 4-DOF ship (:mod:`finroll.plant.son_nomoto`) at straight running at a shaft speed: its
one CasADi model, the operating point, the discrete and continuous MIMO linearisations, the
limits of the rudder and the fins, and the *lateral* linear model the rudder-roll and heading
controllers are designed on.

The lateral model keeps the states ``[v, r, psi, p, phi, delta]`` (+ ``alpha_m`` with fins)
and the commands ``[delta_c]`` (+ ``alpha_c``) of the full linearisation: at straight running
the surge speed, the shaft and the position do not enter the lateral rows (every lateral force
is odd in the lateral motion, so its derivative by ``u`` or ``n`` vanishes there; checked in
``tests/controllers/test_ship4_problem.py``), and the position does not feed back at all.

The command a ship controller returns is the model's input vector ``[delta_c, n_c]``
(+ ``alpha_c``): rudder [rad], shaft [rev/s] (held at the operating point by every controller
here), fin [rad]; :meth:`ShipControlProblem.command` builds it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from finroll import validate
from finroll.plant.son_nomoto.linear import ShipLinearModel, linearize_ship
from finroll.plant.son_nomoto.model import SonNomotoModel
from finroll.plant.son_nomoto.operating import RPM_RANGE, straight_running
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.validate import Interval

__all__ = ["COMMAND_NAMES", "LateralModel", "ShipControlProblem", "ShipLimits"]

#: The ship's named command vector (the model's inputs, in its order): rudder, shaft, fin.
COMMAND_NAMES = ("rudder", "shaft", "fin")


@dataclass(frozen=True)
class ShipLimits:
    """The actuator limits of the container ship (SI).

    Attributes
    ----------
    rudder_max, rudder_rate_max, rudder_time_constant : float [rad, rad/s, s]
        Rudder magnitude and rate limits, servo time constant ``T_R``.
    fin_max, fin_rate_max, fin_time_constant, alpha_stall : float [rad, rad/s, s, rad]
        The fins' (present or not: the ship's parameters).
    """

    rudder_max: float
    rudder_rate_max: float
    rudder_time_constant: float
    fin_max: float
    fin_rate_max: float
    fin_time_constant: float
    alpha_stall: float

    @property
    def rudder_step(self) -> float:
        """Largest ``|delta_c - delta|`` [rad] that keeps the servo off its rate limit,
        ``T_R rudder_rate_max`` (the servo's rate is ``(delta_c - delta) / T_R``)."""
        return self.rudder_time_constant * self.rudder_rate_max

    @property
    def fin_step(self) -> float:
        """Largest ``|alpha_c - alpha_m|`` [rad] that keeps the fin off its rate limit."""
        return self.fin_time_constant * self.fin_rate_max


@dataclass(frozen=True, eq=False)
class LateralModel:
    """``x+ = A x + B u + E d`` on the lateral deviations (module docstring).

    Attributes
    ----------
    state_names, input_names : tuple of str
        ``("v", "r", "psi", "p", "phi", "delta"[, "alpha_m"])``, ``("delta_c"[, "alpha_c"])``.
    states, inputs : tuple of int
        Their positions in the full state and input.
    A, B, E : ndarray
        Shapes (n, n), (n, m), (n, 3) (waves ``[Y_w, K_w, N_w]``).
    Ts : float [s]
    """

    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    states: tuple[int, ...]
    inputs: tuple[int, ...]
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    Ts: float

    def index(self, name: str) -> int:
        """Position of a lateral state."""
        return self.state_names.index(name)

    def select(
        self, states: tuple[str, ...], inputs: tuple[str, ...]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, E)`` of the subsystem of ``states`` driven by ``inputs``.

        The states left out must not feed the ones kept (checked: e.g. the heading, whose
        column is zero, or a servo held at zero).
        """
        rows = [self.index(k) for k in states]
        cols = [self.input_names.index(k) for k in inputs]
        out = [i for i in range(len(self.state_names)) if i not in rows]
        feeding = [i for i in out if np.abs(self.A[rows, i]).max() > 0.0]
        if not _held(self, feeding):
            raise ValueError(f"states {states} are fed by the ones left out")
        return self.A[np.ix_(rows, rows)], self.B[np.ix_(rows, cols)], self.E[rows, :]


@dataclass(frozen=True, eq=False)
class ShipControlProblem:
    """What a controller of the container ship may know (module docstring).

    Parameters
    ----------
    params : SonNomotoParams
        The controller's model; the truth plant may differ.
    Ts : float [s]
        Sample time.
    rpm : float [rev/min]
        Shaft speed of the operating point (straight running).
    heading : float [rad]
        The heading to keep.
    sea_frequency : float or None [rad/s]
        The sea's peak encounter frequency (None: calm or unknown).
    default_weights : any
        The scenario's ``[controller] weights`` (the 1-DOF sets do not apply here: kept for
        provenance only).
    """

    params: SonNomotoParams
    Ts: float = 0.5
    rpm: float = 70.0
    heading: float = 0.0
    sea_frequency: float | None = None
    default_weights: Any = None
    #: No wave preview is granted on this plant.
    preview: ClassVar[None] = None
    plant: ClassVar[str] = "ship4"

    def __post_init__(self) -> None:
        validate.real("Ts", self.Ts, Interval(0.0, 10.0, lo_open=True), "s")
        validate.real("rpm", self.rpm, RPM_RANGE, "rpm")
        validate.real("heading", self.heading, Interval(-2 * math.pi, 2 * math.pi), "rad")

    @cached_property
    def model(self) -> SonNomotoModel:
        """The one CasADi model of the ship."""
        return SonNomotoModel(self.params)

    @cached_property
    def operating_point(self) -> tuple[np.ndarray, np.ndarray]:
        """``(x_op, u_op)``: straight running at :attr:`rpm` on :attr:`heading`."""
        x, u = straight_running(self.params, self.rpm)
        x[self.model.index("psi")] = self.heading
        for a in (x, u):
            a.flags.writeable = False
        return x, u

    @property
    def speed(self) -> float:
        """Straight-running surge speed [m/s]."""
        return float(self.operating_point[0][0])

    @cached_property
    def discrete(self) -> ca.Function:
        """``F(x, u, d)`` over ``Ts`` (RK4)."""
        return self.model.discrete(self.Ts)

    @cached_property
    def linear(self) -> ShipLinearModel:
        """The discrete MIMO linearisation at the operating point."""
        x, u = self.operating_point
        return linearize_ship(self.model, self.rpm, Ts=self.Ts, x_op=x, u_op=u)

    @cached_property
    def linear_continuous(self) -> ShipLinearModel:
        """The continuous MIMO linearisation at the operating point."""
        x, u = self.operating_point
        return linearize_ship(self.model, self.rpm, x_op=x, u_op=u)

    @cached_property
    def lateral(self) -> LateralModel:
        """The discrete lateral model (module docstring)."""
        lin = self.linear
        names = ("v", "r", "psi", "p", "phi", "delta") + (
            ("alpha_m",) if self.params.has_fins else ()
        )
        inputs = ("delta_c",) + (("alpha_c",) if self.params.has_fins else ())
        rows = tuple(lin.state_names.index(k) for k in names)
        cols = tuple(lin.input_names.index(k) for k in inputs)
        A = lin.A[np.ix_(rows, rows)]
        B = lin.B[np.ix_(rows, cols)]
        E = lin.E[list(rows), :]
        for a in (A, B, E):
            a.flags.writeable = False
        return LateralModel(names, inputs, rows, cols, A, B, E, self.Ts)

    @property
    def limits(self) -> ShipLimits:
        """The rudder's and the fins' limits."""
        p = self.params
        return ShipLimits(
            p.rudder_max,
            p.rudder_rate_max,
            p.rudder_time_constant,
            p.fin_alpha_sat,
            p.fin_slew,
            p.fin_T_e,
            p.alpha_stall,
        )

    @property
    def input_names(self) -> tuple[str, ...]:
        """The named command vector: ``("rudder", "shaft")`` (+ ``"fin"`` with fins)."""
        return COMMAND_NAMES[: 3 if self.params.has_fins else 2]

    def command(self, rudder: float, fin: float = 0.0) -> np.ndarray:
        """The model's input vector for a rudder and a fin command [rad]; the shaft held at
        the operating point (no fin entry on a ship without fins)."""
        u = np.array(self.operating_point[1], dtype=float)
        u[0] = rudder
        if self.params.has_fins:
            u[2] = fin
        return u

    def lateral_state(self, x: np.ndarray) -> np.ndarray:
        """The lateral deviations of a full state ``x`` (heading error wrapped to +-pi)."""
        dx = (
            np.asarray(x, dtype=float)[list(self.lateral.states)]
            - self.operating_point[0][list(self.lateral.states)]
        )
        i = self.lateral.index("psi")
        dx[i] = wrap_angle(dx[i])
        return dx


def _held(model: LateralModel, out: list[int]) -> bool:
    """True when every state left out that feeds the kept ones is a servo angle (held at zero
    by its own command, or another controller's: the autopilot's rudder in ``fins-lq``)."""
    return all(model.state_names[i] in ("delta", "alpha_m") for i in out)


def wrap_angle(a: float) -> float:
    """``a`` wrapped to ``[-pi, pi)`` [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
