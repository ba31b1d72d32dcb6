"""Where Theorem 1's LMIs are feasible, and how large a remainder bound they tolerate.

Two questions about the robust MPC's design problem (:mod:`finroll.controllers.lmi.theorem1`):

- :func:`feasibility_region`: over a grid of roll angles and roll rates (fin at
  ``alpha_m``, 0 by default), is the problem feasible at that state, and what is gamma?
  :func:`plot_feasibility_region` draws the answer.
- :func:`largest_feasible_w`: with ``W = w I4``, the largest ``w`` for which the problem is
  feasible at a state, by bisection. Feasibility is monotone in ``w`` (a smaller ``W`` only
  loosens (36)), so the bisection is exact up to its tolerance.

A state counts as feasible when the solver returns a solution (OK or INACCURATE) that
:func:`~finroll.controllers.lmi.theorem1.check_theorem1` grades usable (``LMICheck.grade``); an
infeasible or failed solve counts as infeasible. Without the bounds (51)-(52) the problem is
homogeneous in ``x``, so feasibility then does not depend on the state at all: the
state-dependence of the region comes only from the input and state bounds.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from finroll import validate
from finroll.controllers.base import ControlProblem, Status, check_options
from finroll.controllers.lmi.common import LMIOptions, lmi_data, resolve_W
from finroll.controllers.lmi.solver import Theorem1
from finroll.controllers.lmi.theorem1 import LMIData, check_theorem1
from finroll.controllers.weights import resolve_weights
from finroll.errors import ParameterError
from finroll.units import to_deg
from finroll.validate import POSITIVE

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "FeasibilityRegion",
    "LargestW",
    "design_data",
    "feasibility_region",
    "is_feasible",
    "largest_feasible_w",
    "plot_feasibility_region",
]

_OPTIONS = ("eps", "weights", "rho", "u_max", "W", "region")
#: Size of the state solved in place of the origin [rad].
_ORIGIN_SUBSTITUTE = 1e-9


def design_data(source: ControlProblem | LMIData, **options: Any) -> LMIData:
    """The LMI data of a problem with ``rmpc-lmi`` options, or an :class:`LMIData` modified.

    Parameters
    ----------
    source : ControlProblem or LMIData
        A problem (its linearisation and limits; options default as for ``rmpc-lmi``) or
        ready data.
    **options
        ``eps``, ``weights``, ``rho``, ``u_max``, ``W``, ``region`` (as for ``rmpc-lmi``;
        ``weights`` defaults to Bryson's). On :class:`LMIData`, ``W`` must be a number or a
        4x4 array, ``weights`` ``"paper"`` or ``{Q, R}`` (replacing ``Qx``, ``Ru``) and
        ``rho`` multiplies ``Ru``.
    """
    check_options("feasibility", options, _OPTIONS)
    if isinstance(source, LMIData):
        changes = dict(options)
        changes.pop("region", None)
        if "W" in changes:
            if isinstance(changes["W"], str):
                raise ParameterError("W", changes["W"], "a number or a 4x4 array with LMIData")
            changes["W"] = resolve_W(None, changes["W"])
        if "weights" in changes:
            w = resolve_weights(None, changes.pop("weights"), normalise=True)
            changes |= {"Qx": w.Q, "Ru": w.R}
        if "rho" in changes:  # multiplies the data's input weight
            rho = validate.real("rho", changes.pop("rho"), POSITIVE)
            changes["Ru"] = changes.get("Ru", source.Ru) * rho
        return dataclasses.replace(source, **changes)
    return lmi_data(source, LMIOptions(**options))


def is_feasible(program: Theorem1, x: np.ndarray) -> tuple[bool, float, str]:
    """Solve ``program`` at ``x``: (feasible, gamma or NaN, cvxpy status).

    At the origin the problem is solved at ``[1e-9, 0, 0]``: feasibility there is that of
    the homogeneous LMIs (35)-(37) with the bounds at their loosest; gamma is then 0.
    """
    x = np.asarray(x, dtype=float)
    origin = bool(np.linalg.norm(x) < _ORIGIN_SUBSTITUTE)
    if origin:
        x = np.array([_ORIGIN_SUBSTITUTE, 0.0, 0.0])
    sol = program.solve(x)
    if not sol.has_solution or sol.Q is None:
        return False, float("nan"), sol.cvxpy_status
    assert sol.Y is not None and sol.gamma is not None and sol.xi is not None  # set with Q
    check = check_theorem1(program.data, x, sol.Q, sol.Y, sol.gamma, sol.xi)
    ok = sol.status in (Status.OK, Status.INACCURATE) and check.grade() != "unusable"
    gamma = (0.0 if origin else float(sol.gamma)) if ok else float("nan")
    return ok, gamma, sol.cvxpy_status


@dataclass(frozen=True)
class FeasibilityRegion:
    """Result of :func:`feasibility_region`.

    Attributes
    ----------
    phi_grid : ndarray (n_phi,)
        Roll angles [rad].
    p_grid : ndarray (n_p,)
        Roll rates [rad/s].
    alpha_m : float
        Fin angle of every grid state [rad].
    feasible : ndarray of bool (n_p, n_phi)
    gamma : ndarray (n_p, n_phi)
        Optimal cost bound [-]; NaN where infeasible.
    status : ndarray of str (n_p, n_phi)
        cvxpy status of each solve.
    W : ndarray (4, 4)
    eps : float
    n_solves : int
    elapsed : float
        Wall time of all solves [s].
    """

    phi_grid: np.ndarray
    p_grid: np.ndarray
    alpha_m: float
    feasible: np.ndarray
    gamma: np.ndarray
    status: np.ndarray
    W: np.ndarray
    eps: float
    n_solves: int
    elapsed: float

    @property
    def fraction(self) -> float:
        """Share of feasible grid points [-]."""
        return float(np.mean(self.feasible))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary in degrees."""
        return {
            "phi_deg": to_deg(self.phi_grid).tolist(),
            "p_deg_s": to_deg(self.p_grid).tolist(),
            "alpha_m_deg": to_deg(self.alpha_m),
            "feasible": self.feasible.tolist(),
            # numpy's stubs refuse None, an object array of floats and None is what is meant
            "gamma": np.where(self.feasible, self.gamma, None).tolist(),  # type: ignore[call-overload]
            "W_diag": np.diag(self.W).tolist(),
            "eps": self.eps,
            "fraction_feasible": self.fraction,
            "n_solves": self.n_solves,
            "elapsed_s": self.elapsed,
        }


def feasibility_region(
    source: ControlProblem | LMIData,
    phi_grid: np.ndarray,
    p_grid: np.ndarray,
    *,
    alpha_m: float = 0.0,
    solver: str = "CLARABEL",
    **options: Any,
) -> FeasibilityRegion:
    """Feasibility of Theorem 1 over a grid of states ``[phi, p, alpha_m]``.

    Parameters
    ----------
    source : ControlProblem or LMIData
        See :func:`design_data`.
    phi_grid : array_like (n_phi,)
        Roll angles [rad].
    p_grid : array_like (n_p,)
        Roll rates [rad/s].
    alpha_m : float
        Fin angle of the grid states [rad]. Default 0.
    solver : {"CLARABEL", "SCS"}
    **options
        ``W`` (default ``"paper"``), ``eps`` (0.01) and the other LMI options of
        :func:`design_data`.

    Returns
    -------
    FeasibilityRegion
    """
    data = design_data(source, **options)
    phi = np.asarray(phi_grid, dtype=float).ravel()
    p = np.asarray(p_grid, dtype=float).ravel()
    program = Theorem1(data, solver=solver)
    feasible = np.zeros((p.size, phi.size), dtype=bool)
    gamma = np.full(feasible.shape, np.nan)
    status = np.empty(feasible.shape, dtype=object)
    start = time.perf_counter()
    for i, pi in enumerate(p):
        for j, phj in enumerate(phi):
            feasible[i, j], gamma[i, j], status[i, j] = is_feasible(
                program, np.array([phj, pi, alpha_m])
            )
    return FeasibilityRegion(
        phi,
        p,
        float(alpha_m),
        feasible,
        gamma,
        status.astype(str),
        data.W.copy(),
        data.eps,
        int(feasible.size),
        time.perf_counter() - start,
    )


def plot_feasibility_region(result: FeasibilityRegion, ax: Axes | None = None) -> Axes:
    """Draw a :class:`FeasibilityRegion`: log10(gamma) where feasible, grey where not.

    Parameters
    ----------
    result : FeasibilityRegion
    ax : matplotlib Axes, optional
        Drawn into a new figure when None.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 4.5))
    phi, p = to_deg(result.phi_grid), to_deg(result.p_grid)
    positive = result.feasible & (np.nan_to_num(result.gamma) > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.where(positive, np.log10(result.gamma), np.nan)
    if np.any(positive):  # gamma = 0 (the origin) takes the lowest colour
        lg = np.where(result.feasible & ~positive, np.nanmin(lg), lg)
    ax.pcolormesh(
        phi,
        p,
        np.where(result.feasible, np.nan, 1.0),
        cmap=ListedColormap(["0.75"]),
        shading="nearest",
    )
    if np.any(positive):
        mesh = ax.pcolormesh(phi, p, lg, cmap="viridis", shading="nearest")
        ax.figure.colorbar(mesh, ax=ax, label=r"$\log_{10}\gamma$ (cost bound) [-]")
    if 0 < result.fraction < 1 and min(phi.size, p.size) > 1:
        ax.contour(phi, p, result.feasible.astype(float), levels=[0.5], colors="k", linewidths=1.0)
    handles = []  # a patch only for what the map shows: no "infeasible" on an all-feasible map
    if not np.all(result.feasible):
        handles.append(Patch(facecolor="0.75", label="infeasible"))
    if np.any(result.feasible):
        handles.append(Patch(facecolor=plt.get_cmap("viridis")(0.6), label="feasible"))
    ax.legend(handles=handles, loc="upper left", framealpha=0.9, fontsize=8)
    ax.set_xlabel(r"roll angle $\phi$ [deg]")
    ax.set_ylabel(r"roll rate $p$ [deg/s]")
    w = ", ".join(f"{v:.2g}" for v in np.diag(result.W))
    ax.set_title(
        f"Theorem-1 feasibility, alpha_m = {to_deg(result.alpha_m):g} deg\n"
        f"eps = {result.eps:g}, W = diag({w})",
        fontsize=9,
    )
    return ax


@dataclass(frozen=True)
class LargestW:
    """Result of :func:`largest_feasible_w`.

    Attributes
    ----------
    w : float
        Largest ``w`` found feasible (``W = w I4``) [-]; 0 when even ``W = 0`` is infeasible.
    w_infeasible : float
        Smallest ``w`` found infeasible (inf if none up to ``w_max``) [-].
    n_solves : int
        LMI solves used.
    x0 : ndarray (3,)
        The state (SI).
    rtol : float
        Relative width of the final bracket, ``w_infeasible / w - 1 <= rtol``.
    feasible_at_zero : bool
    """

    w: float
    w_infeasible: float
    n_solves: int
    x0: np.ndarray
    rtol: float
    feasible_at_zero: bool


def largest_feasible_w(
    x0: np.ndarray,
    source: ControlProblem | LMIData,
    *,
    rtol: float = 1e-3,
    w_start: float = 1e-3,
    w_max: float = 1e3,
    max_solves: int = 100,
    solver: str = "CLARABEL",
    **options: Any,
) -> LargestW:
    """Largest scalar ``w`` (``W = w I4``) for which Theorem 1 is feasible at ``x0``.

    Bracketing by doubling or halving from ``w_start``, then geometric bisection until the
    bracket ``[w, w_infeasible]`` satisfies ``w_infeasible / w - 1 <= rtol``.

    Parameters
    ----------
    x0 : array_like (3,)
        State [rad, rad/s, rad].
    source : ControlProblem or LMIData
        See :func:`design_data` (``W`` is set here; the other options pass through).
    rtol : float
        Relative tolerance on ``w``, > 0.
    w_start, w_max : float
        First trial and the largest ``w`` tried [-].
    max_solves : int
        Budget of solves (the bracket is returned as reached).
    solver : {"CLARABEL", "SCS"}
    **options
        Other LMI options (``eps``, ``weights``, ``rho``, ``u_max``).

    Returns
    -------
    LargestW
    """
    if not (np.isfinite(rtol) and rtol > 0):
        raise ParameterError("rtol", rtol, "a finite number > 0")
    if "W" in options:
        raise ParameterError("W", options["W"], "not an option here: w is what is searched")
    x0 = np.asarray(x0, dtype=float).reshape(3)
    base = design_data(source, **options)
    n = 0

    def feasible(w: float) -> bool:
        nonlocal n
        n += 1
        ok, _, _ = is_feasible(Theorem1(design_data(base, W=w), solver=solver), x0)
        return ok

    if not feasible(0.0):
        return LargestW(0.0, 0.0, n, x0, rtol, False)
    lo, hi = 0.0, np.inf
    w = w_start
    if feasible(w):
        lo = w
        while hi == np.inf and lo < w_max and n < max_solves:
            w = min(2.0 * lo, w_max)
            lo, hi = (w, hi) if feasible(w) else (lo, w)
            if lo >= w_max:
                break
    else:
        hi = w
        while lo == 0.0 and hi > 1e-12 and n < max_solves:
            w = 0.5 * hi
            lo, hi = (w, hi) if feasible(w) else (lo, w)
    while np.isfinite(hi) and lo > 0 and hi / lo - 1.0 > rtol and n < max_solves:
        w = float(np.sqrt(lo * hi))
        lo, hi = (w, hi) if feasible(w) else (lo, w)
    return LargestW(float(lo), float(hi), n, x0, rtol, True)
