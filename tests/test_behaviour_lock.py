"""Refactoring guard: the closed-loop metrics of every controller on ``paper`` and ``ss6``.

The golden file ``data/behaviour_lock.json`` holds the metrics that every registered
controller reached on the two scenarios when it was written (``python
tests/test_behaviour_lock.py --write``). A change that is meant to keep behaviour (a
refactoring, a move, a faster implementation of the same formulation) must reproduce them to
``RTOL`` relative; a change that is meant to alter a closed loop rewrites the file in the same
commit and says why in its message. A new controller is added to the file with ``--add``,
which leaves every entry already there as it is.

Timing figures are not compared (they are measurements, not behaviour).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

GOLDEN = Path(__file__).parent / "data" / "behaviour_lock.json"
SCENARIOS = ("paper", "ss6")
#: Relative tolerance of the lock (the issue's 1e-9), with an absolute floor for values that
#: are zero in one run and rounding noise in another [same unit as the metric].
RTOL = 1e-9
ATOL = 1e-12


def current_metrics(scenario: str, names: list[str] | None = None) -> dict[str, dict[str, float]]:
    """Metrics of every registered controller (or of ``names``) on ``scenario``."""
    from finroll.controllers.registry import available
    from finroll.simulation.comparison import run_comparison

    if names is None:
        names = [name for name, ok in available().items() if ok]
    comparison = run_comparison(scenario, names)
    return {name: dict(run.metrics) for name, run in comparison.runs.items()}


def _close(got: float, want: float | None) -> bool:
    if want is None:  # NaN in the golden file (JSON null)
        return got is None or math.isnan(got)
    return math.isfinite(got) and abs(got - want) <= ATOL + RTOL * abs(want)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_metrics_equal_the_locked_ones(scenario: str) -> None:
    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))[scenario]
    got = current_metrics(scenario)
    assert set(got) >= set(golden), f"controllers missing: {set(golden) - set(got)}"
    bad = [
        f"{name}.{key}: {got[name].get(key)!r} != {want!r}"
        for name, metrics in golden.items()
        for key, want in metrics.items()
        if not _close(got[name].get(key, math.nan), want)
    ]
    assert not bad, f"{len(bad)} metrics changed on {scenario}:\n" + "\n".join(bad[:40])


def _json_metrics(metrics: dict[str, float]) -> dict[str, float | None]:
    return {k: (v if math.isfinite(v) else None) for k, v in metrics.items()}


def _write() -> None:
    out = {}
    for scenario in SCENARIOS:
        out[scenario] = {
            name: _json_metrics(metrics) for name, metrics in current_metrics(scenario).items()
        }
    GOLDEN.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {GOLDEN}")


def _add() -> None:
    """Lock the registered controllers the file does not hold yet; every entry it holds is
    kept as it is (a new controller is locked without re-running, or touching, the others)."""
    from finroll.controllers.registry import available

    out = json.loads(GOLDEN.read_text(encoding="utf-8"))
    for scenario in SCENARIOS:
        new = [n for n, ok in available().items() if ok and n not in out[scenario]]
        if new:
            got = current_metrics(scenario, ["passive", *new])  # passive: the reference
            out[scenario].update({n: _json_metrics(got[n]) for n in new})
            print(f"{scenario}: added {', '.join(new)}")
    GOLDEN.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n", encoding="utf-8")


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        _write()
    elif sys.argv[1:] == ["--add"]:
        _add()
    else:
        sys.exit("usage: python tests/test_behaviour_lock.py --write | --add")
