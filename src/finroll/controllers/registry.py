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

import importlib
import importlib.metadata
import importlib.util
import inspect
import textwrap
import warnings
from dataclasses import dataclass
from typing import Any

from finroll.controllers.base import Controller, ControlProblem
from finroll.errors import FinrollError, UnknownNameError

__all__ = [
    "ENTRY_POINT_GROUP",
    "REGISTRY",
    "ControllerSpec",
    "available",
    "describe",
    "load_class",
    "load_plugins",
    "make_controller",
    "names_for",
    "register",
    "spec",
]

#: The entry-point group in which installed packages declare their controllers.
ENTRY_POINT_GROUP = "finroll.controllers"
#: The plant families a controller can be for: the 1-DOF fin-roll plant, the 4-DOF ship.
PLANTS = ("roll", "ship4")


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
        """Import and return the controller class (what importing raises is passed on)."""
        module, _, attr = self.entry_point.partition(":")
        return getattr(importlib.import_module(module), attr)

    def headline(self) -> str:
        """The summary; for a plugin without one, its class's first docstring line."""
        if self.summary:
            return self.summary
        try:
            doc = inspect.getdoc(self.load()) or ""
        except Exception as exc:  # a plugin that does not import: say so, list the others
            return f"not usable: {type(exc).__name__}: {exc}"
        return (doc.splitlines() or [self.entry_point])[0]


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
    if ":" in name:
        load_class(name)  # a bad entry point fails now, in one line
        return ControllerSpec(name, name, "")
    try:
        return REGISTRY[name]
    except KeyError:
        raise UnknownNameError("controller", name, REGISTRY) from None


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
        A registered name (see ``finroll controllers``), a ``"package.module:Class"``, or a
        class taking ``(problem, **options)``.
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
    options = getattr(s.load(), "Options", None)
    infos = options.describe() if options is not None else []
    lines.append("options:" if infos else "options: none")
    indent = " " * 6
    for info in infos:
        unit = f"  [{info.unit}]" if info.unit else ""
        lines.append(f"  {info.name} = {info.default}{unit}")
        text = f"{info.doc} Allowed: {info.allowed}." if info.allowed else info.doc
        lines += textwrap.wrap(text, width, initial_indent=indent, subsequent_indent=indent)
    return "\n".join(lines)


_BUILTIN = (
    ControllerSpec("passive", "finroll.controllers.baselines.passive:Passive", "fins held at zero"),
    ControllerSpec(
        "pid",
        "finroll.controllers.baselines.pid:PID",
        "roll angle and rate feedback with anti-windup integral, saturated",
    ),
    ControllerSpec(
        "phase-lead",
        "finroll.controllers.baselines.phase_lead:PhaseLead",
        "full fin against the roll rate advanced by a lead angle, smooth-switched",
    ),
    ControllerSpec(
        "lqr",
        "finroll.controllers.baselines.lqr:LQR",
        "discrete LQR on the linearised model (Bryson's or the paper's Q, R), saturated",
        ("control",),
    ),
    ControllerSpec(
        "rmpc-lmi",
        "finroll.controllers.lmi.online:RobustMPC",
        "the paper's LMI robust MPC (Theorem 1), solved every step (cvxpy + Clarabel)",
        ("cvxpy", "clarabel"),
    ),
    ControllerSpec(
        "rmpc-offline",
        "finroll.controllers.lmi.offline:ScheduledRobustMPC",
        "Wan & Kothare scheduled robust MPC: nested ellipsoids and gains computed offline",
        ("cvxpy", "clarabel"),
    ),
    ControllerSpec(
        "mpc-qp",
        "finroll.controllers.mpc.linear:LinearMPC",
        "linear MPC on the discrete linearisation, one QP per step (OSQP)",
        ("osqp",),
    ),
    ControllerSpec(
        "nmpc-ipopt",
        "finroll.controllers.mpc.nmpc:NonlinearMPC",
        "nonlinear MPC, multiple shooting on the CasADi model (IPOPT)",
        ("casadi",),
    ),
    ControllerSpec(
        "nmpc-rti",
        "finroll.controllers.mpc.nmpc_rti:RealTimeIterationMPC",
        "nonlinear MPC by real-time iteration: one SQP step per sample (OSQP)",
        ("casadi", "osqp"),
    ),
)
_SHIP4 = "finroll.controllers.ship4"
_BUILTIN_SHIP = (
    ControllerSpec(
        "heading-pid",
        f"{_SHIP4}.autopilot:HeadingPID",
        "heading autopilot alone (PID on the Nomoto model), fins held: the ship's reference",
        plant="ship4",
    ),
    ControllerSpec(
        "heading-lq",
        f"{_SHIP4}.lq:HeadingLQ",
        "LQ heading keeping on the lateral model, no roll feedback",
        plant="ship4",
    ),
    ControllerSpec(
        "rrd-lq",
        f"{_SHIP4}.lq:RRDLQ",
        "LQ rudder-roll damping with the heading and roll bands separated by filters",
        plant="ship4",
    ),
    ControllerSpec(
        "fins-lq",
        f"{_SHIP4}.fins:FinsLQ",
        "LQ fins against the roll, the heading autopilot on the rudder",
        plant="ship4",
    ),
    ControllerSpec(
        "rrd-mpc",
        f"{_SHIP4}.mpc:RRDMPC",
        "linear MPC of heading and roll with the rudder, its rate limit a constraint (OSQP)",
        ("osqp",),
        plant="ship4",
    ),
    ControllerSpec(
        "rrd-fins-mpc",
        f"{_SHIP4}.mpc:RRDFinsMPC",
        "linear MPC of heading and roll with rudder and fins in one QP (OSQP)",
        ("osqp",),
        plant="ship4",
    ),
    ControllerSpec(
        "rrd-nmpc",
        f"{_SHIP4}.nmpc:RRDNonlinearMPC",
        "nonlinear MPC of heading and roll with the rudder on the 4-DOF model (IPOPT)",
        ("casadi",),
        plant="ship4",
    ),
)
for _spec in (*_BUILTIN, *_BUILTIN_SHIP):
    register(_spec)
load_plugins()
