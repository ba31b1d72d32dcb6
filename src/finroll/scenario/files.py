"""Scenario files: TOML read into a :class:`~finroll.scenario.scenario.Scenario`.

A shipped scenario is found by name (package data ``finroll/scenarios``), any other by its
path. Every OS, size, encoding and syntax error of a file is a one-line
:class:`~finroll.errors.ScenarioError` naming the file; unknown keys, wrong types and
out-of-range values name the key path, e.g. ``sea.Hs_m``. The file format, with every key,
its unit, range and default, is documented in ``docs/scenarios.md``.
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Mapping
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

from finroll.errors import ScenarioError, UnknownNameError
from finroll.scenario.resolved import ResolvedScenario
from finroll.scenario.scenario import Scenario
from finroll.scenario.schema import check_type, key_path, keyed_fields, si_value
from finroll.scenario.sections import SEA_TYPES, SECTIONS, EstimatorSpec, PlantSpec, SeaSpec

__all__ = [
    "MAX_FILE_BYTES",
    "list_scenarios",
    "load_scenario",
    "resolve_scenario",
    "scenario_from_dict",
]


def _parse(cls: type, raw: Any, section: str) -> dict[str, Any]:
    """File keys of one section -> SI field values; unknown keys and bad types rejected."""
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"{section or 'scenario'}: expected a table, got {raw!r}")
    fields = {f.metadata["key"]: f for f in keyed_fields(cls)}
    where = ""
    if cls is SeaSpec:
        sea_type = check_type("sea.type", raw.get("type", "none"), str)
        if sea_type not in SEA_TYPES:
            raise ScenarioError(
                f"sea.type = {sea_type!r} is not allowed: must be one of {SEA_TYPES}"
            )
        fields = {k: f for k, f in fields.items() if sea_type in (f.metadata["seas"] or SEA_TYPES)}
        where = f" for sea.type = {sea_type!r}"
    extra = {PlantSpec: {"overrides"}, Scenario: set(SECTIONS)}.get(cls, set())
    out: dict[str, Any] = {}
    if cls is EstimatorSpec:  # name, and the options of that estimator (checked by it)
        out["options"] = tuple((k, v) for k, v in raw.items() if k not in fields)
        extra = {k for k, _ in out["options"]}
    for key, value in raw.items():
        path = key_path(section, key)
        if key in extra:
            continue
        if key not in fields:
            known = sorted([*fields, *extra])
            close = difflib.get_close_matches(key, known, 1)
            hint = f" (did you mean {key_path(section, close[0])!r}?)" if close else ""
            raise ScenarioError(f"unknown key {path!r}{where}{hint}; known: {', '.join(known)}")
        m = fields[key].metadata
        value = check_type(path, value, m["kind"])
        out[fields[key].name] = si_value(m["unit"], value) if m["kind"] is float else value
    if cls is PlantSpec and "overrides" in raw:
        if not isinstance(raw["overrides"], Mapping):
            raise ScenarioError("plant.overrides: expected a table of ShipParams fields")
        out["overrides"] = tuple(raw["overrides"].items())
    return out


def scenario_from_dict(d: Mapping[str, Any], *, source: str = "<dict>") -> Scenario:
    """Build a :class:`Scenario` from a TOML-shaped mapping (file keys and units)."""
    kwargs = _parse(Scenario, d, "")
    for sec, cls in SECTIONS.items():
        if sec == "sensors" and sec not in d:
            continue  # no [sensors] table: perfect measurement
        kwargs[sec] = cls(**_parse(cls, d.get(sec, {}), sec))
    return Scenario(**kwargs, source=source)


#: Largest scenario file read [bytes]: every key of the schema takes a few kB at most.
MAX_FILE_BYTES = 1_000_000


def _is_file(file: Traversable | Path, shown: str) -> bool:
    try:
        return file.is_file()
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte
        raise ScenarioError(f"{shown!r}: not a usable scenario path ({exc})") from None


def _read_toml(file: Traversable | Path, source: str) -> dict[str, Any]:
    """The TOML table of a scenario file; every OS, size, encoding or syntax error one line."""
    try:
        with file.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the file ({exc.strerror or exc})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(f"{source}: larger than {MAX_FILE_BYTES} bytes; not a scenario file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{source}: not UTF-8 text (byte {exc.start}: {raw[exc.start : exc.start + 1]!r}); "
            "a scenario is a TOML file"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: TOML syntax error: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: TOML nested too deeply; not a scenario file") from None


def _shipped(name: str) -> Traversable:
    return resources.files("finroll") / "scenarios" / f"{name}.toml"


def list_scenarios() -> list[str]:
    """Names of the scenarios shipped with finroll (package data ``finroll/scenarios``)."""
    folder = resources.files("finroll") / "scenarios"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | Path | Scenario) -> Scenario:
    """Load a shipped scenario by name, or a ``.toml`` file by path (a Scenario passes).

    Raises
    ------
    UnknownNameError
        For a name that is not shipped (with "did you mean").
    ScenarioError
        For a malformed file: the message starts with the source and names the key path, or,
        for a TOML syntax error, the line.
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    s = str(name_or_path)
    if isinstance(name_or_path, Path) or s.endswith(".toml") or "/" in s or "\\" in s:
        file: Traversable | Path = Path(s)
        source, stem = s, Path(s).stem
        if not _is_file(file, s):
            what = "a folder, not a scenario file" if file.is_dir() else "no such scenario file"
            raise ScenarioError(f"{s}: {what}")
    else:
        file, source, stem = _shipped(s), f"finroll:scenarios/{s}.toml", s
        if not _is_file(file, s):
            raise UnknownNameError("scenario", s, list_scenarios())
    d = _read_toml(file, source)
    d.setdefault("name", stem)
    try:
        return scenario_from_dict(d, source=source)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None


def resolve_scenario(scenario: ResolvedScenario | Scenario | str | Path) -> ResolvedScenario:
    """A resolved scenario as it is; a scenario, or its name or path, loaded and resolved.

    Raises
    ------
    UnknownNameError, ScenarioError
        As :func:`load_scenario`.
    """
    if isinstance(scenario, ResolvedScenario):
        return scenario
    return load_scenario(scenario).resolve()
