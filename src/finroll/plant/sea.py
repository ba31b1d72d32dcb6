"""The sea of a closed-loop run: what a sea and a preview are.

Two small protocols sit at the seams between the waves, the harness and the controllers:

* a :class:`Sea` answers everything a caller asks of the waves: the roll moment [N m] on a
  ship at any times, its spectrum, its peak encounter frequency, regular or not
  (:class:`~finroll.plant.waves.RegularWave`, :class:`~finroll.plant.waves.IrregularSea`), so
  that no caller tests the type of a sea;
* a :class:`Preview` gives a controller the wave moment over its next samples, when a scenario
  grants it (:class:`WavePreview`, handed over in ``ControlProblem.preview``).

The sea of a scenario is described once, by its ``[sea]`` section
(:class:`finroll.scenario.SeaSpec`), which builds it (:meth:`~finroll.scenario.SeaSpec.build`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from finroll.plant.params import ShipParams

__all__ = ["Preview", "Sea", "WavePreview", "peak_encounter_frequency"]


class Sea(Protocol):
    """Waves that act on a ship: what every caller asks of a sea, so that none asks its type.

    :class:`~finroll.plant.waves.RegularWave` and :class:`~finroll.plant.waves.IrregularSea`
    answer it; the roll-moment model behind every answer is written once
    (:func:`~finroll.plant.waves.moment_per_slope`).
    """

    @property
    def regular(self) -> bool:
        """True for one regular wave (a line spectrum), False for a continuous spectrum."""
        ...

    @property
    def peak_encounter_frequency(self) -> float | None:
        """The encounter frequency at which the sea forces the roll most [rad/s] (> 0), or
        None when it is zero (a following sea as fast as the waves)."""
        ...

    @property
    def top_frequency(self) -> float:
        """The highest frequency, absolute or of encounter, at which the sea has energy
        [rad/s]: a grid of :meth:`moment_spectrum` up to it holds all of it."""
        ...

    def roll_moment(self, t: ArrayLike, ship: ShipParams) -> np.ndarray:
        """Wave roll moment [N m] on ``ship`` at times ``t`` [s], shape of ``t``."""
        ...

    def moment_spectrum(self, we: ArrayLike, ship: ShipParams) -> np.ndarray:
        """One-sided spectrum [N^2 m^2 s/rad] of the roll moment on ``ship`` on bins centred
        on the increasing encounter frequencies ``we`` [rad/s] (variance per bin over its
        width: a regular wave is a line in one bin)."""
        ...

    def __hash__(self) -> int:
        """A sea is hashable: the harness caches its wave moment grid per sea."""
        ...


class Preview(Protocol):
    """What a controller granted preview knows of the waves ahead."""

    def __call__(self, t: float, n: int) -> np.ndarray:
        """The wave roll moment [N m] at the next ``n`` samples from ``t`` [s], shape (n,)."""
        ...


@dataclass(frozen=True)
class WavePreview:
    """The :class:`Preview` of a sea: its roll moment on ``ship`` at ``t + k Ts``, k < n.

    Attributes
    ----------
    sea : Sea or None
        The waves (None: calm water, the preview is zeros).
    ship : ShipParams
        The ship the moment acts on (the truth plant: a preview is of the real waves).
    Ts : float
        Sample time [s].
    """

    sea: Sea | None
    ship: ShipParams
    Ts: float

    def at(self, t: ArrayLike) -> np.ndarray:
        """The wave roll moment [N m] at times ``t`` [s] (zeros without waves)."""
        if self.sea is None:
            return np.zeros(np.shape(t))
        return np.asarray(self.sea.roll_moment(t, self.ship), dtype=float)

    def __call__(self, t: float, n: int) -> np.ndarray:
        return self.at(t + self.Ts * np.arange(n))


def peak_encounter_frequency(sea: Sea | None) -> float | None:
    """The frequency at which a sea forces the roll most [rad/s], or None.

    ``sea.peak_encounter_frequency``: a regular wave's encounter frequency; for an irregular
    sea the encounter frequency of the spectrum's peak ``2 pi / Tp`` at the sea's speed and
    heading (absolute values). None in calm water and when it is zero (a following sea as fast
    as the waves).
    """
    return None if sea is None else sea.peak_encounter_frequency
