"""Scenarios of the container ship: the 4-DOF plant family of a ``son-nomoto*`` preset.

A scenario whose ``[plant] preset`` is a container-ship preset
(:data:`finroll.plant.son_nomoto.SHIP_PRESETS`) describes a run of the Son & Nomoto ship
(:mod:`finroll.plant.son_nomoto`) instead of the 1-DOF roll plant. The file is the same
format; what its sections mean on this ship:

- ``[plant]``: the preset and its overrides (:class:`~finroll.plant.son_nomoto.SonNomotoParams`
  fields, e.g. ``rudder_max``, ``fin_area``); ``speed_kn`` the straight-running speed, reached
  with the shaft speed :func:`~finroll.plant.son_nomoto.operating.rpm_for_speed` gives (none:
  70 rpm, 7.33 m/s). The run starts in straight running on heading 0, which the controllers
  keep.
- ``[initial]``: roll, roll rate and fin angle at the start (fin only with fins).
- ``[sea]``: ``"none"``, ``"spectrum"`` (the sway force, roll and yaw moment of
  :class:`~finroll.plant.son_nomoto.waves.ShipIrregularSea`, at the wave heading and the
  straight-running speed) or ``"narrowband"`` (the roll moment of the classic rudder-roll
  damping example, :class:`~finroll.plant.son_nomoto.waves.NarrowbandRollSea`). A regular
  wave is not a sea of this ship yet.
- ``[truth]``: ``GM_rel`` scales GM, ``inertia_rel`` the roll inertia (``Ix`` and ``Jx``),
  ``damping_rel`` the linear roll damping ``K_p``, ``fin_lift_rel`` the fins' lift slope.
- ``[sensors]``: the ship's measurement (:class:`~finroll.simulation.sensors.ShipSensors`):
  roll and roll rate (IMU), yaw rate, heading (gyrocompass), rudder angle and, with fins,
  fin angle, each with white noise (the 1-DOF keys plus ``yaw_rate_noise_std_deg_s``,
  ``heading_noise_std_deg``, ``rudder_noise_std_deg``), the IMU's biases and bandwidths, the
  delay; the sway and surge velocities, the position and the shaft are not measured.
- ``[estimator]``: ``ideal`` (the true state) or ``kalman`` (the lateral model augmented with
  a wave model of the three loads, :mod:`finroll.estimation.ship_filter`); ``ekf`` does not
  work on this ship.

Not on this ship yet, refused in one line when the file is read: ``[noise]`` (use
``[sensors]``), ``[controller] preview`` and a ``command_delay`` other than ``"none"``.

:func:`resolve_ship` makes the :class:`ShipResolvedScenario` a run reads.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from finroll.errors import FinrollError, ScenarioError
from finroll.plant.son_nomoto.data import SON_NOMOTO
from finroll.plant.son_nomoto.params import SHIP_PRESETS, SonNomotoParams, ship_preset
from finroll.scenario.resolved import ResolvedScenario
from finroll.units import ms_to_kn, to_deg

if TYPE_CHECKING:
    from finroll.controllers.ship4.problem import ShipControlProblem
    from finroll.plant.son_nomoto.waves import NarrowbandRollSea, ShipIrregularSea
    from finroll.scenario.scenario import Scenario
    from finroll.scenario.sea_spec import SeaSpec
    from finroll.scenario.sections import TruthSpec

__all__ = [
    "DEFAULT_RPM",
    "SHIP_FAMILY",
    "ShipResolvedScenario",
    "build_ship_sea",
    "check_ship_scenario",
    "is_ship_preset",
    "operating_rpm",
    "resolve_ship",
    "ship_params",
    "ship_truth",
]

#: The plant family of the container ship (:data:`finroll.controllers.registry.PLANTS`).
SHIP_FAMILY = "ship4"
#: Shaft speed of a ship scenario without ``speed_kn`` [rpm] (7.33 m/s straight running).
DEFAULT_RPM = 70.0
#: The reference run of a ship comparison: heading keeping alone, no roll feedback.
REFERENCE = "heading-pid"


def is_ship_preset(name: str) -> bool:
    """True for a container-ship preset name."""
    return name in SHIP_PRESETS


def ship_params(sc: Scenario) -> SonNomotoParams:
    """The controller's model of a ship scenario: the preset with its overrides."""
    try:
        return ship_preset(sc.plant.preset, **dict(sc.plant.overrides))
    except FinrollError as exc:
        name = getattr(exc, "field", None) or getattr(exc, "name", "")
        raise ScenarioError(f"plant.overrides.{name}: {exc}") from None


def ship_truth(params: SonNomotoParams, truth: TruthSpec) -> SonNomotoParams:
    """The truth ship: ``params`` with the ``[truth]`` changes (module docstring)."""
    if not (truth.GM_rel or truth.inertia_rel or truth.damping_rel or truth.fin_lift_rel):
        return params
    d = params.data
    K = dict(d.K)
    K["p"] = K["p"] * (1.0 + truth.damping_rel)
    scale = 1.0 + truth.inertia_rel
    data = dataclasses.replace(
        d,
        GM=d.GM * (1.0 + truth.GM_rel),
        Ix=d.Ix * scale,
        Jx=d.Jx * scale,
        K=MappingProxyType(K),
    )
    try:
        return params.replace(data=data, lift_slope=params.lift_slope * (1 + truth.fin_lift_rel))
    except FinrollError as exc:
        raise ScenarioError(f"truth: {exc}") from None


def operating_rpm(sc: Scenario) -> float:
    """The shaft speed [rpm] of straight running at ``plant.speed_kn`` (70 rpm without)."""
    from finroll.plant.son_nomoto.operating import RPM_RANGE, rpm_for_speed

    if sc.plant.speed is None:
        return DEFAULT_RPM
    rpm = rpm_for_speed(SON_NOMOTO, sc.plant.speed)
    if rpm not in RPM_RANGE:
        raise ScenarioError(
            f"plant.speed_kn = {ms_to_kn(sc.plant.speed):.6g}: the container ship needs "
            f"{rpm:.4g} rpm for it, outside {RPM_RANGE.bracket()} rpm"
        )
    return rpm


def build_ship_sea(
    sea: SeaSpec, ship: SonNomotoParams, speed: float
) -> ShipIrregularSea | NarrowbandRollSea | None:
    """The waves of a ``[sea]`` section on the container ship at ``speed`` [m/s]."""
    from finroll.plant.son_nomoto.waves import NarrowbandRollSea, ShipIrregularSea

    if sea.calm:
        return None
    if sea.narrowband:
        return NarrowbandRollSea(
            speed,
            ship,
            omega=sea.filter_omega,
            zeta=sea.filter_zeta,
            gain=sea.filter_gain,
            noise_step=sea.noise_step,
            seed=sea.seed,
            n_components=sea.n_components,
        )
    base = sea.build(speed)
    if base is None or base.regular:
        raise ScenarioError(
            "sea.type = 'regular' is not a sea of the container ship: use 'spectrum' or "
            "'narrowband'"
        )
    return ShipIrregularSea(base, ship)  # type: ignore[arg-type]  # base: an IrregularSea


_REFUSED = {
    "noise": "[noise] (its measurement noise is [sensors]')",
    "preview": "controller.preview (no wave preview on the container ship)",
    "command_delay": "controller.command_delay other than 'none'",
}


def check_ship_scenario(sc: Scenario) -> None:
    """Refuse what a scenario of the container ship cannot have yet (module docstring).

    Raises
    ------
    ScenarioError
        One line naming the key.
    """
    refused = [
        _REFUSED["noise"] if (sc.noise.roll_std or sc.noise.rate_std) else "",
        _REFUSED["preview"] if sc.controller.preview else "",
        _REFUSED["command_delay"] if sc.controller.command_delay != "none" else "",
    ]
    found = [r for r in refused if r]
    if found:
        raise ScenarioError(
            f"plant.preset = {sc.plant.preset!r} (the container ship) does not support "
            f"{found[0]} yet"
        )
    from finroll.estimation.registry import check_estimator_plant

    check_estimator_plant(sc.estimator.estimator_name, SHIP_FAMILY)
    params = ship_truth(ship_params(sc), sc.truth)
    if sc.initial.fin0 and not params.has_fins:
        raise ScenarioError(
            f"initial.fin0_deg = {to_deg(sc.initial.fin0)!r}: preset {sc.plant.preset!r} has "
            "no fins"
        )
    if abs(sc.initial.fin0) > params.fin_alpha_sat * (1 + 1e-12):
        raise ScenarioError(
            f"initial.fin0_deg = {to_deg(sc.initial.fin0)!r} exceeds the fin limit "
            f"{to_deg(params.fin_alpha_sat):g} deg"
        )
    if not sc.sea.calm and sc.sea.type == "regular":
        raise ScenarioError(
            "sea.type = 'regular' is not a sea of the container ship: use 'spectrum' or "
            "'narrowband'"
        )
    operating_rpm(sc)


@dataclass(frozen=True, eq=False)
class ShipResolvedScenario(ResolvedScenario):
    """A container-ship scenario resolved: what its runs read (see :func:`resolve_ship`).

    The fields of :class:`~finroll.scenario.ResolvedScenario` with the ship's values:
    ``params`` and ``truth`` are :class:`~finroll.plant.son_nomoto.SonNomotoParams`, ``sea``
    a ship sea (``loads(t)`` gives ``[Y_w, K_w, N_w]``), ``x0`` the whole initial state
    (:func:`finroll.plant.son_nomoto.model.state_names`), and the :attr:`problem` a
    :class:`~finroll.controllers.ship4.problem.ShipControlProblem`.

    Attributes
    ----------
    rpm : float [rev/min]
        Shaft speed of the straight running the run starts from.
    heading : float [rad]
        The heading the controllers keep (0: the initial one).
    """

    rpm: float = DEFAULT_RPM
    heading: float = 0.0
    family: ClassVar[str] = SHIP_FAMILY
    reference: ClassVar[str] = REFERENCE

    @property
    def ship(self) -> SonNomotoParams:
        """The controller's model (``params``, typed)."""
        return self.params  # type: ignore[return-value]

    @property
    def ship_truth(self) -> SonNomotoParams:
        """The truth ship (``truth``, typed)."""
        return self.truth  # type: ignore[return-value]

    @cached_property
    def problem(self) -> ShipControlProblem:  # type: ignore[override]
        """The controllers' :class:`~finroll.controllers.ship4.problem.ShipControlProblem`."""
        from finroll.controllers.ship4.problem import ShipControlProblem

        return ShipControlProblem(
            self.ship,
            Ts=self.Ts,
            rpm=self.rpm,
            heading=self.heading,
            sea_frequency=sea_frequency(self.sea),
            default_weights=self.default_weights,
        )

    def loads(self, t: ArrayLike) -> np.ndarray:
        """Truth wave loads ``[Y_w, K_w, N_w]`` [N, N m, N m] at times ``t``, shape (3, n)."""
        t = np.asarray(t, dtype=float)
        if self.sea is None:
            return np.zeros((3, *t.shape))
        return np.asarray(self.sea.loads(t), dtype=float)  # type: ignore[attr-defined]

    def wave_moment(self, t: ArrayLike) -> np.ndarray:
        """Truth wave roll moment [N m] at times ``t`` (zeros without waves)."""
        return self.loads(t)[1]

    def measurement_noise(self) -> np.ndarray:
        """No ``[noise]`` on this ship (its noise is ``[sensors]``'): zeros, shape
        (n_steps, len(x0))."""
        return np.zeros((self.n_steps, self.x0.size))


def sea_frequency(sea: Any) -> float | None:
    """The peak encounter frequency [rad/s] of a ship sea (the filter's for the narrowband)."""
    if sea is None:
        return None
    inner = getattr(sea, "sea", None)
    if inner is not None:
        return float(inner.peak_encounter_frequency)
    return float(sea.omega)


def resolve_ship(sc: Scenario) -> ShipResolvedScenario:
    """Everything a run of ship scenario ``sc`` is built from, built once."""
    from finroll.plant.son_nomoto.operating import straight_running

    params = ship_params(sc)
    truth = ship_truth(params, sc.truth)
    rpm = operating_rpm(sc)
    x0, _ = straight_running(truth, rpm)
    names = _state_names(truth)
    x0[names.index("phi")] = sc.initial.roll0
    x0[names.index("p")] = sc.initial.rate0
    if truth.has_fins:
        x0[names.index("alpha_m")] = sc.initial.fin0
    speed = float(x0[0])
    return ShipResolvedScenario(
        sc,
        params,  # type: ignore[arg-type]  # the ship's parameters (see the class)
        truth,  # type: ignore[arg-type]
        build_ship_sea(sc.sea, truth, speed),  # type: ignore[arg-type]
        x0,
        sensors=sc.sensors,
        estimator=sc.estimator.choice,
        name=sc.name,
        Ts=sc.Ts,
        duration=sc.duration,
        transient=sc.transient,
        description=sc.description,
        plant_preset=sc.plant.preset,
        sea_seed=sc.sea.seed,
        default_weights=sc.controller.weights,
        rpm=rpm,
    )


def _state_names(params: SonNomotoParams) -> tuple[str, ...]:
    from finroll.plant.son_nomoto.model import state_names

    return state_names(params)
