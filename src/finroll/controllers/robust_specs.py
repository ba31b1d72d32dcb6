"""The registry entries of the three robust formulations (docs/robust.md).

Each entry holds the fields of :class:`finroll.controllers.registry.ControllerSpec` in its
order: name, ``"module:Class"`` entry point, one-line summary, required modules. The registry
registers them after its other built-ins.
"""

from __future__ import annotations

__all__ = ["ROBUST_SPECS"]

#: (name, entry point, summary, required modules) of each robust formulation.
ROBUST_SPECS: tuple[tuple[str, str, str, tuple[str, ...]], ...] = (
    (
        "mpc-multistage",
        "finroll.controllers.mpc.multistage:MultistageMPC",
        "multi-stage robust MPC: one horizon per plant of a parameter set, a shared first "
        "move (CasADi + IPOPT)",
        ("casadi",),
    ),
    (
        "mpc-tube",
        "finroll.controllers.mpc.tube:TubeMPC",
        "tube MPC: the nominal linear MPC with its bounds tightened by the error set of a "
        "parameter set (CasADi + IPOPT)",
        ("casadi",),
    ),
    (
        "rmpc-sat",
        "finroll.controllers.lmi.saturation:SaturatedRobustMPC",
        "saturation-aware LMI robust MPC: invariant ellipsoid of the saturated feedback, "
        "auxiliary gain, per step (cvxpy + Clarabel)",
        ("cvxpy", "clarabel"),
    ),
)
