"""A second implementation of the Son & Nomoto container ship, made for the tests (issue 23).

Written from the published equations (Son & Nomoto 1982 as restated by Fossen 2021, see
docs/son-nomoto.md), not from finroll's modules: plain NumPy and SciPy, the equations in the
prime system (forces over rho L^2 U^2 / 2, accelerations back to SI with U^2 / L), the mass
matrix solved per evaluation, the rudder servo as the rate-clipped first-order law
``delta' = clip((clip(delta_c) - delta) / T_R, +-rate)``, and ``solve_ivp`` (DOP853, tight
tolerances, exact event times for the zig-zag reversals and the heading marks). It imports
nothing from finroll: the coefficients are typed in again below.

State ``[u, v, r, x, y, psi, p, phi, delta, n]`` (SI, ``n`` in rev/s), as finroll's.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

L, RHO, G = 175.0, 1025.0, 9.81
NABLA, GM, D_PROP, T_DED = 21222.0, 0.3, 6.533, 0.175
A_R, ASPECT = 33.0376, 1.8219
M_, MX, MY = 0.00792, 0.000238, 0.007049
IX, JX, IZ, JZ = 0.0000176, 0.0000034, 0.000456, 0.000419
ALPHA_Y, LX, LY = 0.05, 0.0313, 0.0313
# surge
XUU, XVR, XRR, XPHIPHI, XVV = -0.0004226, -0.00311, 0.00020, -0.00020, -0.00386
# sway, roll, yaw: [v, r, p, phi, vvv, rrr, vvr, vrr, vvphi, vphiphi, rrphi, rphiphi]
YC = [
    -0.0116,
    0.00242,
    0.0,
    -0.000063,
    -0.109,
    0.00177,
    0.0214,
    -0.0405,
    0.04605,
    0.00304,
    0.009325,
    -0.001368,
]
KC = [
    0.0003026,
    -0.000063,
    -0.0000075,
    -0.000021,
    0.002843,
    -0.0000462,
    -0.000588,
    0.0010565,
    -0.0012012,
    -0.0000793,
    -0.000243,
    0.00003569,
]
NC = [
    -0.0038545,
    -0.00222,
    0.000213,
    -0.0001424,
    0.001492,
    -0.00229,
    -0.0424,
    0.00156,
    -0.019058,
    -0.0053766,
    -0.0038592,
    0.0024195,
]
KAPPA, EPS, XR, WP, TAU, XP = 0.631, 0.921, -0.5, 0.184, 1.09, -0.526
GAMMA_R, CRR, CRRRR, CRRRV, CRX, AH, ZR, XH = 0.088, -0.156, -0.275, 1.96, 0.71, 0.237, 0.033, -0.48
T_RUDDER = 1.0


def _lateral(c: list[float], v: float, r: float, p: float, phi: float) -> float:
    terms = [
        v,
        r,
        p,
        phi,
        v**3,
        r**3,
        v * v * r,
        v * r * r,
        v * v * phi,
        v * phi * phi,
        r * r * phi,
        r * phi * phi,
    ]
    return float(np.dot(c, terms))


def prime_forces(state: np.ndarray) -> tuple[float, float, float, float, float]:
    """Prime ``X', Y', K', N'`` (restoring included in ``K'``) and the speed ``U`` [m/s]."""
    u_, v_, r_, _, _, _, p_, phi, delta, n = state
    U = math.hypot(u_, v_)
    u, v, r, p = u_ / U, v_ / U, r_ * L / U, p_ * L / U
    u_p = u * ((1 - WP) + TAU * (v + XP * r) ** 2)
    J = u_p * U / (n * D_PROP)
    KT = 0.527 - 0.455 * J
    u_r = u_p * EPS * math.sqrt(1 + 8 * KAPPA * KT / (math.pi * J**2))
    v_r = GAMMA_R * v + CRR * r + CRRRR * r**3 + CRRRV * r**2 * v
    angle = delta + math.atan(v_r / u_r)
    FN = -(6.13 * ASPECT / (ASPECT + 2.25)) * (A_R / L**2) * (u_r**2 + v_r**2) * math.sin(angle)
    thrust = 2 * D_PROP**4 / (U**2 * L**2) * KT * n * abs(n)
    W = RHO * G * NABLA / (0.5 * RHO * L**2 * U**2)
    X = (
        XUU * u * u
        + (1 - T_DED) * thrust
        + XVR * v * r
        + XVV * v * v
        + XRR * r * r
        + XPHIPHI * phi * phi
        + CRX * FN * math.sin(delta)
        + (M_ + MY) * v * r
    )
    Y = _lateral(YC, v, r, p, phi) + (1 + AH) * FN * math.cos(delta) - (M_ + MX) * u * r
    K = (
        _lateral(KC, v, r, p, phi)
        - (1 + AH) * ZR * FN * math.cos(delta)
        + MX * LX * u * r
        - W * (GM / L) * phi
    )
    N = _lateral(NC, v, r, p, phi) + (XR + AH * XH) * FN * math.cos(delta)
    return X, Y, K, N, U


def rudder_rate(delta: float, delta_c: float, limit: float, rate: float) -> float:
    target = min(max(delta_c, -limit), limit)
    return min(max((target - delta) / T_RUDDER, -rate), rate)


def derivative(
    state: np.ndarray, delta_c: float, n_c: float, limit: float, rate: float, servo: bool = True
) -> np.ndarray:
    """State derivative; ``servo=False`` gives the smooth (unlimited) rudder servo."""
    u_, v_, r_, _, _, psi, p_, phi, delta, n = state
    X, Y, K, N, U = prime_forces(state)
    mass = np.array(
        [[M_ + MY, -MY * LY, MY * ALPHA_Y], [-MY * LY, IX + JX, 0.0], [MY * ALPHA_Y, 0.0, IZ + JZ]]
    )
    vdot_p, pdot_p, rdot_p = np.linalg.solve(mass, [Y, K, N])
    d_delta = rudder_rate(delta, delta_c, limit, rate) if servo else (delta_c - delta) / T_RUDDER
    n_c = min(max(n_c, 0.3), 160 / 60) if servo else n_c
    return np.array(
        [
            X / (M_ + MX) * U**2 / L,
            vdot_p * U**2 / L,
            rdot_p * U**2 / L**2,
            u_ * math.cos(psi) - v_ * math.sin(psi) * math.cos(phi),
            u_ * math.sin(psi) + v_ * math.cos(psi) * math.cos(phi),
            r_ * math.cos(phi),
            pdot_p * U**2 / L**2,
            p_,
            d_delta,
            (n_c - n) * max(n, 0.3) / 5.65,
        ]
    )


def straight_speed(rpm: float) -> float:
    """Straight-running speed by root finding on the surge equation (not the closed form)."""
    from scipy.optimize import brentq

    n = rpm / 60

    def surge(u: float) -> float:
        return prime_forces(np.array([u, 0, 0, 0, 0, 0, 0, 0, 0, n]))[0]

    return brentq(surge, 1.0, 20.0, xtol=1e-13)


def initial(rpm: float) -> np.ndarray:
    return np.array([straight_speed(rpm), 0, 0, 0, 0, 0, 0, 0, 0, rpm / 60])


def _options() -> dict:
    return {"method": "DOP853", "rtol": 1e-10, "atol": 1e-10, "max_step": 0.5}


def run(x0, delta_c, rpm, t_end, limit, rate, t_eval=None):
    """Hold the commands from ``x0`` for ``t_end`` seconds."""
    return solve_ivp(
        lambda t, s: derivative(s, delta_c, rpm / 60, limit, rate),
        (0, t_end),
        x0,
        t_eval=t_eval,
        dense_output=True,
        **_options(),
    )


def turning_circle(delta: float, rpm: float, limit: float, rate: float) -> dict[str, float]:
    """Advance, transfer, tactical diameter at exact heading events; steady values at 540 deg."""
    x0 = initial(rpm)
    marks = {}
    events = []
    for k, target in enumerate((math.pi / 2, math.pi, 3 * math.pi)):
        ev = (lambda tt: lambda t, s: abs(s[5]) - tt)(target)
        ev.terminal = k == 2
        events.append(ev)
    sol = solve_ivp(
        lambda t, s: derivative(s, delta, rpm / 60, limit, rate),
        (0, 5000),
        x0,
        events=events,
        **_options(),
    )
    s90, s180, s540 = (sol.y_events[i][0] for i in range(3))
    marks["advance"] = s90[3]
    marks["transfer"] = abs(s90[4])
    marks["tactical_diameter"] = abs(s180[4])
    U = math.hypot(s540[0], s540[1])
    marks["steady_diameter"] = 2 * U / abs(s540[2])
    marks["steady_heel"] = s540[7]
    marks["steady_speed"] = U
    marks["speed_loss"] = 1 - U / x0[0]
    return marks


def zigzag(
    delta: float, switch: float, rpm: float, limit: float, rate: float, reversals: int = 3
) -> dict[str, float]:
    """Overshoots and period with the rudder reversed at the exact switching times."""
    x, t0, cmd = initial(rpm), 0.0, delta
    switches, peaks = [], []
    for _ in range(reversals + 1):
        sign = math.copysign(1.0, cmd)

        def cross(t, s, sign=sign):
            return sign * s[5] - switch

        cross.terminal, cross.direction = True, 1.0
        sol = solve_ivp(
            lambda t, s, c=cmd: derivative(s, c, rpm / 60, limit, rate),
            (t0, t0 + 2000),
            x,
            events=[cross],
            dense_output=True,
            **_options(),
        )
        if switches:  # the largest excursion since the previous reversal
            tt = np.linspace(t0, sol.t[-1], 20001)
            peaks.append(np.max(np.abs(sol.sol(tt)[5])) - switch)
        t0, x = sol.t_events[0][0], sol.y_events[0][0]
        switches.append(t0)
        cmd = -cmd
    return {
        "first_overshoot": peaks[0],
        "second_overshoot": peaks[1],
        "period": switches[2] - switches[0],
        "time_to_first_switch": switches[0],
    }
