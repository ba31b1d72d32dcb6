"""The published data of the Son & Nomoto (1982) high-speed container ship, with sources.

Sources
-------
[SN82]
    K. Son and K. Nomoto (1982). On the coupled motion of steering and rolling of a high speed
    container ship. Naval Architecture and Ocean Engineering 20: 73-83 (from J. Soc. Naval
    Architects of Japan 150, 1981). The hull's nonlinear manoeuvring derivatives, the
    propeller and rudder model, and the main dimensions.
[F21]
    T. I. Fossen (2021). Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed.,
    Wiley: the model restated with these values, and its linear version (Appendix D, eq. D.13)
    ``M' nu' + N' nu + G' eta = b' delta``, which his MSS toolbox carries as ``container``
    and ``Lcontainer`` (with the rudder limits, the shaft model and the RRD examples).

Non-dimensional quantities use the "prime" system of [SN82]: speeds over ``U``, rates over
``U / L``, forces over ``rho L^2 U^2 / 2``, moments over ``rho L^3 U^2 / 2``, masses over
``rho L^3 / 2``, moments of inertia over ``rho L^5 / 2``, lengths over ``L``. Each field says
its unit; ``[-]`` marks a prime (non-dimensional) value. Every value is the printed one;
``docs/son-nomoto.md`` tabulates them with their meaning.

The hull force polynomials are tables ``{term: coefficient}``: a term names its monomial in
the prime sway speed ``v``, yaw rate ``r``, roll rate ``p`` and roll angle ``phi``, e.g.
``"vvr"`` is ``v^2 r`` and ``"rphiphi"`` is ``r phi^2``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

__all__ = ["PUBLISHED_LINEAR", "SON_NOMOTO", "PublishedLinear", "SonNomotoData", "monomial_powers"]


def _table(**terms: float) -> Mapping[str, float]:
    return MappingProxyType(dict(terms))


@dataclass(frozen=True)
class SonNomotoData:
    """The ship's data as [SN82] print them (via [F21]).

    Attributes
    ----------
    L, B, d, d_fore, d_aft : float [m]
        Length between perpendiculars, beam, mean draft, draft fore and aft.
    volume : float [m^3]
        Displaced volume ``nabla``.
    KM, KB, GM : float [m]
        Transverse metacentre and centre of buoyancy above the keel; metacentric height.
    rho, g : float [kg/m^3, m/s^2]
        Sea-water density and gravity.
    rudder_area, rudder_aspect_ratio : float [m^2, -]
        Rudder area ``A_R`` and aspect ratio ``Lambda``.
    propeller_diameter : float [m]
        ``D``.
    thrust_deduction : float [-]
        ``t``.
    m, mx, my : float [-]
        Mass and the surge and sway added masses.
    Ix, Jx, Iz, Jz : float [-]
        Roll and yaw moments of inertia and their added parts.
    alpha_y, lx, ly : float [-]
        Sway-yaw added-mass coupling ratio, and the heights of the surge and sway added-mass
        centres (the roll couplings ``mx lx u r`` and ``-my ly``).
    X, Y, K, N : Mapping[str, float] [-]
        Hull surge, sway, roll and yaw derivatives (tables of terms, see the module).
    kappa, epsilon, w_p, tau, x_p, c_pv, c_pr : float [-]
        Propeller race (``k``), rudder inflow ratio, wake fraction at the propeller and its
        growth with the drift at the propeller, the propeller's position, two more wake terms
        (zero here).
    gamma_R, c_Rr, c_Rrrr, c_Rrrv : float [-]
        Flow straightening of the rudder's inflow angle ``v_R``.
    c_RX, a_H, x_R, x_H, z_R : float [-]
        Rudder drag factor, hull interaction factor and its position, rudder position and
        the height of its centre of pressure below the centre of gravity.
    K_T0, K_T1 : float [-]
        Open-water thrust coefficient ``K_T = K_T0 + K_T1 J``.
    rudder_lift_gain, rudder_lift_offset : float [-]
        The rudder normal-force slope ``6.13 Lambda / (Lambda + 2.25)`` (Fujii's formula).
    shaft_time_gain : float [s rev/s]
        Shaft time constant ``T_m = shaft_time_gain / n`` above ``shaft_n_low``.
    shaft_n_low : float [rev/s]
        Below it ``T_m`` stays at ``shaft_time_gain / shaft_n_low`` (18.83 s).
    shaft_n_max : float [rev/s]
        Largest shaft speed, 160 rpm.
    """

    L: float = 175.0
    B: float = 25.40
    d: float = 8.50
    d_fore: float = 8.00
    d_aft: float = 9.00
    volume: float = 21222.0
    KM: float = 10.39
    KB: float = 4.6154
    GM: float = 0.3
    rho: float = 1025.0
    g: float = 9.81
    rudder_area: float = 33.0376
    rudder_aspect_ratio: float = 1.8219
    propeller_diameter: float = 6.533
    thrust_deduction: float = 0.175
    m: float = 0.00792
    mx: float = 0.000238
    my: float = 0.007049
    Ix: float = 0.0000176
    Jx: float = 0.0000034
    Iz: float = 0.000456
    Jz: float = 0.000419
    alpha_y: float = 0.05
    lx: float = 0.0313
    ly: float = 0.0313
    X: Mapping[str, float] = field(
        default_factory=lambda: _table(
            uu=-0.0004226, vr=-0.00311, rr=0.00020, phiphi=-0.00020, vv=-0.00386
        )
    )
    Y: Mapping[str, float] = field(
        default_factory=lambda: _table(
            v=-0.0116,
            r=0.00242,
            p=0.0,
            phi=-0.000063,
            vvv=-0.109,
            rrr=0.00177,
            vvr=0.0214,
            vrr=-0.0405,
            vvphi=0.04605,
            vphiphi=0.00304,
            rrphi=0.009325,
            rphiphi=-0.001368,
        )
    )
    K: Mapping[str, float] = field(
        default_factory=lambda: _table(
            v=0.0003026,
            r=-0.000063,
            p=-0.0000075,
            phi=-0.000021,
            vvv=0.002843,
            rrr=-0.0000462,
            vvr=-0.000588,
            vrr=0.0010565,
            vvphi=-0.0012012,
            vphiphi=-0.0000793,
            rrphi=-0.000243,
            rphiphi=0.00003569,
        )
    )
    N: Mapping[str, float] = field(
        default_factory=lambda: _table(
            v=-0.0038545,
            r=-0.00222,
            p=0.000213,
            phi=-0.0001424,
            vvv=0.001492,
            rrr=-0.00229,
            vvr=-0.0424,
            vrr=0.00156,
            vvphi=-0.019058,
            vphiphi=-0.0053766,
            rrphi=-0.0038592,
            rphiphi=0.0024195,
        )
    )
    kappa: float = 0.631
    epsilon: float = 0.921
    w_p: float = 0.184
    tau: float = 1.09
    x_p: float = -0.526
    c_pv: float = 0.0
    c_pr: float = 0.0
    gamma_R: float = 0.088
    c_Rr: float = -0.156
    c_Rrrr: float = -0.275
    c_Rrrv: float = 1.96
    c_RX: float = 0.71
    a_H: float = 0.237
    x_R: float = -0.5
    x_H: float = -0.48
    z_R: float = 0.033
    K_T0: float = 0.527
    K_T1: float = -0.455
    rudder_lift_gain: float = 6.13
    rudder_lift_offset: float = 2.25
    shaft_time_gain: float = 5.65
    shaft_n_low: float = 0.3
    shaft_n_max: float = 160.0 / 60.0

    @property
    def displacement(self) -> float:
        """Weight ``rho g nabla`` [N]."""
        return self.rho * self.g * self.volume

    @property
    def rudder_lift_slope(self) -> float:
        """Rudder normal-force slope ``6.13 Lambda / (Lambda + 2.25)`` [1/rad]."""
        lam = self.rudder_aspect_ratio
        return self.rudder_lift_gain * lam / (lam + self.rudder_lift_offset)

    def mass_matrix(self) -> np.ndarray:
        """Dimensional rigid-body plus added mass of ``[v, p, r]`` [kg, kg m, kg m^2].

        Constant: each prime entry times ``rho L^k / 2`` with k = 3 (sway), 4 (the sway-roll
        ``-my ly`` and sway-yaw ``my alpha_y`` couplings), 5 (roll and yaw inertia).
        """
        q, L = 0.5 * self.rho, self.L
        m22, m32, m42 = self.m + self.my, -self.my * self.ly, self.my * self.alpha_y
        m33, m44 = self.Ix + self.Jx, self.Iz + self.Jz
        return np.array(
            [
                [m22 * q * L**3, m32 * q * L**4, m42 * q * L**4],
                [m32 * q * L**4, m33 * q * L**5, 0.0],
                [m42 * q * L**4, 0.0, m44 * q * L**5],
            ]
        )

    def surge_mass(self) -> float:
        """Dimensional ``m + mx`` [kg]."""
        return (self.m + self.mx) * 0.5 * self.rho * self.L**3


SON_NOMOTO = SonNomotoData()


def monomial_powers(term: str) -> dict[str, int]:
    """The powers of ``u``, ``v``, ``r``, ``p``, ``phi`` in a term name, e.g. ``"vvphi"``."""
    powers = {"u": 0, "v": 0, "r": 0, "p": 0, "phi": 0}
    i = 0
    while i < len(term):
        if term.startswith("phi", i):
            powers["phi"] += 1
            i += 3
        elif term[i] in powers:
            powers[term[i]] += 1
            i += 1
        else:
            raise ValueError(f"term {term!r}: unknown symbol at {term[i:]!r}")
    return powers


@dataclass(frozen=True)
class PublishedLinear:
    """The linear model of [F21] (Appendix D, eq. D.13; MSS ``Lcontainer``).

    ``T M' T^-1 nu' + (U/L) T N' T^-1 nu + (U/L)^2 T G' T^-1 eta = (U^2/L) T b' delta`` with
    ``nu = [v, r, p]``, ``eta = [y, psi, phi]`` and ``T = diag(1, 1/L, 1/L)``. The matrices are
    prime values [-] printed for the service speed ``U0`` = 7 m/s (``Lcontainer``'s default;
    ``G'`` holds the restoring ``W GM'`` with ``W = rho g nabla / (rho L^2 U^2 / 2)`` at that
    speed).
    """

    U0: float = 7.0
    M: np.ndarray = field(
        default_factory=lambda: np.array(
            [
                [0.01497, 0.0003525, -0.0002205],
                [0.0003525, 0.000875, 0.0],
                [-0.0002205, 0.0, 0.0000210],
            ]
        )
    )
    N: np.ndarray = field(
        default_factory=lambda: np.array(
            [
                [0.012035, 0.00522, 0.0],
                [0.0038436, 0.00243, -0.000213],
                [-0.000314, 0.0000692, 0.0000075],
            ]
        )
    )
    G: np.ndarray = field(
        default_factory=lambda: np.array(
            [[0.0, 0.0, 0.0000704], [0.0, 0.0, 0.0001468], [0.0, 0.0, 0.0004966]]
        )
    )
    b: np.ndarray = field(default_factory=lambda: np.array([-0.002578, 0.00126, 0.0000855]))

    def state_matrices(self, U: float, L: float = SON_NOMOTO.L) -> tuple[np.ndarray, np.ndarray]:
        """``A`` (of ``[v, r, p, phi]``) and ``B`` (of ``delta``) in SI at speed ``U`` [m/s].

        Parameters
        ----------
        U : float [m/s]
            Speed at which the prime matrices are given dimension (the printed ``G'`` stays
            the 7 m/s value: that is the published model).
        L : float [m]
            Length.
        """
        T = np.diag([1.0, 1.0 / L, 1.0 / L])
        Ti = np.diag([1.0, L, L])
        Minv = np.linalg.inv(T @ self.M @ Ti)
        A11 = -Minv @ ((U / L) * T @ self.N @ Ti)
        A12 = -Minv @ ((U / L) ** 2 * T @ self.G @ Ti)
        B1 = Minv @ ((U**2 / L) * T @ self.b)
        A = np.zeros((4, 4))
        A[:3, :3] = A11
        A[:3, 3] = A12[:, 2]
        A[3, 2] = 1.0  # phi' = p
        B = np.concatenate([B1, [0.0]])
        return A, B


PUBLISHED_LINEAR = PublishedLinear()
