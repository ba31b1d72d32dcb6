"""Equal-effort comparison: each controller's roll reduction at the same RMS fin angle.

A comparison at each controller's own tuning ranks the tunings as much as the formulations:
a controller that spends twice the fin wins. Read off each controller's front (a
``finroll tune`` JSON, :func:`load_fronts`) at the same RMS fin angles instead, and set each
controller's best against the fin-authority bound (:mod:`finroll.simulation.authority`).
The tables go into the ``finroll compare`` and ``finroll at-sea`` reports (``--fronts FILE``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from finroll.errors import FinrollError
from finroll.studies.tuning.fronts import FRONT_METRICS, at_effort

__all__ = ["EQUAL_EFFORT_DEG", "add_equal_effort_section", "equal_effort_rows", "load_fronts"]

#: RMS fin angles [deg] at which the fronts are compared (the issue's 5 and 10 deg).
EQUAL_EFFORT_DEG = (5.0, 10.0)


def load_fronts(path: str | Path) -> dict[str, Any]:
    """Read a ``finroll tune`` JSON (``--json`` or ``OUT/tune.json``) and check its layout.

    Raises
    ------
    FinrollError
        One line naming the file and what is wrong (unreadable, not JSON, a key missing).
    """
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise FinrollError(f"--fronts {path}: cannot read it ({exc})") from None
    except json.JSONDecodeError as exc:
        raise FinrollError(f"--fronts {path}: not JSON ({exc})") from None
    where = f"--fronts {path}"
    if not isinstance(data, dict) or not {"scenario", "authority_bound_pct", "controllers"} <= set(
        data
    ):
        raise FinrollError(
            f"{where}: expected a finroll tune JSON with scenario, authority_bound_pct, controllers"
        )
    for name, entry in data["controllers"].items():
        if not isinstance(entry, dict) or not isinstance(entry.get("front"), list):
            raise FinrollError(f"{where}: controllers.{name}.front: expected a list of points")
        for i, p in enumerate(entry["front"]):
            missing = [k for k in ("params", *FRONT_METRICS) if k not in p]
            if missing:
                raise FinrollError(f"{where}: controllers.{name}.front[{i}]: missing {missing}")
            for k in FRONT_METRICS:
                if p[k] is None:
                    p[k] = math.nan
    return data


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
