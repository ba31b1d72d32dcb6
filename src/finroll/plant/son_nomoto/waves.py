"""Wave loads on the container ship: sway force, roll and yaw moment.

Two sea models, each giving ``loads(t)`` = ``[Y_w, K_w, N_w]`` [N, N m, N m] at times ``t``:

:class:`ShipIrregularSea`, a long-crested irregular sea (the spectra of
:mod:`finroll.plant.waves`), derived at the level of the 1-DOF model's Froude-Krylov roll
moment. For one component of amplitude ``a``, wavenumber ``k``, heading ``chi`` (0 following,
pi/2 beam sea from starboard) and phase ``theta = w_e t + eps``, the transverse wave slope at
a station ``x`` along the ship is ``alpha(x) = k a sin(chi) cos(theta - kappa x)`` with
``kappa = k cos(chi)`` (the 1-DOF slope, positive when the port side is higher). The
simplifications:

1. the pressure is that of the undisturbed wave (Froude-Krylov: no diffraction, no
   radiation; the hull's added mass would add about ``m_y / m`` = 0.89 of the sway force);
2. the hull is wall-sided and prismatic: section area ``nabla / L`` from ``-L/2`` to
   ``L/2``, draft ``d``; the pressure gradient decays as ``exp(-k z)`` over the draft;
3. the ship is small against the wave *across* its beam (the slope is uniform over ``B``,
   as in the 1-DOF model) but not along its length: the station-by-station sum is kept;
4. the wave's phase at the ship follows the nominal course and speed (yaw deviations and
   sway drift do not change it), as in the 1-DOF model.

Then, per component (``xi = kappa L / 2``, ``S0 = sin(xi) / xi``,
``S1 = (sin(xi) - xi cos(xi)) / xi^2``, ``D = (1 - exp(-k d)) / (k d)``):

- sway force ``Y_w = Delta D S0 k a sin(chi) cos(theta)`` (the displaced weight times the
  slope, toward the lower side: starboard when the port side is higher);
- roll moment ``K_w = r Delta GM S0 k a sin(chi) cos(theta)``: the 1-DOF Froude-Krylov moment
  ``r Delta GM alpha`` (``r`` the effective wave-slope coefficient) averaged over the length;
- yaw moment ``N_w = Delta D (L/2) S1 k a sin(chi) sin(theta)``: the sway force's moment
  about midships, zero in beam (``kappa = 0``) and head or following seas (``sin(chi) = 0``),
  largest in quartering and bow seas.

At ``xi -> 0`` (beam seas, or a short ship) ``K_w`` is the 1-DOF model's moment exactly.

:class:`NarrowbandRollSea`, the roll moment of [F21]'s RRD example (MSS ``exRRD2``): a
second-order filter ``K'' + 2 zeta w0 K' + w0^2 K = K_w w(t)`` of white noise, acting on the
prime roll moment only. The example integrates it with Euler steps of ``h`` = 0.05 s and a
unit normal sample per step, a white noise of intensity ``h``; finroll keeps that intensity
and the continuous filter (the variance ``K_w^2 h / (4 zeta w0^3)`` then does not depend on a
step; the example's own Euler recursion, less damped per step, has 1.33 times it) and
synthesises the stationary process as a seeded sum of cosines with the filter's one-sided
spectrum ``(h / pi) K_w^2 / ((w0^2 - w^2)^2 + (2 zeta w0 w)^2)``. The prime moment is given
dimension at the nominal speed, ``K = K' rho L^3 U^2 / 2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from finroll import validate
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.plant.waves import IrregularSea, _sum_cos
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = ["NarrowbandRollSea", "ShipIrregularSea", "length_factors", "load_coefficients"]


def length_factors(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``S0 = sin(xi) / xi`` and ``S1 = (sin(xi) - xi cos(xi)) / xi^2`` (series near 0)."""
    xi = np.asarray(xi, dtype=float)
    small = np.abs(xi) < 1e-4
    safe = np.where(small, 1.0, xi)
    s0 = np.where(small, 1.0 - xi**2 / 6.0, np.sin(safe) / safe)
    s1 = np.where(small, xi / 3.0 - xi**3 / 30.0, (np.sin(safe) - safe * np.cos(safe)) / safe**2)
    return s0, s1


def load_coefficients(ship: SonNomotoParams, k: np.ndarray, heading: float) -> np.ndarray:
    """``[Y_w, K_w, N_w]`` per radian of effective slope of components of wavenumbers ``k``
    [rad/m] at wave heading ``heading`` [rad], shape (3, len(k)) [N, N m, N m] (module
    docstring: ``Y_w`` and ``K_w`` in phase with the slope, ``N_w`` a quarter period behind)."""
    data = ship.data
    s0, s1 = length_factors(k * np.cos(heading) * data.L / 2.0)
    kd = k * data.d
    depth = np.where(kd > 1e-8, -np.expm1(-kd) / np.where(kd > 1e-8, kd, 1.0), 1.0)
    weight = ship.Delta
    return np.vstack(
        [
            weight * depth * s0,
            ship.wave_slope_coefficient * weight * data.GM * s0 * np.ones_like(k),
            weight * depth * (data.L / 2.0) * s1,
        ]
    )


@dataclass(frozen=True)
class ShipIrregularSea:
    """Sway force, roll and yaw moment of a long-crested irregular sea (module docstring).

    Parameters
    ----------
    sea : IrregularSea
        The components (spectrum, heading, speed, seed): the 1-DOF model's sea.
    ship : SonNomotoParams
        The ship (length, draft, displacement, GM, ``wave_slope_coefficient``).
    """

    sea: IrregularSea
    ship: SonNomotoParams
    coefficients: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        sea = self.sea  # slope: k a sin(chi), signed
        coef = load_coefficients(self.ship, sea.k_i, sea.heading) * sea.slope_amplitude_i
        coef.flags.writeable = False
        object.__setattr__(self, "coefficients", coef)

    def loads(self, t: ArrayLike) -> np.ndarray:
        """``[Y_w, K_w, N_w]`` [N, N m, N m] at times ``t`` [s], shape ``(3,) + shape(t)``."""
        w, eps = self.sea.omega_e_i, self.sea.phase_i
        c = self.coefficients
        return np.stack(
            [
                _sum_cos(t, w, eps, c[0]),
                _sum_cos(t, w, eps, c[1]),
                _sum_cos(t, w, eps - np.pi / 2.0, c[2]),  # sin(theta) = cos(theta - pi/2)
            ]
        )

    def roll_moment(self, t: ArrayLike, ship: object = None) -> np.ndarray:
        """The roll moment ``K_w`` [N m] alone (the 1-DOF :class:`~finroll.plant.sea.Sea` view)."""
        return _sum_cos(t, self.sea.omega_e_i, self.sea.phase_i, self.coefficients[1])


@dataclass(frozen=True)
class NarrowbandRollSea:
    """[F21]'s RRD-example roll moment: filtered white noise (module docstring).

    Parameters
    ----------
    speed : float [m/s]
        Speed giving the prime moment its dimension (the straight-running speed).
    ship : SonNomotoParams
        The ship (length, density).
    omega : float [rad/s]
        Filter frequency ``w0`` (the example's 1.0).
    zeta : float [-]
        Filter damping (0.1).
    gain : float [-]
        ``K_w`` on the prime moment (1e-4).
    noise_step : float [s]
        Step ``h`` of the example's Euler integration, which sets the noise intensity (0.05).
    seed, n_components : int
        Seed of the frequencies and phases; number of components.
    omega_min, omega_max : float [rad/s]
        Band synthesised.
    """

    speed: float
    ship: SonNomotoParams
    omega: float = 1.0
    zeta: float = 0.1
    gain: float = 1e-4
    noise_step: float = 0.05
    seed: int = 0
    n_components: int = 400
    omega_min: float = 0.02
    omega_max: float = 5.0
    omega_i: np.ndarray = field(init=False, repr=False, compare=False)
    phase_i: np.ndarray = field(init=False, repr=False, compare=False)
    amplitude_i: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        validate.real("speed", self.speed, POSITIVE, "m/s")
        w0 = validate.real("omega", self.omega, POSITIVE, "rad/s")
        zeta = validate.real("zeta", self.zeta, Interval(0.0, 1.0, lo_open=True))
        gain = validate.real("gain", self.gain, NON_NEGATIVE)
        h = validate.real("noise_step", self.noise_step, POSITIVE, "s")
        validate.integer("seed", self.seed, NON_NEGATIVE)
        n = validate.integer("n_components", self.n_components, Interval(100))
        lo = validate.real("omega_min", self.omega_min, POSITIVE, "rad/s")
        hi = validate.real("omega_max", self.omega_max, Interval(lo, lo_open=True), "rad/s")
        rng = np.random.default_rng(self.seed)
        dw = (hi - lo) / n
        w = lo + (np.arange(n) + rng.uniform(0.0, 1.0, n)) * dw
        phase = rng.uniform(0.0, 2.0 * np.pi, n)
        data = self.ship.data
        scale = 0.5 * data.rho * data.L**3 * self.speed**2
        amp = scale * np.sqrt(2.0 * self.prime_spectrum(w, w0, zeta, gain, h) * dw)
        for name, value in (("omega_i", w), ("phase_i", phase), ("amplitude_i", amp)):
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @staticmethod
    def prime_spectrum(w: np.ndarray, w0: float, zeta: float, gain: float, h: float) -> np.ndarray:
        """One-sided spectrum of the prime roll moment [s/rad]."""
        return (h / np.pi) * gain**2 / ((w0**2 - w**2) ** 2 + (2.0 * zeta * w0 * w) ** 2)

    def prime_variance(self) -> float:
        """Exact variance of the prime moment, ``K_w^2 h / (4 zeta w0^3)`` [-]."""
        return self.gain**2 * self.noise_step / (4.0 * self.zeta * self.omega**3)

    def loads(self, t: ArrayLike) -> np.ndarray:
        """``[0, K_w, 0]`` [N, N m, N m] at times ``t`` [s]."""
        k = self.roll_moment(t)
        return np.stack([np.zeros_like(k), k, np.zeros_like(k)])

    def roll_moment(self, t: ArrayLike, ship: object = None) -> np.ndarray:
        """The roll moment [N m] at times ``t`` [s]."""
        return _sum_cos(t, self.omega_i, self.phase_i, self.amplitude_i)
