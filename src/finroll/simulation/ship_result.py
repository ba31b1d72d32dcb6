"""The record of one closed-loop run of the container ship, :class:`ShipSimResult`.

A :class:`~finroll.simulation.result.SimResult` whose 1-DOF fields hold the ship's roll view
(``x`` = ``[phi, p, alpha_m]``, ``alpha_m`` = 0 without fins; ``tau_d`` the wave roll moment
``K_w``; the fin's moment, angle of attack and rate), so that every roll metric, figure and
table of finroll reads a ship run as it reads a 1-DOF one, plus the ship's own record: the
whole truth state, the rudder's largest rate per sample, the wave loads, the straight-running
speed the speed loss is measured against, the heading kept, the rudder's limits and the
actuators the controller damps roll with (:attr:`ShipSimResult.actuators`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from finroll.plant.son_nomoto.data import SON_NOMOTO, SonNomotoData
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.simulation.result import SimResult

__all__ = ["ACTUATOR_SETS", "ShipSimResult"]

#: The actuator sets a ship controller damps roll with (the comparison's tables, one each):
#: none (heading keeping only), the rudder, the fins (the rudder keeps the heading), both.
ACTUATOR_SETS = ("none", "rudder", "fins", "fins+rudder")
_SHIP_ARRAYS = ("states", "states_measured", "rudder_rate_max", "loads")


@dataclass
class ShipSimResult(SimResult):
    """One closed-loop run of the container ship (module docstring).

    Attributes (beyond :class:`SimResult`'s)
    ----------------------------------------
    states : ndarray, shape (n+1, nx)
        The whole true state at the samples, named by :attr:`state_names` (SI; ``n`` in
        rev/s).
    states_measured : ndarray, shape (n, nx)
        What the controller was given (the estimator's state).
    state_names : tuple of str
        :func:`finroll.plant.son_nomoto.model.state_names` of the truth ship.
    rudder_rate_max : ndarray, shape (n,) [rad/s]
        The rudder's largest rate inside each sample (the truth step's).
    loads : ndarray, shape (n+1, 3) [N, N m, N m]
        Wave sway force, roll and yaw moment at the samples.
    speed0 : float [m/s]
        Straight-running speed at the run's shaft speed (the base of the speed loss).
    heading_ref : float [rad]
        The heading the controller keeps.
    rudder_max, rudder_rate_max_limit : float [rad, rad/s]
        The truth rudder's magnitude and rate limits.
    has_fins : bool
        Whether the ship carries fins (without, every fin index is undefined).
    actuators : {"none", "rudder", "fins", "fins+rudder"}
        What the controller damps roll with (its ``actuators``).
    """

    states: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    states_measured: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    state_names: tuple[str, ...] = ()
    rudder_rate_max: np.ndarray = field(default_factory=lambda: np.zeros(0))
    loads: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    speed0: float = 0.0
    heading_ref: float = 0.0
    rudder_max: float = 0.0
    rudder_rate_max_limit: float = 0.0
    has_fins: bool = False
    actuators: str = "none"

    def __post_init__(self) -> None:
        super().__post_init__()
        self.state_names = tuple(self.state_names)
        if self.actuators not in ACTUATOR_SETS:
            raise ValueError(f"actuators = {self.actuators!r}: must be one of {ACTUATOR_SETS}")

    def plant_metrics(
        self, steady: np.ndarray, reference: SimResult | None = None
    ) -> dict[str, float]:
        """The ship's indices (:func:`~finroll.simulation.ship_metrics.ship_metrics`)."""
        from finroll.simulation.ship_metrics import ship_metrics

        return ship_metrics(self, steady, reference)

    def plant_notes(self, nan: list[str], reference: SimResult | None = None) -> dict[str, str]:
        """Why the ship's NaN indices are NaN (:func:`~.ship_metrics.ship_notes`)."""
        from finroll.simulation.ship_metrics import ship_notes

        return ship_notes(self, nan, reference)

    def ship_series(self) -> list[tuple[str, str, np.ndarray]]:
        """``(name, unit, values)`` of the ship's own time series for the tables: the states
        (per sample) and the rudder command and largest rate (per step)."""
        units = {"u": "m/s", "v": "m/s", "r": "rad/s", "x": "m", "y": "m", "psi": "rad"}
        units |= {"p": "rad/s", "phi": "rad", "delta": "rad", "n": "rev/s", "alpha_m": "rad"}
        out = [
            (f"ship_{k}", units[k], self.states[:, i])
            for i, k in enumerate(self.state_names)
            if k not in ("phi", "p", "alpha_m")  # in the roll view already
        ]
        out.append(("delta_c", "rad", self.command("rudder")))
        out.append(("rudder_rate_max", "rad/s", self.rudder_rate_max))
        return out

    def state(self, name: str) -> np.ndarray:
        """The true state ``name`` at the samples, shape (n+1,) (SI)."""
        if name not in self.state_names:
            raise KeyError(f"no state {name!r}: the run's are {', '.join(self.state_names)}")
        return self.states[:, self.state_names.index(name)]

    def to_dict(self) -> dict[str, Any]:
        """:meth:`SimResult.to_dict` with the ship's fields; the truth ship by its
        configurable fields and the published data it changes."""
        truth = self.truth
        self.truth = None
        try:
            out = super().to_dict()
        finally:
            self.truth = truth
        out["truth"] = None if truth is None else _ship_dict(truth)  # type: ignore[arg-type]
        out["state_names"] = list(self.state_names)
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ShipSimResult:
        """Inverse of :meth:`to_dict`."""
        kw = dict(d)
        truth = kw.pop("truth", None)
        nx = len(kw.get("state_names", ()))
        own = {f.name for f in dataclasses.fields(SimResult)}
        base = SimResult.from_dict({k: v for k, v in kw.items() if k in own} | {"truth": None})
        values = {f.name: getattr(base, f.name) for f in dataclasses.fields(SimResult)}
        values["truth"] = None if truth is None else _ship_from_dict(truth)
        for name in _SHIP_ARRAYS:
            if name in kw:
                values[name] = np.array(kw[name], dtype=float)
        for name in ("states", "states_measured"):
            if name in values:
                values[name] = values[name].reshape(-1, nx)
        values["loads"] = values.get("loads", np.zeros((0, 3))).reshape(-1, 3)
        extra = {f.name for f in dataclasses.fields(cls)} - set(values) - set(_SHIP_ARRAYS)
        values.update({k: kw[k] for k in extra if k in kw})
        return cls(**values)


def _ship_dict(params: SonNomotoParams) -> dict[str, Any]:
    out = params.to_dict()
    changed = {}
    for f in dataclasses.fields(SonNomotoData):
        value, published = getattr(params.data, f.name), getattr(SON_NOMOTO, f.name)
        if value != published:
            changed[f.name] = dict(value) if isinstance(value, MappingProxyType) else value
    out["data"] = changed
    return out


def _ship_from_dict(d: dict[str, Any]) -> SonNomotoParams:
    kw = dict(d)
    changed = {
        k: MappingProxyType(dict(v)) if isinstance(v, dict) else v
        for k, v in kw.pop("data", {}).items()
    }
    data = dataclasses.replace(SON_NOMOTO, **changed)  # type: ignore[arg-type]
    return SonNomotoParams(**kw, data=data)
