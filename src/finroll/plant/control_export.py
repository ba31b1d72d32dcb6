"""The nonlinear plant as a python-control ``NonlinearIOSystem``.

:func:`to_nonlinear_iosystem` wraps finroll's one CasADi model
(:class:`~finroll.plant.model.RollModel`: nonlinear GZ, quadratic damping, fin lift with
stall, the actuator lag) for python-control's simulation and analysis
(``control.input_output_response``, ``control.linearize``, ``control.interconnect`` with a
python-control controller). The continuous system's update function is the model's ``f(x, u,
d)``; the discrete one (``Ts`` given) is the sampled map the controllers predict with
(``RollModel.discrete``: RK4 with the command held over the sample). Signals, SI: states
``phi`` [rad], ``p`` [rad/s], ``alpha_m`` [rad]; inputs ``alpha_c`` [rad] and ``tau_d`` [N
m] (the wave roll moment); outputs the three states and ``alpha_e`` [rad], the effective
angle of attack. Its linearisation at the upright origin is
:func:`finroll.plant.linearize.linearize`'s (a test checks it).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from finroll.plant.model import DISTURBANCE_NAMES, INPUT_NAMES, STATE_NAMES, RollModel
from finroll.plant.params import ShipParams

__all__ = ["to_nonlinear_iosystem"]

#: Outputs of the exported system: the states and the effective angle of attack.
OUTPUTS = (*STATE_NAMES, "alpha_e")


def to_nonlinear_iosystem(
    plant: ShipParams | RollModel, Ts: float | None = None, name: str | None = None
) -> Any:
    """The nonlinear roll plant as a ``control.NonlinearIOSystem`` (module docstring).

    Parameters
    ----------
    plant : ShipParams or RollModel
        The ship (a preset: :func:`finroll.plant.params.preset`).
    Ts : float, optional [s]
        Sample time: a discrete-time system (``dt = Ts``) stepping the sampled model; None
        (default) for the continuous system.
    name : str, optional
        The system's name (default ``finroll-<preset>``).

    Returns
    -------
    control.NonlinearIOSystem
    """
    import control

    model = plant if isinstance(plant, RollModel) else RollModel(plant)
    step = model.f if Ts is None else model.discrete(Ts)
    alpha_e = model.alpha_e_fn

    def update(t: float, x: np.ndarray, u: np.ndarray, params: Any = None) -> np.ndarray:
        return np.asarray(step(x, u[0], u[1]), dtype=float).ravel()

    def output(t: float, x: np.ndarray, u: np.ndarray, params: Any = None) -> np.ndarray:
        return np.concatenate([np.asarray(x, dtype=float).ravel(), [float(alpha_e(x))]])

    return control.nlsys(
        update,
        output,
        states=list(STATE_NAMES),
        inputs=[*INPUT_NAMES, *DISTURBANCE_NAMES],
        outputs=list(OUTPUTS),
        dt=0 if Ts is None else Ts,
        name=name or f"finroll-{getattr(model.params, 'name', 'custom')}",
    )
