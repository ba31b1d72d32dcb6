"""MIMO linearisation of the container ship: named A, B, E, C, D, poles, zeros, python-control.

The Jacobians of the one model (:class:`.model.SonNomotoModel`) at straight running
(:func:`.operating.straight_running`), continuous or of the sampled map. The outputs are the
states (``C = I``). :meth:`ShipLinearModel.zeros` gives the transmission zeros of one
input-output pair on its minimal realisation: ``zeros("delta_c", "phi")`` holds the
right-half-plane zero of rudder to roll (:mod:`.limit`).

The same model in the published prime form (``M' nu' + N' nu + G' eta = b' delta`` of [F21],
:class:`.data.PublishedLinear`) is :func:`prime_derivatives`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from scipy import linalg

from finroll.errors import ParameterError
from finroll.plant.linearize import LinearModel
from finroll.plant.son_nomoto.forces import hull_forces
from finroll.plant.son_nomoto.model import SonNomotoModel
from finroll.plant.son_nomoto.operating import straight_running
from finroll.plant.son_nomoto.params import SonNomotoParams

__all__ = [
    "PrimeDerivatives",
    "ShipLinearModel",
    "linearize_ship",
    "prime_derivatives",
    "transmission_zeros",
]


def transmission_zeros(
    A: np.ndarray, b: np.ndarray, c: np.ndarray, tol: float = 1e-9
) -> np.ndarray:
    """Zeros of the SISO ``c (sI - A)^-1 b`` on its minimal realisation.

    Parameters
    ----------
    A, b, c : ndarray, shapes (n, n), (n, 1), (1, n)
    tol : float
        Relative rank tolerance of the PBH tests.
    """
    n = A.shape[0]
    pencil = np.block([[A, b], [c, np.zeros((1, 1))]])
    weight = np.zeros_like(pencil)
    weight[:n, :n] = np.eye(n)
    alpha, beta = linalg.eig(pencil, weight, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-12 * np.maximum(np.abs(alpha), 1.0)
    candidates = alpha[finite] / beta[finite]
    norms = [float(np.linalg.norm(A, 2)), float(np.linalg.norm(b)), float(np.linalg.norm(c))]
    scale = max(*norms, 1e-300)
    kept = []
    for z in candidates:
        shifted = A - z * np.eye(n)
        moves = linalg.svdvals(np.hstack([shifted, b]))[-1] > tol * scale
        sees = linalg.svdvals(np.vstack([shifted, c]))[-1] > tol * scale
        if moves and sees:
            kept.append(z)
    return np.sort_complex(np.asarray(kept, dtype=complex))


@dataclass(frozen=True)
class ShipLinearModel(LinearModel):
    """:class:`finroll.plant.linearize.LinearModel` of the 4-DOF ship (MIMO, named).

    ``E`` has the three wave inputs ``Y_w`` [N], ``K_w``, ``N_w`` [N m]; ``C = I``.
    """

    def index(self, names: tuple[str, ...], name: str, what: str) -> int:
        """Position of ``name`` in ``names`` or a one-line error naming ``what``."""
        if name not in names:
            raise ParameterError(what, name, f"one of {', '.join(names)}")
        return names.index(name)

    def siso(self, input_name: str, output_name: str) -> tuple[np.ndarray, ...]:
        """``(A, b, c)`` from one input (a command or a wave input) to one output."""
        inputs = self.input_names + self.disturbance_names
        j = self.index(inputs, input_name, "input")
        i = self.index(self.output_names, output_name, "output")
        return self.A, np.hstack([self.B, self.E])[:, [j]], self.C[[i], :]

    def transfer(self, input_name: str, output_name: str) -> Any:
        """The SISO python-control ``StateSpace`` from one input to one output (not reduced:
        the modes it cannot see or move stay, which leaves its frequency response unchanged)."""
        import control

        A, b, c = self.siso(input_name, output_name)
        return control.ss(A, b, c, np.zeros((1, 1)), dt=self.Ts or 0)

    def zeros(self, input_name: str = "delta_c", output_name: str = "phi") -> np.ndarray:
        """Transmission zeros of one input to one output [1/s] (z-plane when discrete).

        The finite generalised eigenvalues of the Rosenbrock pencil, less the decoupling zeros
        (modes the input cannot move or the output cannot see, found by the PBH rank test):
        the zeros of the minimal realisation, without slycot.
        """
        A, b, c = self.siso(input_name, output_name)
        return transmission_zeros(A, b, c)

    def rhp_zeros(self, input_name: str = "delta_c", output_name: str = "phi") -> np.ndarray:
        """The zeros in the open right half-plane (outside the unit circle when discrete)."""
        z = self.zeros(input_name, output_name)
        unstable = np.abs(z) > 1.0 if self.is_discrete else z.real > 0.0
        return z[unstable]

    def to_control(self, inputs: str = "commands", outputs: str = "all") -> Any:
        """A python-control ``StateSpace`` with named states, inputs and outputs.

        Parameters
        ----------
        inputs : {"commands", "commands+waves"}
            The commands alone (``delta_c`` [rad], ``n_c`` [rev/s], ``alpha_c`` [rad] with
            fins), or with the wave inputs ``Y_w`` [N], ``K_w``, ``N_w`` [N m] after them.
        outputs : {"all", "state"}
            The model's outputs, or the states alone (``C = I``: a state-feedback gain closes
            the loop with ``control.feedback``).
        """
        import control

        if inputs not in ("commands", "commands+waves"):
            raise ParameterError("inputs", inputs, "'commands' or 'commands+waves'")
        if outputs not in ("all", "state"):
            raise ParameterError("outputs", outputs, "'all' or 'state'")
        B, labels = self.B, list(self.input_names)
        if inputs == "commands+waves":
            B, labels = np.hstack([self.B, self.E]), labels + list(self.disturbance_names)
        C = np.eye(self.A.shape[0]) if outputs == "state" else self.C
        names = self.state_names if outputs == "state" else self.output_names
        return control.ss(
            self.A,
            B,
            C,
            np.zeros((C.shape[0], B.shape[1])),
            dt=self.Ts or 0,
            states=list(self.state_names),
            inputs=labels,
            outputs=list(names),
            name=f"finroll-{self.params_name}",
        )

    def to_dict(self) -> dict[str, Any]:
        """:meth:`LinearModel.to_dict` with the rudder-to-roll zeros and the speed."""
        out = super().to_dict()
        z = self.zeros("delta_c", "phi")
        out["rudder_to_roll_zeros"] = {"real": z.real.tolist(), "imag": z.imag.tolist()}
        rhp = self.rhp_zeros("delta_c", "phi")
        out["rudder_to_roll_rhp_zero"] = float(rhp.real.max()) if rhp.size else None
        out["speed_m_s"] = float(self.x_op[self.state_names.index("u")])
        out["shaft_rpm"] = 60.0 * float(self.x_op[self.state_names.index("n")])
        return out


def linearize_ship(
    model: SonNomotoModel | SonNomotoParams,
    rpm: float = 70.0,
    Ts: float | None = None,
    x_op: np.ndarray | None = None,
    u_op: np.ndarray | None = None,
) -> ShipLinearModel:
    """Linearise the ship, by default at straight running at ``rpm``.

    Parameters
    ----------
    model : SonNomotoModel or SonNomotoParams
    rpm : float [rev/min]
        Shaft speed of the straight-running operating point (ignored when ``x_op`` is given).
    Ts : float, optional [s]
        None: Jacobians of the continuous ``f``; given: of the RK4 map ``discrete(Ts)``.
    x_op, u_op : ndarray, optional
        Another operating point (SI, the model's order); the wave input is zero.
    """
    if isinstance(model, SonNomotoParams):
        model = SonNomotoModel(model)
    x0, u0 = straight_running(model.params, rpm)
    x0 = x0 if x_op is None else np.asarray(x_op, dtype=float).reshape(model.nx)
    u0 = u0 if u_op is None else np.asarray(u_op, dtype=float).reshape(model.nu)
    d0 = np.zeros(model.nd)
    expr = model.xdot if Ts is None else model.discrete(Ts)(model.x, model.u, model.d)
    jac = ca.Function(
        "jacobians",
        [model.x, model.u, model.d],
        [ca.jacobian(expr, model.x), ca.jacobian(expr, model.u), ca.jacobian(expr, model.d)],
    )
    A, B, E = (np.asarray(m, dtype=float) for m in jac(x0, u0, d0))
    prm = model.params
    return ShipLinearModel(
        A=A,
        B=B,
        E=E,
        C=np.eye(model.nx),
        D=np.zeros((model.nx, model.nu)),
        Ts=None if Ts is None else float(Ts),
        x_op=x0,
        u_op=u0,
        d_op=d0,
        state_names=model.state_names,
        input_names=model.input_names,
        disturbance_names=model.disturbance_names,
        output_names=model.state_names,
        params_name=prm.name,
        restoring_stiffness=prm.Delta * prm.GM,
        wave_moment_per_slope=prm.wave_slope_coefficient * prm.Delta * prm.GM,
    )


@dataclass(frozen=True)
class PrimeDerivatives:
    """The nonlinear model's linear part in [F21]'s prime form (rows and columns ``v, r, p``).

    Attributes
    ----------
    M, N : ndarray, shape (3, 3) [-]
    G : ndarray, shape (3,) [-]
        The roll-angle column of ``G'`` (the others are zero).
    b : ndarray, shape (3,) [-]
    speed : float [m/s]
    rudder_inflow : float [-]
        ``u_R'`` at the operating point (the rudder's share of ``N'`` and ``b'`` scales with it).
    """

    M: np.ndarray
    N: np.ndarray
    G: np.ndarray
    b: np.ndarray
    speed: float
    rudder_inflow: float


def prime_derivatives(params: SonNomotoParams, rpm: float = 70.0) -> PrimeDerivatives:
    """``M', N', G', b'`` of the nonlinear model's Jacobian at straight running at ``rpm``.

    ``N'_ij = -s_i c_j dtau_i/dnu_j``, ``G'_i = -s_i dtau_i/dphi``, ``b'_i = s_i dtau_i/ddelta``
    with ``tau = [Y, N, K]``, ``s = 1 / (rho/2 [L^2, L^3, L^3] U^2)``, ``c = [U, U/L, U/L]``.
    """
    data = params.data
    x, _ = straight_running(params, rpm)
    U, n = float(x[0]), rpm / 60.0
    s = ca.SX.sym("s", 7)  # u, v, r, p, phi, delta, n
    forces = hull_forces(data, *ca.vertsplit(s))
    tau = ca.vertcat(forces.Y, forces.N, forces.K)
    point = np.array([U, 0.0, 0.0, 0.0, 0.0, 0.0, n])
    J = np.asarray(ca.Function("J", [s], [ca.jacobian(tau, s)])(point))
    q, L = 0.5 * data.rho, data.L
    rows = 1.0 / (q * np.array([L**2, L**3, L**3]) * U**2)
    cols = np.array([U, U / L, U / L])
    order = [0, 2, 1]  # dimensional mass matrix is [v, p, r]: reorder to v, r, p
    mass = data.mass_matrix()[np.ix_(order, order)]
    accel = np.array([U**2 / L, U**2 / L**2, U**2 / L**2])
    J_T = data.K_T0 + data.K_T1 * (1.0 - data.w_p) * U / (n * data.propeller_diameter)
    J_adv = (1.0 - data.w_p) * U / (n * data.propeller_diameter)
    race = np.sqrt(1.0 + 8.0 * data.kappa * J_T / (np.pi * J_adv**2))
    return PrimeDerivatives(
        M=rows[:, None] * mass * accel[None, :],
        N=-rows[:, None] * J[:, [1, 2, 3]] * cols[None, :],
        G=-rows * J[:, 4],
        b=rows * J[:, 5],
        speed=U,
        rudder_inflow=float((1.0 - data.w_p) * data.epsilon * race),
    )
