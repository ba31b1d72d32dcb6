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

The controllers are variants (:mod:`finroll.variants`), e.g.
``rrd-mpc+kf=rrd-mpc[estimator=kalman;wave_estimate=true]``: each runs its base controller's
grid with its own options and estimator, under its label. ``sensors = "default"`` adds the
container ship's default ``[sensors]`` (:class:`~finroll.scenario.sensing.SensorSpec`, seed
0) to every sea, so that the entries with an estimator read noisy sensors on the same waves
as the others; an entry on ``ideal`` reads the true state (the perfect-information
yardstick), so a fair comparison gives every formulation a filter (``rrd-lq+kf=rrd-lq
[estimator=kalman]``). Every pair of rudder-only entries (bases ``rrd-lq``, ``rrd-mpc``) is
compared at equal RMS rudder and heading error (``rudder_pairs``: each pair's matches and
summary, as ``mpc_vs_lq``).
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
from finroll.variants import Variant, check_unique, format_variant, parse_variant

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
    controllers: tuple[str | Variant, ...] = tuple(GRIDS)
    seeds: tuple[int, ...] = (1, 2, 3)
    held_out_seeds: tuple[int, ...] = (11, 12, 13)
    duration_s: float | None = None
    rudder: str | None = None
    sensors: str = "none"

    def variants(self) -> list[Variant]:
        """The controllers as variants (a plain name is its own variant)."""
        return [c if isinstance(c, Variant) else parse_variant(c) for c in self.controllers]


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
    if spec.rudder is None and spec.duration_s is None and spec.sensors == "none":
        return sea
    sc = load_scenario(sea)
    if spec.sensors == "default" and sc.sensors is None:
        sc = sc.replace(sensor_seed=0)  # the defaults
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


@dataclass(frozen=True)
class _Entry:
    """One grid point of one variant: its variant's label, base controller, options and
    estimator."""

    variant: str
    controller: str
    options: dict[str, Any]
    estimator: str | None

    def table(self) -> dict[str, Any]:
        est = {} if self.estimator is None else {"estimator": self.estimator}
        return {"controller": self.controller, "options": self.options, **est}


def _entries(variants: Sequence[Variant]) -> dict[str, _Entry]:
    out = {}
    for v in variants:
        for grid in GRIDS[v.controller]:
            options = {**v.options_dict, **grid}
            out[_label(v.name, grid)] = _Entry(v.name, v.controller, options, v.estimator)
    return out


def _campaign(
    name: str,
    base: str,
    entries: dict[str, _Entry],
    seeds: Sequence[int],
    out: Path,
    run: dict,
) -> list[dict[str, Any]]:
    cfg = sweep_config_from_dict(
        {
            "campaign": {"name": name, "base": base},
            "axes": {"controllers": list(entries), "seeds": list(seeds)},
            "controllers": {k: e.table() for k, e in entries.items()},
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
    variants = spec.variants()
    unknown = [v.name for v in variants if v.controller not in GRIDS]
    if unknown:
        raise FinrollError(f"--controllers: {unknown} are not in the study ({', '.join(GRIDS)})")
    check_unique(variants)
    if set(spec.seeds) & set(spec.held_out_seeds):
        raise FinrollError("--held-out-seeds: must not repeat a training seed")
    result = RRDResult()
    run = {"workers": workers, "progress": progress}
    for sea in spec.seas:
        base = _base(sea, spec, out)
        entries = _entries(variants)
        train = _points(
            _campaign(f"{sea}-train", base, entries, spec.seeds, out / sea / "train", run),
            result.failed,
        )
        kept: dict[str, list[str]] = {}
        for v in variants:
            pts = [{"label": k, **p} for k, p in train.items() if entries[k].variant == v.name]
            kept[v.name] = [p["label"] for p in pareto(pts, EFFORTS[v.controller])]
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
    entries: dict[str, _Entry],
    kept: dict[str, list[str]],
    train: dict[str, dict[str, Any]],
    held: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    fronts = {
        c: [{"params": entries[k].options, **held[k]} for k in labels if k in held]
        for c, labels in kept.items()
    }
    out: dict[str, Any] = {
        "seeds": list(spec.seeds),
        "held_out_seeds": list(spec.held_out_seeds),
        "rudder": spec.rudder or "rrd",
        "sensors": spec.sensors,
        "variants": {v.name: format_variant(v) for v in spec.variants()},
        "fronts": fronts,
        "grid": {k: {"params": entries[k].options, **p} for k, p in train.items()},
    }
    rudder = [v.name for v in spec.variants() if v.controller in ("rrd-lq", "rrd-mpc")]
    out["rudder_pairs"] = {
        f"{a} - {b}": equal_rudder_and_heading(fronts[a], fronts[b])
        for a, b in itertools.permutations(rudder, 2)
        if fronts.get(a) and fronts.get(b)
    }
    if fronts.get("rrd-mpc") and fronts.get("rrd-lq"):
        out["mpc_vs_lq"] = equal_rudder_and_heading(fronts["rrd-mpc"], fronts["rrd-lq"])
        out["lq_vs_mpc"] = equal_rudder_and_heading(fronts["rrd-lq"], fronts["rrd-mpc"])
    if all(fronts.get(c) for c in ("rrd-fins-mpc", "rrd-mpc", "fins-lq")):
        out["combined_vs_alone"] = combined_against_alone(
            fronts["rrd-fins-mpc"], fronts["rrd-mpc"] + fronts.get("rrd-lq", []), fronts["fins-lq"]
        )
    return out
