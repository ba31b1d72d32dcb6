"""finroll against the peers on the same problems, in lockstep: ``finroll bench --peers``.

Two phases per group of controllers:

1. **First moves** (:func:`check_first_moves`): each peer is given its finroll counterpart's
   own closed-loop states and last applied commands and must return the same first move
   within the pair's tolerance (:data:`PAIRS`, each with why). A peer that fails this check
   solves another problem, and its speed ratio does not count (the target is reported as a
   miss, whatever the ratio).
2. **Timing** (:func:`lockstep`): every controller of the group runs its own closed loop on the
   same scenario and waves, all loops advanced together, sample by sample, the call order
   reversed on every other sample, in one process, so that they share the same moments of
   machine load. Each whole ``step`` call is timed by the wall clock and by the thread's CPU
   clock; ratios are of medians.

Why CPU time for the ratios: on a loaded machine a long step (milliseconds) is preempted
several times where a short one (tens of microseconds) usually finishes inside its time slice,
so wall-time ratios between a millisecond and a microsecond controller are inflated by about
the inverse of the CPU share even in lockstep; the thread CPU time is immune to preemption
(every controller here is single-threaded). The wall time is reported beside it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import cast

import numpy as np

from finroll.controllers.base import Controller, ControllerBase, ControlProblem
from finroll.controllers.lmi.naive import NaiveRobustMPC
from finroll.controllers.registry import make_controller
from finroll.plant.model import TRUTH_SUBSTEPS
from finroll.scenario import ResolvedScenario, Scenario, resolve_scenario
from finroll.simulation.harness import simulate
from finroll.simulation.truth import TruthStep, truth_model, wave_grid
from finroll.studies.multistage_peer import DoMPCMultistage
from finroll.studies.peer_targets import peer_targets
from finroll.studies.peers import DoMPC, PythonControlMPC, do_mpc_available
from finroll.tuned import has_weights

__all__ = [
    "GROUPS",
    "PAIRS",
    "LoopTiming",
    "MoveCheck",
    "Pair",
    "PeerBench",
    "check_first_moves",
    "controller_factory",
    "first_move_gap",
    "lockstep",
    "peer_targets",
    "run_peer_bench",
    "solver_settings",
]

Factory = Callable[[ControlProblem], ControllerBase]


@dataclass(frozen=True)
class Pair:
    """A peer, its finroll counterpart and the first-move tolerance that proves them equal."""

    peer: str
    finroll: str
    factory: Factory
    tolerance: float  # [rad]
    why: str
    check_steps: int = 40  # samples of the counterpart's closed loop replayed to the peer


PAIRS: tuple[Pair, ...] = (
    Pair(
        "do-mpc-discrete",
        "nmpc-ipopt",
        lambda p: DoMPC(p, "discrete"),
        1e-6,
        "the same NLP; IPOPT's tol 1e-8 leaves the first move converged to ~1e-7 rad",
    ),
    Pair(
        "do-mpc-collocation",
        "nmpc-ipopt",
        lambda p: DoMPC(p, "collocation"),
        3e-4,
        "Radau-3 with one element mispredicts alpha_m by up to 1e-4 rad per sample; 3x that",
    ),
    Pair(
        "do-mpc-collocation-tuned",
        "nmpc-ipopt",
        lambda p: DoMPC(p, "collocation", ipopt="finroll"),
        3e-4,
        "do-mpc-collocation given nmpc-ipopt's IPOPT settings: the same NLP, the same bound",
    ),
    Pair(
        "python-control-mpc",
        "mpc-qp",
        PythonControlMPC,
        2e-3,
        "SLSQP stops at ftol 1e-6 on a cost flat in u (R = 0.01): sqrt(2 ftol / R) ~ 1.4e-2 "
        "bounds the input error, 8e-4 rad observed",
        check_steps=10,
    ),
    Pair(
        "do-mpc-multistage",
        "mpc-multistage",
        DoMPCMultistage,
        1e-6,
        "the same scenario tree (3 branches, one shared move); IPOPT's tol 1e-8 leaves the "
        "first move converged to ~4e-7 rad",
    ),
    Pair(
        "rmpc-naive",
        "rmpc-lmi",
        NaiveRobustMPC,
        1e-3,
        "the same SDP (gamma equal to 1e-6 rel.); its minimiser (Q, Y) is weakly determined, "
        "3.4e-4 rad apart also at Clarabel tolerances of 1e-12",
    ),
)

#: Controllers timed together: finroll's and the peers that need the same time scale.
GROUPS: dict[str, tuple[str, ...]] = {
    "nmpc": (
        "nmpc-ipopt",
        "nmpc-rti",
        "do-mpc-collocation",
        "do-mpc-collocation-tuned",
        "do-mpc-discrete",
    ),
    "qp": ("mpc-qp", "python-control-mpc"),
    "lmi": ("rmpc-lmi", "rmpc-offline", "rmpc-naive"),
    "multistage": ("mpc-multistage", "nmpc-ipopt", "do-mpc-multistage"),
}

#: Samples timed per group by default (python-control's SLSQP takes ~0.35 s per step).
DEFAULT_STEPS = {"nmpc": 400, "qp": 100, "lmi": 400, "multistage": 400}


def controller_factory(name: str) -> Factory:
    """The peer of that name (:data:`PAIRS`), else the registered controller on the paper's
    weights (the peers solve the paper's OCP: Q = diag(1, 0.1, 0.1), R = 0.01)."""
    for pair in PAIRS:
        if pair.peer == name:
            return pair.factory
    options = {"weights": "paper"} if has_weights(name) else {}
    return lambda p: cast(ControllerBase, make_controller(name, p, **options))


@dataclass
class LoopTiming:
    """Per-step times of one controller's closed loop [s]."""

    name: str
    wall: np.ndarray
    cpu: np.ndarray
    solver: np.ndarray
    rms_roll_deg: float

    @property
    def wall_p50(self) -> float:
        """Median wall time of a step [s]."""
        return float(np.median(self.wall))

    @property
    def cpu_p50(self) -> float:
        """Median thread CPU time of a step [s]."""
        return float(np.median(self.cpu))

    @property
    def overhead(self) -> float:
        """Median of the per-step ratio wall time / solver time (NaN without a solver)."""
        ok = np.isfinite(self.solver) & (self.solver > 0)
        return float(np.median(self.wall[ok] / self.solver[ok])) if ok.any() else math.nan


class _Loop:
    """One closed loop on the truth plant, advanced one sample at a time (the harness's body)."""

    def __init__(self, name: str, controller: Controller, rs: ResolvedScenario, n: int) -> None:
        self.name, self.c, self.n, self.Ts = name, controller, n, rs.Ts
        self.fine = 2 * TRUTH_SUBSTEPS
        self.tau = wave_grid(rs.sea, rs.truth, rs.Ts, rs.n_steps)
        self.truth = TruthStep(truth_model(rs.truth).truth_step(rs.Ts, TRUTH_SUBSTEPS))
        self.noise = rs.measurement_noise()
        self.x = np.empty((n + 1, 3))
        self.x[0] = rs.x0
        self.wall, self.cpu = np.empty(n), np.empty(n)
        self.solver = np.full(n, np.nan)
        self.k = 0
        controller.reset(rs.x0.copy(), 0.0)

    def advance(self) -> None:
        k, f = self.k, self.fine
        xm = self.x[k] + self.noise[k]
        c0, w0 = time.thread_time(), time.perf_counter()
        res = self.c.step(xm, k * self.Ts)
        self.wall[k] = time.perf_counter() - w0
        self.cpu[k] = time.thread_time() - c0
        if res.solver_time is not None:
            self.solver[k] = res.solver_time
        self.truth(self.x[k], float(res.u), self.tau[f * k : f * (k + 1) + 1], self.x[k + 1])
        self.k += 1

    def timing(self, transient_s: float) -> LoopTiming:
        roll = self.x[round(transient_s / self.Ts) :, 0]  # empty for a run inside the transient
        rms = math.degrees(float(np.sqrt(np.mean(roll**2)))) if roll.size else math.nan
        return LoopTiming(self.name, self.wall, self.cpu, self.solver, rms)


def lockstep(
    controllers: Mapping[str, Controller],
    scenario: ResolvedScenario | Scenario | str,
    steps: int | None = None,
) -> dict[str, LoopTiming]:
    """Advance one closed loop per controller together, the call order alternating."""
    rs = resolve_scenario(scenario)
    n = rs.n_steps if steps is None else min(steps, rs.n_steps)
    loops = [_Loop(name, c, rs, n) for name, c in controllers.items()]
    for k in range(n):
        for loop in loops if k % 2 == 0 else reversed(loops):
            loop.advance()
    return {loop.name: loop.timing(rs.transient) for loop in loops}


@dataclass(frozen=True)
class MoveCheck:
    """The largest first-move difference of a peer from its counterpart on the same states."""

    peer: str
    finroll: str
    max_diff: float  # [rad]
    tolerance: float  # [rad]
    steps: int

    @property
    def passed(self) -> bool:
        """True when the peer's first moves equal the counterpart's within the tolerance."""
        return math.isfinite(self.max_diff) and self.max_diff <= self.tolerance


def first_move_gap(
    ref: ControllerBase,
    peer: ControllerBase,
    scenario: ResolvedScenario | Scenario | str,
    steps: int,
) -> float:
    """Largest ``|u_peer - u_ref|`` [rad] on the states and commands of ``ref``'s closed loop.

    Both see, at every sample, the same measured state and the same last applied command (the
    one ``ref`` applied in its own loop); each keeps its own warm start.
    """
    run = simulate(ref, scenario)
    xs, ts, us = run.x_measured, run.t[:-1], run.u
    n = min(steps, len(ts))
    ref.reset(xs[0], ts[0])
    peer.reset(xs[0], ts[0])
    gap = 0.0
    for k in range(n):
        if k > 0:
            ref.u_prev = peer.u_prev = float(us[k - 1])
        gap = max(gap, abs(peer.step(xs[k], ts[k]).u - ref.step(xs[k], ts[k]).u))
    return gap if n else math.nan


def check_first_moves(
    built: dict[str, ControllerBase],
    scenario: ResolvedScenario | Scenario | str,
    pairs: Iterable[Pair] = PAIRS,
) -> list[MoveCheck]:
    """:class:`MoveCheck` of every pair whose two controllers are in ``built``."""
    return [
        MoveCheck(
            p.peer,
            p.finroll,
            first_move_gap(built[p.finroll], built[p.peer], scenario, p.check_steps),
            p.tolerance,
            p.check_steps,
        )
        for p in pairs
        if p.peer in built and p.finroll in built
    ]


@dataclass
class PeerBench:
    """What ``finroll bench --peers`` measured: the checks and one timing per repeat."""

    scenario: str
    checks: list[MoveCheck]
    runs: list[dict[str, LoopTiming]] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)  # group -> why it did not run
    settings: dict[str, dict[str, object]] = field(default_factory=dict)  # solver options


def solver_settings(controller: ControllerBase) -> dict[str, object]:
    """The NLP solver settings of an NMPC of the bench (finroll's or a peer's), else {}."""
    from finroll.controllers.mpc.nmpc import NonlinearMPC
    from finroll.studies.peers import finroll_ipopt_settings

    if isinstance(controller, NonlinearMPC):
        o = controller.options
        out: dict[str, object] = {"ipopt.tol": o.tol, "ipopt.max_iter": o.max_iter}
        out.update(finroll_ipopt_settings())
        out["hess_lag"] = "Gauss-Newton (the exact Hessian after a failed solve)"
        return out
    return dict(getattr(controller, "settings", {}))


def run_peer_bench(
    scenario: ResolvedScenario | Scenario | str = "paper",
    *,
    groups: Iterable[str] = tuple(GROUPS),
    repeats: int = 1,
    steps: int | None = None,
    progress: Callable[[str], object] | None = None,
) -> PeerBench:
    """Check the first moves, then time each group in lockstep ``repeats`` times.

    Parameters
    ----------
    scenario : Scenario or str
        The closed loops' scenario (the issue's: ``paper``).
    groups : iterable of str
        Keys of :data:`GROUPS`.
    repeats : int
        Lockstep runs per group (the controllers are built once and reset).
    steps : int, optional
        Samples per lockstep run (default :data:`DEFAULT_STEPS`) and at most this many in
        each first-move check.
    progress : callable, optional
        Called with a short message per phase.
    """
    say = progress or (lambda _msg: None)
    sc = resolve_scenario(scenario)
    problem = sc.problem
    bench = PeerBench(sc.name, [])
    built: dict[str, dict[str, ControllerBase]] = {}
    for g in groups:
        if g not in GROUPS:
            raise ValueError(f"unknown peer group {g!r}; known: {', '.join(GROUPS)}")
        if g in ("nmpc", "multistage") and not do_mpc_available():
            bench.skipped[g] = "do-mpc is not installed: pip install 'finroll[peers]'"
            continue
        built[g] = {name: controller_factory(name)(problem) for name in GROUPS[g]}
        for name, ctrl in built[g].items():
            if solver_settings(ctrl):
                bench.settings[name] = solver_settings(ctrl)
    for g, ctrls in built.items():
        say(f"first moves: {g}")
        pairs = [
            p if steps is None else replace(p, check_steps=min(p.check_steps, steps)) for p in PAIRS
        ]
        bench.checks += check_first_moves(ctrls, sc, pairs)
    for i in range(repeats):
        timings: dict[str, LoopTiming] = {}
        for g, ctrls in built.items():
            say(f"lockstep {i + 1}/{repeats}: {g}")
            timings.update(lockstep(ctrls, sc, steps or DEFAULT_STEPS[g]))
        bench.runs.append(timings)
    return bench
