"""Waves: the regular and irregular seas and the wave roll moment.

Sources (restated in docs/seakeeping.md):

* Spectra (ITTC / Bretschneider, JONSWAP) and the encounter frequency
  ``w_e = w - w^2 U cos(chi) / g``: :mod:`finroll.plant.spectra` (re-exported here).
* Sea states: Bales (1983), North Atlantic annual statistics, WMO sea state codes 4-7
  (:mod:`finroll.plant.sea_states`).
* Wave roll moment: the paper's eq. (12) ``Ixx w_e^2 alpha`` (Malekizade et al. 2016), or the
  Froude-Krylov moment ``r Delta GM alpha`` for a ship small against the wavelength, written
  once in :func:`moment_per_slope` and used by both seas, their time series and their moment
  spectra.

Both seas answer the :class:`~finroll.plant.sea.Sea` protocol: the roll moment at any times,
its one-sided spectrum at given encounter frequencies (:meth:`IrregularSea.moment_spectrum`,
:meth:`RegularWave.moment_spectrum`, binned the same way), the peak encounter frequency and
whether the sea is one regular wave.

Spectra are one-sided [m^2 s/rad], omega in rad/s. Heading chi [rad]: 0 following sea, pi head
sea, pi/2 beam sea.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from finroll import validate
from finroll.plant.sea_states import SEA_STATES, SeaState, sea_state
from finroll.plant.spectra import (
    _GAMMA,
    GAMMA_RANGE,
    SPECTRA,
    encounter_frequency,
    ittc_spectrum,
    jonswap_spectrum,
    spectrum,
)
from finroll.units import G
from finroll.validate import NON_NEGATIVE, POSITIVE, Interval

__all__ = [
    "GAMMA_RANGE",
    "MOMENT_MODELS",
    "SEA_STATES",
    "SLOPE_RANGE",
    "SPECTRA",
    "IrregularSea",
    "RegularWave",
    "SeaState",
    "encounter_frequency",
    "ittc_spectrum",
    "jonswap_spectrum",
    "moment_per_slope",
    "sea_state",
    "spectrum",
]

#: The wave roll moment models of :class:`RegularWave` and :class:`IrregularSea`.
MOMENT_MODELS = ("paper", "froude-krylov")
#: Range of the regular wave's slope [rad] (a scenario's ``sea.slope_amplitude_rad`` takes it).
SLOPE_RANGE = Interval(0.0, 0.5, hi_open=True)
_SLOPE = SLOPE_RANGE
#: Largest number of array elements evaluated at once in a sum over wave components.
_CHUNK_ELEMENTS = 500_000


def moment_per_slope(model: str, ship: Any, omega_e: ArrayLike) -> float | np.ndarray:
    """The wave roll moment per radian of effective wave slope [N m/rad]: the moment model.

    ``"paper"`` (eq. 12): ``Ixx w_e^2``, equal to Froude-Krylov near roll resonance but
    growing as w_e^2 away from it (the moment as w_e^4 with the slope's w^2). ``"froude-krylov"``:
    ``r Delta GM``, the same at every frequency (a float). ``ship`` has ``Ixx`` [kg m^2]
    (rigid body, no added inertia), ``Delta`` [N], ``GM`` [m] and ``wave_slope_coefficient``
    r [-]; ``omega_e`` [rad/s] the encounter frequencies (a float or an array).
    """
    if model == "paper":
        if np.ndim(omega_e) == 0:
            return float(ship.Ixx * float(omega_e) ** 2)  # type: ignore[arg-type]
        return ship.Ixx * np.asarray(omega_e, dtype=float) ** 2
    return float(ship.wave_slope_coefficient * ship.Delta * ship.GM)


def _binned(we: np.ndarray, freq: np.ndarray, power: np.ndarray) -> np.ndarray:
    """Variance ``power`` at frequencies ``freq`` as a one-sided spectrum on bins centred on
    the increasing grid ``we`` [rad/s]: variance per bin over the bin width (first bin from 0)."""
    we = np.asarray(we, dtype=float)
    mid = 0.5 * (we[1:] + we[:-1])
    edges = np.concatenate([[0.0], mid, [we[-1] + 0.5 * (we[-1] - we[-2])]])
    hist, _ = np.histogram(freq, bins=edges, weights=power)
    return hist / np.diff(edges)


def _positive(omega: float) -> float | None:
    """``|omega|``, or None when it is zero (a following sea as fast as the waves)."""
    omega = abs(float(omega))
    return omega if omega > 0.0 else None


def _check_heading_speed(heading: Any, speed: Any) -> None:
    validate.real("heading", heading, unit="rad")
    validate.real("speed", speed, NON_NEGATIVE, "m/s")


@dataclass(frozen=True)
class RegularWave:
    """The paper's regular wave (eqs. 12-13).

    Effective wave slope ``alpha(t) = alpha_max sin(chi) cos(w_e t)``.

    Parameters
    ----------
    omega : float [rad/s]
        Wave frequency, > 0.
    slope_amplitude : float [rad]
        Maximum wave slope alpha_max, in [0, 0.5).
    heading, speed : float [rad, m/s]
        Wave heading chi (0 following, pi head, pi/2 beam sea) and ship speed (>= 0).
    moment_model : {"paper", "froude-krylov"}
        Roll moment model, see :meth:`roll_moment`. The default is ``"paper"`` (eq. 12), to
        reproduce the paper.
    """

    omega: float
    slope_amplitude: float
    heading: float = np.pi / 2
    speed: float = 0.0
    moment_model: str = "paper"

    def __post_init__(self) -> None:
        validate.real("omega", self.omega, POSITIVE, "rad/s")
        validate.real("slope_amplitude", self.slope_amplitude, _SLOPE, "rad")
        _check_heading_speed(self.heading, self.speed)
        validate.choice("moment_model", self.moment_model, MOMENT_MODELS)

    #: One sinusoid: a line spectrum (the :class:`~finroll.plant.sea.Sea` protocol).
    regular = True

    @property
    def omega_e(self) -> float:
        """Encounter frequency [rad/s]."""
        return float(encounter_frequency(self.omega, self.speed, self.heading))

    @property
    def peak_encounter_frequency(self) -> float | None:
        """``|omega_e|`` [rad/s]; None when it is zero."""
        return _positive(self.omega_e)

    @property
    def top_frequency(self) -> float:
        """The larger of ``omega`` and ``|omega_e|`` [rad/s]: a grid to it holds the line."""
        return max(abs(self.omega_e), self.omega)

    def slope(self, t: ArrayLike) -> np.ndarray:
        """Effective roll wave slope ``alpha_max sin(chi) cos(w_e t)`` [rad] at times ``t`` [s]."""
        amp = self.slope_amplitude * np.sin(self.heading)
        return amp * np.cos(self.omega_e * np.asarray(t, dtype=float))

    def roll_moment(self, t: ArrayLike, ship: Any) -> np.ndarray:
        """Wave roll moment [N m] at times ``t`` [s]: :func:`moment_per_slope` at ``omega_e``
        times :meth:`slope` (``"paper"``, eq. 12, by default here)."""
        return moment_per_slope(self.moment_model, ship, self.omega_e) * self.slope(t)

    def moment_spectrum(self, we: ArrayLike, ship: Any) -> np.ndarray:
        """One-sided spectrum of the roll moment [N^2 m^2 s/rad] on bins centred on ``we``.

        A line: the variance ``A^2 / 2`` of the moment amplitude ``A`` in the bin holding
        ``|omega_e|``, over its width (zero elsewhere; bins as
        :meth:`IrregularSea.moment_spectrum`).
        """
        variance = 0.5 * float(self.roll_moment(0.0, ship)) ** 2
        return _binned(np.asarray(we, float), np.array([abs(self.omega_e)]), np.array([variance]))


def _sum_cos(t: ArrayLike, omega: np.ndarray, phase: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """``sum_i coef_i cos(omega_i t + phase_i)``, vectorised in chunks of t (bounded memory).

    On a uniform time grid (what the harness asks for) each chunk of ``m`` samples starting at
    ``t_c`` is ``Re(E @ (coef exp(i (omega t_c + phase))))`` with the fixed matrix
    ``E = exp(i omega dt k)``, ``k < m``: one complex matrix-vector product per chunk instead of
    ``m`` cosines per component. Every factor is computed directly (no recurrence), so it
    agrees with the direct sum to rounding.
    """
    t = np.asarray(t, dtype=float)
    flat = t.ravel()
    out = np.empty(flat.shape)
    rows = max(1, _CHUNK_ELEMENTS // max(1, omega.size))
    if _is_uniform(flat) and flat.size > 2 * rows:
        dt = flat[1] - flat[0]
        base = np.exp(1j * np.multiply.outer(dt * np.arange(rows), omega))
        for start in range(0, flat.size, rows):
            m = min(rows, flat.size - start)
            weights = coef * np.exp(1j * (omega * flat[start] + phase))
            out[start : start + m] = (base[:m] @ weights).real
        return out.reshape(t.shape)
    for start in range(0, flat.size, rows):
        tc = flat[start : start + rows]
        out[start : start + rows] = np.cos(np.multiply.outer(tc, omega) + phase) @ coef
    return out.reshape(t.shape)


def _is_uniform(t: np.ndarray) -> bool:
    """True for an increasing grid of constant step (to 1e-9 of the step)."""
    if t.size < 3:
        return False
    step = np.diff(t)
    return bool(step[0] > 0 and np.all(np.abs(step - step[0]) <= 1e-9 * step[0]))


@dataclass(frozen=True)
class IrregularSea:
    """Irregular long-crested sea synthesised as a sum of components (seeded).

    ``eta(t) = sum a_i cos(w_e,i t + eps_i + pi/2)`` (a quarter period ahead of the slope,
    :meth:`slope`) with ``a_i = sqrt(2 S(w_i) dw)``. ``[omega_min,
    omega_max]`` is cut into ``n_components`` equal bins of width ``domega``; ``w_i`` is drawn
    uniformly inside bin i so that the record does not repeat after ``2 pi / domega``; the
    phases ``eps_i`` are uniform on [0, 2 pi). Both come from ``np.random.default_rng(seed)``:
    the same parameters give identical numbers. Phases advance at the encounter frequency,
    which avoids the singular Jacobian of the spectrum transform in following seas.

    Parameters
    ----------
    Hs, Tp : float [m, s]
        Significant wave height (>= 0) and peak period (> 0; the modal period T0 for "ittc").
    spectrum, gamma : str, float [-]
        A key of :data:`SPECTRA`; JONSWAP peak enhancement factor in [1, 7] (ignored by "ittc").
    heading, speed : float [rad, m/s]
        Wave heading chi (0 following, pi head, pi/2 beam sea) and ship speed (>= 0).
    seed, n_components : int
        Seed of the random frequencies and phases (>= 0); number of components (>= 100).
    omega_min, omega_max : float [rad/s]
        Frequency band synthesised, ``0 < omega_min < omega_max``.
    moment_model : {"froude-krylov", "paper"}
        Roll moment model, see :meth:`roll_moment`; the default is ``"froude-krylov"``.

    Attributes
    ----------
    omega_i, omega_e_i, amplitude_i, phase_i : ndarray [rad/s, rad/s, m, rad]
        Component wave and encounter frequencies, amplitudes and phases (read-only arrays).
    domega : float [rad/s]
        Bin width.
    k_i, slope_amplitude_i : ndarray [rad/m, rad]
        Deep-water wavenumbers ``omega_i^2 / g``, effective slopes ``k_i a_i sin(chi)`` (signed).
    """

    #: A continuous spectrum (the :class:`~finroll.plant.sea.Sea` protocol).
    regular = False

    Hs: float
    Tp: float
    spectrum: str = "jonswap"
    gamma: float = 3.3
    heading: float = np.pi / 2
    speed: float = 0.0
    seed: int = 0
    n_components: int = 200
    omega_min: float = 0.2
    omega_max: float = 3.0
    moment_model: str = "froude-krylov"
    omega_i: np.ndarray = field(init=False, repr=False, compare=False)
    domega: float = field(init=False, repr=False, compare=False)
    amplitude_i: np.ndarray = field(init=False, repr=False, compare=False)
    phase_i: np.ndarray = field(init=False, repr=False, compare=False)
    omega_e_i: np.ndarray = field(init=False, repr=False, compare=False)
    k_i: np.ndarray = field(init=False, repr=False, compare=False)
    slope_amplitude_i: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        validate.real("Hs", self.Hs, NON_NEGATIVE, "m")
        validate.real("Tp", self.Tp, POSITIVE, "s")
        validate.choice("spectrum", self.spectrum, tuple(SPECTRA))
        validate.real("gamma", self.gamma, _GAMMA)
        _check_heading_speed(self.heading, self.speed)
        validate.integer("seed", self.seed, NON_NEGATIVE)
        n = validate.integer("n_components", self.n_components, Interval(100))
        w_lo = validate.real("omega_min", self.omega_min, POSITIVE, "rad/s")
        above_lo = Interval(w_lo, lo_open=True)  # "> omega_min"
        w_hi = validate.real("omega_max", self.omega_max, above_lo, "rad/s")
        validate.choice("moment_model", self.moment_model, MOMENT_MODELS)

        rng = np.random.default_rng(self.seed)
        dw = (w_hi - w_lo) / n
        w = w_lo + (np.arange(n) + rng.uniform(0.0, 1.0, n)) * dw
        phase = rng.uniform(0.0, 2.0 * np.pi, n)
        amp = np.sqrt(2.0 * spectrum(self.spectrum, w, self.Hs, self.Tp, self.gamma) * dw)
        k = w**2 / G
        object.__setattr__(self, "domega", dw)
        arrays = {"omega_i": w, "amplitude_i": amp, "phase_i": phase, "k_i": k}
        arrays["omega_e_i"] = encounter_frequency(w, self.speed, self.heading)
        arrays["slope_amplitude_i"] = k * amp * np.sin(self.heading)  # signed: port is < 0
        for name, value in arrays.items():
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @classmethod
    def from_sea_state(cls, code: int, **kw: Any) -> IrregularSea:
        """Sea with the mean Hs and most probable Tp of WMO ``code`` (keywords may override)."""
        ss = sea_state(code)
        return cls(**{"Hs": ss.Hs, "Tp": ss.Tp, **kw})

    def elevation(self, t: ArrayLike) -> np.ndarray:
        """Wave elevation ``sum a_i cos(w_e,i t + eps_i + pi/2)`` [m] at times ``t`` [s].

        A quarter period ahead of the slope, component by component (see :meth:`slope`).
        """
        return _sum_cos(t, self.omega_e_i, self.phase_i + np.pi / 2, self.amplitude_i)

    def slope(self, t: ArrayLike) -> np.ndarray:
        """Effective roll wave slope ``sum k_i a_i sin(chi) cos(w_e,i t + eps_i)`` [rad].

        The transverse slope of the elevation: for a wave travelling towards +y (starboard to
        port for ``chi`` = 90 deg), ``eta = a cos(w t - k y sin(chi) + eps + pi/2)`` and
        ``d eta / dy = k a sin(chi) cos(w t + eps)`` at the ship (``y = 0``), with the sign of
        ``sin chi`` (a sea from port, ``chi < 0``, tilts the other way, as
        :class:`RegularWave` does). ``eps_i`` (``phase_i``) is the phase of the slope, hence of
        the roll moment; the elevation leads it by 90 deg.
        """
        return _sum_cos(t, self.omega_e_i, self.phase_i, self.slope_amplitude_i)

    def roll_moment(self, t: ArrayLike, ship: Any) -> np.ndarray:
        """Wave roll moment [N m] at times ``t`` [s]: each component's slope times
        :func:`moment_per_slope` at its encounter frequency (``"froude-krylov"``, the same for
        every component, by default here; ``"paper"``, eq. 12 per component, grows as w_e^4
        away from roll resonance)."""
        c = moment_per_slope(self.moment_model, ship, self.omega_e_i)
        if np.ndim(c) == 0:  # one factor for the whole slope
            return c * self.slope(t)
        return _sum_cos(t, self.omega_e_i, self.phase_i, c * self.slope_amplitude_i)

    @property
    def peak_encounter_frequency(self) -> float | None:
        """The encounter frequency of the spectrum's peak ``2 pi / Tp`` [rad/s] (its absolute
        value); None when it is zero."""
        return _positive(encounter_frequency(2.0 * math.pi / self.Tp, self.speed, self.heading))

    @property
    def top_frequency(self) -> float:
        """The larger of ``omega_max`` and its ``|w_e|`` [rad/s]: the top of the band."""
        top = abs(float(encounter_frequency(self.omega_max, self.speed, self.heading)))
        return max(top, self.omega_max)

    def moment_spectrum(self, we: ArrayLike, ship: Any, n_fine: int = 20000) -> np.ndarray:
        """One-sided spectrum of the roll moment [N^2 m^2 s/rad] at encounter frequencies.

        ``tau = c alpha`` with the effective slope ``alpha = k a |sin chi|``, ``k = w^2 / g``
        and ``c`` of :func:`moment_per_slope`, so in absolute frequency the moment spectrum is
        ``c^2 (w^2/g)^2 sin^2(chi) S(w)``. It is mapped to encounter frequency by binning a fine
        grid of ``n_fine`` frequencies w on the bins centred on ``we`` (exact for any heading,
        also where w -> w_e is not one-to-one), inside the synthesis band ``[omega_min,
        omega_max]`` like the synthesised record. The nominal spectrum (Hs, Tp, gamma), never
        the seeded realisation.

        Parameters
        ----------
        we : array_like
            Increasing encounter frequencies [rad/s], > 0.
        ship : ShipParams
            The ship the moment acts on (as :meth:`roll_moment`).
        """
        w = np.linspace(self.omega_min, self.omega_max, n_fine)
        S = spectrum(self.spectrum, w, self.Hs, self.Tp, self.gamma)
        wei = np.abs(encounter_frequency(w, self.speed, self.heading))
        slope2 = (w**2 / G) ** 2 * math.sin(self.heading) ** 2 * S
        c2 = moment_per_slope(self.moment_model, ship, wei) ** 2
        power = c2 * slope2 * (w[1] - w[0])  # variance per fine bin
        return _binned(np.asarray(we, float), wei, power)
