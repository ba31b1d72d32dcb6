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

A table may be a variant (:mod:`finroll.variants`): its name is then the variant's label, and
two keys beside the options say what it is, ``controller`` (the registered controller, when
the label is not its name) and ``estimator`` (the estimator its runs are given)::

    [controllers."mpc-qp+kf"]
    controller = "mpc-qp"
    estimator = "kalman"
    wave_estimate = true
    weights = "bryson"
    rho = 0.0316

``finroll compare --tuned FILE`` and ``finroll at-sea --tuned FILE`` run every table of the
file as a variant labelled ``LABEL@tuned`` (:func:`tuned_variants`); ``--weights FILE`` gives
the options of each table to the run of that label.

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
weight set of the optimal controllers run on it unless their options set one: the resolved
scenario hands it to every controller as ``problem.default_weights``
(:func:`finroll.controllers.weights.resolve_weights`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from finroll.errors import FinrollError, ScenarioError

if TYPE_CHECKING:
    from finroll.controllers.options import Options
    from finroll.variants import Variant

__all__ = [
    "RESERVED_KEYS",
    "TUNED_SUFFIX",
    "WEIGHT_CHOICES",
    "has_weights",
    "load_tuned",
    "resolve_tuned",
    "run_options",
    "shipped_tuned",
    "table_options",
    "tuned_variants",
]

#: The names ``--weights`` accepts besides a file.
WEIGHT_CHOICES = ("paper", "bryson")
#: The keys of a table that are not options: what the variant is.
RESERVED_KEYS = ("controller", "estimator")
#: Appended to a table's label when ``--tuned`` runs it.
TUNED_SUFFIX = "@tuned"


def table_options(table: Mapping[str, Any]) -> dict[str, Any]:
    """The options of a ``tuned.toml`` table (its :data:`RESERVED_KEYS` left out)."""
    return {k: v for k, v in table.items() if k not in RESERVED_KEYS}


def _check_variant_keys(name: str, table: Mapping[str, Any]) -> str:
    """The controller a table is for (its ``controller`` key, else its name); the estimator
    name checked."""
    from finroll.estimation.registry import check_estimator_name

    controller = table.get("controller", name)
    if not isinstance(controller, str) or not controller:
        raise ScenarioError(f"controller = {controller!r}: expected a controller name")
    estimator = table.get("estimator")
    if estimator is not None:
        if not isinstance(estimator, str):
            raise ScenarioError(f"estimator = {estimator!r}: expected an estimator name")
        check_estimator_name(estimator)
    return controller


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
            controller = _check_variant_keys(name, options)
        except FinrollError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        use = used is None or name in used or controller in used
        try:
            _check_table(controller, table_options(options), use, allow_code, where)
        except ScenarioError:
            raise  # already names the table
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
    return {n: table_options(tuned[n]) for n in names if n in tuned}


def tuned_variants(path: str | Path) -> list[Variant]:
    """Every table of a ``tuned.toml`` as a variant labelled ``LABEL@tuned`` (checked)."""
    from finroll.variants import Variant

    out = []
    for name, table in load_tuned(path).items():
        options = tuple(sorted(table_options(table).items()))
        controller = str(table.get("controller", name))
        estimator = table.get("estimator")
        label = f"{name}{TUNED_SUFFIX}"
        out.append(Variant(controller, options, estimator, label, tuned=str(path)))
    return out


def shipped_tuned() -> list[str]:
    """The scenarios finroll ships a ``tuned.toml`` for (``finroll/scenarios/tuned/``)."""
    from importlib import resources

    folder = resources.files("finroll") / "scenarios" / "tuned"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def resolve_tuned(name_or_path: str | Path) -> Path:
    """A ``--tuned`` value: a file, or the name of a shipped scenario's tuned configuration.

    Raises
    ------
    UnknownNameError
        For a value that is neither a file nor a shipped name (the shipped names listed).
    """
    from importlib import resources

    from finroll.errors import UnknownNameError

    path = Path(name_or_path)
    if path.is_file() or str(name_or_path).endswith(".toml") or "/" in str(name_or_path):
        return path
    if str(name_or_path) not in shipped_tuned():
        raise UnknownNameError("shipped tuned configuration", str(name_or_path), shipped_tuned())
    folder = resources.files("finroll") / "scenarios" / "tuned"
    return Path(str(folder / f"{name_or_path}.toml"))
