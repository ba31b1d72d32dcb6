"""The built-in controllers as the registry lists them, as data (none of them imported).

Each entry is ``(name, "module:Class", one-line summary, optional modules it needs)``;
:mod:`finroll.controllers.registry` registers :data:`ROLL_CONTROLLERS` for the 1-DOF fin-roll
plant (family ``"roll"``) and :data:`SHIP_CONTROLLERS` for the container ship (``"ship4"``).
"""

from __future__ import annotations

__all__ = ["ROLL_CONTROLLERS", "SHIP_CONTROLLERS"]

#: ``(name, target, summary, needs)`` of each built-in controller of the 1-DOF plant.
ROLL_CONTROLLERS: tuple[tuple[str, str, str, tuple[str, ...]], ...] = (
    (
        "passive",
        "finroll.controllers.baselines.passive:Passive",
        "fins held at zero",
        (),
    ),
    (
        "pid",
        "finroll.controllers.baselines.pid:PID",
        "roll angle and rate feedback with anti-windup integral, saturated",
        (),
    ),
    (
        "phase-lead",
        "finroll.controllers.baselines.phase_lead:PhaseLead",
        "full fin against the roll rate advanced by a lead angle, smooth-switched",
        (),
    ),
    (
        "lqr",
        "finroll.controllers.baselines.lqr:LQR",
        "discrete LQR on the linearised model (Bryson's or the paper's Q, R), saturated",
        ("control",),
    ),
    (
        "rmpc-lmi",
        "finroll.controllers.lmi.online:RobustMPC",
        "the paper's LMI robust MPC (Theorem 1), solved every step (cvxpy + Clarabel)",
        (
            "cvxpy",
            "clarabel",
        ),
    ),
    (
        "rmpc-offline",
        "finroll.controllers.lmi.offline:ScheduledRobustMPC",
        "Wan & Kothare scheduled robust MPC: nested ellipsoids and gains computed offline",
        (
            "cvxpy",
            "clarabel",
        ),
    ),
    (
        "mpc-qp",
        "finroll.controllers.mpc.linear:LinearMPC",
        "linear MPC on the discrete linearisation, one condensed QP per step (DAQP; or OSQP)",
        (
            "daqp",
            "osqp",
        ),
    ),
    (
        "nmpc-ipopt",
        "finroll.controllers.mpc.nmpc:NonlinearMPC",
        "nonlinear MPC, multiple shooting on the CasADi model (IPOPT)",
        ("casadi",),
    ),
    (
        "nmpc-rti",
        "finroll.controllers.mpc.nmpc_rti:RealTimeIterationMPC",
        "nonlinear MPC by real-time iteration: one SQP step per sample (DAQP; or OSQP)",
        (
            "casadi",
            "daqp",
            "osqp",
        ),
    ),
)

_SHIP4 = "finroll.controllers.ship4"

#: The same of each built-in controller of the container ship.
SHIP_CONTROLLERS: tuple[tuple[str, str, str, tuple[str, ...]], ...] = (
    (
        "heading-pid",
        f"{_SHIP4}.autopilot:HeadingPID",
        "heading autopilot alone (PID on the Nomoto model), fins held: the ship's reference",
        (),
    ),
    (
        "heading-lq",
        f"{_SHIP4}.lq:HeadingLQ",
        "LQ heading keeping on the lateral model, no roll feedback",
        (),
    ),
    (
        "rrd-lq",
        f"{_SHIP4}.lq:RRDLQ",
        "LQ rudder-roll damping with the heading and roll bands separated by filters",
        (),
    ),
    (
        "fins-lq",
        f"{_SHIP4}.fins:FinsLQ",
        "LQ fins against the roll, the heading autopilot on the rudder",
        (),
    ),
    (
        "rrd-mpc",
        f"{_SHIP4}.mpc:RRDMPC",
        "linear MPC of heading and roll with the rudder, its rate limit a constraint (OSQP)",
        ("osqp",),
    ),
    (
        "rrd-fins-mpc",
        f"{_SHIP4}.mpc:RRDFinsMPC",
        "linear MPC of heading and roll with rudder and fins in one QP (OSQP)",
        ("osqp",),
    ),
    (
        "rrd-rmpc-offline",
        f"{_SHIP4}.rmpc_lmi:RRDScheduledRobustMPC",
        "the paper's LMI robust MPC (Theorem 1) with the rudder: nested ellipsoids, gains offline",
        ("cvxpy", "clarabel"),
    ),
    (
        "rrd-nmpc",
        f"{_SHIP4}.nmpc:RRDNonlinearMPC",
        "nonlinear MPC of heading and roll with the rudder on the 4-DOF model (IPOPT)",
        ("casadi",),
    ),
    (
        "rrd-nmpc-rti",
        f"{_SHIP4}.nmpc_rti:RRDRealTimeIterationMPC",
        "rrd-nmpc by real-time iteration: one SQP step per sample (CasADi sqpmethod, qrqp)",
        ("casadi",),
    ),
)
