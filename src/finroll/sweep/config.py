"""Sweep configuration: a TOML file read into frozen dataclasses, validated at the boundary.

The file format, with every key, its unit and range, is documented in ``docs/sweeps.md`` and
``examples/sweep_small.toml``. Axis values stay in file units here (degrees, knots, metres,
seconds) because they label the result rows; :mod:`finroll.sweep.plan` converts them to SI
when it builds the scenarios. Unknown keys, wrong types, out-of-range and duplicate values
raise :class:`~finroll.errors.ScenarioError` naming the key path, e.g. ``axes.seeds[2]``.
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from finroll.errors import FinrollError, ScenarioError
from finroll.scenario import Scenario, load_scenario
from finroll.sweep import checks as check
from finroll.units import from_deg, kn_to_ms, ms_to_kn, to_deg

__all__ = [
    "TRUTH_FIELDS",
    "ControllerEntry",
    "SweepConfig",
    "UncertaintySpec",
    "load_sweep_config",
    "sweep_config_from_dict",
]


#: Largest sweep config file read [bytes].
MAX_CONFIG_BYTES = 10**7

#: The ``[truth]`` fields an uncertainty sample perturbs, in draw order.
TRUTH_FIELDS = ("inertia_rel", "damping_rel", "GM_rel", "fin_lift_rel")

_SECTIONS = {"campaign", "axes", "controllers"}
_CAMPAIGN = {"name", "base", "duration_s", "transient_s", "run_timeout_s"}
_AXES = {
    "sea_states",
    "Hs_m",
    "Tp_s",
    "headings_deg",
    "speeds_kn",
    "seeds",
    "controllers",
    "uncertainty",
}
_UNCERTAINTY = {"samples", "seed", "include_nominal", *TRUTH_FIELDS}
_ENTRY = {"controller", "options", "estimator"}


@dataclass(frozen=True)
class ControllerEntry:
    """One value of the controller axis.

    Attributes
    ----------
    label : str
        The name rows carry (``controller`` column); a registry name or a
        ``[controllers.LABEL]`` table of the config.
    controller : str
        Registry name, or an entry point ``"package.module:Class"`` of a class taking
        ``(problem, **options)`` (importable on every worker).
    options : tuple of (str, value)
        Controller options, sorted by name (JSON-ready TOML values).
    estimator : str or None
        Registered estimator of this entry's runs; None: the base scenario's ``[estimator]``.
    """

    label: str
    controller: str
    options: tuple[tuple[str, Any], ...] = ()
    estimator: str | None = None


@dataclass(frozen=True)
class UncertaintySpec:
    """``[axes.uncertainty]``: samples of the truth plant around the base scenario's truth.

    Sample ``i`` adds ``w * U(-1, 1)`` to each ``[truth]`` field, ``w`` its half-width [-],
    drawn from ``numpy.random.default_rng([seed, i])`` in the order of :data:`TRUTH_FIELDS`
    (so a sample does not change when the count or another half-width changes). With
    ``include_nominal`` sample 0 is the base truth itself.

    Attributes
    ----------
    samples : int
        Number of truth samples, >= 1 (1: the base truth only).
    seed : int
        Seed of the draws, >= 0.
    include_nominal : bool
    half_widths : tuple of (str, float)
        Half-width [-] of each field in :data:`TRUTH_FIELDS`.
    """

    samples: int = 1
    seed: int = 0
    include_nominal: bool = True
    half_widths: tuple[tuple[str, float], ...] = tuple((f, 0.0) for f in TRUTH_FIELDS)


@dataclass(frozen=True)
class SweepConfig:
    """A campaign: a base scenario and the axes whose product is the set of runs.

    Axis values are in file units; an absent axis holds the base scenario's single value.

    Attributes
    ----------
    name : str
        Campaign name (default: the config file's stem).
    base : Scenario
        The base scenario, with ``campaign.duration_s`` / ``transient_s`` applied.
    sea_states : tuple of int or None
        WMO codes 4-7 (Bales 1983 mean Hs); None: the Hs axis is ``Hs_m``.
    Hs_m : tuple of float or None
        Significant wave heights [m]; None with ``sea_states`` given; ``(None,)`` when the
        base sea is not a spectrum (its sea is then used as it is).
    Tp_s : tuple of float
        Peak periods [s]; ``(None,)`` keeps each sea state's most probable Tp.
    headings_deg : tuple of float
        Wave headings [deg] (90 beam sea, 180 head sea).
    speeds_kn : tuple of float
        Ship speeds [kn].
    seeds : tuple of int or range
        Wave synthesis seeds (a ``range`` for ``{ start, count }``: never materialised).
    controllers : tuple of ControllerEntry
    uncertainty : UncertaintySpec
    run_timeout_s : float or None
        Wall-clock limit of one run [s] (controller build and simulation); None: no limit.
    source : str
        Where the config came from.
    """

    name: str
    base: Scenario
    sea_states: tuple[int, ...] | None
    Hs_m: tuple[float, ...] | None
    Tp_s: tuple[float | None, ...]
    headings_deg: tuple[float, ...]
    speeds_kn: tuple[float, ...]
    seeds: tuple[int, ...] | range
    controllers: tuple[ControllerEntry, ...]
    uncertainty: UncertaintySpec = field(default_factory=UncertaintySpec)
    run_timeout_s: float | None = None
    source: str = field(default="<dict>", compare=False)


def _scenario_check(base: Scenario, path: str, **changes: Any) -> None:
    """Let the scenario's own validation judge an axis value; relabel its error."""
    try:
        base.replace(**changes)
    except FinrollError as exc:
        raise ScenarioError(f"{path}: {exc}") from None


# Sections ----------------------------------------------------------------------------------------
def _base(raw: Mapping[str, Any], here: Path | None) -> Scenario:
    camp = check.table(raw.get("campaign", {}), "campaign", _CAMPAIGN)
    if "base" not in camp:
        raise ScenarioError("campaign.base: required (a scenario name such as 'ss5', or a path)")
    name = check.string(camp["base"], "campaign.base")
    looks_like_path = name.endswith(".toml") or "/" in name or "\\" in name
    if looks_like_path and here is not None and not Path(name).is_absolute():
        name = str(here / name)
    try:
        base = load_scenario(name)
    except (ValueError, OSError) as exc:  # FinrollError is a ValueError
        raise ScenarioError(f"campaign.base: {exc}") from None
    changes = {}
    for key, attr in (("duration_s", "duration"), ("transient_s", "transient")):
        if key in camp:
            changes[attr] = check.number(camp[key], f"campaign.{key}", 0.0, 604800.0, key[0] == "d")
    try:
        return base.replace(**changes)
    except FinrollError as exc:
        raise ScenarioError(f"campaign: {exc}") from None


def _sea_axes(axes: Mapping[str, Any], base: Scenario) -> tuple[Any, Any, Any]:
    codes: tuple[int | None, ...] | None  # a None entry keeps the base scenario's value
    hs: tuple[float | None, ...] | None
    tp: tuple[float | None, ...] | None
    codes = check.axis(axes, "sea_states", lambda v, p: check.integer(v, p, 4, 7))
    hs = check.axis(axes, "Hs_m", lambda v, p: check.number(v, p, 0.0, 20.0, open_lo=True))
    tp = check.axis(axes, "Tp_s", lambda v, p: check.number(v, p, 0.0, 30.0, open_lo=True))
    if codes is not None and hs is not None:
        raise ScenarioError("axes.Hs_m: cannot be combined with axes.sea_states (a code sets Hs)")
    for key in ("sea_states", "Hs_m", "Tp_s", "seeds"):
        seeded = key == "seeds" and base.sea.seeded  # a narrowband sea has seeds too
        if key in axes and not (base.sea.irregular or seeded):
            raise ScenarioError(
                f"axes.{key}: needs a base scenario with sea.type = 'spectrum'"
                f"{' or narrowband' if key == 'seeds' else ''} (campaign.base has "
                f"{base.sea.type!r})"
            )
    if codes is None and hs is None:
        if base.sea.irregular and base.sea.Hs is None:  # the base names a sea state
            codes = (base.sea.sea_state,)
        else:
            hs = (base.sea.Hs,) if base.sea.irregular else (None,)
    if tp is None:
        keep = codes is not None or not base.sea.irregular
        tp = (None,) if keep else (base.sea.peak_period,)
    for key in ("Hs_m", "Tp_s"):
        for i, v in enumerate(axes.get(key, ())):
            _scenario_check(base, f"axes.{key}[{i}]", **{key[:2]: float(v)})
    return codes, hs, tp


def _uncertainty(raw: Any, base: Scenario) -> UncertaintySpec:
    path = "axes.uncertainty"
    unc = check.table(raw, path, _UNCERTAINTY)
    samples = check.integer(unc.get("samples", 1), f"{path}.samples", 1, 100000)
    seed = check.integer(unc.get("seed", 0), f"{path}.seed", 0)
    nominal = unc.get("include_nominal", True)
    if not isinstance(nominal, bool):
        got = check.short(nominal)
        raise ScenarioError(f"{path}.include_nominal: expected true or false, got {got}")
    widths = []
    for name in TRUTH_FIELDS:
        w = check.number(unc.get(name, 0.0), f"{path}.{name}", 0.0, 0.5)
        centre = getattr(base.truth, name)
        if w and not (-0.5 <= centre - w and centre + w <= 0.5):
            raise ScenarioError(
                f"{path}.{name} = {w!r}: the base truth {centre:g} +- {w:g} leaves [-0.5, 0.5]"
            )
        widths.append((name, w))
    if samples > 1 and not any(w for _, w in widths):
        raise ScenarioError(
            f"{path}.samples = {samples}: needs a nonzero half-width "
            f"({', '.join(TRUTH_FIELDS)}), or the samples repeat"
        )
    return UncertaintySpec(samples, seed, nominal, tuple(widths))


def _controllers(axes: Mapping[str, Any], tables: Any) -> tuple[ControllerEntry, ...]:
    from finroll.controllers.registry import REGISTRY

    labels = check.axis(axes, "controllers", check.label)
    if labels is None:
        raise ScenarioError("axes.controllers: required (e.g. ['passive', 'pid', 'lqr'])")
    if not isinstance(tables, Mapping):
        got = check.short(tables)
        raise ScenarioError(f"controllers: expected a table of [controllers.LABEL], got {got}")
    for label in tables:
        if label not in labels:
            raise ScenarioError(f"controllers.{label}: not listed in axes.controllers {labels}")
    entries = []
    for i, label in enumerate(labels):
        path = f"controllers.{label}"
        table = check.table(tables.get(label, {}), path, _ENTRY)
        name = check.string(table.get("controller", label), f"{path}.controller")
        if ":" in name:  # an entry point "package.module:Class", imported by the workers
            module, _, attr = name.partition(":")
            if not (all(p.isidentifier() for p in module.split(".")) and attr.isidentifier()):
                raise ScenarioError(
                    f"{path}.controller = {check.short(name)}: expected 'package.module:Class'"
                )
        elif name not in REGISTRY:
            close = difflib.get_close_matches(name, sorted(REGISTRY), 1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            where = f"{path}.controller" if "controller" in table else f"axes.controllers[{i}]"
            raise ScenarioError(
                f"{where}: unknown controller {name!r}{hint} (known: {', '.join(sorted(REGISTRY))})"
            )
        options = table.get("options", {})
        if not isinstance(options, Mapping):
            raise ScenarioError(f"{path}.options: expected a table, got {check.short(options)}")
        items = ((k, check.json_ready(v, f"{path}.options.{k}")) for k, v in options.items())
        estimator = _estimator(table.get("estimator"), f"{path}.estimator")
        entries.append(ControllerEntry(label, name, tuple(sorted(items)), estimator))
    return tuple(entries)


def base_speed_kn(base: Scenario) -> float:
    """The base scenario's ship speed [kn] (rounded to 15 digits): the preset's or
    ``speed_kn`` on the 1-DOF plant; on the container ship its straight-running speed."""
    if base.family == "ship4":
        speed = base.resolve().problem.speed  # type: ignore[attr-defined]
    else:
        speed = base.controller_params().speed
    return float(f"{ms_to_kn(speed):.15g}")


def _estimator(value: Any, path: str) -> str | None:
    """A registered estimator name, or None when the entry names none."""
    if value is None:
        return None
    from finroll.estimation.registry import check_estimator_name

    try:
        return check_estimator_name(check.string(value, path))
    except ScenarioError:
        raise
    except FinrollError as exc:
        raise ScenarioError(f"{path}: {exc}") from None


def sweep_config_from_dict(
    raw: Mapping[str, Any], *, source: str = "<dict>", here: Path | None = None
) -> SweepConfig:
    """Build a :class:`SweepConfig` from a TOML-shaped mapping.

    Parameters
    ----------
    raw : mapping
        Sections ``campaign``, ``axes`` and ``controllers`` (see ``docs/sweeps.md``).
    source : str
        Shown in error messages and kept on the config.
    here : Path, optional
        Folder against which a relative ``campaign.base`` path resolves.
    """
    check.table(raw, "", _SECTIONS)
    base = _base(raw, here)
    axes = check.table(raw.get("axes", {}), "axes", _AXES)
    codes, hs, tp = _sea_axes(axes, base)
    headings = check.axis(axes, "headings_deg", lambda v, p: check.number(v, p, -360.0, 360.0))
    if headings is not None and base.sea.calm:
        raise ScenarioError("axes.headings_deg: the base scenario has no waves (sea.type = 'none')")
    for i, v in enumerate(headings or ()):
        _scenario_check(base, f"axes.headings_deg[{i}]", heading=from_deg(v))
    speeds = check.axis(axes, "speeds_kn", lambda v, p: check.number(v, p, 0.0, 60.0, open_lo=True))
    for i, v in enumerate(speeds or ()):
        _scenario_check(base, f"axes.speeds_kn[{i}]", speed=kn_to_ms(v))
    seeds = check.seed_axis(axes)
    camp = raw.get("campaign", {})
    name = camp.get("name", Path(source).stem if here else "campaign")
    timeout = camp.get("run_timeout_s")
    if timeout is not None:
        timeout = check.number(timeout, "campaign.run_timeout_s", 0.0, 1e7, open_lo=True)
    return SweepConfig(
        name=check.file_name(name, "campaign.name"),
        base=base,
        sea_states=codes,
        Hs_m=hs,
        Tp_s=tp,
        headings_deg=headings or (float(f"{to_deg(base.sea.heading):.15g}"),),
        speeds_kn=speeds or (base_speed_kn(base),),
        seeds=seeds or (base.sea.seed,),
        controllers=_controllers(axes, raw.get("controllers", {})),
        uncertainty=_uncertainty(axes.get("uncertainty", {}), base),
        run_timeout_s=timeout,
        source=source,
    )


def load_sweep_config(path: str | Path) -> SweepConfig:
    """Read a sweep config file.

    Raises
    ------
    ScenarioError
        The message starts with the file and names the key path (or the TOML syntax line).
    """
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = fh.read(MAX_CONFIG_BYTES + 1)
    except (OSError, ValueError) as exc:  # missing, a folder, no permission, a NUL in the name
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ScenarioError(f"{path}: cannot read the sweep config: {reason}") from None
    if len(data) > MAX_CONFIG_BYTES:
        raise ScenarioError(
            f"{path}: larger than {MAX_CONFIG_BYTES // 10**6} MB; a sweep config "
            "is a small TOML text file"
        )
    try:
        raw = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        msg = f"{path}: not a TOML text file (byte {exc.start} is not UTF-8)"
        raise ScenarioError(msg) from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: TOML syntax error: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{path}: TOML nested too deeply") from None
    try:
        return sweep_config_from_dict(raw, source=str(path), here=path.parent)
    except ScenarioError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
