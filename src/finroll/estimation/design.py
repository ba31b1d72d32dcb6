"""The wave models of a filter, registered with their designs from the sea (never its record).

Each entry of :data:`WAVE_MODELS` is a name (the ``wave_model`` option of ``kalman`` and
``ekf``), a one-line summary and the design that makes it from the sea's moment on the
controller's model (:class:`SeaMoment`: the :class:`~finroll.plant.sea.Sea` protocol, no type
tests):

* ``"resonator"``: the second-order resonator at the peak encounter frequency. A regular wave:
  at its encounter frequency, with the variance ``A^2 / 2`` of its moment amplitude A on the
  controller's model, ``zeta`` 0.01. An irregular sea: at the peak of its roll-moment
  spectrum, with the band's variance, ``zeta`` 0.05.
* ``"spectrum"``: the shaping filter of order ``order`` (4) fitted to the sea's roll-moment
  spectrum in encounter frequency (irregular seas only).
* ``"random-walk"``: one state, ``d' = white`` of intensity ``2 var w_peak``.
* ``"none"``: no wave state; the moment is white noise of the sea's variance.
* ``"auto"``: the resonator on a regular wave, the spectrum at sea, none in calm water.

Beside its wave model each filter allows a white roll-moment noise of intensity
``moment_noise_frac var Ts`` [N^2 m^2 s] (0.01 by default, 1.0 without a wave model): model
error and the part of the spectrum the model leaves out.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from finroll.errors import ScenarioError
from finroll.estimation.spectral_fit import fit_shaping_filter
from finroll.estimation.wave_models import WaveModel, none_model, random_walk, resonator
from finroll.plant.params import ShipParams
from finroll.plant.sea import Sea

__all__ = [
    "WAVE_MODELS",
    "SeaMoment",
    "WaveModelDesign",
    "design_wave_model",
    "moment_noise_intensity",
    "sea_moment_spectrum",
]

_GRID_POINTS = 1200


@functools.lru_cache(maxsize=8)
def sea_moment_spectrum(sea: Sea, ship: ShipParams) -> tuple[np.ndarray, np.ndarray]:
    """Encounter-frequency grid [rad/s] and the roll-moment spectrum of ``sea`` on ``ship``
    [N^2 m^2 s/rad] (1200 points from 0.005 rad/s to 1.05 times ``sea.top_frequency``)."""
    we = np.linspace(0.005, 1.05 * sea.top_frequency, _GRID_POINTS)
    S = np.asarray(sea.moment_spectrum(we, ship), dtype=float)
    S.flags.writeable = False
    return we, S


@functools.lru_cache(maxsize=8)
def _fitted(sea: Sea, ship: ShipParams, order: int) -> WaveModel:
    we, S = sea_moment_spectrum(sea, ship)
    return fit_shaping_filter(we, np.asarray(S), order)


@dataclass(frozen=True, eq=False)
class SeaMoment:
    """What a design reads of a sea: its moment on the controller's model.

    Attributes
    ----------
    sea : Sea
    ship : ShipParams
        The controller's model the moment acts on.
    variance : float
        Moment variance [N^2 m^2]: ``A^2 / 2`` of a regular wave, the band's of a spectrum.
    peak : float
        Peak encounter frequency [rad/s]: a regular wave's, the argmax of a spectrum's grid.
    zeta : float
        The resonator's default damping ratio on this sea (0.01 regular, 0.05 at sea).
    """

    sea: Sea
    ship: ShipParams
    variance: float
    peak: float
    zeta: float

    @classmethod
    def of(cls, sea: Sea, ship: ShipParams) -> SeaMoment:
        """The moment of ``sea`` on ``ship``."""
        if sea.regular:
            amplitude = abs(float(sea.roll_moment(0.0, ship)))
            peak = sea.peak_encounter_frequency
            if peak is None:
                raise ScenarioError(
                    "estimator.wave_model: the regular wave meets the ship at zero encounter "
                    "frequency (a following sea as fast as the waves): use 'none'"
                )
            return cls(sea, ship, amplitude**2 / 2.0, peak, 0.01)
        we, S = sea_moment_spectrum(sea, ship)
        variance = float(np.sum(S) * (we[1] - we[0]))
        return cls(sea, ship, variance, float(we[np.argmax(S)]), 0.05)


def _resonator(m: SeaMoment, order: int, zeta: float | None) -> WaveModel:
    return resonator(m.peak, m.variance, zeta or m.zeta)


def _spectrum(m: SeaMoment, order: int, zeta: float | None) -> WaveModel:
    if m.sea.regular:
        raise ScenarioError(
            "estimator.wave_model = 'spectrum' needs an irregular sea; a regular wave "
            "takes 'resonator' (or 'auto')"
        )
    return _fitted(m.sea, m.ship, order)


def _random_walk(m: SeaMoment, order: int, zeta: float | None) -> WaveModel:
    return random_walk(2.0 * m.variance * m.peak)


def _none(m: SeaMoment, order: int, zeta: float | None) -> WaveModel:
    return none_model()


@dataclass(frozen=True)
class WaveModelDesign:
    """A registered wave model: its name, a one-line summary and its design.

    ``design(moment, order, zeta)`` makes the model from a :class:`SeaMoment` (``order`` of a
    fitted filter, ``zeta`` of a resonator or None for the sea's default); None for
    ``"auto"``, which picks another entry by the sea.
    """

    name: str
    summary: str
    design: Callable[[SeaMoment, int, float | None], WaveModel] | None


#: The wave models by name (the ``wave_model`` choices of ``kalman`` and ``ekf``).
WAVE_MODELS: dict[str, WaveModelDesign] = {
    d.name: d
    for d in (
        WaveModelDesign(
            "auto", "the resonator on a regular wave, the spectrum at sea, none in calm", None
        ),
        WaveModelDesign("resonator", "second-order resonator at the peak frequency", _resonator),
        WaveModelDesign(
            "spectrum", "filter of the option order fitted to the moment spectrum", _spectrum
        ),
        WaveModelDesign("random-walk", "a slowly varying moment (one state)", _random_walk),
        WaveModelDesign("none", "no wave state: the moment is white noise", _none),
    )
}


def design_wave_model(
    kind: str, sea: Sea | None, ship: ShipParams, *, order: int = 4, zeta: float | None = None
) -> tuple[WaveModel, float]:
    """The wave model ``kind`` (a key of :data:`WAVE_MODELS`) for ``sea`` on the model ``ship``.

    Parameters
    ----------
    kind : str
    sea : Sea or None
        None: calm water (only ``"none"`` and ``"auto"``).
    ship : ShipParams
        The controller's model.
    order : int
        Order of the fitted filter (``"spectrum"``): 2, 4 or 6.
    zeta : float or None
        Damping ratio of the resonator; None: the sea's default.

    Returns
    -------
    model : WaveModel
    variance : float
        The sea's roll-moment variance on ``ship`` [N^2 m^2] (0 in calm water), the scale of
        the white moment noise.

    Raises
    ------
    ScenarioError
        A model the sea cannot have (a spectrum fit of a regular wave, a wave state in calm
        water).
    """
    if kind == "auto":
        kind = "none" if sea is None else ("resonator" if sea.regular else "spectrum")
    if sea is None:
        if kind != "none":
            raise ScenarioError(f"estimator.wave_model = {kind!r} needs a sea (sea.type = 'none')")
        return none_model(), 0.0
    design = WAVE_MODELS[kind].design
    assert design is not None  # only "auto" has none, and it was replaced above
    moment = SeaMoment.of(sea, ship)
    return design(moment, order, zeta), moment.variance


def moment_noise_intensity(
    frac: float | None, model: WaveModel, variance: float, Ts: float
) -> float:
    """``frac var Ts`` [N^2 m^2 s] (``frac`` None: 0.01, or 1.0 without a wave model)."""
    if frac is None:
        frac = 1.0 if model.nw == 0 else 0.01
    return frac * variance * Ts if math.isfinite(variance) else 0.0
