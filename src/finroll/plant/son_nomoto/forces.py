"""The hull, propeller and rudder forces of [SN82], written once as CasADi expressions.

Dimensional inputs (SI), dimensional outputs (N, N m); the published prime polynomials inside
(:mod:`.data` for the sources and the prime system). With ``U = sqrt(u^2 + v^2)``,
``u' = u / U``, ``v' = v / U``, ``r' = r L / U``, ``p' = p L / U``:

- propeller: inflow ``u_P' = u' ((1 - w_p) + tau ((v' + x_p r')^2 + c_pv v' + c_pr r'))``,
  advance ratio ``J = u_P' U / (n D)``, ``K_T = K_T0 + K_T1 J``, thrust ``rho D^4 K_T n |n|``;
- rudder: inflow ``u_R' = u_P' epsilon sqrt(1 + 8 kappa K_T / (pi J^2))`` and
  ``v_R' = gamma_R v' + c_Rr r' + c_Rrrr r'^3 + c_Rrrv r'^2 v'``, angle of attack
  ``alpha_R = delta + atan(v_R' / u_R')``, normal force
  ``F_N' = -(6.13 Lambda / (Lambda + 2.25)) (A_R / L^2) (u_R'^2 + v_R'^2) sin(alpha_R)``;
- ``X' = sum X_terms + (1 - t) T' + c_RX F_N' sin(delta) + (m + m_y) v' r'``,
  ``Y' = sum Y_terms + (1 + a_H) F_N' cos(delta) - (m + m_x) u' r'``,
  ``K' = sum K_terms - (1 + a_H) z_R F_N' cos(delta) + m_x l_x u' r'``,
  ``N' = sum N_terms + (x_R + a_H x_H) F_N' cos(delta)``;
- the hydrostatic roll restoring ``-rho g nabla GM phi`` (linear, as printed), in N m.

The propeller's race term is kept real where the propeller windmills (``K_T < 0`` with a
small ``J``): the square root's argument is floored at 0 (never reached near straight running).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca

from finroll.plant.son_nomoto.data import SonNomotoData, monomial_powers

__all__ = ["HullForces", "hull_forces", "polynomial"]


@dataclass(frozen=True)
class HullForces:
    """Dimensional forces [N] and moments [N m] on the hull, with the rudder's and thrust.

    Attributes
    ----------
    X, Y, K, N : casadi.SX
        Surge and sway force, roll and yaw moment (restoring included in ``K``).
    thrust : casadi.SX
        Propeller thrust ``rho D^4 K_T n |n|`` [N].
    rudder_normal_force : casadi.SX
        ``F_N`` [N] (negative for a positive angle of attack).
    advance_ratio : casadi.SX
        ``J`` [-].
    """

    X: ca.SX
    Y: ca.SX
    K: ca.SX
    N: ca.SX
    thrust: ca.SX
    rudder_normal_force: ca.SX
    advance_ratio: ca.SX


def polynomial(table: Mapping[str, float], values: Mapping[str, ca.SX]) -> ca.SX:
    """``sum coefficient * monomial`` over a table of :mod:`.data` terms."""
    total: ca.SX = ca.SX(0)
    for term, coefficient in table.items():
        if coefficient == 0.0:
            continue
        product: ca.SX = ca.SX(coefficient)
        for symbol, power in monomial_powers(term).items():
            if power:
                product = product * values[symbol] ** power
        total = total + product
    return total


def hull_forces(
    data: SonNomotoData,
    u: ca.SX,
    v: ca.SX,
    r: ca.SX,
    p: ca.SX,
    phi: ca.SX,
    delta: ca.SX,
    n: ca.SX,
) -> HullForces:
    """The forces of the module's equations at the given motion, rudder and shaft.

    Parameters
    ----------
    data : SonNomotoData
        Published data.
    u, v, r, p, phi : casadi.SX
        Surge [m/s], sway [m/s], yaw rate [rad/s], roll rate [rad/s], roll [rad].
    delta : casadi.SX
        Rudder angle [rad].
    n : casadi.SX
        Shaft speed [rev/s], > 0.
    """
    d = data
    L = d.L
    U = ca.sqrt(u**2 + v**2)
    up, vp, rp, pp = u / U, v / U, r * L / U, p * L / U
    prime = {"u": up, "v": vp, "r": rp, "p": pp, "phi": phi}

    drift = (vp + d.x_p * rp) ** 2 + d.c_pv * vp + d.c_pr * rp
    u_P = up * ((1.0 - d.w_p) + d.tau * drift)
    J = u_P * U / (n * d.propeller_diameter)
    K_T = d.K_T0 + d.K_T1 * J
    race = ca.fmax(1.0 + 8.0 * d.kappa * K_T / (ca.pi * J**2), 0.0)
    u_R = u_P * d.epsilon * ca.sqrt(race)
    v_R = d.gamma_R * vp + d.c_Rr * rp + d.c_Rrrr * rp**3 + d.c_Rrrv * rp**2 * vp
    alpha_R = delta + ca.atan(v_R / u_R)
    F_N = -d.rudder_lift_slope * (d.rudder_area / L**2) * (u_R**2 + v_R**2) * ca.sin(alpha_R)
    thrust = d.rho * d.propeller_diameter**4 * K_T * n * ca.fabs(n)

    q = 0.5 * d.rho
    force_scale = q * L**2 * U**2
    moment_scale = q * L**3 * U**2
    X_p = polynomial(d.X, prime) + d.c_RX * F_N * ca.sin(delta) + (d.m + d.my) * vp * rp
    Y_p = polynomial(d.Y, prime) + (1.0 + d.a_H) * F_N * ca.cos(delta) - (d.m + d.mx) * up * rp
    K_p = (
        polynomial(d.K, prime) - (1.0 + d.a_H) * d.z_R * F_N * ca.cos(delta) + d.mx * d.lx * up * rp
    )
    N_p = polynomial(d.N, prime) + (d.x_R + d.a_H * d.x_H) * F_N * ca.cos(delta)
    return HullForces(
        X=X_p * force_scale + (1.0 - d.thrust_deduction) * thrust,
        Y=Y_p * force_scale,
        K=K_p * moment_scale - d.displacement * d.GM * phi,
        N=N_p * moment_scale,
        thrust=thrust,
        rudder_normal_force=F_N * force_scale,
        advance_ratio=J,
    )
