"""Linearised models from CasADi Jacobians of the one plant model, and python-control export."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from finroll.plant.model import DISTURBANCE_NAMES, INPUT_NAMES, STATE_NAMES, RollModel
from finroll.plant.params import ShipParams

__all__ = ["OUTPUT_NAMES", "LinearModel", "linearize"]

OUTPUT_NAMES = ("phi", "p", "alpha_m", "alpha_e")


@dataclass(frozen=True)
class LinearModel:
    """``x' = A x + B u + E d`` (continuous) or ``x+ = A x + B u + E d`` (discrete, ``Ts`` set).

    Deviation variables about the operating point ``(x_op, u_op, d_op)``. The outputs are the
    three states and the effective angle of attack ``alpha_e`` (its row of ``C``).

    Attributes
    ----------
    A : ndarray, shape (3, 3)
    B : ndarray, shape (3, 1)
        Fin command input [rad].
    E : ndarray, shape (3, 1)
        Wave moment input [N m].
    C : ndarray, shape (4, 3)
    D : ndarray, shape (4, 1)
    Ts : float or None
        Sample time [s]; None for the continuous model.
    x_op, u_op, d_op : ndarray
        Operating point (SI).
    """

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Ts: float | None
    x_op: np.ndarray
    u_op: np.ndarray
    d_op: np.ndarray
    state_names: tuple[str, ...] = STATE_NAMES
    input_names: tuple[str, ...] = INPUT_NAMES
    disturbance_names: tuple[str, ...] = DISTURBANCE_NAMES
    output_names: tuple[str, ...] = OUTPUT_NAMES
    params_name: str = field(default="custom")

    @property
    def is_discrete(self) -> bool:
        """True when ``Ts`` is set."""
        return self.Ts is not None

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A`` (z-plane when discrete)."""
        return np.linalg.eigvals(self.A)

    def continuous_poles(self) -> np.ndarray:
        """Poles in the s-plane [1/s] (``log(z) / Ts`` when discrete)."""
        poles = self.poles().astype(complex)
        return np.log(poles) / self.Ts if self.is_discrete else poles

    def roll_mode(self) -> tuple[float, float]:
        """Natural frequency [rad/s] and damping ratio [-] of the oscillatory roll mode.

        Computed as python-control's ``damp`` does: ``wn = |s|``, ``zeta = -Re(s) / |s|`` for
        the s-plane pole pair with the largest imaginary part.
        """
        s = self.continuous_poles()
        pole = s[np.argmax(np.abs(s.imag))]
        wn = float(abs(pole))
        return wn, float(-pole.real / wn)

    def to_control(self) -> Any:
        """A python-control ``StateSpace`` with named states, inputs and outputs.

        Inputs are ``alpha_c`` and ``tau_d`` (columns ``[B E]``); ``dt = Ts`` when discrete.
        """
        import control

        return control.ss(
            self.A,
            np.hstack([self.B, self.E]),
            self.C,
            np.hstack([self.D, np.zeros((self.C.shape[0], 1))]),
            dt=self.Ts if self.is_discrete else 0,
            states=list(self.state_names),
            inputs=[*self.input_names, *self.disturbance_names],
            outputs=list(self.output_names),
            name=f"finroll-{self.params_name}",
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary: matrices, poles, roll natural frequency and damping."""
        wn, zeta = self.roll_mode()
        poles = self.poles()
        return {
            "preset": self.params_name,
            "discrete": self.is_discrete,
            "Ts_s": self.Ts,
            "states": list(self.state_names),
            "inputs": list(self.input_names),
            "disturbances": list(self.disturbance_names),
            "outputs": list(self.output_names),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "E": self.E.tolist(),
            "C": self.C.tolist(),
            "D": self.D.tolist(),
            "poles": {"real": poles.real.tolist(), "imag": poles.imag.tolist()},
            "roll_natural_frequency_rad_s": wn,
            "roll_natural_period_s": 2 * np.pi / wn,
            "roll_damping_ratio": zeta,
            "operating_point": {
                "x": self.x_op.tolist(),
                "u": self.u_op.tolist(),
                "d": self.d_op.tolist(),
            },
        }

    def to_json(self, **kwargs: Any) -> str:
        """:meth:`to_dict` as a JSON string."""
        return json.dumps(self.to_dict(), **kwargs)


def linearize(
    model: RollModel | ShipParams,
    Ts: float | None = None,
    x_op: np.ndarray | None = None,
    u_op: float = 0.0,
    d_op: float = 0.0,
    substeps: int | None = None,
) -> LinearModel:
    """Linearise the plant at an operating point with CasADi Jacobians.

    Parameters
    ----------
    model : RollModel or ShipParams
        The plant (a model is built from parameters).
    Ts : float, optional
        Sample time [s]. None: Jacobians of the continuous ``f``. Given: Jacobians of the
        discretised map ``F`` (:meth:`RollModel.discrete`), which is what a sampled-data
        controller acts on (the paper prints the continuous ones: notes 4.7).
    x_op : array_like, shape (3,), optional
        Operating state (SI); the origin by default.
    u_op, d_op : float
        Operating fin command [rad] and wave moment [N m].
    substeps : int, optional
        RK4 substeps of ``F`` (its default when None).

    Returns
    -------
    LinearModel
    """
    if isinstance(model, ShipParams):
        model = RollModel(model)
    x0 = np.zeros(model.nx) if x_op is None else np.asarray(x_op, dtype=float).reshape(model.nx)
    u0 = np.array([float(u_op)])
    d0 = np.array([float(d_op)])
    if Ts is None:
        expr = model.xdot
    else:
        F = model.discrete(Ts) if substeps is None else model.discrete(Ts, substeps)
        expr = F(model.x, model.u, model.d)
    jac = ca.Function(
        "jacobians",
        [model.x, model.u, model.d],
        [ca.jacobian(expr, model.x), ca.jacobian(expr, model.u), ca.jacobian(expr, model.d)],
    )
    A, B, E = (np.asarray(m, dtype=float) for m in jac(x0, u0, d0))
    c_alpha = np.asarray(
        ca.Function("alpha_e_jac", [model.x], [ca.jacobian(model.alpha_e_fn(model.x), model.x)])(x0)
    )
    C = np.vstack([np.eye(model.nx), c_alpha])
    D = np.zeros((C.shape[0], model.nu))
    return LinearModel(
        A=A,
        B=B,
        E=E,
        C=C,
        D=D,
        Ts=None if Ts is None else float(Ts),
        x_op=x0,
        u_op=u0,
        d_op=d0,
        params_name=model.params.name,
    )
