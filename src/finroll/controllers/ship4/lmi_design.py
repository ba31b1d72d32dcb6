"""Theorem 1's data on the container ship: the rudder's model, its remainder weight, its bounds.

The paper's LMI robust MPC (:mod:`finroll.controllers.lmi`) carried over to the 4-DOF ship
(:mod:`finroll.plant.son_nomoto`) as far as its assumptions allow
(:mod:`finroll.controllers.lmi.general` for ``n`` states and ``m`` inputs):

- the model: the discrete linearisation at straight running restricted to the rudder's
  states ``[v, r, psi, p, phi, delta]`` with the command ``delta_c`` (``rrd-lq``'s and
  ``rrd-mpc``'s), optionally with the surge deviation ``u`` in front (``surge=True``). At
  straight running the surge row and column of ``A`` vanish off the diagonal and ``B`` has no
  surge entry for the rudder (every lateral force is odd in the lateral motion), so the
  surge mode ``exp(-Ts/T_u)`` is uncontrollable from the rudder; but the speed loss in the
  lateral motion is second order in it, part of the remainder ``f~``, and the lateral rows
  of ``f~`` depend on ``u``: only the model with ``u`` carries the remainder bound of
  :func:`~finroll.plant.son_nomoto.lipschitz.ship_lipschitz_bound` honestly. The shaft
  (held at its operating point by its own command) and the fins (held at zero) stay out;
- ``W``: the ship's Lipschitz bound on its box (``"lipschitz"``: the diagonal ``W``
  restricted to the kept states and ``delta_c``; ``"lipschitz-scalar"``: its scalar ``w``
  times the identity), or a number ``w`` (``w I``);
- the weights of ``rrd-mpc`` on the states themselves, ``diag(0, q_r, q_psi, q_p, q_phi, 0)``
  and ``rho r_rudder``;
- the bound rows: the rudder angle ``|delta_c| <= rudder_max``, its step from the rudder's
  angle ``|delta_c - delta| <= T_R rudder_rate_max`` (the servo's rate limit), and with
  ``box=True`` the Lipschitz box ``|x_j| <= box_j`` for each kept state (the remainder bound
  holds only there, so the invariant ellipsoid must lie inside it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from finroll.controllers.lmi.general import GeneralLMIData
from finroll.controllers.ship4.problem import ShipControlProblem
from finroll.errors import ParameterError
from finroll.plant.son_nomoto.lipschitz import (
    DEFAULT_BOX,
    ShipLipschitzBound,
    ship_lipschitz_bound,
)

__all__ = ["RUDDER_LMI_STATES", "R_RUDDER", "WEIGHTS", "ShipLMIDesign", "ship_lmi_design"]

#: The rudder's states of the design model (``u`` in front with ``surge=True``).
RUDDER_LMI_STATES = ("v", "r", "psi", "p", "phi", "delta")

#: ``rrd-mpc``'s state weights (per rad and rad/s) and its rudder weight [1/rad^2].
WEIGHTS = {"r": 1000.0, "psi": 1.0, "p": 1000.0, "phi": 10.0}
R_RUDDER = 5.0


@dataclass(frozen=True)
class ShipLMIDesign:
    """The data with what they came from.

    Attributes
    ----------
    data : GeneralLMIData
    states : tuple of str
        Names of the design model's states.
    lipschitz : ShipLipschitzBound or None
        The bound ``W`` came from (None for a given ``w``).
    W_name : str
        ``"lipschitz"``, ``"lipschitz-scalar"`` or ``"w=..."``.
    """

    data: GeneralLMIData
    states: tuple[str, ...]
    lipschitz: ShipLipschitzBound | None
    W_name: str


def ship_lmi_design(
    problem: ShipControlProblem,
    *,
    W: str | float = "lipschitz",
    eps: float = 1e-3,
    surge: bool = True,
    box: bool = True,
    rho: float = 1.0,
    weights: dict[str, float] | None = None,
    r_rudder: float = R_RUDDER,
    lipschitz: ShipLipschitzBound | None = None,
    lipschitz_box: dict[str, float] | None = None,
    n_fit: int = 20_000,
) -> ShipLMIDesign:
    """Theorem 1's data on the rudder's model of ``problem`` (module docstring).

    Parameters
    ----------
    problem : ShipControlProblem
    W : {"lipschitz", "lipschitz-scalar"} or float
        Remainder weight (module docstring); a number ``w >= 0`` is ``w I``.
    eps : float
        Lemma-2 parameter (> 0). With ``surge`` it must be below ``1/lambda_u^2 - 1`` of the
        uncontrollable surge mode ``lambda_u`` for (36) to be feasible at all.
    surge : bool
        Put the surge deviation ``u`` in the model.
    box : bool
        Add the Lipschitz box's state bounds (needs a Lipschitz bound: computed if not given).
    rho : float
        Multiplies the rudder weight.
    weights : dict, optional
        State weights by name (``q_r``, ``q_psi``, ``q_p``, ``q_phi`` as ``"r"``, ``"psi"``,
        ``"p"``, ``"phi"``) [per rad, rad/s]; default :data:`WEIGHTS` (``rrd-mpc``'s).
    r_rudder : float
        Weight on the rudder command [1/rad^2].
    lipschitz : ShipLipschitzBound, optional
        A bound already computed on this ship, rpm and Ts (else computed, about 10 s).
    lipschitz_box : dict, optional
        Half-widths of the box, by name (:data:`~finroll.plant.son_nomoto.lipschitz.DEFAULT_BOX`
        entries; the rudder's default to its limit).
    n_fit : int
        Samples of the Lipschitz fit (and of its verification).
    """
    lin = problem.linear
    states = (("u",) if surge else ()) + RUDDER_LMI_STATES
    rows = [lin.state_names.index(k) for k in states]
    col = [lin.input_names.index("delta_c")]
    A, B = lin.A[np.ix_(rows, rows)], lin.B[np.ix_(rows, col)]
    need_bound = box or isinstance(W, str)
    if need_bound and lipschitz is None:
        lipschitz = ship_lipschitz_bound(
            problem.params,
            rpm=problem.rpm,
            Ts=problem.Ts,
            box=lipschitz_box,
            n_fit=n_fit,
            n_verify=n_fit,
        )
    z_names = (*states, "delta_c")
    if isinstance(W, str):
        if W not in ("lipschitz", "lipschitz-scalar"):
            raise ParameterError("W", W, "'lipschitz', 'lipschitz-scalar' or a number >= 0")
        assert lipschitz is not None
        if W == "lipschitz":
            pick = [lipschitz.names.index(k) for k in z_names]
            Wm = np.diag(np.diag(lipschitz.W)[pick])
        else:
            Wm = lipschitz.w * np.eye(len(z_names))
        W_name = W
    else:
        w = float(W)
        if not (np.isfinite(w) and w >= 0):
            raise ParameterError("W", W, "'lipschitz', 'lipschitz-scalar' or a number >= 0")
        Wm, W_name = w * np.eye(len(z_names)), f"w={w:g}"
    lim = problem.limits
    i_delta = states.index("delta")
    G_u = [[1.0], [1.0]]
    G_x = [np.zeros(len(states)), -np.eye(len(states))[i_delta]]
    bound = [lim.rudder_max, lim.rudder_step]
    if box:
        assert lipschitz is not None
        for j, k in enumerate(states):
            G_u.append([0.0])
            G_x.append(np.eye(len(states))[j])
            bound.append(float(lipschitz.box[lipschitz.names.index(k)]))
    q = WEIGHTS | dict(weights or {})
    # Conditioning only: the states in units of the default Lipschitz box, the rudder of its
    # limit (the Riccati scale of the 1-DOF program left Clarabel with solver errors here).
    scale = {**DEFAULT_BOX, "delta": lim.rudder_max}
    Qx = np.diag([q.get(k, 0.0) for k in states])
    data = GeneralLMIData(
        A=A,
        B=B,
        W=Wm,
        eps=eps,
        Qx=Qx,
        Ru=np.array([[rho * r_rudder]]),
        G_u=np.array(G_u),
        G_x=np.array(G_x),
        bound=np.array(bound),
        state_scale=np.diag([scale[k] for k in states]),
        input_scale=np.array([lim.rudder_max]),
    )
    return ShipLMIDesign(data, states, lipschitz, W_name)
