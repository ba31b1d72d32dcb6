"""Refactoring guard: the closed-loop metrics of every controller on ``paper`` and ``ss6``.

The golden file ``data/behaviour_lock.json`` holds the metrics that every registered
controller reached on the two scenarios when it was written (``python
tests/test_behaviour_lock.py --write``), and the relative tolerance of each of them. A change
that is meant to keep behaviour (a refactoring, a move, a faster implementation of the same
formulation) must reproduce them within that tolerance; a change that is meant to alter a
closed loop rewrites the file in the same commit and says why in its message. A new
controller is added with ``--add``, which locks it (metrics, sensitivity, tolerances) and
leaves every entry already in the file as it is.

How the tolerances follow from the solvers
------------------------------------------
A controller with no solver in the loop (passive, pid, phase-lead, lqr: closed-form laws and
one Riccati solve) is deterministic to rounding, so it is locked to ``RTOL_EXACT`` = 1e-9.

A controller that solves an optimisation problem every step returns its solver's answer only
to the solver's stopping tolerance, and where that answer lands inside the tolerance depends
on the floating-point path, i.e. on the build of NumPy, BLAS, OSQP, Clarabel or IPOPT. The
closed loop feeds each answer back, so a metric moves by the loop's sensitivity times that
error. ``--write`` measures the sensitivity directly: it re-runs every such controller with
its stopping tolerance tightened 10x and 100x (``SOLVERS``), and locks each metric ``m`` to

    rtol(m) = max(stopping tolerance, SAFETY * max |m_tight - m| / |m|),

i.e. to ten times the largest change that moving the solver's answer within its own tolerance
made. Measured when this rule was introduced (issue 19): the lock written on one machine and
the metrics of a fresh machine with the newest releases (numpy 2.4.6, scipy 1.17.1, casadi
3.8.2, osqp 1.1.3, clarabel 0.11.1, cvxpy 1.9.4) differed by up to 7.1x the 100x-tightening
change of the same metric (mpc-qp's ``max_alpha_e_deg`` on ss6: 1.2e-8 against 1.7e-9), and
by 1.4 % on rmpc-offline's ``max_fin_rate_deg_s`` on ss6, where tightening alone moved it by
1.3 % (its scheduled gains switch at ellipsoid boundaries); no difference exceeded the rule.

That the tolerances still catch a real change is tested too
(``test_a_one_line_change_of_a_design_value_fails_the_lock``): rho = 1.05 instead of 1 moves
the headline metrics of every solver controller outside their tolerance on ``paper`` (and of
mpc-qp on ``ss6``); on ``ss6`` rmpc-offline's weights hardly act, and a change of its eps is
what the lock must catch there (see ``_CHANGES``).

Timing figures are not compared (they are measurements, not behaviour).

Not locked (issue 22): mpc-multistage, mpc-tube and rmpc-sat. Each step of theirs costs 0.1-0.9 s on
``ss6-fins4`` (``finroll robustness``, a loaded 2-core machine: a scenario tree of IPOPT solves, a
tightened IPOPT plan, an LMI per step), so a lock run with its two tightenings would take an hour
here and CI would pay minutes on every run. They are pinned by their own tests instead (the
one-plant tree equals nmpc-ipopt, sampled plants stay in the tube, V decreases on the ellipsoid),
and the tests below run only the controllers the file holds.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import pytest

GOLDEN = Path(__file__).parent / "data" / "behaviour_lock.json"
SCENARIOS = ("paper", "ss6")
#: Relative tolerance where no solver is in the loop (rounding only).
RTOL_EXACT = 1e-9
#: Absolute floor for values that are zero in one run and rounding noise in another [unit of
#: the metric].
ATOL = 1e-12
#: Factor between the measured sensitivity to the stopping tolerance and the lock's tolerance.
SAFETY = 10.0

_CLARABEL = ("tol_gap_abs", "tol_gap_rel", "tol_feas")


def _clarabel(tol: float) -> dict[str, Any]:
    return {"solver_options": dict.fromkeys(_CLARABEL, tol)}


def _osqp(eps: float) -> dict[str, Any]:
    return {"eps_abs": eps, "eps_rel": eps}


def _exact_osqp(eps: float) -> dict[str, Any]:
    return {"solver": "osqp", "max_iter": 100_000, **_osqp(eps)}


#: Controllers with a solver in the loop: (stopping tolerance of their default settings [-],
#: the options that tighten it 10x and 100x). Every registered controller is either here or
#: in ``NO_SOLVER``; a new one must be added to one of them.
SOLVERS: dict[str, tuple[float, tuple[dict[str, Any], dict[str, Any]]]] = {
    # DAQP (issue 24) ends on the exact minimiser of its active set (primal tolerance 1e-6 on
    # the scaled rows): its answer is moved by solving the same QP on another path, the
    # sparse QP with OSQP at 1e-8 and 1e-9
    "mpc-qp": (1e-6, (_exact_osqp(1e-8), _exact_osqp(1e-9))),
    "nmpc-rti": (1e-6, (_exact_osqp(1e-8), _exact_osqp(1e-9))),  # the RTI QP, condensed
    "nmpc-ipopt": (1e-8, ({"tol": 1e-9}, {"tol": 1e-10})),  # IPOPT tol
    "rmpc-lmi": (1e-8, (_clarabel(1e-9), _clarabel(1e-10))),  # Clarabel gap and feasibility
    "rmpc-offline": (1e-8, (_clarabel(1e-9), _clarabel(1e-10))),  # its offline sequence
    "mpc-multistage": (1e-8, ({"tol": 1e-9}, {"tol": 1e-10})),  # IPOPT tol
    "mpc-tube": (1e-8, ({"tol": 1e-9}, {"tol": 1e-10})),  # IPOPT tol
    "rmpc-sat": (1e-8, (_clarabel(1e-9), _clarabel(1e-10))),  # Clarabel gap and feasibility
}
#: Controllers whose closed loop has no iterative solver in it.
NO_SOLVER = frozenset({"passive", "pid", "phase-lead", "lqr"})


def current_metrics(
    scenario: str,
    options: dict[str, dict[str, Any]] | None = None,
    names: list[str] | None = None,
) -> dict[str, dict[str, float]]:
    """Metrics of every registered controller (or of ``names``) on ``scenario``."""
    from finroll.controllers.registry import available
    from finroll.simulation.comparison import run_comparison

    if names is None:
        names = [name for name, ok in available("roll").items() if ok]
    unknown = set(names) - NO_SOLVER - set(SOLVERS)
    assert not unknown, f"add {sorted(unknown)} to SOLVERS or NO_SOLVER of the behaviour lock"
    comparison = run_comparison(scenario, names, options=options)
    return {name: dict(run.metrics) for name, run in comparison.runs.items()}


def _relative(got: float, want: float) -> float:
    return abs(got - want) / max(abs(want), ATOL)


def _close(got: float, want: float | None, rtol: float) -> bool:
    if want is None:  # NaN in the golden file (JSON null)
        return got is None or math.isnan(got)
    return math.isfinite(got) and abs(got - want) <= ATOL + rtol * abs(want)


def _golden() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(GOLDEN.read_text(encoding="utf-8"))
    return data


def _outside(scenario: str, got: dict[str, dict[str, float]]) -> list[str]:
    golden = _golden()
    metrics, rtols = golden["metrics"][scenario], golden["rtol"][scenario]
    assert set(got) >= set(metrics), f"controllers missing: {set(metrics) - set(got)}"
    return [
        f"{name}.{key}: {got[name].get(key)!r} != {want!r} (rtol {rtols[name][key]:.1e})"
        for name, values in metrics.items()
        for key, want in values.items()
        if not _close(got[name].get(key, math.nan), want, rtols[name][key])
    ]


@pytest.mark.slow
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_metrics_equal_the_locked_ones(scenario: str) -> None:
    # the controllers the file locks (``--add`` locks a new one): a registered controller
    # the file does not hold yet is not run here, so a costly new one does not slow CI
    # before it is locked; test_every_registered_controller_is_classified still sees it
    locked = list(_golden()["metrics"][scenario])
    bad = _outside(scenario, current_metrics(scenario, names=locked))
    assert not bad, f"{len(bad)} metrics changed on {scenario}:\n" + "\n".join(bad[:40])


def test_every_registered_controller_is_classified() -> None:
    """Each registered controller is in SOLVERS or NO_SOLVER, so its lock gets a tolerance."""
    from finroll.controllers.registry import available

    names = {name for name, ok in available("roll").items() if ok}
    assert not names - NO_SOLVER - set(SOLVERS), "add them to SOLVERS or NO_SOLVER"


def test_every_tolerance_follows_the_rule() -> None:
    """No tolerance looser than the rule allows, none of an exact controller above 1e-9."""
    golden = _golden()
    for scenario in SCENARIOS:
        for name, rtols in golden["rtol"][scenario].items():
            for key, rtol in rtols.items():
                if name in NO_SOLVER:
                    assert rtol == RTOL_EXACT, (scenario, name, key)
                else:
                    change = golden["sensitivity"][scenario][name][key]
                    assert rtol == max(SOLVERS[name][0], SAFETY * change), (scenario, name, key)


#: Headline metrics that a changed design value must move outside the lock.
_HEADLINE = ("rms_roll_ss_deg", "rms_fin_deg")
#: One-line changes of a design value: rho 1 -> 1.05 (a 5 % heavier input weight) for every
#: solver controller on ``paper`` (with the paper's weight set, as the scenario runs them) and
#: for mpc-qp on ``ss6``. On ``ss6`` rmpc-offline has the widest tolerances (its offline LMI
#: optimum fixes gamma but not the gain once the fin-angle bound is active, so its gains
#: follow the solver's path) and its weights hardly act there: rho = 0.5 moves its RMS fin
#: angle by 2.9 %, inside the 4.6 % its tightened solves moved it. The change it must still
#: catch is one of eps (0.01 -> 0.02, which moves the RMS fin angle by 64 %).
_LOCKED = set(json.loads(GOLDEN.read_text(encoding="utf-8"))["metrics"]["paper"])
_CHANGES = [
    (name, "paper", {"rho": 1.05, "weights": "paper"}) for name in sorted(set(SOLVERS) & _LOCKED)
] + [
    ("mpc-qp", "ss6", {"rho": 1.05}),
    ("rmpc-offline", "ss6", {"eps": 0.02}),
]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "scenario", "change"), _CHANGES)
def test_a_one_line_change_of_a_design_value_fails_the_lock(
    name: str, scenario: str, change: dict[str, Any]
) -> None:
    """The lock is not so loose that it hides a one-line change of a weight or of eps."""
    from finroll.simulation.comparison import run_comparison

    golden = _golden()
    run = run_comparison(scenario, [name], options={name: change}).runs[name]
    for key in _HEADLINE:
        want = golden["metrics"][scenario][name][key]
        rtol = golden["rtol"][scenario][name][key]
        assert not _close(run.metrics[key], want, rtol), (key, run.metrics[key], want, rtol)


def _write(only: list[str] | None = None) -> None:
    """Write the lock; with ``only``, rewrite those controllers' entries and keep the rest."""
    from finroll.simulation.comparison import run_comparison

    if only:
        metrics = {
            scenario: {n: dict(r.metrics) for n, r in run_comparison(scenario, only).runs.items()}
            for scenario in SCENARIOS
        }
    else:
        metrics = {scenario: current_metrics(scenario) for scenario in SCENARIOS}
    sensitivity: dict[str, dict[str, dict[str, float]]] = {}
    for scenario in SCENARIOS:
        base = metrics[scenario]
        change = {name: dict.fromkeys(base[name], 0.0) for name in SOLVERS if name in base}
        for level in (0, 1):
            tight = {name: SOLVERS[name][1][level] for name in change}
            runs = run_comparison(scenario, list(change), options=tight).runs if change else {}
            for name in change:
                for key, want in base[name].items():
                    got = runs[name].metrics[key]
                    if math.isfinite(want) and math.isfinite(got):
                        change[name][key] = max(change[name][key], _relative(got, want))
        sensitivity[scenario] = change
    rtol = {
        scenario: {
            name: {
                key: (
                    RTOL_EXACT
                    if name in NO_SOLVER
                    else max(SOLVERS[name][0], SAFETY * sensitivity[scenario][name][key])
                )
                for key in values
            }
            for name, values in metrics[scenario].items()
        }
        for scenario in SCENARIOS
    }
    out = {
        "metrics": {
            scenario: {
                name: {k: (v if math.isfinite(v) else None) for k, v in values.items()}
                for name, values in metrics[scenario].items()
            }
            for scenario in SCENARIOS
        },
        "sensitivity": sensitivity,
        "rtol": rtol,
    }
    if only:  # the other controllers' entries as they were
        kept = _golden()
        for part, scenario in ((p, sc) for p in out for sc in SCENARIOS):
            kept[part][scenario].update(out[part][scenario])
        out = kept
    GOLDEN.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {GOLDEN}")


def _add() -> None:
    """Lock the registered controllers the file does not hold yet: ``_write`` of those names,
    so every entry the file holds is kept as it is."""
    from finroll.controllers.registry import available

    held = _golden()["metrics"][SCENARIOS[0]]
    new = [n for n, ok in available("roll").items() if ok and n not in held]
    if not new:
        print("nothing to add")
        return
    _write(new)


if __name__ == "__main__":
    if sys.argv[1:] == ["--add"]:
        _add()
    elif sys.argv[1:2] == ["--write"]:
        _write(sys.argv[2:])
    else:
        sys.exit("usage: python tests/test_behaviour_lock.py --write [CONTROLLER ...] | --add")
