"""Straight running: the equilibrium of the container ship at a shaft speed, in closed form.

With ``v = r = p = phi = delta = 0`` every lateral force vanishes (the polynomials are odd in
the lateral motion and the rudder's angle of attack is zero), ``U = u`` and the surge balance
``X_uu' (rho/2) L^2 u^2 + (1 - t) rho D^4 n^2 (K_T0 + K_T1 (1 - w_p) u / (n D)) = 0`` is a
quadratic in ``u`` (or in ``n`` for a given speed).
"""

from __future__ import annotations

import math

import numpy as np

from finroll import validate
from finroll.plant.son_nomoto.data import SonNomotoData
from finroll.plant.son_nomoto.model import state_names
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.validate import Interval

__all__ = ["RPM_RANGE", "rpm_for_speed", "straight_running", "straight_running_speed"]

#: Shaft speeds accepted at the edges [rpm]: above the slow-shaft floor, at most n_max.
RPM_RANGE = Interval(18.0, 160.0)


def _coefficients(data: SonNomotoData, n: float) -> tuple[float, float, float]:
    """``(a2, a1, a0)`` of ``a2 u^2 + a1 u + a0 = 0`` at shaft speed ``n`` [rev/s]."""
    kt = (1.0 - data.thrust_deduction) * data.rho * data.propeller_diameter**4
    a2 = data.X["uu"] * 0.5 * data.rho * data.L**2
    a1 = kt * n * data.K_T1 * (1.0 - data.w_p) / data.propeller_diameter
    a0 = kt * n**2 * data.K_T0
    return a2, a1, a0


def straight_running_speed(data: SonNomotoData, rpm: float) -> float:
    """Steady straight-running speed [m/s] at ``rpm`` [rev/min]."""
    rpm = validate.real("rpm", rpm, RPM_RANGE, "rpm")
    a2, a1, a0 = _coefficients(data, rpm / 60.0)
    return (-a1 - math.sqrt(a1**2 - 4.0 * a2 * a0)) / (2.0 * a2)


def rpm_for_speed(data: SonNomotoData, speed: float) -> float:
    """Shaft speed [rpm] for a straight-running speed [m/s] (the inverse of the above)."""
    speed = validate.real("speed", speed, Interval(0.0, lo_open=True), "m/s")
    kt = (1.0 - data.thrust_deduction) * data.rho * data.propeller_diameter**4
    b2 = kt * data.K_T0
    b1 = kt * data.K_T1 * (1.0 - data.w_p) * speed / data.propeller_diameter
    b0 = data.X["uu"] * 0.5 * data.rho * data.L**2 * speed**2
    n = (-b1 + math.sqrt(b1**2 - 4.0 * b2 * b0)) / (2.0 * b2)
    return 60.0 * n


def straight_running(params: SonNomotoParams, rpm: float = 70.0) -> tuple[np.ndarray, np.ndarray]:
    """Operating state and input of straight running at ``rpm`` (heading 0, at the origin).

    Returns
    -------
    x_op, u_op : ndarray
        In the order of :func:`.model.state_names` and the model's inputs (SI; ``n`` in rev/s).
    """
    names = state_names(params)
    x = np.zeros(len(names))
    x[names.index("u")] = straight_running_speed(params.data, rpm)
    x[names.index("n")] = rpm / 60.0
    u = np.zeros(3 if params.has_fins else 2)
    u[1] = rpm / 60.0
    return x, u
