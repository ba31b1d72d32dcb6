"""Print the sets the robust controllers are built on, per preset, as JSON (docs/robust.md).

``PYTHONPATH=src python tools/robust_sets.py [PRESET ...]`` (default: paper-printed,
paper-consistent, paper-consistent-fins4; about 20 s each). Figures:

* ``tube``: ``mpc-tube``'s error bound on its default box (20 deg, 10 deg/s, 20 deg, 20 deg)
  over the 17 plants of the +-20 % corners: ``w_max`` (roll [deg], roll rate [deg/s], fin
  [deg] per sample), its parameter and remainder parts, whether it held on the fresh
  samples; the stall-row tightening [deg] of the fixed tube of the whole box at stages 1,
  5, 10, 20 and the input tightening [deg] an LQR ancillary gain (Bryson's weights) adds at
  stage 1;
* ``rmpc_sat``: the roll-rate bound ``p_stall`` [deg/s] that keeps the stall bound with the
  fin anywhere in its range, the Lipschitz W's diagonal as rmpc-sat fits it and as the
  cheapest fit has it, and the largest half width of the ``"extremes"`` set (to 0.01) at
  which the LMIs are feasible at x = (6 deg, 2 deg/s, 0), with W = 0 and with its W.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from finroll.controllers.base import ControlProblem
from finroll.controllers.lmi.saturation import FIN_COST, SaturatedRobustMPC
from finroll.controllers.mpc.tube_problem import reach_coefficients
from finroll.controllers.registry import make_controller
from finroll.plant.lipschitz import lipschitz_bound
from finroll.plant.params import preset

DEFAULT = ("paper-printed", "paper-consistent", "paper-consistent-fins4")


def _deg(a: np.ndarray) -> list[float]:
    return [round(math.degrees(float(v)), 4) for v in np.ravel(a)]


def tube_figures(problem: ControlProblem) -> dict[str, object]:
    tube = make_controller("mpc-tube", problem)
    b, mpc = tube.bound, tube.mpc
    up = b.region.upper
    fixed = reach_coefficients(mpc.A, mpc.B, mpc.c_alpha_e, np.zeros(3), mpc.N)
    stall = np.einsum("kij,j->k", fixed.stall, b.w_max)
    lqr = reach_coefficients(mpc.A, mpc.B, mpc.c_alpha_e, -mpc.K, mpc.N)
    return {
        "w_max": _deg(b.w_max),
        "parameter_part": _deg(b.parameter_part @ up),
        "remainder_part": _deg(b.remainder_part @ up),
        "holds": b.holds,
        "worst_ratio": b.worst_ratio,
        "fixed_tube_stall_tightening_deg": {k: _deg(stall[k])[0] for k in (1, 5, 10, 20)},
        "lqr_ancillary_input_tightening_stage1_deg": _deg(lqr.inputs[1].sum(0) @ b.w_max)[0],
    }


def _feasible(problem: ControlProblem, h: float, W: object) -> bool:
    ctrl = SaturatedRobustMPC(problem, plants="extremes", half_width=h, W=W)
    return ctrl.solve(np.radians([6.0, 2.0, 0.0])).has_solution


def largest_half_width(problem: ControlProblem, W: object) -> float:
    lo, hi = 0.0, 0.5
    while hi - lo > 0.01:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _feasible(problem, mid, W) else (lo, mid)
    return round(lo, 3)


def sat_figures(problem: ControlProblem) -> dict[str, object]:
    ctrl = SaturatedRobustMPC(problem)
    p = problem.params
    return {
        "p_stall_deg_s": _deg(ctrl.data.rate_max)[0],
        "W_diag_rmpc_sat": np.diag(ctrl.data.base.W).round(5).tolist(),
        "fin_cost": FIN_COST,
        "W_diag_cheapest": np.diag(lipschitz_bound(p).W).round(5).tolist(),
        "largest_feasible_half_width_W0": largest_half_width(problem, 0.0),
        "largest_feasible_half_width_W": largest_half_width(problem, "lipschitz"),
    }


def main(argv: list[str]) -> int:
    out = {}
    for name in argv or DEFAULT:
        problem = ControlProblem(preset(name))
        out[name] = {"tube": tube_figures(problem), "rmpc_sat": sat_figures(problem)}
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
