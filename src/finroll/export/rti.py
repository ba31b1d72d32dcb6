"""The export of ``nmpc-rti``: its condensed QP function and prediction map as CasADi C code.

The exported controller is ``nmpc-rti`` with ``solver = "daqp"``
(:mod:`~finroll.controllers.mpc.rti_condensed`): each sample evaluates the generated ``rti_qp`` (the
stage linearisations along the shifted trajectory and the condensed QP, the very function the Python
controller compiles), solves it with DAQP, and shifts the solution with the LQR tail; ``rti_F`` (the
prediction map) gives the LQR rollout a reset starts from.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import casadi as ca

from finroll.controllers.base import ControlProblem
from finroll.errors import FinrollError
from finroll.export.c_text import c_array

__all__ = ["rti_export"]


def _generated(functions: list[ca.Function]) -> dict[str, bytes]:
    """``finroll_model.c`` and ``.h`` holding the functions (CasADi's code generation)."""
    with tempfile.TemporaryDirectory(prefix="finroll-export-") as tmp:
        gen = ca.CodeGenerator("finroll_model.c", {"with_header": True})
        for fn in functions:
            gen.add(fn)
        gen.generate(os.path.join(tmp, ""))
        return {n: Path(tmp, n).read_bytes() for n in ("finroll_model.c", "finroll_model.h")}


def rti_export(
    problem: ControlProblem, options: dict[str, Any]
) -> tuple[Any, dict[str, Any], dict[str, bytes]]:
    """The Python controller, the template values and the generated model files."""
    from finroll.controllers.mpc.nmpc_rti import RealTimeIterationMPC
    from finroll.controllers.mpc.qp_scaling import bryson_scaling
    from finroll.controllers.mpc.rti_condensed import (
        condensed_rti_function,
        rti_layout,
        rti_parameters,
    )
    from finroll.controllers.mpc.rti_stage import prediction_map, stage_linearization
    from finroll.controllers.mpc.sparse_qp import SparseQP

    if options.setdefault("solver", "daqp") != "daqp":
        raise FinrollError("finroll export: nmpc-rti is exported with solver = daqp only")
    ctrl = RealTimeIterationMPC(problem, **options)
    mpc, N = ctrl.mpc, ctrl.mpc.N
    scaling = bryson_scaling(SparseQP(mpc), problem.params.natural_frequency)
    qp_fn = condensed_rti_function(stage_linearization(problem), mpc)
    x, u, d = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("d")
    F = ca.Function("rti_F", [x, u, d], [prediction_map(problem)(x, u, d)])
    layout = rti_layout(N)
    sat = mpc.limits.alpha_sat
    data = [
        c_array("LV", [-1.0] * N + [0.0] * N),
        c_array("UV", [1.0] * N + [1e30] * N),
        c_array("D_U", [sat] * N),
        c_array("K_LQR", mpc.K),
        c_array("A_LIN", mpc.A),
        c_array("B_LIN", mpc.B[:, 0]),
        c_array("QP_PAR", rti_parameters(mpc, scaling)),
    ]
    consts = {"SAT": sat, "DU": mpc.du, "E_RATE": 1.0 / sat, "D_S": mpc.alpha_stall}
    ints = {
        "IU": mpc.iu[0],
        "IS": mpc.i_s[0],
        **{f"OUT_{k.upper()}": sl.start for k, sl in layout.items()},
        "QP_SZ_ARG": qp_fn.sz_arg(),
        "QP_SZ_RES": qp_fn.sz_res(),
        "QP_SZ_IW": qp_fn.sz_iw(),
        "QP_SZ_W": qp_fn.sz_w(),
        "F_SZ_IW": F.sz_iw(),
        "F_SZ_W": F.sz_w(),
    }
    values = {
        "data": data,
        "consts": consts,
        "ints": {k: int(v) for k, v in ints.items()},
        "warm": mpc.warm_start,
        "qp_out": layout["offset"].stop,
    }
    return ctrl, values, _generated([qp_fn, F])
