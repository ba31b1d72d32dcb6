"""Bound on the nonlinear remainder of the discretised model, for the LMI robust MPC.

The paper splits the sampled plant as ``x+ = A x + B u + f~(x, u)`` (eq. 25) and assumes
``f~' f~ <= z' W' W z`` with ``z = [x; u]`` (eq. 27; W is 4x4, erratum E8). finroll estimates
W from the model itself: ``f~ = F(x, u, 0) - A x - B u`` with ``F`` the RK4 map and ``A, B``
its Jacobians at the origin, over a stated box of states and inputs.

**The fit.** A diagonal ``W = diag(w_j)`` is the solution of a linear programme in
``v_j = w_j^2``: minimise ``sum_j v_j z_max,j^2`` (the bound at the region's corner) subject
to ``sum_j v_j z_sj^2 >= |f~(z_s)|^2`` on samples ``z_s``: points on each axis (where one
term alone must carry the remainder), the box's corners, uniform samples of the box and
points on its faces (the remainder grows with |z|, so the binding samples sit on the
boundary). The remainder spans ten decades between the axes (``phi`` and ``p`` against the
fin angles), so the programme is solved scaled: each ``v_j`` in units of what its axis alone
needs, and only the samples that the axis weights do not already cover as constraints
(every coefficient then lies in [0, 1]); unscaled, the solver's absolute tolerance let a
weight of 0 pass, and the bound then failed by orders of magnitude in the planes where that
term alone carries the remainder (``python tools/lipschitz_margin.py`` measures). A scalar ``w``
(``W = w I``) is the largest observed ``|f~| / |z|``.

**The margin, derived.** A fit on ``n`` samples is exact on them, not on the samples it has
not seen: at ``n = 2000`` the ratio ``rho(z) = |f~|^2 / z'W'Wz`` of fresh samples exceeded 1
by up to 67 % at margin 1 (``n = 20000``: 0.2 %; ``tools/lipschitz_margin.py``). So the
margin comes from samples, not from a constant. ``rho`` is evaluated at margin 1 on ``n``
calibration samples of their own stream of the seed, drawn uniformly in the box with a
random set of coordinates at 0 (:meth:`Region.sample_subspaces`: no atoms, and the closure
of its support holds every point the verification draws). The margin is an upper
confidence bound on the supremum ``rho*`` of ``rho`` there, from the top order statistics
``rho_(1) >= ... >= rho_(k)`` (``k = 16``). Near ``rho*`` the tail is
``P(rho > rho* - t) ~ c t^a``: ``rho`` is Lipschitz on the box (the plant's kinks,
saturation and stall, are Lipschitz), so the set where it exceeds ``rho* - t`` holds a cone
of radius proportional to ``t`` at the maximiser, of volume ``~ t^d`` in its sub-box of
dimension ``d <= 4``. Hence ``a <= 4``. For such a tail the top order statistics are
``rho* - c' U_(j)^(1/a)`` with ``U_(j)`` uniform order statistics, ``U_(1) / U_(k)`` is
Beta(1, k - 1), and ``rho* <= rho_(1) + r (rho_(1) - rho_(k))`` holds with probability
``1 - delta`` for ``r = q / (1 - q)``, ``q = (1 - delta^(1/(k-1)))^(1/a)``. With ``a = 4``
(the slowest approach, the widest bound), ``k = 16`` and ``delta = 0.01``, ``r = 2.535``
(:func:`endpoint_bound`; its coverage is checked by simulation in the tests). The margin is
that bound (at least 1), for ``W^2`` and, by the same argument, for ``w^2``. A smaller fit
has a larger spread of its top ratios and so a larger margin: it does not fail its own
check. The price is looseness: at ``n = 20000`` the margin is 1.01 to 1.65 where margin 1
already held.
Then both bounds are verified on fresh samples: the verification, not the fit, is what the
result reports as holding.

The bound is an estimate from samples, not a proof; the wave moment is not part of it, so it
gives no guarantee against the waves (erratum E11, docs/paper.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from finroll.errors import ParameterError
from finroll.plant.linearize import linearize
from finroll.plant.model import RollModel
from finroll.plant.params import ShipParams
from finroll.units import from_deg

__all__ = ["LipschitzBound", "Region", "endpoint_bound", "lipschitz_bound", "remainder"]


@dataclass(frozen=True)
class Region:
    """Symmetric box ``|phi| <= phi_max``, ``|p| <= p_max``, ``|alpha_m|, |u| <= ...`` (SI).

    Attributes
    ----------
    phi_max : float
        Roll bound [rad]. Default 20 deg.
    p_max : float
        Roll-rate bound [rad/s]. Default 10 deg/s.
    alpha_m_max : float
        Mechanical fin angle bound [rad]. Default 20 deg.
    u_max : float
        Fin command bound [rad]. Default 20 deg.
    """

    phi_max: float = from_deg(20.0)
    p_max: float = from_deg(10.0)
    alpha_m_max: float = from_deg(20.0)
    u_max: float = from_deg(20.0)

    def __post_init__(self) -> None:
        for name in ("phi_max", "p_max", "alpha_m_max", "u_max"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ParameterError(f"region.{name}", value, "a finite number > 0")

    @property
    def upper(self) -> np.ndarray:
        """Upper corner ``[phi_max, p_max, alpha_m_max, u_max]`` (SI)."""
        return np.array([self.phi_max, self.p_max, self.alpha_m_max, self.u_max])

    def sample(
        self,
        n: int,
        rng: np.random.Generator,
        boundary_share: float = 0.5,
        zero_share: float = 0.25,
    ) -> np.ndarray:
        """``n`` points ``z`` (shape (n, 4)): uniform in the box, a share pushed to its faces,
        a share with coordinates set to 0 (the planes where a diagonal bound has the fewest
        terms to carry the remainder, e.g. ``phi = p = 0`` with the fins at their limits)."""
        z = rng.uniform(-1.0, 1.0, size=(n, 4))
        n_face = int(boundary_share * n)
        on_face = rng.random((n_face, 4)) < 0.5  # each coordinate moved to a bound with p=1/2
        z[:n_face][on_face] = np.sign(z[:n_face][on_face])
        zeroed = (rng.random((n, 4)) < 0.5) & (rng.random((n, 1)) < zero_share)
        z[zeroed] = 0.0
        return z * self.upper

    def sample_subspaces(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` points uniform in the box with a random set of coordinates (never all) set
        to 0: a distribution without atoms whose support's closure holds every point of
        :meth:`sample` (the calibration of the margin, module docstring)."""
        z = rng.uniform(-1.0, 1.0, size=(n, 4))
        keep = rng.random((n, 4)) < 0.5
        keep[~keep.any(axis=1), 0] = True  # never the origin alone
        return np.where(keep, z, 0.0) * self.upper

    def axis_points(self, per_side: int = 32) -> np.ndarray:
        """``per_side`` evenly spaced points on each half of each axis, shape (8 per_side, 4)."""
        t = np.arange(1, per_side + 1) / per_side
        t = np.concatenate([-t[::-1], t])
        return np.vstack([np.outer(t, np.eye(4)[j]) for j in range(4)]) * self.upper

    def corners(self) -> np.ndarray:
        """The 16 corners of the box, shape (16, 4)."""
        signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * 4, indexing="ij")).reshape(4, -1).T
        return signs * self.upper

    def to_dict(self) -> dict[str, float]:
        """The bounds in SI."""
        return {
            "phi_max_rad": self.phi_max,
            "p_max_rad_s": self.p_max,
            "alpha_m_max_rad": self.alpha_m_max,
            "u_max_rad": self.u_max,
        }


@dataclass(frozen=True)
class LipschitzBound:
    """Result of :func:`lipschitz_bound`.

    Attributes
    ----------
    W : ndarray, shape (4, 4)
        Diagonal weight with ``|f~|^2 <= z' W' W z`` on the region.
    w : float
        Scalar bound: ``|f~| <= w |z|`` on the region.
    region : Region
    Ts : float
        Sample time of ``F`` [s].
    margin : float
        Factor applied to the fitted ``W^2`` (derived from calibration samples unless given).
    n_fit, n_verify : int
        Samples used to fit (axis points and corners included) and to verify.
    worst_ratio_W, worst_ratio_w : float
        Largest ``|f~|^2 / z'W'Wz`` and ``|f~|^2 / (w^2 |z|^2)`` on the fresh samples; <= 1
        means the bound held on every one of them.
    """

    W: np.ndarray
    w: float
    region: Region
    Ts: float
    margin: float
    n_fit: int
    n_verify: int
    worst_ratio_W: float
    worst_ratio_w: float
    margin_w: float = 1.0

    @property
    def holds(self) -> bool:
        """True when both bounds held on every verification sample (NaN never holds)."""
        return bool(self.worst_ratio_W <= 1.0 and self.worst_ratio_w <= 1.0)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary."""
        return {
            "W_diag": np.diag(self.W).tolist(),
            "w": self.w,
            "region": self.region.to_dict(),
            "Ts_s": self.Ts,
            "margin": self.margin,
            "margin_w": self.margin_w,
            "n_fit": self.n_fit,
            "n_verify": self.n_verify,
            "worst_ratio_W": self.worst_ratio_W,
            "worst_ratio_w": self.worst_ratio_w,
            "holds": self.holds,
        }


def remainder(model: RollModel, Ts: float, z: np.ndarray) -> np.ndarray:
    """``f~(x, u) = F(x, u, 0) - A x - B u`` for rows ``z = [x, u]`` (shape (n, 4)) -> (n, 3)."""
    lin = linearize(model, Ts=Ts)
    F = model.discrete(Ts).map(z.shape[0])
    x, u = z[:, :3].T, z[:, 3:].T
    x_next = np.asarray(F(x, u, np.zeros((1, z.shape[0]))))
    return (x_next - lin.A @ x - lin.B @ u).T


#: Order statistics behind the margin, the tail exponent bound and the confidence level.
_TAIL_K, _TAIL_EXPONENT, _TAIL_DELTA = 16, 4.0, 0.01


def endpoint_bound(
    ratios: np.ndarray,
    k: int = _TAIL_K,
    exponent: float = _TAIL_EXPONENT,
    delta: float = _TAIL_DELTA,
) -> float:
    """Upper ``1 - delta`` confidence bound on the supremum of the distribution of ``ratios``.

    ``rho_(1) + r (rho_(1) - rho_(k))`` with ``r = q / (1 - q)``,
    ``q = (1 - delta^(1/(k-1)))^(1/exponent)``: exact for a tail ``P(rho > rho* - t) = c t^a``
    with ``a = exponent``, conservative for a smaller ``a`` (module docstring). Needs at least
    ``k`` finite values.
    """
    top = np.sort(np.asarray(ratios, dtype=float))[::-1]
    if top.size < k or not np.all(np.isfinite(top[:k])):
        return math.inf
    q = (1.0 - delta ** (1.0 / (k - 1))) ** (1.0 / exponent)
    return float(top[0] + q / (1.0 - q) * (top[0] - top[k - 1]))


def _fit_diagonal(
    r2: np.ndarray, z: np.ndarray, region: Region, axis: np.ndarray, fin_cost: float = 1.0
) -> np.ndarray:
    """``v = diag(W)^2`` of the scaled LP (module docstring); ``axis`` marks the axis points;
    ``fin_cost`` multiplies the objective's fin-angle and command terms."""
    zeta2 = (z / region.upper) ** 2
    need = np.zeros(4)  # what each axis alone needs, in units of v_j z_max,j^2
    for j in range(4):
        on = axis & (zeta2[:, j] > 0)
        need[j] = float(np.max(r2[on] / zeta2[on, j])) if on.any() else 0.0
    unit = np.where(need > 0, need, max(float(need.max()), 1e-300))
    low = np.where(need > 0, 1.0, 0.0)
    covered = zeta2 @ (unit * low)
    rows = r2 > covered  # samples the axis weights alone do not cover
    y = low.copy()
    if rows.any():
        A = zeta2[rows] * unit / r2[rows][:, None]  # each row: sum_j A_ij y_j >= 1, A in [0, 1]
        lp = optimize.linprog(
            c=unit * np.array([1.0, 1.0, fin_cost, fin_cost]) / unit.max(),
            A_ub=-A,
            b_ub=-np.ones(int(rows.sum())),
            bounds=[(lo, None) for lo in low],
            method="highs",
        )
        if lp.status != 0 or lp.x is None:  # pragma: no cover - feasible: y large enough
            raise RuntimeError(f"Lipschitz LP failed: {lp.message}")
        y = np.maximum(lp.x, low)
    return unit * y / region.upper**2


def _ratios(r2: np.ndarray, bound: np.ndarray) -> np.ndarray:
    """``r2 / bound`` (0 where both are 0, inf where only the bound is; NaN stays NaN)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(bound > 0, r2 / bound, np.where(r2 > 0, np.inf, 0.0))
    return np.where(np.isnan(bound) | np.isnan(r2), np.nan, out)


def _worst(ratios: np.ndarray) -> float:
    return float(np.max(ratios)) if not np.any(np.isnan(ratios)) else math.nan


def lipschitz_bound(
    model: RollModel | ShipParams,
    region: Region | None = None,
    *,
    Ts: float = 0.5,
    n_fit: int = 20_000,
    n_verify: int = 100_000,
    margin: float | None = None,
    seed: int = 0,
    fin_cost: float = 1.0,
) -> LipschitzBound:
    """Estimate W (diagonal 4x4) and a scalar w bounding the remainder on ``region``.

    Parameters
    ----------
    model : RollModel or ShipParams
        The plant.
    region : Region, optional
        The box of ``z = [phi, p, alpha_m, u]`` (SI); :class:`Region` defaults when None.
    Ts : float
        Sample time of the discretised map [s].
    n_fit, n_verify : int
        Samples for the fit (as many again calibrate the margin) and for the verification
        (fresh, from another seed).
    margin : float, optional
        Factor >= 1 on ``W^2`` and ``w^2``; None: derived from the calibration samples
        (:func:`endpoint_bound`, module docstring), one for ``W^2`` and one for ``w^2``.
    seed : int
        Seed of the fitting samples (calibration uses the stream ``[seed, 1]``,
        verification ``seed + 1``).
    fin_cost : float
        Factor >= 1 on the fin angle's and the command's terms (``v_3 alpha_m,max^2``,
        ``v_4 u_max^2``) of the LP's objective. The diagonal fit is not unique: a cross term
        such as ``p u`` (the flow angle and the fin angle meet in the lift curve) can be
        bounded through the roll-rate weight or through the fin's; a large factor puts such
        terms on roll and roll rate, which is what a controller whose fin is always within
        its range while its gain is not (a saturated one) wants.

    Returns
    -------
    LipschitzBound
    """
    if isinstance(model, ShipParams):
        model = RollModel(model)
    region = Region() if region is None else region
    if margin is not None and not (np.isfinite(margin) and margin >= 1.0):
        raise ParameterError("margin", margin, "a finite number >= 1, or None (derived)")
    if not (isinstance(n_fit, int) and n_fit >= _TAIL_K):
        raise ParameterError("n_fit", n_fit, f"an integer >= {_TAIL_K}")
    if not (np.isfinite(fin_cost) and fin_cost >= 1.0):
        raise ParameterError("fin_cost", fin_cost, "a finite number >= 1")
    rng = np.random.default_rng(seed)
    axis = region.axis_points()
    z = np.vstack([axis, region.corners(), region.sample(n_fit, rng)])
    r2 = np.sum(remainder(model, Ts, z) ** 2, axis=1)
    v = _fit_diagonal(r2, z, region, np.arange(len(z)) < len(axis), fin_cost)
    with np.errstate(divide="ignore", invalid="ignore"):
        w2 = float(np.max(np.where(r2 > 0, r2 / np.sum(z**2, axis=1), 0.0)))
    margin_w = margin
    if margin is None:
        zc = region.sample_subspaces(n_fit, np.random.default_rng([seed, 1]))
        rc2 = np.sum(remainder(model, Ts, zc) ** 2, axis=1)
        margin = max(1.0, endpoint_bound(_ratios(rc2, (zc**2) @ v)))
        margin_w = max(1.0, endpoint_bound(_ratios(rc2, w2 * np.sum(zc**2, axis=1))))
    assert margin_w is not None
    W = np.diag(np.sqrt(margin * v))
    w = float(np.sqrt(margin_w * w2))
    zv = region.sample(n_verify, np.random.default_rng(seed + 1))
    rv2 = np.sum(remainder(model, Ts, zv) ** 2, axis=1)
    worst_W = _worst(_ratios(rv2, (zv**2) @ np.diag(W) ** 2))
    worst_w = _worst(_ratios(rv2, w**2 * np.sum(zv**2, axis=1)))
    return LipschitzBound(
        W=W,
        w=w,
        region=region,
        Ts=float(Ts),
        margin=float(margin),
        n_fit=z.shape[0],
        n_verify=n_verify,
        worst_ratio_W=worst_W,
        worst_ratio_w=worst_w,
        margin_w=float(margin_w),
    )
