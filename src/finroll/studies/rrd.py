"""The rudder-roll damping study: fronts over held-out seeds on the container ship.

``finroll rrd-study --out DIR`` (:mod:`finroll.cli.rrd`) answers, on the classic narrowband sea
(``sn-narrowband``) and on a beam swell at the roll resonance (``sn-swell``), both with the
fast RRD rudder (20 deg, 20 deg/s):

1. does the RRD-MPC (``rrd-mpc``) reduce the RMS roll more than the LQ RRD (``rrd-lq``) at
   equal RMS rudder angle *and* equal RMS heading error?
2. do fins and rudder in one MPC (``rrd-fins-mpc``) beat the rudder alone and the fins
   alone (``fins-lq``, the rudder on the heading autopilot) at equal effort (the same RMS
   rudder, the same RMS fin)?

Each controller's knobs are swept over a grid (:data:`GRIDS`: the effort knob ``rho`` times
the heading weight ``q_psi`` of the rudder controllers, times the fin weight ``r_fin`` of the
combined one) on the training seeds; the points that no other point of the same controller
beats on roll reduction and every effort (:func:`~finroll.studies.rrd_compare.pareto`) are
run again on the held-out seeds, and every comparison reads those held-out means
(:mod:`finroll.studies.rrd_compare`). The campaigns run on the sweep engine (local pool or
Dask, resumable) in ``OUT/<sea>/train`` and ``OUT/<sea>/heldout``; ``OUT/rrd.json`` holds the
points and the comparisons, ``OUT/report.md`` and ``report.html`` the tables
(:mod:`finroll.report.rrd`). ``--rudder course-keeping`` runs the same study with the slow
rudder (10 deg, 5 deg/s): what the rate limit costs.
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from finroll.errors import FinrollError
from finroll.scenario import Scenario, load_scenario
from finroll.studies.rrd_compare import (
    combined_against_alone,
    equal_rudder_and_heading,
    pareto,
    summarize,
)
from finroll.sweep import read_results, run_campaign, sweep_config_from_dict

__all__ = ["EFFORTS", "GRIDS", "SEAS", "RRDSpec", "run_rrd_study", "scenario_toml"]

#: The seas of the study.
SEAS = ("sn-narrowband", "sn-swell")
_RHO = (0.03, 0.1, 0.3, 1.0, 3.0, 10.0)
#: Each controller's grid of options (6 x 3, 6 x 3, 8 and 6 x 3 points).
GRIDS: dict[str, list[dict[str, float]]] = {
    "rrd-lq": [{"rho": r, "q_psi": q} for r, q in itertools.product(_RHO, (0.1, 10.0, 1000.0))],
    "rrd-mpc": [{"rho": r, "q_psi": q} for r, q in itertools.product(_RHO, (0.1, 10.0, 1000.0))],
    "fins-lq": [{"rho": r} for r in (0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0)],
    "rrd-fins-mpc": [{"rho": r, "r_fin": f} for r, f in itertools.product(_RHO, (0.5, 5.0, 50.0))],
}
#: The efforts each controller's front is filtered on (besides roll reduction).
EFFORTS: dict[str, tuple[str, ...]] = {
    "rrd-lq": ("rms_rudder_ss_deg", "rms_heading_error_ss_deg"),
    "rrd-mpc": ("rms_rudder_ss_deg", "rms_heading_error_ss_deg"),
    "fins-lq": ("rms_fin_deg",),
    "rrd-fins-mpc": ("rms_rudder_ss_deg", "rms_fin_deg"),
}


@dataclass(frozen=True)
class RRDSpec:
    """What the study runs (module docstring)."""

    seas: tuple[str, ...] = SEAS
    controllers: tuple[str, ...] = tuple(GRIDS)
    seeds: tuple[int, ...] = (1, 2, 3)
    held_out_seeds: tuple[int, ...] = (11, 12, 13)
    duration_s: float | None = None
    rudder: str | None = None


@dataclass
class RRDResult:
    """The study's points and comparisons per sea (:func:`run_rrd_study`)."""

    data: dict[str, Any] = field(default_factory=dict)
    failed: list[str] = field(default_factory=list)


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(value)


def scenario_toml(sc: Scenario) -> str:
    """``sc`` as a scenario file (read back equal: checked)."""
    import tomllib

    from finroll.scenario import scenario_from_dict

    data = sc.to_dict()
    lines = [f"{k} = {_toml(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for section, table in data.items():
        if not isinstance(table, dict):
            continue
        lines += ["", f"[{section}]"]
        lines += [f"{k} = {_toml(v)}" for k, v in table.items() if not isinstance(v, dict)]
        for sub, inner in ((k, v) for k, v in table.items() if isinstance(v, dict)):
            lines += ["", f"[{section}.{sub}]", *(f"{k} = {_toml(v)}" for k, v in inner.items())]
    text = "\n".join(lines) + "\n"
    if scenario_from_dict(tomllib.loads(text)).to_dict() != data:  # a writer bug
        raise AssertionError("scenario_toml: the file does not read back")
    return text


def _base(sea: str, spec: RRDSpec, out: Path) -> str:
    """The campaign base of ``sea``: its name, or a file with the study's changes."""
    if spec.rudder is None and spec.duration_s is None:
        return sea
    sc = load_scenario(sea)
    if spec.duration_s is not None:
        sc = sc.replace(duration=spec.duration_s, transient=min(sc.transient, spec.duration_s / 4))
    if spec.rudder is not None:
        sc = sc.replace(overrides={**dict(sc.plant.overrides), "rudder": spec.rudder})
    path = out / sea / "scenario.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(scenario_toml(sc), encoding="utf-8")
    return str(path.resolve())


def _label(name: str, options: dict[str, float]) -> str:
    return name + "@" + ",".join(f"{k}={v:g}" for k, v in options.items())


def _campaign(
    name: str,
    base: str,
    entries: dict[str, tuple[str, dict]],
    seeds: Sequence[int],
    out: Path,
    run: dict,
) -> list[dict[str, Any]]:
    cfg = sweep_config_from_dict(
        {
            "campaign": {"name": name, "base": base},
            "axes": {"controllers": list(entries), "seeds": list(seeds)},
            "controllers": {k: {"controller": c, "options": o} for k, (c, o) in entries.items()},
        },
        source=f"<rrd {name}>",
    )
    run_campaign(cfg, out, task_runs=24, **run)
    return read_results(out, cfg)


def _points(rows: list[dict[str, Any]], failed: list[str]) -> dict[str, dict[str, Any]]:
    by_label: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        by_label[row["controller"]].append(row)
    out = {}
    for label, group in by_label.items():
        bad = [r for r in group if r.get("status") != "ok"]
        if bad:
            failed.append(f"{label}: {len(bad)} of {len(group)} runs not ok")
            continue
        out[label] = summarize(group)
    return out


def run_rrd_study(
    spec: RRDSpec, out: str | Path, *, workers: int | None = None, progress: bool = True
) -> RRDResult:
    """Run (or resume) the study into ``out`` (module docstring)."""
    out = Path(out)
    unknown = [c for c in spec.controllers if c not in GRIDS]
    if unknown:
        raise FinrollError(f"--controllers: {unknown} are not in the study ({', '.join(GRIDS)})")
    if set(spec.seeds) & set(spec.held_out_seeds):
        raise FinrollError("--held-out-seeds: must not repeat a training seed")
    result = RRDResult()
    run = {"workers": workers, "progress": progress}
    for sea in spec.seas:
        base = _base(sea, spec, out)
        entries = {_label(c, o): (c, o) for c in spec.controllers for o in GRIDS[c]}
        train = _points(
            _campaign(f"{sea}-train", base, entries, spec.seeds, out / sea / "train", run),
            result.failed,
        )
        kept: dict[str, list[str]] = {}
        for c in spec.controllers:
            pts = [{"label": k, **p} for k, p in train.items() if entries[k][0] == c]
            kept[c] = [p["label"] for p in pareto(pts, EFFORTS[c])]
        chosen = {k: entries[k] for labels in kept.values() for k in labels}
        held = _points(
            _campaign(
                f"{sea}-heldout", base, chosen, spec.held_out_seeds, out / sea / "heldout", run
            ),
            result.failed,
        )
        result.data[sea] = _analyse(spec, entries, kept, train, held)
    return result


def _analyse(
    spec: RRDSpec,
    entries: dict[str, tuple[str, dict]],
    kept: dict[str, list[str]],
    train: dict[str, dict[str, Any]],
    held: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    fronts = {
        c: [{"params": entries[k][1], **held[k]} for k in labels if k in held]
        for c, labels in kept.items()
    }
    out: dict[str, Any] = {
        "seeds": list(spec.seeds),
        "held_out_seeds": list(spec.held_out_seeds),
        "rudder": spec.rudder or "rrd",
        "fronts": fronts,
        "grid": {k: {"params": entries[k][1], **p} for k, p in train.items()},
    }
    if fronts.get("rrd-mpc") and fronts.get("rrd-lq"):
        out["mpc_vs_lq"] = equal_rudder_and_heading(fronts["rrd-mpc"], fronts["rrd-lq"])
        out["lq_vs_mpc"] = equal_rudder_and_heading(fronts["rrd-lq"], fronts["rrd-mpc"])
    if all(fronts.get(c) for c in ("rrd-fins-mpc", "rrd-mpc", "fins-lq")):
        out["combined_vs_alone"] = combined_against_alone(
            fronts["rrd-fins-mpc"], fronts["rrd-mpc"] + fronts.get("rrd-lq", []), fronts["fins-lq"]
        )
    return out
