"""Registry of named controllers: lazy entry points, required modules, one-line summaries.

Modelled on Gymnasium's registry: a spec names a ``"module:Class"`` entry point that is only
imported when the controller is made, so ``finroll controllers`` can list every controller and
say which are usable on this install without importing their solvers.

Besides the built-ins, the registry holds every controller that an installed package declares
in the entry-point group :data:`ENTRY_POINT_GROUP` (``finroll.controllers``; read with
``importlib.metadata.entry_points`` when this module is imported, so in every sweep worker
too), and :func:`spec` accepts any ``"package.module:Class"`` (docs/writing-a-controller.md).

Each spec names the plant family its controller is for (:data:`PLANTS`): ``"roll"``, the 1-DOF
fin-roll plant of :mod:`finroll.plant` (every controller so far), or ``"ship4"``, the 4-DOF
container ship of :mod:`finroll.plant.son_nomoto` (the rudder-roll and heading controllers of
:mod:`finroll.controllers.ship4`). :func:`make_controller` refuses a controller on a problem
of another family in one line, and :func:`names_for` lists one family's controllers (what the
conformance check and the behaviour lock run on that family's problems).
"""

from __future__ import annotations

import ast
import importlib
import importlib.machinery
import importlib.metadata
import importlib.util
import inspect
import os
import textwrap
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from finroll.controllers.base import Controller, ControlProblem
from finroll.controllers.catalog import ROLL_CONTROLLERS, SHIP_CONTROLLERS
from finroll.controllers.plugin_options import check_option_names, constructor_options
from finroll.controllers.robust_specs import ROBUST_SPECS
from finroll.errors import FinrollError, UnknownNameError

__all__ = [
    "ENTRY_POINT_GROUP",
    "REGISTRY",
    "ControllerSpec",
    "available",
    "check_run_options",
    "describe",
    "load_class",
    "load_plugins",
    "loadable",
    "make_controller",
    "names_for",
    "register",
    "spec",
    "static_docstring",
]

#: The entry-point group in which installed packages declare their controllers.
ENTRY_POINT_GROUP = "finroll.controllers"
#: The plant families a controller can be for: the 1-DOF fin-roll plant, the 4-DOF ship.
PLANTS = ("roll", "ship4")
#: ``exported:DIR`` names the C library that ``finroll export`` wrote into DIR.
_EXPORTED = "exported:"


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Attributes
    ----------
    name : str
        Registry name, e.g. ``"rmpc-lmi"``.
    entry_point : str
        ``"module:Class"``; the class is constructed as ``Class(problem, **options)``.
    summary : str
        One line for ``finroll controllers``.
    requires : tuple of str
        Importable modules the controller needs.
    plugin : str
        The installed distribution that declared it (``""`` for a built-in).
    plant : {"roll", "ship4"}
        The plant family it controls (:data:`PLANTS`); a plugin's is ``"roll"``.
    """

    name: str
    entry_point: str
    summary: str
    requires: tuple[str, ...] = ()
    plugin: str = ""
    plant: str = "roll"

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ValueError(f"plant = {self.plant!r}: must be one of {', '.join(PLANTS)}")

    def missing(self) -> list[str]:
        """Required modules that are not importable here."""
        return [m for m in self.requires if importlib.util.find_spec(m) is None]

    def load(self) -> type:
        """Import and return the controller class.

        Raises
        ------
        FinrollError
            In one line, whatever importing it raised: an exception, or a ``SystemExit``
            of a plugin that calls ``sys.exit`` when imported (it would end finroll).
        """
        module, _, attr = self.entry_point.partition(":")
        try:
            return getattr(importlib.import_module(module), attr)
        except (Exception, SystemExit) as exc:  # importing runs the module's code
            source = f" of the installed package {self.plugin}" if self.plugin else ""
            raise FinrollError(
                f"controller {self.name!r}{source} ({self.entry_point}) cannot be imported: "
                f"{type(exc).__name__}: {exc}"
            ) from None

    def headline(self) -> str:
        """The summary; for a plugin without one, its class's first docstring line.

        The plugin's docstring is read from its source, never imported: a plugin that exits
        or crashes the interpreter when imported cannot take the listing down.
        """
        if self.summary:
            return self.summary
        doc = static_docstring(self.entry_point)
        return (doc.splitlines() or [""])[0] if doc else f"(no docstring: {self.entry_point})"


#: Largest plugin source file read for its docstring [bytes].
_MAX_SOURCE_BYTES = 2_000_000


def static_docstring(entry_point: str) -> str | None:
    """The docstring of the class ``"package.module:Class"`` read from its source file.

    The module is found as the import system would find it (``importlib.machinery.PathFinder``,
    package by package) but nothing is executed: no package ``__init__``, no module body. None when
    the source cannot be found or parsed, or has no such class.
    """
    module, _, attr = entry_point.partition(":")
    locations: list[str] | None = None
    found = None
    parts = module.split(".")
    try:
        for i in range(len(parts)):
            name = ".".join(parts[: i + 1])
            found = importlib.machinery.PathFinder.find_spec(name, locations)
            if found is None:
                return None
            locations = list(found.submodule_search_locations or [])
        origin = found.origin if found is not None else None
        if not origin or not origin.endswith(".py") or os.path.getsize(origin) > _MAX_SOURCE_BYTES:
            return None
        with open(origin, "rb") as fh:
            tree = ast.parse(fh.read())
    except (Exception, RecursionError):  # an unreadable or unparsable file: no docstring
        return None
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == attr:
            return ast.get_docstring(node)
    return None


def load_class(entry_point: str) -> type:
    """The controller class an entry point ``"package.module:Class"`` names.

    Raises
    ------
    FinrollError
        The text is not ``module:Class``, the module does not import, has no such attribute,
        or the attribute is not a class with callable ``reset`` and ``step`` (nothing of it
        is called to find out).
    """
    module, _, attr = entry_point.partition(":")
    if not (all(p.isidentifier() for p in module.split(".")) and attr.isidentifier()):
        raise FinrollError(f"controller {entry_point!r}: expected 'package.module:Class'")
    try:
        obj = getattr(importlib.import_module(module), attr)
    except (Exception, SystemExit) as exc:  # importing runs the module's code
        raise FinrollError(
            f"{entry_point!r}: cannot import it: {type(exc).__name__}: {exc}"
        ) from None
    methods = [inspect.getattr_static(obj, m, None) for m in ("reset", "step")]
    if not (inspect.isclass(obj) and all(callable(m) for m in methods)):
        raise FinrollError(
            f"{entry_point!r} is {type(obj).__name__} {obj!r:.60}, not a controller class (a "
            "class with reset(x0, t0) and step(x, t), the protocol finroll.controllers.base."
            "Controller)"
        )
    return obj


REGISTRY: dict[str, ControllerSpec] = {}


def register(spec: ControllerSpec) -> ControllerSpec:
    """Add a spec to the registry (a name registered twice is an error)."""
    if spec.name in REGISTRY:
        raise ValueError(f"controller {spec.name!r} is already registered")
    REGISTRY[spec.name] = spec
    return spec


def spec(name: str) -> ControllerSpec:
    """The spec of a registered name or of a ``"package.module:Class"``.

    Raises
    ------
    UnknownNameError
        An unregistered name, with suggestions.
    FinrollError
        A ``module:Class`` that does not name an importable controller class.
    """
    if name.startswith(_EXPORTED):  # exported:DIR, a folder written by finroll export
        return ControllerSpec(name, "finroll.controllers.exported:ExportedController", "")
    if ":" in name:
        load_class(name)  # a bad entry point fails now, in one line
        return ControllerSpec(name, name, "")
    try:
        return REGISTRY[name]
    except KeyError:
        raise UnknownNameError("controller", name, REGISTRY) from None


def loadable(name: str) -> ControllerSpec:
    """:func:`spec`, and its class imported where its required modules are installed.

    What a command calls for each controller it was given before it simulates anything: a
    plugin that raises or exits when imported is then a one-line usage error.

    Raises
    ------
    UnknownNameError, FinrollError
        As :func:`spec`, and :meth:`ControllerSpec.load`.
    """
    found = spec(name)
    if not found.missing():
        found.load()
    return found


def load_plugins() -> list[str]:
    """Register the controllers of the entry-point group :data:`ENTRY_POINT_GROUP`.

    Nothing is imported: a plugin's class is loaded when it is made or described. A name
    already registered (a built-in, or a plugin seen before) is skipped with a warning, so
    one broken package cannot shadow a built-in. Returns the names added.
    """
    added = []
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = ep.dist.name if ep.dist is not None else "?"
        target = f"{ep.module}:{ep.attr}"
        known = REGISTRY.get(ep.name)
        if known is not None:
            if known.entry_point != target:
                warnings.warn(
                    f"controller {ep.name!r} of {dist} ({target}) is skipped: the name is "
                    f"taken by {known.entry_point}",
                    stacklevel=2,
                )
            continue
        register(ControllerSpec(ep.name, target, "", plugin=dist))
        added.append(ep.name)
    return added


def available(plant: str | None = None) -> dict[str, bool]:
    """Every registered name (of plant family ``plant``, or all) and whether its required
    modules are importable."""
    return {name: not s.missing() for name, s in REGISTRY.items() if plant in (None, s.plant)}


def names_for(plant: str) -> list[str]:
    """The registered controllers of plant family ``plant`` (:data:`PLANTS`), in order."""
    if plant not in PLANTS:
        raise UnknownNameError("plant family", plant, PLANTS)
    return [name for name, s in REGISTRY.items() if s.plant == plant]


def check_plant(name: str, plant: str, problem_plant: str) -> None:
    """Refuse controller ``name`` of family ``plant`` on a problem of ``problem_plant``.

    Raises
    ------
    FinrollError
        One line naming both families and the controllers of the problem's.
    """
    if plant != problem_plant:
        what = {"roll": "the 1-DOF fin-roll plant", "ship4": "the 4-DOF container ship"}
        raise FinrollError(
            f"controller {name!r} is for {what[plant]} (plant family {plant!r}) but the "
            f"scenario's plant is {what[problem_plant]}: use one of "
            f"{', '.join(names_for(problem_plant))}"
        )


def make_controller(
    name_or_class: str | type, problem: ControlProblem, **options: Any
) -> Controller:
    """Build a controller by registry name or from a class.

    Parameters
    ----------
    name_or_class : str or type
        A registered name (see ``finroll controllers``), a ``"package.module:Class"``, an
        ``"exported:DIR"`` (a folder written and built by ``finroll export``), or a class
        taking ``(problem, **options)``.
    problem : ControlProblem
        What the controller may know.
    **options
        Controller options; each controller rejects unknown ones.
    """
    if isinstance(name_or_class, str):  # a registry name or "package.module:Class"
        s = spec(name_or_class)
        missing = s.missing()
        if missing:
            raise ImportError(
                f"controller {s.name!r} needs {', '.join(missing)}; install them to use it"
            )
        cls = s.load()
        name = s.name
        if name_or_class.startswith(_EXPORTED):
            return cls(problem, folder=name_or_class[len(_EXPORTED) :], **options)
    else:
        cls, name = name_or_class, getattr(name_or_class, "name", name_or_class.__name__)
    plant = getattr(cls, "plant", "roll")  # a class says its family; the 1-DOF one if silent
    check_plant(str(name), plant if plant in PLANTS else "roll", getattr(problem, "plant", "roll"))
    return cls(problem, **options)


def describe(name: str, width: int = 79) -> str:
    """The page ``finroll controllers NAME`` prints: summary, class, needs and options.

    Each option is a line ``name = default [unit]`` followed by its doc and allowed values,
    wrapped to ``width`` columns (79: an 80-column terminal).
    """
    s = spec(name)
    missing = s.missing()
    needs = ", ".join(s.requires) or "nothing beyond finroll"
    lines = textwrap.wrap(f"{s.name}: {s.headline()}", width, subsequent_indent="  ")
    lines += [f"  class {s.entry_point}", f"  needs {needs}", f"  plant family {s.plant}"]
    if s.plugin:
        lines.append(f"  from the installed package {s.plugin}")
    if missing:
        lines.append(f"  not usable here: install {', '.join(missing)} to see its options")
        return "\n".join(lines)
    infos, takes_more = constructor_options(s.load())  # Options class, else the signature
    lines.append("options:" if infos else "options: none" if not takes_more else "options:")
    indent = " " * 6
    for info in infos:
        unit = f"  [{info.unit}]" if info.unit else ""
        lines.append(f"  {info.name} = {info.default}{unit}")
        text = f"{info.doc} Allowed: {info.allowed}." if info.allowed else info.doc
        lines += textwrap.wrap(text, width, initial_indent=indent, subsequent_indent=indent)
    if takes_more:
        lines.append("  ... and any other keyword (**options): not checked before a run")
    return "\n".join(lines)


def check_run_options(options: Mapping[str, Mapping[str, Any]], classes: Mapping[str, Any]) -> None:
    """Refuse misspelt options before anything runs
    (:func:`~finroll.controllers.plugin_options.check_option_names`): ``options`` by run
    label, ``classes`` each run's registry name, ``module:Class`` or class by label. A
    controller whose required modules are missing is left to its build (which says so)."""
    for label, given in options.items():
        if not given or label not in classes:
            continue
        target = classes[label]
        if isinstance(target, str):
            found = spec(target)
            if found.missing():
                continue
            target = found.load()
        check_option_names(label, target, given)


_BUILTIN = tuple(
    ControllerSpec(name, target, summary, needs, plant=plant)
    for plant, entries in (("roll", ROLL_CONTROLLERS), ("ship4", SHIP_CONTROLLERS))
    for name, target, summary, needs in entries
)
for _spec in (*_BUILTIN, *(ControllerSpec(*fields) for fields in ROBUST_SPECS)):
    register(_spec)
load_plugins()
