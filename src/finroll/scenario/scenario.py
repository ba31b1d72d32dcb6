"""The scenario: one frozen dataclass holding every section, SI inside.

Degrees and knots exist only in the file keys that say so (``roll0_deg``, ``speed_kn``); the
dataclasses hold SI values in radians. The schema (the ``key`` metadata of each field, here and
in :mod:`finroll.scenario.sections`) is the single source of the file's names and ranges;
out-of-range values raise :class:`~finroll.errors.ScenarioError` naming the key path.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from finroll import fields as fl
from finroll.errors import FinrollError, ParameterError, ScenarioError, UnknownNameError
from finroll.plant.params import ShipParams, preset
from finroll.plant.sea import Sea
from finroll.scenario.resolved import ResolvedScenario
from finroll.scenario.schema import CONVERTED_UNITS, file_value, keyed_fields, validate_section
from finroll.scenario.sections import (
    OPTIONAL_SECTIONS,
    SECTIONS,
    AccessSpec,
    EstimatorSpec,
    InitialSpec,
    NoiseSpec,
    PlantSpec,
    SeaSpec,
    SensorSpec,
    TruthSpec,
)
from finroll.scenario.ship import SHIP_FAMILY, check_ship_scenario, is_ship_preset, resolve_ship
from finroll.units import to_deg
from finroll.validate import Interval

if TYPE_CHECKING:
    from finroll.controllers.base import ControlProblem

__all__ = ["Scenario"]


@dataclass(frozen=True)
class Scenario:
    """A complete closed-loop scenario, SI. Build with :func:`load_scenario`.

    Attributes
    ----------
    name, description : str
    duration, Ts, transient : float
        Run length [s] (a multiple of ``Ts``), sample time [s], and the time [s] from which
        "after transient" statistics are taken (file ``duration_s``, ``Ts_s``, ``transient_s``).
    plant, initial, sea, truth, noise, controller, estimator : the section dataclasses
    sensors : SensorSpec or None
        None (no ``[sensors]`` table): the controller's estimator sees the true state
        (plus the ``[noise]`` of older scenarios).
    source : str
        Where the scenario came from (not compared).
    """

    name: str = fl.text("custom", "The scenario's name.", key="name")
    description: str = fl.text("", "One line on what it is.", key="description")
    duration: float = fl.real(
        200.0,
        "Run length.",
        unit="s",
        within=Interval(0.0, 604800.0, lo_open=True),
        key="duration_s",
    )
    Ts: float = fl.real(
        0.5, "Sample time.", unit="s", within=Interval(0.0, 10.0, lo_open=True), key="Ts_s"
    )
    transient: float = fl.real(
        0.0,
        "Start of the after-transient window.",
        unit="s",
        within=Interval(0.0),
        key="transient_s",
    )
    plant: PlantSpec = field(default_factory=PlantSpec)
    initial: InitialSpec = field(default_factory=InitialSpec)
    sea: SeaSpec = field(default_factory=SeaSpec)
    truth: TruthSpec = field(default_factory=TruthSpec)
    noise: NoiseSpec = field(default_factory=NoiseSpec)
    controller: AccessSpec = field(default_factory=AccessSpec)
    estimator: EstimatorSpec = field(default_factory=EstimatorSpec)
    sensors: SensorSpec | None = None
    source: str = field(default="<dict>", compare=False)

    def __post_init__(self) -> None:
        validate_section(self, "")
        for sec, cls in SECTIONS.items():
            value = getattr(self, sec)
            if not isinstance(value, cls) and not (sec == "sensors" and value is None):
                raise ScenarioError(f"{sec}: expected a {cls.__name__}")
        noise = self.noise.roll_std or self.noise.rate_std
        if self.sensors is not None and noise:
            raise ScenarioError(
                "noise: a scenario with a [sensors] table describes its noise there "
                "(sensors.roll_noise_std_deg, sensors.rate_noise_std_deg_s); remove [noise]"
            )
        samples = self.duration / self.Ts
        if not math.isfinite(samples):
            raise ScenarioError(f"Ts_s = {self.Ts!r} is too small: duration_s / Ts_s overflows")
        n = round(samples)
        if n < 1 or abs(n * self.Ts - self.duration) > 1e-9 * self.duration:
            raise ScenarioError(
                f"duration_s = {self.duration!r} is not a multiple of Ts_s = {self.Ts!r}"
            )
        if self.transient >= self.duration:
            raise ScenarioError(f"transient_s = {self.transient!r} must be < duration_s")
        if self.family == SHIP_FAMILY:
            check_ship_scenario(self)
            return
        _check_ship_channels(self.sensors)
        if self.sea.narrowband:
            raise ScenarioError(
                "sea.type = 'narrowband' is a sea of the container ship only (a son-nomoto* "
                "plant.preset)"
            )
        alpha_sat = self.truth_params().alpha_sat  # also validates the plant and the truth
        if abs(self.initial.fin0) > alpha_sat * (1 + 1e-12):
            raise ScenarioError(
                f"initial.fin0_deg = {to_deg(self.initial.fin0)!r} exceeds the fin limit "
                f"alpha_sat = {to_deg(alpha_sat):g} deg"
            )

    @property
    def n_steps(self) -> int:
        """Number of controller samples, ``duration / Ts``."""
        return round(self.duration / self.Ts)

    @property
    def family(self) -> str:
        """The plant family: ``"roll"`` (the 1-DOF plant) or ``"ship4"`` (the container ship
        of a ``son-nomoto*`` preset, :mod:`finroll.scenario.ship`)."""
        return SHIP_FAMILY if is_ship_preset(self.plant.preset) else "roll"

    @property
    def x0(self) -> np.ndarray:
        """True initial state ``[phi, p, alpha_m]`` [rad, rad/s, rad], shape (3,), a copy."""
        return np.array([self.initial.roll0, self.initial.rate0, self.initial.fin0])

    def controller_params(self) -> ShipParams:
        """The controller's model of the 1-DOF plant: preset, overrides and speed (SI).

        Raises
        ------
        ScenarioError
            On a container-ship scenario (its model is ``resolve().params``).
        """
        if self.family == SHIP_FAMILY:
            raise ScenarioError(
                f"plant.preset = {self.plant.preset!r} is the container ship, not a 1-DOF "
                "plant: its parameters are resolve().params"
            )
        kw = dict(self.plant.overrides)
        if self.plant.speed is not None:
            kw["speed"] = self.plant.speed
        try:
            return preset(self.plant.preset, **kw)
        except (ParameterError, UnknownNameError) as exc:
            name = getattr(exc, "field", None) or getattr(exc, "name", "")
            path = "plant.speed_kn" if name == "speed" else f"plant.overrides.{name}"
            raise ScenarioError(f"{path}: {exc}") from None

    def truth_params(self) -> ShipParams:
        """The truth plant: :meth:`controller_params` with the ``[truth]`` changes applied."""
        return self._truth_of(self.controller_params())

    def _truth_of(self, p: ShipParams) -> ShipParams:
        tr = self.truth
        changes = {
            "inertia": p.inertia * (1 + tr.inertia_rel),
            "kp": p.kp * (1 + tr.damping_rel),
            "kpp": p.kpp * (1 + tr.damping_rel),
            "c1": p.c1 * (1 + tr.GM_rel),
            "lift_slope": p.lift_slope * (1 + tr.fin_lift_rel),
        }
        try:
            return p.replace(**changes)
        except FinrollError as exc:
            raise ScenarioError(f"truth: {exc}") from None

    def resolve(self) -> ResolvedScenario:
        """Everything a run of this scenario is built from, built once.

        Returns
        -------
        ResolvedScenario
            The controller's model, the truth plant, the sea (for the truth's speed), the
            initial state and, on demand, the controller's problem (with the preview when
            ``controller.preview`` is granted).
        """
        if self.family == SHIP_FAMILY:
            return resolve_ship(self)
        params = self.controller_params()
        truth = self._truth_of(params)
        return ResolvedScenario(
            self,
            params,
            truth,
            self.sea.build(truth.speed),
            self.x0,
            sensors=self.sensors,
            estimator=self.estimator.choice,
            name=self.name,
            Ts=self.Ts,
            duration=self.duration,
            transient=self.transient,
            description=self.description,
            plant_preset=self.plant.preset,
            sea_seed=self.sea.seed,
            command_delay=self.controller.command_delay,
            preview_granted=self.controller.preview,
            default_weights=self.controller.weights,
            noise_std=(self.noise.roll_std, self.noise.rate_std),
            noise_seed=self.noise.noise_seed,
        )

    def with_estimator(self, name: str) -> Scenario:
        """The scenario run with estimator ``name`` (``--estimator NAME``): the options of its
        ``[estimator]`` table that ``name`` takes are kept, the others dropped
        (:meth:`~finroll.scenario.sensing.EstimatorSpec.with_name`)."""
        return dataclasses.replace(self, estimator=self.estimator.with_name(name))

    def make_sea(self) -> Sea | None:
        """The sea, built with the truth's speed (None when ``sea.type = "none"``)."""
        if self.family == SHIP_FAMILY:
            return self.resolve().sea
        return self.sea.build(self.truth_params().speed)

    def wave_moment(self, t: np.ndarray) -> np.ndarray:
        """Truth wave roll moment [N m] at times ``t`` [s] (zeros without waves)."""
        return self.resolve().wave_moment(t)

    def control_problem(self) -> ControlProblem:
        """The controller's view, :attr:`ResolvedScenario.problem`: its model, ``Ts`` and, when
        ``controller.preview`` is granted, ``preview(t, n)``: the truth wave moment [N m] at
        ``t + k Ts``, k < n. Each call builds a new problem; a run uses one resolution."""
        return self.resolve().problem

    def replace(self, **changes: Any) -> Scenario:
        """A validated copy with changes (SI), for sweeps.

        Keys are top-level fields (``duration``, ``Ts``, ``sea=SeaSpec(...)``) or section
        fields, all names unique: ``seed`` (the sea's), ``Hs``, ``inertia_rel``, ``roll0``,
        ``noise_seed``, ``preview``, ``overrides={"fin_lever": 12.0}``, ``estimator_name``,
        and the options of the estimators (``wave_model``, ``order``, ...: added to the
        ``[estimator]`` table and checked against its estimator)...
        """
        from finroll.estimation.registry import ESTIMATORS

        top = {f.name for f in dataclasses.fields(Scenario)}
        owner = {f.name: s for s, c in SECTIONS.items() for f in dataclasses.fields(c)}
        owner.pop("options")  # the estimator's options are named one by one
        owner |= {n: "estimator" for e in ESTIMATORS.values() for n in e.options.names()}
        direct: dict[str, Any] = {}
        per_section: dict[str, dict[str, Any]] = {}
        for key, value in changes.items():
            if key in top:
                direct[key] = value
            elif key in owner:
                per_section.setdefault(owner[key], {})[key] = value
            else:
                close = difflib.get_close_matches(key, [*top, *owner], 3)
                raise ScenarioError(f"replace: unknown field {key!r}; did you mean {close}?")
        for sec, ch in per_section.items():  # all changes of a section at once
            current = direct.get(sec, getattr(self, sec))
            if current is None:  # the sensors of a scenario without them: the defaults
                current = SECTIONS[sec]()
            if sec == "estimator":
                name = ch.pop("estimator_name", current.estimator_name)
                ch = {"options": tuple({**dict(current.options), **ch}.items())}
                ch["estimator_name"] = name
            direct[sec] = dataclasses.replace(current, **ch)
        return dataclasses.replace(self, **direct)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as a TOML-shaped dict in file units (:func:`scenario_from_dict`)."""
        out = _emit(self)
        for sec in SECTIONS:
            value = getattr(self, sec)
            if value is None:  # no [sensors]
                continue
            emitted = _emit(value)
            if sec == "estimator":
                emitted.update(value.emitted())
            if emitted or sec not in OPTIONAL_SECTIONS:
                out[sec] = emitted
        out["plant"]["overrides"] = dict(self.plant.overrides)
        return out


def _emit(obj: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    sea_type = obj.type if isinstance(obj, SeaSpec) else None
    for f in keyed_fields(obj):
        m, value = f.metadata, getattr(obj, f.name)
        if value is None or (m["seas"] is not None and sea_type not in m["seas"]):
            continue
        if not m["emit_default"] and value == f.default:
            continue
        if m["unit"] in CONVERTED_UNITS:  # round away the ulp a conversion adds: 12 deg stays 12
            value = float(f"{file_value(m['unit'], value):.15g}")
        out[m["key"]] = value
    return out


def _check_ship_channels(sensors: SensorSpec | None) -> None:
    """Refuse a container-ship channel of ``[sensors]`` on the 1-DOF plant (one line)."""
    if sensors is None:
        return
    for f in dataclasses.fields(sensors):
        if f.name in SensorSpec.SHIP_ONLY and getattr(sensors, f.name) != f.default:
            raise ScenarioError(
                f"sensors.{f.metadata['key']}: a channel of the container ship only (a "
                "son-nomoto* plant.preset); the 1-DOF plant measures roll, rate and fin"
            )
