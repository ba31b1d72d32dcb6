"""Linearised models from CasADi Jacobians of the one plant model, and python-control export."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Literal

import casadi as ca
import numpy as np

from finroll.errors import FinrollError, ParameterError
from finroll.io import dumps_strict
from finroll.plant.linear_json import OUTPUT_NAMES, linear_model_fields, read_linear_model_json
from finroll.plant.model import DISTURBANCE_NAMES, INPUT_NAMES, STATE_NAMES, RollModel
from finroll.plant.params import ShipParams

__all__ = ["CONTROL_INPUTS", "OUTPUT_NAMES", "LinearModel", "linearize"]


ControlInputs = Literal["fin+moment", "fin", "fin+heel", "fin+wave_slope"]
ControlOutputs = Literal["all", "state"]

#: ``to_control(inputs=...)`` -> (name of the disturbance input, or None for none; the
#: LinearModel attribute giving the wave moment [N m] per unit of it, or None for N m itself)
CONTROL_INPUTS: dict[str, tuple[str | None, str | None]] = {
    "fin+moment": ("tau_d", None),
    "fin": (None, None),
    "fin+heel": ("heel_eq", "restoring_stiffness"),
    "fin+wave_slope": ("wave_slope", "wave_moment_per_slope"),
}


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
    restoring_stiffness : float or None
        Upright restoring moment per radian of heel, ``Delta GM`` [N m/rad]: a moment ``M``
        heels the ship by ``M / (Delta GM)`` at steady state (the equivalent static heel).
        None when unknown (then the scaled disturbances of :meth:`to_control` are refused).
    wave_moment_per_slope : float or None
        Froude-Krylov wave moment per radian of effective wave slope, ``r Delta GM``
        [N m/rad] (``r`` the wave-slope coefficient), or None when unknown.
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
    restoring_stiffness: float | None = None
    wave_moment_per_slope: float | None = None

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

    def to_control(
        self, inputs: ControlInputs = "fin+moment", outputs: ControlOutputs = "all"
    ) -> Any:
        """A python-control ``StateSpace`` with named states, inputs and outputs.

        States ``phi`` [rad], ``p`` [rad/s], ``alpha_m`` [rad]; outputs the same three and
        ``alpha_e`` [rad] (``outputs="all"``), or the three states alone
        (``outputs="state"``: ``C = I``, so a state-feedback gain closes the loop with
        ``control.feedback(to_control("fin", "state"), K)``); ``dt = Ts`` when discrete. The
        first input is always the fin command ``alpha_c`` [rad]; ``inputs`` chooses the
        disturbance input beside it:

        ``"fin+moment"`` (default)
            ``tau_d``, the wave roll moment [N m] (columns ``[B E]``). Its gains are tiny:
            the DC gain to ``phi`` is ``1 / (Delta GM)``, 5.3e-10 rad per N m (-186 dB) for
            ``paper-consistent``.
        ``"fin"``
            No disturbance input: the plant as a controller sees it, ready for
            ``control.feedback``, ``control.lqr`` / ``control.dlqr`` and ``ss2tf``.
        ``"fin+heel"``
            ``heel_eq = tau_d / (Delta GM)`` [rad], the equivalent static heel: on the
            continuous model at the upright origin, its DC gain to ``phi`` is 1.
        ``"fin+wave_slope"``
            ``wave_slope`` [rad], the effective wave slope ``alpha`` of the Froude-Krylov
            moment ``tau_d = r Delta GM alpha`` (the default wave model; eq. 12's
            ``Ixx omega_e^2 alpha`` depends on frequency and is no fixed gain).

        Parameters
        ----------
        inputs : {"fin+moment", "fin", "fin+heel", "fin+wave_slope"}
        outputs : {"all", "state"}

        Returns
        -------
        control.StateSpace
        """
        import control

        if inputs not in CONTROL_INPUTS:
            raise ParameterError("inputs", inputs, f"one of {', '.join(map(repr, CONTROL_INPUTS))}")
        if outputs not in ("all", "state"):
            raise ParameterError("outputs", outputs, "'all' or 'state'")
        name, scale_field = CONTROL_INPUTS[inputs]
        B, labels = self.B, list(self.input_names)
        if name is not None:
            B = np.hstack([B, self.E * self._scale(inputs, scale_field)])
            labels.append(name)
        rows = len(self.state_names) if outputs == "state" else self.C.shape[0]
        C = self.C[:rows]
        D = np.hstack([self.D[:rows], np.zeros((rows, B.shape[1] - self.D.shape[1]))])
        return control.ss(
            self.A,
            B,
            C,
            D,
            dt=self.Ts if self.is_discrete else 0,
            states=list(self.state_names),
            inputs=labels,
            outputs=list(self.output_names[:rows]),
            name=f"finroll-{self.params_name}",
        )

    def _scale(self, inputs: str, field_name: str | None) -> float:
        """Wave moment [N m] per unit of the disturbance input of ``inputs``."""
        if field_name is None:
            return 1.0
        scale = getattr(self, field_name)
        if scale is None:
            raise FinrollError(
                f"to_control(inputs={inputs!r}) needs {field_name}, which this LinearModel "
                "lacks (linearize() sets it; JSON from an older finroll has none)"
            )
        return float(scale)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary: matrices, poles, roll natural frequency and damping.

        ``preset`` is the name of the finroll preset the model was linearised from, or
        ``"custom"`` for a ship of other parameters (whatever its own name).
        """
        import finroll.plant.fin_presets  # noqa: F401  (registers the fin-scaled presets)
        from finroll.plant.params import PRESETS

        wn, zeta = self.roll_mode()
        poles = self.poles()
        return {
            "preset": self.params_name if self.params_name in PRESETS else "custom",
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
            "restoring_stiffness_N_m_rad": self.restoring_stiffness,
            "wave_moment_per_slope_N_m_rad": self.wave_moment_per_slope,
        }

    def to_json(self, **kwargs: Any) -> str:
        """:meth:`to_dict` as standard JSON text (what ``finroll linearize --json`` writes)."""
        return dumps_strict(self.to_dict(), **kwargs)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LinearModel:
        """The model that :meth:`to_dict` described (derived entries such as poles are ignored).

        Checked whole (:func:`finroll.plant.linear_json.linear_model_fields`): known keys,
        ``Ts_s`` null or > 0 and finite, matrices of finite numbers (no booleans) shaped as
        the operating point and the signal names say, a known ``preset``.

        Raises
        ------
        FinrollError
            One line naming the key that is missing, unknown, of the wrong type or shape.
        """
        return cls(**linear_model_fields(data))

    @classmethod
    def from_json(cls, source: str | os.PathLike[str]) -> LinearModel:
        """Read what :meth:`to_json` and ``finroll linearize --json`` write.

        Parameters
        ----------
        source : str or path
            JSON text (a string starting with ``{``) or the path of a JSON file (a regular
            file of at most 10 MB, UTF-8, strict JSON: :mod:`finroll.inputs`).

        Raises
        ------
        FinrollError
            One line: the file cannot be read (a FIFO, a device, binary, too large, too
            deeply nested) or is not a linear model (:meth:`from_dict`).
        """
        return cls.from_dict(read_linear_model_json(source))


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
        controller acts on (the paper prints the continuous ones: erratum E7).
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
        restoring_stiffness=model.params.Delta * model.params.c1,
        wave_moment_per_slope=model.params.wave_slope_coefficient
        * model.params.Delta
        * model.params.GM,
    )
