"""Does the paper's Theorem 1 carry over to the container ship? Its assumptions, in numbers.

Run as a tool::

    python -m finroll.studies.ship_lmi [--scenario sn-swell] [--quick] [--json FILE]

For the rudder's design model of ``rrd-rmpc-offline``
(:func:`~finroll.controllers.ship4.lmi_design.ship_lmi_design`: ``[u, v, r, psi, p, phi,
delta]`` and ``delta_c``; ``lateral`` without ``u``) on the scenario's ship at its shaft speed
and sample time, it prints (Markdown):

- the open loop: the surge mode ``lambda_u`` (uncontrollable from the rudder) and the largest
  ``eps`` it admits, ``1/lambda_u^2 - 1``; the heading's integrator and whether it is
  controllable (rank of ``[A - I, B]``);
- the ship's Lipschitz bound on its default box
  (:func:`~finroll.plant.son_nomoto.lipschitz.ship_lipschitz_bound`): scalar ``w`` and the
  diagonal ``W`` on the model's ``z``;
- for a grid of ``eps``, the largest ``w`` with Theorem 1 feasible anywhere for ``W = w I``
  and the largest multiple of the ship's diagonal ``W``
  (:func:`~finroll.controllers.lmi.remainder_margin.largest_remainder_weight`, each solution
  checked in numpy);
- the Lipschitz bound on the default box shrunk by factors ``c``: how small the region must
  be for its ``w`` to fall below the largest tolerable one;
- Theorem 1 itself (:class:`~finroll.controllers.lmi.general.GeneralLMI`, with the rudder's
  bounds) at 1 deg of roll with the ship's bound and with the design value ``w = 1e-4``;
- the wave load the bound leaves out: the RMS of ``|E d|`` per sample in the scenario's sea
  (``f~(0) = E d != 0``, so (27) cannot hold; the paper's erratum E11 on the 1-DOF plant).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["ship_lmi_check"]

_EPS = (1e-4, 1e-3, 3e-3, 5e-3, 8e-3, 1e-2, 3e-2)
_SHRINK = (1.0, 0.3, 0.1, 0.03, 0.01)


def _w_max(design: Any, W0: np.ndarray, eps: float) -> dict[str, Any]:
    from finroll.controllers.lmi.remainder_margin import largest_remainder_weight

    d = design.data
    assert d.state_scale is not None and d.input_scale is not None
    r = largest_remainder_weight(
        d.A, d.B, W0, eps, np.diag(d.state_scale), np.asarray(d.input_scale)
    )
    return {"status": r.status, "w_max": r.w_max if r.verified else None, "margin": r.margin}


def ship_lmi_check(scenario: str = "sn-swell", quick: bool = False) -> dict[str, Any]:
    """The numbers of the module docstring, as a JSON-ready dict."""
    from finroll.errors import ParameterError
    from finroll.scenario import load_scenario

    resolved: Any = load_scenario(scenario).resolve()
    problem = resolved.problem
    if getattr(problem, "plant", None) != "ship4":
        raise ParameterError("scenario", scenario, "a son-nomoto* scenario (the container ship)")
    n_fit = 4000 if quick else 20_000
    with np.errstate(divide="ignore", invalid="ignore"):  # zero entries of a fitted W
        return _check(resolved, problem, scenario, n_fit, quick)


def _check(resolved: Any, problem: Any, scenario: str, n_fit: int, quick: bool) -> dict[str, Any]:
    from finroll.controllers.lmi.general import GeneralLMI
    from finroll.controllers.ship4.lmi_design import ship_lmi_design
    from finroll.plant.son_nomoto.lipschitz import DEFAULT_BOX, ship_lipschitz_bound
    from finroll.units import from_deg

    bound = ship_lipschitz_bound(
        problem.params, rpm=problem.rpm, Ts=problem.Ts, n_fit=n_fit, n_verify=n_fit
    )
    out: dict[str, Any] = {"scenario": scenario, "Ts_s": problem.Ts, "rpm": problem.rpm}
    models = {}
    for label, surge in (("surge+lateral", True), ("lateral", False)):
        models[label] = ship_lmi_design(problem, W=0.0, eps=1e-3, surge=surge, box=False)
    full = models["surge+lateral"]
    A, B = full.data.A, full.data.B
    lam_u = float(A[0, 0])
    n = A.shape[0]
    rank = int(np.linalg.matrix_rank(np.hstack([A - np.eye(n), B])))
    out["open_loop"] = {
        "lambda_u": lam_u,
        "B_u": float(B[0, 0]),
        "eps_limit_surge": 1.0 / lam_u**2 - 1.0,
        "rho_lateral": float(np.max(np.abs(np.linalg.eigvals(models["lateral"].data.A)))),
        "heading_integrator_controllable": rank == n,
    }
    z_names = (*full.states, "delta_c")
    pick = [bound.names.index(k) for k in z_names]
    W_diag = np.diag(bound.W)[pick]
    out["lipschitz"] = {
        "z": list(z_names),
        "W_diag": W_diag.tolist(),
        "w": bound.w,
        "holds": bound.holds,
    }
    rows = []
    for eps in _EPS:
        row: dict[str, Any] = {"eps": eps}
        for label, design in models.items():
            k = design.data.n + 1
            row[f"{label} w_max"] = _w_max(design, np.eye(k), eps)["w_max"]
            keep = [z_names.index(s) for s in (*design.states, "delta_c")]
            row[f"{label} W multiple"] = _w_max(design, np.diag(W_diag[keep]), eps)["w_max"]
        rows.append(row)
    out["largest_w"] = rows
    best = max((r["surge+lateral w_max"] or 0.0) for r in rows)
    out["best_w_max"] = best
    out["ratio_w_to_best"] = bound.w / best if best > 0 else None
    shrink = []
    for c in _SHRINK if not quick else _SHRINK[::2]:
        box = {k: c * v for k, v in DEFAULT_BOX.items()}
        box |= {k: c * problem.params.rudder_max for k in ("delta", "delta_c")}
        b = (
            bound
            if c == 1.0
            else ship_lipschitz_bound(
                problem.params, rpm=problem.rpm, Ts=problem.Ts, box=box, n_fit=n_fit, n_verify=n_fit
            )
        )
        shrink.append({"c": c, "roll_box_deg": 10.0 * c, "w": b.w, "below_best": b.w <= best})
    out["shrunk_box"] = shrink
    x = np.zeros(full.data.n)
    x[full.states.index("phi")] = from_deg(1.0)
    theorem = []
    for W in ("lipschitz", "lipschitz-scalar", 1e-4):
        for eps in (1e-3, 5e-3):
            d = ship_lmi_design(problem, W=W, eps=eps, surge=True, box=False, lipschitz=bound)
            sol = GeneralLMI(d.data).solve(x)
            theorem.append({"W": d.W_name, "eps": eps, "status": sol.cvxpy_status})
    out["theorem1_at_1deg"] = theorem
    t = np.arange(0.0, resolved.duration, problem.Ts)
    loads = np.asarray(resolved.loads(t))
    lin = problem.linear
    rows_E = [lin.state_names.index(k) for k in full.states]
    Ed = lin.E[rows_E] @ loads
    out["wave"] = {
        "rms_Ed": float(np.sqrt(np.mean(np.sum(Ed**2, axis=0)))),
        "rms_p_increment_deg_s": float(
            np.degrees(np.sqrt(np.mean(Ed[full.states.index("p")] ** 2)))
        ),
    }
    return out


def _g(v: Any) -> str:
    return "-" if v is None else f"{v:.3g}"


def format_check(out: dict[str, Any]) -> str:
    """Markdown of :func:`ship_lmi_check`."""
    ol, lp = out["open_loop"], out["lipschitz"]
    lines = [
        f"Theorem 1 on the container ship ({out['scenario']}, {out['rpm']:g} rpm, "
        f"Ts {out['Ts_s']:g} s)",
        "",
        f"surge mode lambda_u = {ol['lambda_u']:.6f} (rudder B_u = {ol['B_u']:.3g}): "
        f"eps < {ol['eps_limit_surge']:.4g}; rho(A) lateral = {ol['rho_lateral']:.6f}; "
        f"heading integrator controllable: {ol['heading_integrator_controllable']}",
        "",
        f"Lipschitz bound (default box, holds {lp['holds']}): w = {lp['w']:.4g}; diagonal W "
        + ", ".join(f"{k} {v:.3g}" for k, v in zip(lp["z"], lp["W_diag"], strict=True)),
        "",
        "| eps | w_max (u+lateral) | multiple of ship W (u+lateral) | w_max (lateral) "
        "| multiple of ship W (lateral) |",
        "|---|---|---|---|---|",
    ]
    for r in out["largest_w"]:
        lines.append(
            f"| {r['eps']:g} | {_g(r['surge+lateral w_max'])} | "
            f"{_g(r['surge+lateral W multiple'])} | {_g(r['lateral w_max'])} | "
            f"{_g(r['lateral W multiple'])} |"
        )
    lines += [
        "",
        f"best w_max {out['best_w_max']:.3g}; the ship's w is {_g(out['ratio_w_to_best'])} "
        "times larger",
        "",
        "| box factor c | roll box [deg] | w on the box | <= best w_max |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {s['c']:g} | {s['roll_box_deg']:.3g} | {s['w']:.3g} | {s['below_best']} |"
        for s in out["shrunk_box"]
    ]
    lines += ["", "Theorem 1 at 1 deg roll (rudder bounds, surge+lateral):"]
    lines += [f"- W {r['W']}, eps {r['eps']:g}: {r['status']}" for r in out["theorem1_at_1deg"]]
    wv = out["wave"]
    lines += [
        "",
        f"wave load left out of (27): RMS |E d| per sample {wv['rms_Ed']:.3g} (SI), "
        f"RMS roll-rate increment {wv['rms_p_increment_deg_s']:.3g} deg/s per sample",
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """The tool."""
    from finroll.errors import FinrollError

    p = argparse.ArgumentParser(prog="python -m finroll.studies.ship_lmi")
    p.add_argument("--scenario", default="sn-swell", help="a son-nomoto* scenario")
    p.add_argument("--quick", action="store_true", help="4000 Lipschitz samples, fewer boxes")
    p.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    args = p.parse_args(argv)
    try:
        out = ship_lmi_check(args.scenario, args.quick)
    except FinrollError as exc:
        print(f"ship_lmi: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        from pathlib import Path

        from finroll.io import atomic_write_text, dumps_strict

        atomic_write_text(Path(args.json), dumps_strict(out, indent=2) + "\n")
    print(format_check(out), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
