"""Every registered controller passes the public conformance check on every preset.

A controller whose module cannot be imported or built fails here (it is not skipped): the
registry must only list controllers that exist.
"""

from __future__ import annotations

import numpy as np
import pytest

from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.controllers.checker import NON_FINITE_STATES, check_controller
from finroll.controllers.registry import make_controller, names_for
from finroll.plant.params import PRESETS, preset

#: Known failures: (controller, preset) -> why. (nmpc-rti on the x8 fins was one with OSQP
#: at 1e-4, not repeatable after reset to 1.9e-9 rad; its DAQP default is, issue 24.)
KNOWN: dict[tuple[str, str], str] = {}


@pytest.mark.parametrize("preset_name", sorted(PRESETS))
@pytest.mark.parametrize("name", sorted(names_for("roll")))
def test_registered_controller_conforms(name: str, preset_name: str, request) -> None:
    if (name, preset_name) in KNOWN:
        request.applymarker(pytest.mark.xfail(reason=KNOWN[(name, preset_name)], strict=True))
    problem = ControlProblem(preset(preset_name))
    controller = make_controller(name, problem)
    check_controller(controller, problem, n_steps=20, seed=0)


# The checker itself: each broken controller must be caught, with the rule named. ------------
class _Base(ControllerBase):
    name = "probe"

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=0.0)


class _TooLarge(_Base):
    def _step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=self.problem.limits.alpha_sat + 1e-6)


class _NotFloat(_Base):
    def _step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=np.array([0.0]))  # type: ignore[arg-type]


class _NaN(_Base):
    def step(self, x: np.ndarray, t: float) -> StepResult:  # past ControllerBase's guard
        return StepResult(u=float("nan"), wall_time=1e-6)


class _NoGuard:
    """Not a ControllerBase: sees every measurement; ``ok_on_nan`` and ``poisoned`` break."""

    name = "probe"

    def __init__(self, ok_on_nan: bool) -> None:
        self.ok_on_nan = ok_on_nan
        self.total = 0.0

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        self.total = 0.0

    def step(self, x: np.ndarray, t: float) -> StepResult:
        self.total += 1e-3 * float(x[0])  # NaN stays in the sum: every later command is NaN
        broken = not np.isfinite(x).all()
        if broken and self.ok_on_nan:
            return StepResult(u=0.0, wall_time=1e-6)
        if broken:
            return StepResult(u=0.0, status=Status.FAILED, wall_time=1e-6)
        return StepResult(u=float(np.clip(self.total, -0.1, 0.1)), wall_time=1e-6)


class _BadStatus(_Base):
    def _step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=0.0, status="ok")  # type: ignore[arg-type]


class _BadIterations(_Base):
    def _step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=0.0, iterations=-1)


class _NegativeSolverTime(_Base):
    def _step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=0.0, solver_time=-1e-3)


class _Mutates(_Base):
    def step(self, x: np.ndarray, t: float) -> StepResult:
        x[0] = 0.0  # writes into the caller's array
        return super().step(x, t)


class _ForgetsOnReset(_Base):
    """Keeps a running sum that ``reset`` does not clear."""

    total = 0.0

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        self.total += 1e-3 * x[0]
        return StepResult(u=float(np.clip(self.total, -0.1, 0.1)))


class _NegativeWallTime:
    name = "probe"

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        pass

    def step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=0.0, status=_failure(x), wall_time=-1e-6)


def _failure(x: np.ndarray) -> Status:
    return Status.OK if np.all(np.isfinite(x)) else Status.FAILED


class _ProtocolOnly:
    """The protocol and nothing else: no ControllerBase, no timing (wall_time stays 0)."""

    name = "protocol-only"

    def __init__(self, problem: ControlProblem) -> None:
        self.Ts = problem.Ts

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        pass

    def step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=0.0, status=_failure(x))


def test_checker_accepts_a_protocol_only_controller() -> None:
    problem = ControlProblem(preset("paper-printed"))
    check_controller(_ProtocolOnly(problem), problem)


class _NameNotStr(_Base):
    name = 3  # type: ignore[assignment]


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (_TooLarge, "exceeds alpha_sat"),
        (_NotFloat, "not a float"),
        (_NaN, "not finite"),
        (_BadStatus, "not a Status member"),
        (_BadIterations, "iterations"),
        (_NegativeSolverTime, "solver_time"),
        (_Mutates, "mutated its input"),
        (_ForgetsOnReset, "not deterministic after reset"),
        (_NegativeWallTime, "wall_time = -1e-06"),
        (_NameNotStr, "'name' must be a str"),
    ],
)
def test_checker_catches_broken_controllers(cls: type, message: str) -> None:
    problem = ControlProblem(preset("paper-printed"))
    controller = cls(problem) if issubclass(cls, ControllerBase) else cls()
    with pytest.raises(AssertionError, match=message):
        check_controller(controller, problem)


@pytest.mark.parametrize(
    ("ok_on_nan", "message"),
    [(True, "must report a failure"), (False, r"not finite \(the finite state .* after a non")],
)
def test_checker_catches_controllers_broken_by_a_non_finite_measurement(ok_on_nan, message):
    problem = ControlProblem(preset("paper-printed"))
    with pytest.raises(AssertionError, match=message):
        check_controller(_NoGuard(ok_on_nan), problem)


@pytest.mark.parametrize("name", sorted(names_for("roll")))
@pytest.mark.parametrize("x", NON_FINITE_STATES, ids=lambda x: str(x.tolist()))
def test_a_non_finite_measurement_holds_the_last_command_and_fails(name, x) -> None:
    """Issue 11 item 4: pid and lqr returned NaN with OK, rmpc-lmi's fallback NaN."""
    problem = ControlProblem(preset("paper-printed"))
    controller = make_controller(name, problem)
    controller.reset(np.zeros(3), 0.0)
    x_good = np.array([0.1, 0.01, 0.0])
    u_good = controller.step(x_good, 0.0).u
    result = controller.step(x.copy(), problem.Ts)
    assert result.status is Status.FAILED and result.info["fallback"] == "hold"
    assert result.u == u_good  # the last command, which is within the limits
    assert abs(result.u) <= problem.limits.alpha_sat
    again = controller.step(x_good, 2 * problem.Ts)
    assert np.isfinite(again.u) and not again.status.is_failure


def test_checker_accepts_a_minimal_controller() -> None:
    problem = ControlProblem(preset("paper-printed"))
    check_controller(_Base(problem), problem)


# The estimate path. --------------------------------------------------------------------------
WAVE_ESTIMATE_CONTROLLERS = (
    "lqr",
    "mpc-qp",
    "nmpc-ipopt",
    "nmpc-rti",
    "mpc-multistage",
    "mpc-tube",
)


@pytest.mark.parametrize("name", WAVE_ESTIMATE_CONTROLLERS)
def test_controller_predicting_with_the_wave_estimate_conforms(name: str) -> None:
    problem = ControlProblem(preset("paper-printed"))
    controller = make_controller(name, problem, wave_estimate=True)
    assert controller.wave_source is not None
    check_controller(controller, problem, n_steps=10, seed=1)


class _DeafToWave(_Base):
    """Claims to predict with the wave estimate but never reads it."""

    def __init__(self, problem: ControlProblem) -> None:
        super().__init__(problem)
        from finroll.controllers.estimate import EstimatedWave

        self.wave_source = EstimatedWave()


class _ObserveChangesCommand(_Base):
    def _step(self, x: np.ndarray, t: float) -> StepResult:
        return StepResult(u=0.0 if self.estimate is None else 1e-3)


@pytest.mark.parametrize(
    ("cls", "rule"),
    [(_DeafToWave, "left the command"), (_ObserveChangesCommand, "without a wave model changed")],
)
def test_checker_catches_a_broken_estimate_path(cls: type, rule: str) -> None:
    problem = ControlProblem(preset("paper-printed"))
    with pytest.raises(AssertionError, match=rule):
        check_controller(cls(problem), problem, n_steps=3)
