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

A tuned.toml is data, never code: its tables name registered controllers (the built-ins and
the installed plugins, ``finroll controllers``). Reading it imports nothing but finroll's own
controllers (to check their options) and the plugins the run uses. A table
``[controllers."package.module:Class"]`` would import that module, which runs its code: it is
refused unless the caller opts in (``allow_code=True``, ``--allow-code`` on the command
line), and even then only the tables of controllers the run uses are imported.

A scenario's ``[controller] weights`` (:class:`~finroll.scenario.sections.AccessSpec`) is the
weight set of the optimal controllers run on it unless their options set one
(:func:`with_scenario_weights`).
"""

from __future__ import annotations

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
    "with_scenario_weights",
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


def _check_table(
    name: str, options: Mapping[str, Any], used: bool, allow_code: bool, where: str
) -> None:
    """Check one table's controller name, and its options where that imports no one's code."""
    from finroll.controllers.registry import REGISTRY

    if ":" in name and not allow_code:
        raise ScenarioError(
            f"{where}: a 'module:Class' table imports that module, which runs its code; a "
            "tuned.toml is data: name a registered controller (finroll controllers), or pass "
            "--allow-code (allow_code=True) to import the tables of the controllers run"
        )
    registered = REGISTRY.get(name)
    if ":" not in name and registered is None:
        from finroll.controllers.registry import spec

        spec(name)  # the unknown-name error, with suggestions; imports nothing
    if not used and (registered is None or registered.plugin):
        return  # a plugin or module the run does not use is never imported
    if registered is not None and registered.missing():
        return  # cannot be built here; a run using it says so
    cls = _options_class(name)
    if cls is not None:
        cls.parse(name, options)


def load_tuned(
    path: str | Path,
    controllers: Iterable[str] | None = None,
    *,
    allow_code: bool = False,
) -> dict[str, dict[str, Any]]:
    """Read a ``tuned.toml``: controller name -> its options (checked, as written).

    Parameters
    ----------
    path : str or path
    controllers : iterable of str, optional
        The controllers of the run (None: every table is used). The options of finroll's
        own controllers are checked in every table; those of a plugin or ``module:Class``
        only when the run uses it (checking imports it).
    allow_code : bool
        Accept ``[controllers."package.module:Class"]`` tables (they import that module).

    Raises
    ------
    ScenarioError
        For a file that cannot be read or parsed (a FIFO, a device, too large, not UTF-8,
        not TOML), a ``controllers`` entry that is not a table, an unknown controller, a
        ``module:Class`` table without ``allow_code``, or options that are rejected (the
        message names the table).
    """
    from finroll.inputs import load_toml_input, shown_path

    try:
        raw = load_toml_input(path, "--weights")
    except FinrollError as exc:
        raise ScenarioError(f"cannot read the tuned options: {exc}") from None
    used = None if controllers is None else set(controllers)
    tables = raw.get("controllers")
    if not isinstance(tables, Mapping) or not tables:
        raise ScenarioError(f"{shown_path(path)}: expected [controllers.NAME] tables of options")
    out: dict[str, dict[str, Any]] = {}
    for name, options in tables.items():
        where = f"{shown_path(path)}: [controllers.{name}]"
        if not isinstance(options, Mapping):
            raise ScenarioError(f"{where}: expected a table of options")
        try:
            _check_table(name, options, used is None or name in used, allow_code, where)
        except ScenarioError:
            raise
        except FinrollError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        out[name] = dict(options)
    return out


def run_options(
    weights: str | Path | None, controllers: Iterable[str], *, allow_code: bool = False
) -> dict[str, dict]:
    """Options per controller of a run from ``--weights`` (``None``: no options).

    ``"paper"`` or ``"bryson"`` set ``weights`` on each optimal controller among
    ``controllers``; anything else is a ``tuned.toml`` path (:func:`load_tuned`, with
    ``allow_code``), of which the entries of ``controllers`` are kept.
    """
    names = list(controllers)
    if weights is None:
        return {}
    if str(weights) in WEIGHT_CHOICES:
        return {n: {"weights": str(weights)} for n in names if has_weights(n)}
    tuned = load_tuned(weights, names, allow_code=allow_code)
    return {n: tuned[n] for n in names if n in tuned}


def with_scenario_weights(
    controller: str | type, options: Mapping[str, Any], weights: str | None
) -> dict[str, Any]:
    """``options`` with the scenario's weight set added where they do not set one."""
    options = dict(options)
    if weights is not None and "weights" not in options and has_weights(controller):
        options["weights"] = weights
    return options
