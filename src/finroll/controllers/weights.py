"""Weight sets of the optimal controllers: the paper's, Bryson's rule, or given ``Q`` and ``R``.

Every controller with a quadratic cost (``lqr``, ``mpc-qp``, ``nmpc-ipopt``, ``nmpc-rti``,
``mpc-multistage``, ``mpc-tube``, ``rmpc-lmi``, ``rmpc-offline``, ``rmpc-sat``) takes the
options ``weights`` and ``rho`` (:func:`weights_option`, :func:`rho_option`) and turns them
into ``Q`` (on the state ``[phi, p, alpha_m]``) and ``R`` (on the fin command) with
:func:`resolve_weights`:

``"paper"``
    Malekizade et al. (2016), Section 4: ``Q = diag(1, 0.1, 0.1)``, ``R = 0.01``
    (:data:`PAPER_Q`, :data:`PAPER_R`). The weight 0.1 on the fin-angle state is ten times
    ``R``; since ``alpha_m`` follows the command within ``T_e = 0.2 s``,
    ``Q33 alpha_m^2 + R u^2 ~ (Q33 + R) u^2`` and the effective input weight is at least 0.1:
    it caps the fin stroke whatever ``R`` is: the RMS fin angle of ``lqr`` on the paper's
    resonant sea is about 6 % of ``alpha_sat`` on ``paper-consistent`` and 36 % on
    ``paper-printed`` (``rms_fin_deg`` of ``finroll run --scenario paper-consistent
    --controller lqr``, and of ``--scenario paper``). Kept for ``finroll reproduce`` and the
    ``paper`` scenarios.
``"bryson"`` (the default)
    Each quantity scaled by its admissible range (Bryson's rule),
    ``Q = diag(w_phi / phi_max^2, 1 / p_max^2, 0)``, ``R = 1 / alpha_sat^2``, with the ranges

    ==========  ==========================  ================================================
    quantity    range                       why
    ==========  ==========================  ================================================
    roll phi    ``phi_max`` = 1 deg         the roll at which one accepts full fin stroke;
                                            it only places ``rho = 1`` (``rho`` sweeps it)
    rate p      ``p_max = omega_n phi_max`` the rate of a ``phi_max`` roll at the natural
                                            roll frequency: 0.418 deg/s on
                                            ``paper-printed`` and 0.419 deg/s on
                                            ``paper-consistent`` (``omega_n`` is
                                            ``roll_natural_frequency_rad_s`` of ``finroll
                                            linearize --preset NAME``)
    fin alpha_m weight 0                    an actuator state that follows ``u`` within
                                            ``T_e``: a weight on it adds to ``R`` and caps
                                            the stroke (the paper's set); its range
                                            ``alpha_sat`` is a hard constraint in every MPC
                                            and a clip in ``lqr``
    command u   ``alpha_sat`` (20 deg)      the mechanical limit
    ==========  ==========================  ================================================

    and ``w_phi = 0`` (:data:`BRYSON_ROLL_ANGLE_WEIGHT`): the roll is weighted through its
    rate, a high-pass weighted roll that is zero at zero frequency, where the waves carry no
    energy. A cost on the roll *angle* in a controller without a disturbance model buys hull
    stiffness (a fin moment in phase with ``-phi``), which does no work on the roll mode and
    costs fin; with ``w_phi = 0`` the LQR gain's roll-angle entry is the small negative one
    that compensates the sampling and actuator delay. ``w_phi = 1`` (the literal rule, the
    roll mode's energy over ``Delta GM phi_max^2``) is available as a ``{"Q", "R"}`` set.
    ``(A, Q^1/2)`` stays detectable: the rate observes the roll and the fin angle through the
    dynamics. ``finroll reproduce`` reports the share of the fin-authority bound that each
    set reaches on the paper's resonant sea (docs/weights.md).
``{"Q": Q, "R": r}``
    ``Q`` symmetric positive semidefinite 3x3 or its diagonal [1/rad^2, s^2/rad^2, 1/rad^2],
    ``r > 0`` [1/rad^2].

``rho > 0`` multiplies ``R`` of whichever set: the effort knob (``rho < 1`` lets the fin
work harder). The LMI robust MPCs receive ``Q`` and ``R`` divided by ``max(diag Q)``
(``normalise=True``): Theorem 1's optimum is invariant to a common scale of the weights, the
conic solver is not (Bryson's ``diag Q ~ 2e4`` made most rmpc-lmi steps fail unscaled); the
paper's set has ``max(diag Q) = 1`` and is unchanged.

Where a run's set comes from: the controller's own ``weights`` option; else the default of
its :class:`~finroll.controllers.base.ControlProblem` (``problem.default_weights``: a
scenario's ``[controller] weights``, which the ``paper`` scenarios set to ``"paper"``, so
``make_controller("lqr", load_scenario("paper").resolve().problem)`` is the paper's LQR);
else ``"bryson"``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from finroll import validate
from finroll.controllers import options as opt
from finroll.errors import ParameterError
from finroll.units import from_deg
from finroll.validate import POSITIVE

if TYPE_CHECKING:
    from finroll.controllers.base import ControlProblem
    from finroll.plant.params import ShipParams

__all__ = [
    "BRYSON_ROLL",
    "BRYSON_ROLL_ANGLE_WEIGHT",
    "PAPER_Q",
    "PAPER_R",
    "Q_UNIT",
    "WEIGHT_SETS",
    "WeightOptions",
    "Weights",
    "bryson_ranges",
    "bryson_weights",
    "check_weights",
    "resolve_weights",
    "rho_option",
    "weights_option",
]

#: State weight on ``[phi, p, alpha_m]``, ``diag(1, 0.1, 0.1)`` [1/rad^2, s^2/rad^2, 1/rad^2]
#: (read-only).
PAPER_Q = np.diag([1.0, 0.1, 0.1])
PAPER_Q.flags.writeable = False
#: Unit of the state weight's diagonal entries.
Q_UNIT = "1/rad^2, s^2/rad^2, 1/rad^2"
#: Input weight on the fin command ``alpha_c`` [1/rad^2].
PAPER_R = 0.01
#: Bryson's admissible roll amplitude ``phi_max`` [rad] (1 deg).
BRYSON_ROLL = float(from_deg(1.0))
#: Bryson's weight on the roll angle relative to ``1 / phi_max^2`` [-]: 0, roll through its rate.
BRYSON_ROLL_ANGLE_WEIGHT = 0.0
#: The named weight sets.
WEIGHT_SETS = ("paper", "bryson")
_ALLOWED = "'paper', 'bryson' or a table {Q = [q_roll, q_rate, q_fin] or 3x3, R = r > 0}"


@dataclass(frozen=True, eq=False)
class Weights:
    """A resolved weight set.

    Attributes
    ----------
    Q : ndarray, shape (3, 3)
        State weight on ``[phi, p, alpha_m]`` [1/rad^2, s^2/rad^2, 1/rad^2] (read-only).
    R : float
        Input weight on the fin command [1/rad^2].
    """

    Q: np.ndarray
    R: float


def bryson_ranges(params: ShipParams) -> dict[str, float]:
    """Bryson's admissible ranges: ``phi_max`` [rad], ``p_max`` [rad/s], ``u_max`` [rad]."""
    return {
        "phi_max": BRYSON_ROLL,
        "p_max": params.natural_frequency * BRYSON_ROLL,
        "u_max": params.alpha_sat,
    }


def bryson_weights(params: ShipParams) -> Weights:
    """Bryson's set (``rho = 1``) on the controller's model ``params``, see the module doc."""
    r = bryson_ranges(params)
    q = [BRYSON_ROLL_ANGLE_WEIGHT / r["phi_max"] ** 2, 1.0 / r["p_max"] ** 2, 0.0]
    return Weights(_read_only(np.diag(q)), 1.0 / r["u_max"] ** 2)


def check_weights(name: str, value: Any) -> str | Mapping[str, Any] | None:
    """The ``weights`` option in canonical form: a set's name, a read-only ``{Q, R}``, or None
    (the problem's default set).

    Raises
    ------
    ParameterError
        Naming ``weights`` for a wrong name or type, ``weights.Q`` / ``weights.R`` for a bad
        matrix or number, and a table with other keys than ``Q`` and ``R``.
    """
    if value is None:
        return None
    if isinstance(value, str):
        return validate.choice(name, value, WEIGHT_SETS)
    if not isinstance(value, Mapping):
        raise ParameterError(name, value, _ALLOWED)
    if set(value) != {"Q", "R"}:
        raise ParameterError(name, dict(value), "a table with exactly the keys Q and R")
    Q = value["Q"]
    Q = Q.tolist() if isinstance(Q, np.ndarray) else Q  # a one-line message
    Q = _read_only(validate.psd_matrix(f"{name}.Q", Q, 3, Q_UNIT))
    R = validate.real(f"{name}.R", value["R"], POSITIVE, "1/rad^2")
    return MappingProxyType({"Q": Q, "R": R})


def resolve_weights(
    problem: ControlProblem | None, weights: Any, rho: float = 1.0, *, normalise: bool = False
) -> Weights:
    """``Q`` and ``R`` of a ``weights`` option with ``R`` multiplied by ``rho``.

    Parameters
    ----------
    problem : ControlProblem or None
        Bryson's ranges are taken from ``problem.params`` (the controller's model); None
        allows only ``"paper"`` and ``{Q, R}``.
    weights : {"paper", "bryson"}, mapping or None
        The option (checked here again); None: the problem's ``default_weights`` (a
        scenario's ``[controller] weights``), else ``"bryson"``.
    rho : float
        Input weight multiplier, > 0.
    normalise : bool
        Divide both by ``max(diag Q)`` (the LMI robust MPCs; no change when it is 0).
    """
    rho = validate.real("rho", rho, POSITIVE)
    spec = check_weights("weights", weights)
    if spec is None:
        default = None if problem is None else problem.default_weights
        spec = check_weights("default_weights", "bryson" if default is None else default)
    if spec == "paper":
        base = Weights(PAPER_Q, PAPER_R)
    elif spec == "bryson":
        if problem is None:
            raise ParameterError("weights", spec, "'paper' or {Q, R} without a problem")
        base = bryson_weights(problem.params)
    else:
        assert isinstance(spec, Mapping)  # check_weights: a name of WEIGHT_SETS or {Q, R}
        base = Weights(spec["Q"], spec["R"])
    scale = float(np.max(np.diag(base.Q))) if normalise else 1.0
    scale = scale if scale > 0.0 else 1.0
    return Weights(_read_only(base.Q / scale), rho * base.R / scale)


def weights_option(default: str | None = None) -> Any:
    """The ``weights`` option field of an optimal controller (see the module doc)."""
    return opt.option(
        default,
        "Weight set: 'bryson' scales roll rate and command by their ranges (fin-angle "
        "state unweighted), 'paper' is Q = diag(1, 0.1, 0.1), R = 0.01, or {Q, R}; see "
        "finroll.controllers.weights. None: the scenario's [controller] weights "
        "(problem.default_weights), else 'bryson'.",
        allowed=f"{_ALLOWED}, or None",
        check=check_weights,
    )


def rho_option() -> Any:
    """The ``rho`` option field: the multiplier of the input weight (the effort knob)."""
    return opt.real(
        1.0,
        "Multiplies the input weight R of the set: the effort knob (smaller: more fin).",
        within=POSITIVE,
    )


def _read_only(Q: np.ndarray) -> np.ndarray:
    Q = np.array(Q, dtype=float)
    Q.flags.writeable = False
    return Q


@opt.options_class
class WeightOptions(opt.Options):
    """The weight-set options of every optimal controller, declared once: ``weights``, ``rho``."""

    weights: Any = weights_option()
    rho: float = rho_option()
