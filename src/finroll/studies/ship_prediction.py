"""How well the ship's ``kalman`` predicts the wave roll moment over an MPC's horizon.

``python -m finroll.studies.ship_prediction [--scenario sn-swell] [--controller rrd-lq]
[--horizon 20] [--duration 900] [--seed 11] [--json FILE|-]`` runs one closed loop of
``controller`` on ``scenario`` (its ``[sensors]``, or the ship's defaults when it has none)
with the ``kalman`` estimator, and at every sample after the transient compares the
estimate's predicted roll moment ``j`` samples ahead (the held-equivalent ``K_w`` of
:meth:`~finroll.controllers.estimate.Estimate.d_pred`) with the truth's mean roll moment over
that sample (20 points per sample). It prints, per ``j``, the normalised RMS error
``rms(pred - truth) / rms(truth)`` and the correlation: 0 and 1 for a perfect prediction, 1
and 0 for none (predicting zero). Much of a sea's roll moment lies far above the roll
resonance, where the hull does not answer it, so it prints the same for what the MPC's
prediction is for, ``roll_nrmse``: the roll ``j + 1`` samples ahead of the lateral model
driven from rest (no command) by the predicted loads, against the same driven by the truth's
mean loads over each sample.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["main", "prediction_quality"]

_POINTS = 20


class _Recorder:
    """An estimator wrapper keeping each estimate's predicted roll moment over the horizon."""

    def __init__(self, inner: Any, horizon: int) -> None:
        self.inner, self.horizon = inner, horizon
        self.name, self.needs_truth, self.has_wave = inner.name, False, inner.has_wave
        self.predictions: list[np.ndarray] = []

    def reset(self, x0: np.ndarray, t0: float = 0.0) -> None:
        self.predictions = []
        self.inner.reset(x0, t0)

    def update(self, y: np.ndarray, u: Any, t: float, truth: Any = None) -> Any:
        est = self.inner.update(y, u, t)
        self.predictions.append(np.asarray(est.d_pred(self.horizon)).copy())
        return est


def prediction_quality(
    scenario: str = "sn-swell",
    controller: str = "rrd-lq",
    horizon: int = 20,
    duration: float = 900.0,
    seed: int = 11,
) -> dict[str, Any]:
    """The prediction's normalised RMS error and correlation per step ahead (module
    docstring)."""
    from finroll.controllers.registry import make_controller
    from finroll.errors import FinrollError
    from finroll.estimation.registry import make_estimator
    from finroll.scenario import load_scenario
    from finroll.simulation.harness import simulate

    sc = load_scenario(scenario)
    if sc.family != "ship4":
        raise FinrollError(f"--scenario {scenario}: not a container-ship scenario")
    sc = sc.replace(duration=duration, transient=min(sc.transient, duration / 4), seed=seed)
    if sc.sensors is None:
        sc = sc.replace(sensor_seed=0)
    rs = sc.with_estimator("kalman").resolve()
    recorder = _Recorder(make_estimator(rs), horizon)
    result = simulate(make_controller(controller, rs.problem), rs, estimator=recorder)
    if result.outcome != "ok":
        raise RuntimeError(f"the run did not finish: {result.error}")
    Ts, n = rs.Ts, len(recorder.predictions)
    fine = (np.arange(n * _POINTS) + 0.5) * Ts / _POINTS
    loads = rs.loads(fine)  # type: ignore[attr-defined]  # a ship scenario's
    held = loads.reshape(3, n, _POINTS).mean(axis=2).T  # truth's loads per sample
    first = int(np.ceil(rs.transient / Ts))
    pred = np.array(recorder.predictions)  # (n, horizon, 3)
    k = np.arange(first, n - horizon)
    truth_ahead = np.stack([held[k + j] for j in range(horizon)], axis=1)
    roll_pred, roll_true = _roll(rs.problem, pred[k]), _roll(rs.problem, truth_ahead)
    rows = []
    for j in range(horizon):
        rows.append(
            {
                "steps_ahead": j,
                "seconds_ahead": j * Ts,
                **_quality(pred[k, j, 1], truth_ahead[:, j, 1], ""),
                **_quality(roll_pred[:, j], roll_true[:, j], "roll_"),
            }
        )
    return {"scenario": scenario, "controller": controller, "seed": seed, "rows": rows}


def _quality(p: np.ndarray, truth: np.ndarray, prefix: str) -> dict[str, float]:
    rms = float(np.sqrt(np.mean(truth**2)))
    return {
        f"{prefix}nrmse": float(np.sqrt(np.mean((p - truth) ** 2)) / rms),
        f"{prefix}correlation": float(np.corrcoef(p, truth)[0, 1]),
    }


def _roll(problem: Any, loads: np.ndarray) -> np.ndarray:
    """Roll [rad] 1..N samples ahead of the lateral model from rest under ``loads`` (m, N, 3)."""
    lat = problem.lateral
    x = np.zeros((loads.shape[0], lat.A.shape[0]))
    out = np.empty(loads.shape[:2])
    for j in range(loads.shape[1]):
        x = x @ lat.A.T + loads[:, j] @ lat.E.T
        out[:, j] = x[:, lat.index("phi")]
    return out


def main(argv: list[str] | None = None) -> int:
    """The command line (module docstring)."""
    p = argparse.ArgumentParser(prog="python -m finroll.studies.ship_prediction")
    p.add_argument("--scenario", default="sn-swell")
    p.add_argument("--controller", default="rrd-lq")
    p.add_argument("--horizon", type=int, default=20)
    p.add_argument("--duration", type=float, default=900.0)
    p.add_argument("--seed", type=int, default=11)
    p.add_argument("--json", default=None, metavar="FILE|-")
    a = p.parse_args(argv)
    if not 1 <= a.horizon <= 200:
        p.error(f"--horizon {a.horizon}: must be in [1, 200]")
    from finroll.errors import FinrollError

    try:
        out = prediction_quality(a.scenario, a.controller, a.horizon, a.duration, a.seed)
    except FinrollError as exc:
        p.error(str(exc).splitlines()[0])
    except RuntimeError as exc:
        print(f"{p.prog}: {exc}", file=sys.stderr)
        return 1
    from finroll.io import atomic_write_text, dumps_strict

    if a.json == "-":
        print(dumps_strict(out, indent=2))
        return 0
    if a.json:
        try:
            atomic_write_text(Path(a.json), dumps_strict(out, indent=2) + "\n")
        except FinrollError as exc:
            print(f"{p.prog}: {exc}", file=sys.stderr)
            return 1
    print(f"{a.scenario}, {a.controller} on kalman, sea seed {a.seed}: predicted roll moment")
    print("steps ahead  seconds  K_w nrmse  K_w corr  roll nrmse  roll corr")
    for r in out["rows"]:
        print(
            f"{r['steps_ahead']:11d}  {r['seconds_ahead']:7.1f}  {r['nrmse']:9.3f}  "
            f"{r['correlation']:8.3f}  {r['roll_nrmse']:10.3f}  {r['roll_correlation']:9.3f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
