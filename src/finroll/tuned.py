"""Controller options for a whole run: a named weight set, or a ``tuned.toml`` file.

``finroll compare --weights`` and ``finroll at-sea --weights`` take ``paper``, ``bryson`` or
the path of a ``tuned.toml`` (written by ``finroll tune``). A name sets ``weights`` on every
optimal controller of the run (those whose options have ``weights``,
:mod:`finroll.controllers.weights`); a file gives each controller its own options.

The ``tuned.toml`` format: one table ``[controllers.NAME]`` per registered controller with
that controller's options (the names ``finroll controllers NAME`` lists, values in the same
units), e.g.::

    # chosen by finroll tune on the scenario below
    [controllers.lqr]
    weights = "bryson"
    rho = 0.3

    [controllers.phase-lead]
    roll_sat_deg = 0.5

    [controllers.pid]
    gain_scale = 0.3

Other top-level tables (e.g. ``[tune]`` with the scenario and the budget) are ignored. A
controller of the file that a run does not include is ignored; one of the run that the file
does not name keeps its defaults. Unknown controller or option names and bad values are
rejected when the file is read, with the table they are in.

A scenario's ``[controller] weights`` (:class:`~finroll.scenario.sections.AccessSpec`) is the
weight set of the optimal controllers run on it unless their options set one: the resolved
scenario hands it to every controller as ``problem.default_weights``
(:func:`finroll.controllers.weights.resolve_weights`).
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from finroll.errors import FinrollError, ScenarioError

if TYPE_CHECKING:
    from finroll.controllers.options import Options

__all__ = [
    "WEIGHT_CHOICES",
    "has_weights",
    "load_tuned",
    "run_options",
]

#: The names ``--weights`` accepts besides a file.
WEIGHT_CHOICES = ("paper", "bryson")


def _options_class(controller: str | type) -> type[Options] | None:
    from finroll.controllers.registry import spec

    cls = spec(controller).load() if isinstance(controller, str) else controller
    options: type[Options] | None = getattr(cls, "Options", None)
    return options


def has_weights(controller: str | type) -> bool:
    """True for a controller whose options include ``weights`` (an optimal controller)."""
    options = _options_class(controller)
    return options is not None and "weights" in options.names()


def load_tuned(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read a ``tuned.toml``: controller name -> its options (checked, as written).

    Raises
    ------
    ScenarioError
        For a file that cannot be read or parsed, a ``controllers`` entry that is not a
        table, or a controller whose options are rejected (the message names the table).
    """
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read the tuned options ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML ({exc})") from None
    tables = raw.get("controllers")
    if not isinstance(tables, Mapping) or not tables:
        raise ScenarioError(f"{path}: expected [controllers.NAME] tables of options")
    out: dict[str, dict[str, Any]] = {}
    for name, options in tables.items():
        where = f"{path}: [controllers.{name}]"
        if not isinstance(options, Mapping):
            raise ScenarioError(f"{where}: expected a table of options")
        try:
            cls = _options_class(name)
            if cls is not None:
                cls.parse(name, options)
        except FinrollError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        out[name] = dict(options)
    return out


def run_options(weights: str | Path | None, controllers: Iterable[str]) -> dict[str, dict]:
    """Options per controller of a run from ``--weights`` (``None``: no options).

    ``"paper"`` or ``"bryson"`` set ``weights`` on each optimal controller among
    ``controllers``; anything else is a ``tuned.toml`` path (:func:`load_tuned`), of which
    the entries of ``controllers`` are kept.
    """
    names = list(controllers)
    if weights is None:
        return {}
    if str(weights) in WEIGHT_CHOICES:
        return {n: {"weights": str(weights)} for n in names if has_weights(n)}
    tuned = load_tuned(weights)
    return {n: tuned[n] for n in names if n in tuned}
