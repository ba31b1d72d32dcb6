"""Bound on the nonlinear remainder of the container ship's sampled model (for LMI MPC).

As :mod:`finroll.plant.lipschitz` does for the 1-DOF plant, in deviations from straight
running ``(x0, u0)``: ``f~(dx, du) = F(x0 + dx, u0 + du, 0) - F(x0, u0, 0) - A dx - B du``
with ``F`` the RK4 map and ``A, B`` its Jacobians. The positions ``x, y`` feed nothing back
and are left out of both ``z`` and ``f~``, so ``z = [dx without x, y; du]``. A diagonal
``W`` with ``|f~|^2 <= z' W' W z`` on a box of ``z`` is the linear programme of the 1-DOF
module (minimise the bound at the box corner subject to every sample, ``v_j = w_j^2``),
fitted on the box's corners and on samples pushed to its faces, then verified on fresh
samples; the samples it misses join the fit for another round (at most :data:`ROUNDS`). A
scalar ``w`` is the largest ``|f~| / |z|``. The result reports the last verification. The
box's rudder and fin entries default to the ship's limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from finroll.errors import ParameterError
from finroll.plant.son_nomoto.linear import linearize_ship
from finroll.plant.son_nomoto.model import SonNomotoModel
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.units import from_deg

__all__ = ["DEFAULT_BOX", "ShipLipschitzBound", "ship_lipschitz_bound"]

#: Fit-and-verify rounds: the samples a bound misses join the fit (fresh ones verify again).
ROUNDS = 6

#: Half-widths of the default box of deviations (SI): state and input names.
DEFAULT_BOX: dict[str, float] = {
    "u": 1.0,
    "v": 1.0,
    "r": from_deg(0.5),
    "psi": from_deg(20.0),
    "p": from_deg(2.0),
    "phi": from_deg(10.0),
    "delta": from_deg(20.0),
    "n": 10.0 / 60.0,
    "alpha_m": from_deg(20.0),
    "delta_c": from_deg(20.0),
    "n_c": 10.0 / 60.0,
    "alpha_c": from_deg(20.0),
}


@dataclass(frozen=True)
class ShipLipschitzBound:
    """``W = diag(w_j)`` over ``names`` and scalar ``w``; worst verified ratios (<= 1 holds)."""

    names: tuple[str, ...]
    W: np.ndarray
    w: float
    box: np.ndarray
    Ts: float
    worst_ratio_W: float
    worst_ratio_w: float

    @property
    def holds(self) -> bool:
        """True when both bounds held on every verification sample."""
        return self.worst_ratio_W <= 1.0 and self.worst_ratio_w <= 1.0

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary."""
        return {
            "z": list(self.names),
            "W_diag": np.diag(self.W).tolist(),
            "w": self.w,
            "box": self.box.tolist(),
            "Ts_s": self.Ts,
            "worst_ratio_W": self.worst_ratio_W,
            "worst_ratio_w": self.worst_ratio_w,
            "holds": self.holds,
        }


def ship_lipschitz_bound(
    params: SonNomotoParams,
    *,
    rpm: float = 70.0,
    Ts: float = 0.5,
    box: dict[str, float] | None = None,
    n_fit: int = 20_000,
    n_verify: int = 20_000,
    margin: float = 1.1,
    seed: int = 0,
) -> ShipLipschitzBound:
    """Fit and verify ``W`` and ``w`` on a box of deviations (:data:`DEFAULT_BOX` entries)."""
    if not (np.isfinite(margin) and margin >= 1.0):
        raise ParameterError("margin", margin, "a finite number >= 1")
    model = SonNomotoModel(params)
    lin = linearize_ship(model, rpm=rpm, Ts=Ts)
    keep = [i for i, k in enumerate(model.state_names) if k not in ("x", "y")]
    names = tuple(model.state_names[i] for i in keep) + model.input_names
    limits = {"delta": params.rudder_max, "delta_c": params.rudder_max}
    limits.update({"alpha_m": params.fin_alpha_sat, "alpha_c": params.fin_alpha_sat})
    half = {**DEFAULT_BOX, **limits, **(box or {})}
    upper = np.array([half[k] for k in names])
    F = model.discrete(Ts)
    x0, u0 = lin.x_op, lin.u_op
    base = np.asarray(F(x0, u0, np.zeros(3))).ravel()
    A, B = lin.A[np.ix_(keep, keep)], lin.B[keep]
    nxk = len(keep)

    def remainder(z: np.ndarray) -> np.ndarray:
        dx = np.zeros((z.shape[0], model.nx))
        dx[:, keep] = z[:, :nxk]
        du = z[:, nxk:]
        Fm = F.map(z.shape[0])
        nxt = np.asarray(Fm((x0 + dx).T, (u0 + du).T, np.zeros((3, z.shape[0])))).T
        return (nxt - base)[:, keep] - z[:, :nxk] @ A.T - du @ B.T

    def rng(k: int) -> np.random.Generator:
        return np.random.default_rng(k)

    def sample(n: int, rng: np.random.Generator) -> np.ndarray:
        z = rng.uniform(-1.0, 1.0, size=(n, upper.size))
        face = rng.random((n // 2, upper.size)) < 0.5
        z[: n // 2][face] = np.sign(z[: n // 2][face])
        return z * upper

    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * upper.size, indexing="ij"))
    z = np.vstack([corners.reshape(upper.size, -1).T * upper, sample(n_fit, rng(seed))])
    r2 = np.sum(remainder(z) ** 2, axis=1)
    for attempt in range(1, ROUNDS + 1):
        lp = optimize.linprog(c=upper**2, A_ub=-(z**2), b_ub=-r2, bounds=[(0, None)] * upper.size)
        if lp.status != 0 or lp.x is None:  # pragma: no cover - feasible for v large enough
            raise RuntimeError(f"Lipschitz LP failed: {lp.message}")
        W = np.diag(np.sqrt(margin * lp.x))
        w = float(np.sqrt(margin * np.max(r2 / np.sum(z**2, axis=1))))
        zv = sample(n_verify, rng(seed + attempt))
        rv2 = np.sum(remainder(zv) ** 2, axis=1)
        ratio_W = rv2 / ((zv**2) @ np.diag(W) ** 2)
        ratio_w = rv2 / (w**2 * np.sum(zv**2, axis=1))
        bad = (ratio_W > 1.0) | (ratio_w > 1.0)
        if not bad.any():
            break
        z, r2 = np.vstack([z, zv[bad]]), np.concatenate([r2, rv2[bad]])  # cut, fit again
    return ShipLipschitzBound(
        names=names,
        W=W,
        w=w,
        box=upper,
        Ts=float(Ts),
        worst_ratio_W=float(np.max(ratio_W)),
        worst_ratio_w=float(np.max(ratio_w)),
    )
