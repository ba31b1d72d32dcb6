"""What every controller shares: the protocol, its step result, its status, its problem.

A controller is built once from a :class:`ControlProblem` (what it may know: the model views,
the limits, the sample time) and then driven by the harness with ``reset`` and ``step``.
Expensive work (building solvers) belongs in the constructor; ``step`` only updates numbers.
A solver failure is a :class:`Status` plus a documented fallback command, never an exception.
So is a measurement that is not finite: :class:`ControllerBase` answers NaN or inf in the
state (or the time) with ``Status.FAILED`` and the last command held, and turns a non-finite
command of ``_step`` into the same, so no controller built on it returns NaN.

Writing a new controller
------------------------
1. Subclass :class:`ControllerBase` (or implement the small :class:`Controller` protocol
   yourself). Give it a registry-style ``name``.
2. Declare its options as a frozen dataclass: a subclass of
   :class:`~finroll.controllers.options.Options` decorated with
   :func:`~finroll.controllers.options.options_class`, one field per option made with the
   helpers of :mod:`finroll.controllers.options` (default, doc, unit, range; the values are
   checked by :mod:`finroll.validate`). Set it as the class attribute ``Options``. A
   controller with a quadratic cost inherits ``weights`` and ``rho`` from
   :class:`~finroll.controllers.weights.WeightOptions` and resolves them with
   :func:`~.weights.resolve_weights` (which takes the scenario's set from
   ``problem.default_weights`` when ``weights`` is not given); one that can use the coming
   wave inherits ``preview`` and ``wave_estimate`` from
   :class:`~finroll.controllers.options.WaveSourceOptions`.
3. Keep the constructor ``Cls(problem, **options)``: parse with
   ``self.options = self.Options.parse(self.name, options)`` (unknown names raise
   ``UnknownNameError`` with a "did you mean"), call ``super().__init__(problem)``, check what
   depends on the problem (e.g. a limit against ``alpha_sat``) with a ``ParameterError``, and
   build the solver here. Read the options into attributes once: a step never looks them up.
4. Override ``reset(x0, t0)`` to clear internal state (integrals, plans, warm starts); call
   ``super().reset(x0, t0)`` first (it sets ``u_prev`` to hold the initial fin angle).
5. Implement ``_step(x, t) -> StepResult``. ``x`` is a private, finite copy of the measured
   state ``[phi, p, alpha_m]`` (SI, shape (3,)) and ``t`` a finite time [s]. Return the fin
   command ``u`` [rad] as a float with ``|u| <= alpha_sat``, a :class:`Status`, the solver's
   own ``solver_time`` [s] and ``iterations`` where there is a solver, and JSON-ready
   diagnostics in ``info``; the public ``step`` times the call (``wall_time``) and remembers
   ``u_prev``. Status rules: ``OK`` for a solution to tolerance (or no solver);
   ``INACCURATE`` when a usable but inexact solution is applied; ``INFEASIBLE`` or ``FAILED``
   only together with a fallback command that the class docstring documents (the last plan,
   a fallback gain, or :meth:`ControllerBase.hold`). Never raise on solver trouble.
6. Register it: add a :class:`~finroll.controllers.registry.ControllerSpec` (name,
   ``"module:Class"``, a one-line summary, the modules it needs) to the built-ins in
   :mod:`finroll.controllers.registry`, or call ``register`` from your own package (a sweep
   config may also name any ``"package.module:Class"``). ``finroll controllers NAME`` then
   lists its options.
7. Estimates: the harness hands the estimator's :class:`~finroll.controllers.estimate.Estimate`
   to ``observe`` (kept in ``self.estimate``) before ``step(estimate.x, t)``. To predict with
   the estimated wave moment, set ``self.wave_source = EstimatedWave()`` (an option like the
   MPCs' ``wave_estimate``) and read it as a preview, ``self.wave_source(t, n)``.
8. Run :func:`finroll.controllers.checker.check_controller` on it: the test suite does so
   for every registered controller (``tests/controllers/test_conformance.py``).

A minimal example::

    @options_class
    class BangBangOptions(Options):
        gain: float = opt.real(1.0, "Rate gain.", unit="rad/(rad/s)", within=POSITIVE)

    class BangBang(ControllerBase):
        name = "bang-bang"
        Options = BangBangOptions

        def __init__(self, problem: ControlProblem, **options: Any) -> None:
            self.options = self.Options.parse(self.name, options)
            super().__init__(problem)
            self._gain, self._sat = self.options.gain, problem.limits.alpha_sat

        def _step(self, x: np.ndarray, t: float) -> StepResult:
            return StepResult(float(np.clip(-self._gain * x[1], -self._sat, self._sat)))
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar, Protocol, runtime_checkable

import casadi as ca
import numpy as np

from finroll.controllers.estimate import Estimate, EstimatedWave
from finroll.fields import check_names
from finroll.plant.linearize import LinearModel, linearize
from finroll.plant.model import RollModel
from finroll.plant.params import ShipParams
from finroll.plant.sea import Preview

__all__ = [
    "ControlProblem",
    "Controller",
    "ControllerBase",
    "Limits",
    "Status",
    "StepResult",
    "check_options",
]


class Status(enum.Enum):
    """Outcome of one controller step."""

    OK = "ok"  #: solved to tolerance (or no solver involved)
    INACCURATE = "inaccurate"  #: the solver stopped with a usable but inexact solution
    INFEASIBLE = "infeasible"  #: the problem had no solution; the fallback was applied
    FAILED = "failed"  #: the solver failed (numerics, iteration limit); fallback applied

    @property
    def is_failure(self) -> bool:
        """True when a fallback command was applied."""
        return self in (Status.INFEASIBLE, Status.FAILED)


@dataclass(frozen=True)
class StepResult:
    """One controller step.

    Attributes
    ----------
    u : float
        Fin angle command alpha_c [rad].
    status : Status
    wall_time : float
        Wall-clock time of the whole ``step`` call [s] (set by the controller).
    solver_time : float or None
        The solver's own reported time [s]; None when no solver is involved.
    iterations : int or None
        Solver iterations, where there is a solver.
    info : dict
        Controller-specific diagnostics (e.g. gamma, slack use), JSON-ready numbers.
    """

    u: float
    status: Status = Status.OK
    wall_time: float = 0.0
    solver_time: float | None = None
    iterations: int | None = None
    info: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Controller(Protocol):
    """The interface the harness drives.

    ``Ts`` is the sample time [s] the controller was designed for: the harness refuses to run
    it on a scenario of another sample time (:class:`ControllerBase` takes it from its
    problem).
    """

    name: str

    @property
    def Ts(self) -> float: ...  # read-only: a plain attribute fits, and so does a property

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Clear all internal state; ``x0`` is the initial state (SI), ``t0`` the time [s]."""
        ...

    def step(self, x: np.ndarray, t: float) -> StepResult:
        """Return the command for measured state ``x`` (shape (3,), SI) at time ``t`` [s]."""
        ...


@dataclass(frozen=True)
class Limits:
    """Actuator and flow limits a controller must respect.

    Attributes
    ----------
    alpha_sat : float
        Fin angle magnitude limit, command and mechanical [rad].
    slew : float
        Fin rate limit [rad/s].
    alpha_stall : float
        Effective angle of attack limit (dynamic stall) [rad].
    """

    alpha_sat: float
    slew: float
    alpha_stall: float

    def command_step(self, Ts: float) -> float:
        """Largest command change per sample, ``slew Ts`` [rad]."""
        return self.slew * Ts


@dataclass(frozen=True)
class ControlProblem:
    """What a controller may know about the plant.

    Parameters
    ----------
    params : ShipParams
        The controller's (nominal) model parameters; the truth plant may differ.
    Ts : float
        Sample time [s].

    Attributes
    ----------
    model : RollModel
        Continuous symbolic model (``model.f``).
    discrete : casadi.Function
        ``F(x, u, d)`` at ``Ts``.
    linear : LinearModel
        Discrete linearisation at the origin (A, B, E at ``Ts``).
    linear_continuous : LinearModel
        Continuous Jacobians at the origin.
    limits : Limits
    preview : Preview or None
        ``preview(t, n) -> ndarray (n,)``: the wave moment [N m] over the next ``n`` samples,
        handed over only when a scenario grants preview
        (:attr:`finroll.scenario.ResolvedScenario.problem`).
    sea_frequency : float or None
        Peak encounter frequency of the scenario's sea [rad/s]
        (:func:`finroll.plant.sea.peak_encounter_frequency`); None without waves or when the
        problem was built without a scenario.
    irregular_sea : bool
        True when the scenario's sea is irregular (a spectrum); False on a regular wave, in
        calm water and for a problem built without a scenario.
    default_weights : {"paper", "bryson"}, mapping or None
        The weight set an optimal controller uses when its ``weights`` option is not given
        (:func:`~finroll.controllers.weights.resolve_weights`): the scenario's ``[controller]
        weights``; None: ``"bryson"``.
    """

    params: ShipParams
    Ts: float = 0.5
    preview: Preview | None = None
    sea_frequency: float | None = None
    irregular_sea: bool = False
    default_weights: Any = None
    #: The plant family (:data:`finroll.controllers.registry.PLANTS`): the 1-DOF roll plant.
    plant: ClassVar[str] = "roll"

    @cached_property
    def model(self) -> RollModel:
        return RollModel(self.params)

    @cached_property
    def discrete(self) -> ca.Function:
        return self.model.discrete(self.Ts)

    @cached_property
    def linear(self) -> LinearModel:
        return linearize(self.model, Ts=self.Ts)

    @cached_property
    def linear_continuous(self) -> LinearModel:
        return linearize(self.model)

    @property
    def limits(self) -> Limits:
        return Limits(self.params.alpha_sat, self.params.slew, self.params.alpha_stall)

    @property
    def c_alpha_e(self) -> np.ndarray:
        """Row ``c`` with ``alpha_e ~ c x`` near the origin, shape (3,)."""
        return self.linear.C[3].copy()


class ControllerBase:
    """Convenience base class: input copying, wall timing and the last applied command.

    Subclasses implement ``_step(x, t) -> StepResult`` (``wall_time`` is filled in here), may
    extend ``reset`` and declare their options (see "Writing a new controller" in
    :mod:`finroll.controllers.base`). ``step`` never mutates the caller's array. ``_step``
    only ever sees a finite state and time: for a non-finite one ``step`` returns
    ``Status.FAILED`` with :meth:`hold` (``info["fallback"] = "hold"`` and the reason), and
    so it does when ``_step`` returns a non-finite command; internal state (integrals, plans)
    is left as it was.

    Attributes
    ----------
    problem : ControlProblem
    u_prev : float
        The command applied last [rad]: the previous step's, or after ``reset`` the command
        that holds the initial fin angle, ``x0[2] / K_dc``.
    estimate : Estimate or None
        The last estimate the harness handed over with :meth:`observe` (None after reset).
    wave_source : EstimatedWave or None
        Set by a controller that predicts with the estimated wave moment (its
        ``wave_estimate`` option): :meth:`observe` feeds it, the controller reads it as its
        preview. None: the controller uses only the estimated state.
    """

    name = "base"
    wave_source: EstimatedWave | None = None

    def __init__(self, problem: ControlProblem) -> None:
        self.problem = problem
        self.u_prev = 0.0
        self.estimate: Estimate | None = None

    def observe(self, estimate: Estimate) -> None:
        """Take the estimate of this sample (before ``step(estimate.x, t)``)."""
        self.estimate = estimate
        if self.wave_source is not None:
            self.wave_source.feed(estimate)

    @property
    def Ts(self) -> float:
        """Sample time [s]: the problem's."""
        return self.problem.Ts

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        """Clear internal state; the fin is taken to rest at its initial angle (0 if unknown)."""
        u0 = float(np.asarray(x0, dtype=float).reshape(3)[2]) / self.problem.params.K_dc
        self.u_prev = u0 if math.isfinite(u0) else 0.0
        self.estimate = None
        if self.wave_source is not None:
            self.wave_source.clear()

    def hold(self, reason: str) -> StepResult:
        """The failure fallback: the last command, within the magnitude limit, ``FAILED``."""
        sat = self.problem.limits.alpha_sat
        u = min(max(self.u_prev, -sat), sat)
        return StepResult(u, Status.FAILED, info={"fallback": "hold", "reason": reason})

    def step(self, x: np.ndarray, t: float) -> StepResult:
        """Time ``_step`` on a private copy of ``x`` and remember the command."""
        start = time.perf_counter()
        xc = np.array(x, dtype=float, copy=True).reshape(3)
        phi, p, alpha_m = xc.tolist()
        t = float(t)
        finite = math.isfinite
        if finite(phi) and finite(p) and finite(alpha_m) and finite(t):
            result = self._step(xc, t)
            if isinstance(result.u, float | np.floating) and not finite(result.u):
                result = self.hold(f"non-finite command u = {result.u!r} from a finite state")
        else:
            result = self.hold(f"non-finite measurement x = {[phi, p, alpha_m]}, t = {t!r}")
        self.u_prev = result.u
        elapsed = time.perf_counter() - start
        # built directly: dataclasses.replace costs several microseconds, a third of a step
        # of the fastest controllers
        return StepResult(
            result.u, result.status, elapsed, result.solver_time, result.iterations, result.info
        )

    def _step(self, x: np.ndarray, t: float) -> StepResult:  # pragma: no cover - abstract
        raise NotImplementedError


def check_options(controller: str, options: Mapping[str, Any], allowed: Iterable[str]) -> None:
    """Reject option names a controller does not know, with a "did you mean"."""
    check_names("controller", controller, options, allowed)
