"""The conformance check of the container ship's controllers (the 1-DOF one's, for vectors).

:func:`check_ship_controller` drives a controller of the ``ship4`` family through ``reset``
and ``step`` on seeded states about straight running and raises an ``AssertionError`` naming
the controller and the broken rule:

1. its ``Ts`` is the problem's and it says it is for the ship (``plant == "ship4"``);
2. every step returns a :class:`~finroll.controllers.base.StepResult` whose ``u`` is a finite
   vector over the problem's inputs, with ``|rudder| <= rudder_max``, ``|fin| <= fin_max``
   and the shaft at the operating point, a :class:`~finroll.controllers.base.Status`, a wall
   time >= 0 and a dict ``info``;
3. ``step`` does not change its input array;
4. after ``reset`` the same states give the same commands (to 1e-9 rad);
5. a non-finite state is answered with a failure status and a command within the limits,
   and a finite state afterwards with a finite command.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from finroll.controllers.base import Status, StepResult
from finroll.controllers.ship4.problem import ShipControlProblem
from finroll.units import from_deg

__all__ = ["check_ship_controller", "sample_states"]

_TOL = 1e-9


def sample_states(problem: ShipControlProblem, n: int, seed: int = 0) -> np.ndarray:
    """``n`` seeded states about straight running: roll within 10 deg, roll rate 2 deg/s,
    heading error 5 deg, sway 0.5 m/s, yaw rate 0.3 deg/s, rudder and fin within their
    limits (shape (n, nx))."""
    rng = np.random.default_rng(seed)
    model, lim = problem.model, problem.limits
    x = np.tile(problem.operating_point[0], (n, 1))
    spread = {
        "phi": from_deg(10.0),
        "p": from_deg(2.0),
        "psi": from_deg(5.0),
        "v": 0.5,
        "r": from_deg(0.3),
        "delta": lim.rudder_max,
    }
    if problem.params.has_fins:
        spread["alpha_m"] = lim.fin_max
    for name, s in spread.items():
        x[:, model.index(name)] += rng.uniform(-s, s, n)
    return x


def _check(result: Any, who: str, problem: ShipControlProblem, where: str) -> np.ndarray:
    assert isinstance(result, StepResult), (
        f"controller {who}: step returned {type(result).__name__}, not StepResult ({where})"
    )
    u = np.asarray(result.u, dtype=float)
    m = len(problem.input_names)
    assert u.shape == (m,), f"controller {who}: command shape {u.shape}, expected ({m},) ({where})"
    assert np.isfinite(u).all(), f"controller {who}: command {u} is not finite ({where})"
    lim = problem.limits
    assert abs(u[0]) <= lim.rudder_max + _TOL, (
        f"controller {who}: |rudder| = {abs(u[0]):.12g} rad exceeds {lim.rudder_max:.12g} ({where})"
    )
    assert u[1] == problem.operating_point[1][1], (
        f"controller {who}: shaft command {u[1]!r} is not the operating point's ({where})"
    )
    if m == 3:
        assert abs(u[2]) <= lim.fin_max + _TOL, (
            f"controller {who}: |fin| = {abs(u[2]):.12g} rad exceeds {lim.fin_max:.12g} ({where})"
        )
    assert isinstance(result.status, Status), f"controller {who}: status not a Status ({where})"
    wall = result.wall_time
    assert isinstance(wall, float | int) and math.isfinite(wall) and wall >= 0, (
        f"controller {who}: wall_time = {wall!r} must be finite and >= 0 ({where})"
    )
    assert isinstance(result.info, dict), f"controller {who}: info must be a dict ({where})"
    return u


def check_ship_controller(
    controller: Any, problem: ShipControlProblem, n_steps: int = 10, seed: int = 0
) -> None:
    """Run the rules of the module docstring on ``controller`` built from ``problem``."""
    who = repr(getattr(controller, "name", type(controller).__name__))
    assert getattr(controller, "plant", None) == "ship4", f"controller {who}: not plant ship4"
    assert math.isclose(float(controller.Ts), problem.Ts), f"controller {who}: Ts differs"
    states = sample_states(problem, n_steps, seed)
    runs = []
    for run in range(2):
        controller.reset(states[0].copy(), 0.0)
        commands = []
        for k, x in enumerate(states):
            xk = x.copy()
            result = controller.step(xk, k * problem.Ts)
            assert np.array_equal(xk, x), f"controller {who}: step mutated its input (step {k})"
            commands.append(_check(result, who, problem, f"run {run}, step {k}"))
        runs.append(np.array(commands))
    diff = float(np.max(np.abs(runs[0] - runs[1])))
    assert diff <= _TOL, f"controller {who}: not repeatable after reset (differs by {diff:.3g})"
    bad = states[1].copy()
    bad[problem.model.index("phi")] = math.nan
    result = controller.step(bad, n_steps * problem.Ts)
    _check(result, who, problem, "non-finite state")
    assert result.status.is_failure, f"controller {who}: a NaN state must report a failure"
    again = controller.step(states[2].copy(), (n_steps + 1) * problem.Ts)
    _check(again, who, problem, "after a non-finite state")
