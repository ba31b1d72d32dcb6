"""Equal-effort comparison: each controller's roll reduction at the same RMS fin angle.

A comparison at each controller's own tuning ranks the tunings as much as the formulations:
a controller that spends twice the fin wins. Read off each controller's front (a
``finroll tune`` JSON, :func:`load_fronts`) at the same RMS fin angles instead, and set each
controller's best against the fin-authority bound (:mod:`finroll.simulation.authority`).
The tables go into the ``finroll compare`` and ``finroll at-sea`` reports (``--fronts FILE``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from finroll.errors import FinrollError
from finroll.studies.tuning.fronts import FRONT_METRICS, at_effort

__all__ = [
    "EQUAL_EFFORT_DEG",
    "METRIC_RANGES",
    "add_equal_effort_section",
    "check_fronts",
    "equal_effort_rows",
    "load_fronts",
]

#: RMS fin angles [deg] at which the fronts are compared (the issue's 5 and 10 deg).
EQUAL_EFFORT_DEG = (5.0, 10.0)


#: Allowed range of each front metric (a finroll tune JSON never holds another value).
METRIC_RANGES = {
    "roll_reduction_pct": (-math.inf, 100.0),  # 100 %: no roll left; below 0: worse than passive
    "rms_fin_deg": (0.0, math.inf),
    "rms_fin_rate_deg_s": (0.0, math.inf),
    "time_at_angle_limit_pct": (0.0, 100.0),
    "stall_fraction": (0.0, 1.0),
}
#: Metrics a front point must have as numbers (the front is read off with them).
_REQUIRED = ("roll_reduction_pct", "rms_fin_deg")


def _number(value: Any, where: str, key: str, required: bool) -> float:
    """A metric as a float (NaN for null where allowed), in its range, else a one-line error."""
    if value is None and not required:
        return math.nan
    lo, hi = METRIC_RANGES[key]
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (lo <= value <= hi and math.isfinite(value))
    ):
        need = "a number" + ("" if required else " or null")
        span = f" in [{lo:g}, {hi:g}]" if math.isfinite(lo) or math.isfinite(hi) else ""
        raise FinrollError(f"{where}.{key} = {value!r:.40}: expected {need}{span}")
    return float(value)


def _point(p: Any, where: str, strict: bool) -> dict[str, Any]:
    """A front point (``strict``: its roll reduction and RMS fin are numbers) or a best one."""
    if not isinstance(p, dict):
        raise FinrollError(f"{where}: expected an object of params and metrics, got {p!r:.40}")
    missing = [k for k in ("params", *FRONT_METRICS) if k not in p]
    if missing:
        raise FinrollError(f"{where}: missing {missing}")
    if not isinstance(p["params"], dict):
        raise FinrollError(f"{where}.params: expected an object (knob name -> value)")
    out = dict(p)
    for k in FRONT_METRICS:
        out[k] = _number(p[k], where, k, strict and k in _REQUIRED)
    return out


def check_fronts(data: Any, where: str) -> dict[str, Any]:
    """The layout of a ``finroll tune`` JSON, checked whole; metrics null become NaN.

    Raises
    ------
    FinrollError
        One line naming the first entry that is not what ``finroll tune`` writes: the top
        level (``scenario`` a string, ``authority_bound_pct`` a positive number or null,
        ``controllers`` an object), a controller entry (``front`` a list of points sorted by
        ``rms_fin_deg``, ``best`` and ``at_budget`` a point or null), a point (``params`` an
        object, each metric a number in its range; a front point's roll reduction and RMS
        fin angle not null).
    """
    keys = ("scenario", "authority_bound_pct", "controllers")
    if not isinstance(data, dict) or not set(keys) <= set(data):
        raise FinrollError(f"{where}: expected a finroll tune JSON with {', '.join(keys)}")
    if not isinstance(data["scenario"], str):
        raise FinrollError(f"{where}: scenario = {data['scenario']!r:.40}: expected a name")
    if data.get("plant") == "ship4":
        raise FinrollError(
            f"{where}: a container-ship tune (fronts against RMS rudder or fin, with heading "
            "error); the equal-effort table reads 1-DOF fronts at equal RMS fin: read the "
            "ship's in its tune report, or compare them with finroll rrd-study"
        )
    bound = data["authority_bound_pct"]
    if bound is not None and (
        isinstance(bound, bool) or not isinstance(bound, int | float) or not 0 < bound <= 100
    ):
        raise FinrollError(
            f"{where}: authority_bound_pct = {bound!r:.40}: expected a number in (0, 100] or null"
        )
    if not isinstance(data["controllers"], dict) or not data["controllers"]:
        raise FinrollError(f"{where}: controllers: expected an object, controller -> its front")
    controllers = {}
    for name, entry in data["controllers"].items():
        at = f"{where}: controllers.{name}"
        if not isinstance(entry, dict) or not isinstance(entry.get("front"), list):
            raise FinrollError(f"{at}.front: expected a list of points")
        front = [_point(p, f"{at}.front[{i}]", True) for i, p in enumerate(entry["front"])]
        fins = [p["rms_fin_deg"] for p in front]
        if fins != sorted(fins):
            raise FinrollError(f"{at}.front: points not sorted by rms_fin_deg (as tune writes)")
        checked = {**entry, "front": front}
        for key in ("best", "at_budget"):
            if entry.get(key) is not None:
                checked[key] = _point(entry[key], f"{at}.{key}", False)
        controllers[name] = checked
    return {**data, "controllers": controllers}


def load_fronts(path: str | Path) -> dict[str, Any]:
    """Read a ``finroll tune`` JSON (``--json`` or ``OUT/tune.json``) and check it whole.

    The file is read as data (:mod:`finroll.inputs`: a regular file of at most 10 MB,
    UTF-8, strict JSON) and its layout checked by :func:`check_fronts`.

    Raises
    ------
    FinrollError
        One line naming the file and what is wrong (unreadable, not JSON, an entry).
    """
    from finroll.inputs import load_json_input, shown_path

    return check_fronts(load_json_input(path, "--fronts"), f"--fronts {shown_path(path)}")


def equal_effort_rows(
    data: dict[str, Any], efforts_deg: tuple[float, ...] = EQUAL_EFFORT_DEG
) -> list[list[Any]]:
    """Per controller: roll reduction [%] at each RMS fin angle, its best, its share.

    Returns
    -------
    list of rows
        ``[name, rr at efforts_deg[0], ..., best rr, its RMS fin, its share of the bound]``;
        None where the front does not reach that effort, or without a bound.
    """
    bound = data.get("authority_bound_pct")
    rows = []
    for name, entry in data["controllers"].items():
        front = entry["front"]
        best = entry.get("best") or {}
        rr = best.get("roll_reduction_pct")
        share = 100.0 * rr / bound if bound and rr is not None else None
        rows.append(
            [
                name,
                *(at_effort(front, e) for e in efforts_deg),
                rr,
                best.get("rms_fin_deg"),
                share,
            ]
        )
    return rows


def add_equal_effort_section(
    doc: Any, data: dict[str, Any], source: str, ran: Iterable[str] | None = None
) -> None:
    """Add the heading, the table and what it means to a report
    :class:`~finroll.report.document.Document`.

    ``ran``: the labels of the runs the report itself made; each row says whether its
    controller is one of them or only read from the fronts file.
    """
    from finroll.report.paired import add_paired_section

    bound = data.get("authority_bound_pct")
    here = set(ran or ())
    doc.heading("Equal fin effort")
    doc.paragraph(
        f"Every row of this table is read from the fronts file {source} (finroll tune on "
        f"{data['scenario']}, held-out seeds), not from the runs above: each controller's "
        "roll reduction read off its front at the same RMS fin angle, by linear "
        "interpolation between front points; a dash where the front does not reach that "
        "effort. The last column says whether this report also ran that controller. "
        + (
            f"Share: its best against the fin-authority bound {bound:.3g} %."
            if bound
            else "No share: the fin-authority bound is defined for a regular wave only."
        )
    )
    rows = equal_effort_rows(data)
    for row in rows:
        row.append(f"fronts file {source}" + ("; also run here" if row[0] in here else ""))
    doc.table(
        [
            "controller",
            *(f"roll reduction at {e:g} deg RMS fin [%]" for e in EQUAL_EFFORT_DEG),
            "best roll reduction [%]",
            "at RMS fin [deg]",
            "share of the bound [%]",
            "row from",
        ],
        rows,
    )
    add_paired_section(doc, data, EQUAL_EFFORT_DEG)
