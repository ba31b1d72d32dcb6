"""The speed targets of ``finroll bench --peers``, read from a :class:`PeerBench`.

Each target is a ratio of median CPU times per step, the *worst* of the repeats.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from finroll.studies.bench import TargetCheck

if TYPE_CHECKING:  # peer_bench imports this module
    from finroll.studies.peer_bench import PeerBench

__all__ = ["peer_targets"]

#: (name, numerator, denominator, bound): ratios of median CPU times, larger is better.
_SPEEDUPS = (
    ("nmpc-ipopt faster than do-mpc (collocation)", "do-mpc-collocation", "nmpc-ipopt", 2.0),
    ("nmpc-rti faster than do-mpc (collocation)", "do-mpc-collocation", "nmpc-rti", 20.0),
    ("nmpc-ipopt faster than do-mpc tuned", "do-mpc-collocation-tuned", "nmpc-ipopt", 2.0),
    ("nmpc-rti faster than do-mpc tuned", "do-mpc-collocation-tuned", "nmpc-rti", 20.0),
    ("mpc-qp faster than python-control", "python-control-mpc", "mpc-qp", 500.0),
    ("rmpc-offline faster than rmpc-lmi", "rmpc-lmi", "rmpc-offline", 100.0),
    ("rmpc-lmi faster than the rebuilt LMI", "rmpc-naive", "rmpc-lmi", 4.0),
    ("mpc-multistage faster than do-mpc (multi-stage)", "do-mpc-multistage", "mpc-multistage", 2.0),
    ("mpc-multistage within 4x of nmpc-ipopt", "nmpc-ipopt", "mpc-multistage", 0.25),
)


def peer_targets(bench: PeerBench) -> list[TargetCheck]:
    """The issue's targets, each the *worst* of the repeats (a target must pass in every run).

    A ratio against a peer whose first moves failed their check is a miss ("another
    problem"); a ratio whose controllers did not run is NaN (a miss, "not measured").
    """
    wrong = {(c.peer, c.finroll) for c in bench.checks if not c.passed}
    out: list[TargetCheck] = []
    for name, num, den, bound in _SPEEDUPS:
        values = [r[num].cpu_p50 / r[den].cpu_p50 for r in bench.runs if num in r and den in r]
        value = min(values) if values else math.nan
        valid = (num, den) not in wrong and (den, num) not in wrong
        note = "" if valid else "first moves differ: another problem"
        out.append(TargetCheck(name, value, bound, True, note or _spread(values), valid))
    walls = [r["mpc-qp"].overhead for r in bench.runs if "mpc-qp" in r]
    value = max(walls) if walls else math.nan
    out.append(TargetCheck("mpc-qp wall / QP solver time", value, 1.5, False, _spread(walls)))
    out.append(
        TargetCheck(
            "structure-exploiting NMPC faster than do-mpc",
            math.nan,
            5.0,
            True,
            "not built: fatrop in this CasADi has no dual warm start (6-7 iterations a step)",
        )
    )
    return out


def _spread(values: list[float]) -> str:
    return "runs: " + ", ".join(f"{v:.3g}" for v in values) if values else "not measured"
