"""The error set of ``mpc-tube``: how far any plant of the set can drift from the nominal one.

The tube MPC predicts with the nominal linearisation ``x+ = A x + B u`` (:mod:`.tube`). The
true next state of plant ``j`` of the parameter set is ``F_j(x, u, 0)`` (its RK4 map), so the
one-step model error is::

    w_j(x, u) = F_j(x, u, 0) - A x - B u
              = (A_j - A) x + (B_j - B) u + f~_j(x, u)

with ``A_j, B_j`` plant ``j``'s own linearisation and ``f~_j`` its nonlinear remainder, the
quantity the paper's Lipschitz weight ``W`` bounds (:mod:`finroll.plant.lipschitz`).
:func:`error_bound` bounds it componentwise and linearly in ``|z|``, ``z = [x; u]``, on a box
``region`` of states and inputs::

    |w_j(z)| <= M |z|,   M = max_j |[A_j - A, B_j - B]| + R             (elementwise)

The parameter part is exact (a linear map is bounded by its absolute value). ``R`` bounds the
remainders: each row ``i`` is fitted like the Lipschitz ``W`` (a linear programme: the
smallest ``sum_l R_il z_max,l`` with ``sum_l R_il |z_sl| >= max_j |f~_j,i(z_s)|`` on samples
of the box, its corners and faces), times a margin, and then verified on fresh samples of
the box and of every plant; ``worst_ratio`` (<= 1: held on every one) is what the bound
reports as holding. On the box, ``|w| <= M z_max = w_max``: the fixed error set of the tube.

Like ``W``, the bound is an estimate from samples, not a proof, valid inside the box, and it
holds for the wave moment the controller assumes (zero without preview): the wave's own
effect on the roll is no model error of the controller's prediction, and no tube contains
a sea it does not predict.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from finroll.errors import ParameterError
from finroll.plant.linearize import LinearModel, linearize
from finroll.plant.lipschitz import Region
from finroll.plant.model import RollModel
from finroll.plant.params import ShipParams

__all__ = ["ROUNDING", "ErrorBound", "error_bound", "model_error"]

#: Model errors below this [state units per sample] are rounding of the RK4 map (the fin
#: angle's lag is linear: its row of the error is 1e-17), neither fitted nor verified.
ROUNDING = 1e-12


@dataclass(frozen=True)
class ErrorBound:
    """Result of :func:`error_bound`.

    Attributes
    ----------
    M : ndarray, shape (3, 4)
        ``|w_j(z)| <= M |z|`` elementwise on ``region`` for every plant ``j``.
    parameter_part : ndarray, shape (3, 4)
        ``max_j |[A_j - A, B_j - B]|``.
    remainder_part : ndarray, shape (3, 4)
        ``R``, the fitted bound on the remainders (margin included).
    w_max : ndarray, shape (3,)
        ``M z_max``: the bound on the whole box [rad, rad/s, rad per sample].
    region : Region
    worst_ratio : float
        Largest ``|w_j,i(z)| / (M |z|)_i`` on the fresh samples (<= 1: it held on each).
    n_plants, n_fit, n_verify : int
    """

    M: np.ndarray
    parameter_part: np.ndarray
    remainder_part: np.ndarray
    w_max: np.ndarray
    region: Region
    worst_ratio: float
    n_plants: int
    n_fit: int
    n_verify: int

    @property
    def holds(self) -> bool:
        """True when the bound held on every verification sample."""
        return self.worst_ratio <= 1.0


def model_error(
    model: RollModel, nominal: LinearModel, Ts: float, z: np.ndarray, *, own: bool = False
) -> np.ndarray:
    """``F(x, u, 0) - A x - B u`` for rows ``z = [x, u]`` (shape (n, 4)) -> (n, 3).

    ``A, B`` are ``nominal``'s, or with ``own`` the model's own linearisation (its
    remainder ``f~``).
    """
    lin = linearize(model, Ts=Ts) if own else nominal
    F = model.discrete(Ts).map(z.shape[0])
    x, u = z[:, :3].T, z[:, 3:].T
    x_next = np.asarray(F(x, u, np.zeros((1, z.shape[0]))))
    return (x_next - lin.A @ x - lin.B @ u).T


def _fit_rows(z: np.ndarray, r: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Row ``i``: the smallest ``R_i . upper`` with ``R_i . |z_s| >= r_si`` (an LP)."""
    rows = []
    for i in range(r.shape[1]):
        if not np.any(r[:, i] > 0):
            rows.append(np.zeros(z.shape[1]))
            continue
        lp = optimize.linprog(
            c=upper, A_ub=-np.abs(z), b_ub=-r[:, i], bounds=[(0, None)] * z.shape[1], method="highs"
        )
        if lp.status != 0 or lp.x is None:  # pragma: no cover - feasible (R large enough)
            raise RuntimeError(f"remainder bound LP failed: {lp.message}")
        rows.append(lp.x)
    return np.array(rows)


def error_bound(
    nominal: ShipParams,
    plants: Sequence[ShipParams],
    Ts: float,
    region: Region | None = None,
    *,
    n_fit: int = 2000,
    n_verify: int = 5000,
    margin: float = 1.05,
    seed: int = 0,
) -> ErrorBound:
    """Bound the model error of every plant against ``nominal``'s linearisation.

    Parameters
    ----------
    nominal : ShipParams
        The controller's model (its linearisation at ``Ts`` is the prediction).
    plants : sequence of ShipParams
        The parameter set (the nominal among them, or not).
    Ts : float
        Sample time [s].
    region : Region, optional
        The box of ``z`` (:class:`~finroll.plant.lipschitz.Region` defaults when None).
    n_fit, n_verify : int
        Samples of the box per plant for the fit and for the verification (another seed).
    margin : float
        Factor >= 1 on the fitted remainder bound.
    seed : int
        Seed of the fit samples (verification: ``seed + 1``).
    """
    if not (np.isfinite(margin) and margin >= 1.0):
        raise ParameterError("margin", margin, "a finite number >= 1")
    region = Region() if region is None else region
    upper = region.upper
    lin0 = linearize(RollModel(nominal), Ts=Ts)
    z = np.vstack([region.corners(), region.sample(n_fit, np.random.default_rng(seed))])
    models = [RollModel(p) for p in plants]
    param = np.zeros((3, 4))
    remainder = np.zeros((z.shape[0], 3))
    for m in models:
        lin = linearize(m, Ts=Ts)
        param = np.maximum(param, np.abs(np.hstack([lin.A - lin0.A, lin.B - lin0.B])))
        remainder = np.maximum(remainder, np.abs(model_error(m, lin0, Ts, z, own=True)))
    remainder[remainder <= ROUNDING] = 0.0
    R = margin * _fit_rows(z, remainder, upper)
    M = param + R
    zv = region.sample(n_verify, np.random.default_rng(seed + 1))
    bound = np.abs(zv) @ M.T
    worst = 0.0
    for m in models:
        w = np.clip(np.abs(model_error(m, lin0, Ts, zv)) - ROUNDING, 0.0, None)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(bound > 0, w / bound, np.where(w > 0, np.inf, 0.0))
        worst = max(worst, float(np.max(ratio)))
    return ErrorBound(
        M=M,
        parameter_part=param,
        remainder_part=R,
        w_max=M @ upper,
        region=region,
        worst_ratio=worst,
        n_plants=len(models),
        n_fit=z.shape[0],
        n_verify=n_verify,
    )
