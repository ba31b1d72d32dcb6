"""Bound on the nonlinear remainder of the discretised model, for the LMI robust MPC.

The paper splits the sampled plant as ``x+ = A x + B u + f~(x, u)`` (eq. 25) and assumes
``f~' f~ <= z' W' W z`` with ``z = [x; u]`` (eq. 27; W is 4x4, erratum E8). finroll estimates
W from the model itself: ``f~ = F(x, u, 0) - A x - B u`` with ``F`` the RK4 map and ``A, B``
its Jacobians at the origin, over a stated box of states and inputs.

A diagonal ``W = diag(w_j)`` is the solution of a linear programme in ``v_j = w_j^2``:
minimise ``sum_j v_j z_max,j^2`` (the bound at the region's corner) subject to
``sum_j v_j z_sj^2 >= |f~(z_s)|^2`` on samples ``z_s``: uniform samples of the box, its
corners and points on its faces (the remainder grows with |z|, so the binding samples sit on
the boundary). A scalar ``w`` (``W = w I``) is the largest observed ``|f~| / |z|``. Both are
multiplied by a safety margin and then verified on fresh samples: the verification, not the
fit, is what the result reports as holding.

The bound is an estimate from samples, not a proof; the wave moment is not part of it, so it
gives no guarantee against the waves (erratum E11, docs/paper.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from finroll.errors import ParameterError
from finroll.plant.linearize import linearize
from finroll.plant.model import RollModel
from finroll.plant.params import ShipParams
from finroll.units import from_deg

__all__ = ["LipschitzBound", "Region", "lipschitz_bound", "remainder"]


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

    def sample(self, n: int, rng: np.random.Generator, boundary_share: float = 0.5) -> np.ndarray:
        """``n`` points ``z`` (shape (n, 4)): uniform in the box, a share pushed to its faces."""
        z = rng.uniform(-1.0, 1.0, size=(n, 4))
        n_face = int(boundary_share * n)
        on_face = rng.random((n_face, 4)) < 0.5  # each coordinate moved to a bound with p=1/2
        z[:n_face][on_face] = np.sign(z[:n_face][on_face])
        return z * self.upper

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
        Factor applied to the fitted ``W^2`` and ``w^2``.
    n_fit, n_verify : int
        Samples used to fit and to verify.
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

    @property
    def holds(self) -> bool:
        """True when both bounds held on every verification sample."""
        return self.worst_ratio_W <= 1.0 and self.worst_ratio_w <= 1.0

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary."""
        return {
            "W_diag": np.diag(self.W).tolist(),
            "w": self.w,
            "region": self.region.to_dict(),
            "Ts_s": self.Ts,
            "margin": self.margin,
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


def lipschitz_bound(
    model: RollModel | ShipParams,
    region: Region | None = None,
    *,
    Ts: float = 0.5,
    n_fit: int = 20_000,
    n_verify: int = 100_000,
    margin: float = 1.05,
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
        Samples for the fit and for the verification (fresh, from another seed).
    margin : float
        Safety factor >= 1 on ``W^2`` and ``w^2``.
    seed : int
        Seed of the fitting samples (verification uses ``seed + 1``).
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
    if not (np.isfinite(margin) and margin >= 1.0):
        raise ParameterError("margin", margin, "a finite number >= 1")
    if not (np.isfinite(fin_cost) and fin_cost >= 1.0):
        raise ParameterError("fin_cost", fin_cost, "a finite number >= 1")
    rng = np.random.default_rng(seed)
    z = np.vstack([region.corners(), region.sample(n_fit, rng)])
    r2 = np.sum(remainder(model, Ts, z) ** 2, axis=1)
    z2 = z**2
    lp = optimize.linprog(
        c=region.upper**2 * np.array([1.0, 1.0, fin_cost, fin_cost]),
        A_ub=-z2,
        b_ub=-r2,
        bounds=[(0, None)] * 4,
        method="highs",
    )
    if lp.status != 0:  # pragma: no cover - the LP is always feasible (v large enough)
        raise RuntimeError(f"Lipschitz LP failed: {lp.message}")
    assert lp.x is not None  # a solved LP has its point
    W = np.diag(np.sqrt(margin * lp.x))
    with np.errstate(divide="ignore", invalid="ignore"):
        w = float(np.sqrt(margin * np.max(r2 / np.sum(z2, axis=1))))
    zv = region.sample(n_verify, np.random.default_rng(seed + 1))
    rv2 = np.sum(remainder(model, Ts, zv) ** 2, axis=1)
    bound_W = (zv**2) @ np.diag(W) ** 2
    bound_w = w**2 * np.sum(zv**2, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        worst_W = float(np.nanmax(np.where(bound_W > 0, rv2 / bound_W, 0.0)))
        worst_w = float(np.nanmax(np.where(bound_w > 0, rv2 / bound_w, 0.0)))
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
    )
