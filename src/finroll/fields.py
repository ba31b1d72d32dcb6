"""Typed fields: the one idiom of scenario sections, controller options and estimator options.

Every field of a scenario section (:mod:`finroll.scenario.sections`), of a controller's options
(:mod:`finroll.controllers.options`) and of an estimator's options
(:mod:`finroll.estimation.options`) is a dataclass field made by one helper of this module,
which keeps what the field is in its metadata (:data:`METADATA_KEYS`):

``doc``, ``unit``, ``allowed``
    One or two sentences; the unit the value is written in (SI for options; a file unit such
    as ``"deg"`` or ``"kn"`` for a scenario key, converted to SI when the file is read); the
    allowed values in words.
``kind``, ``within``, ``choices``, ``optional``
    The type (``float``, ``int``, ``bool``, ``str``, or ``object`` for a custom check), the
    range as an :class:`~finroll.validate.Interval` in ``unit``, the allowed strings, and
    whether None is allowed.
``check``
    ``check(name, value) -> value`` through :mod:`finroll.validate` (a
    :class:`~finroll.errors.ParameterError` naming the field); what :class:`Options` runs.
``key``, ``seas``, ``emit_default``
    Only for a scenario key: the file key (``"roll0_deg"``), the sea types that may use it,
    and whether ``Scenario.to_dict`` writes it while it holds its default.

:class:`Options` is the frozen, keyword-only base of every controller's and estimator's
options: ``parse(owner, mapping)`` rejects unknown names with a "did you mean" and checks
every value; ``describe()`` lists them for ``finroll controllers NAME`` and ``finroll
estimators``. A scenario section checks its fields itself (in file units, with messages that
name the key path: :func:`finroll.scenario.schema.validate_section`) from the same metadata.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar, dataclass_transform

import numpy as np

from finroll import validate
from finroll.errors import ParameterError, UnknownNameError
from finroll.validate import ANY, Interval

__all__ = [
    "METADATA_KEYS",
    "OptionInfo",
    "Options",
    "check_names",
    "choice",
    "flag",
    "integer",
    "option",
    "options_class",
    "real",
    "text",
]

T = TypeVar("T")
Check = Callable[[str, Any], Any]
#: The metadata every field made here carries.
METADATA_KEYS = (
    "doc",
    "unit",
    "allowed",
    "check",
    "kind",
    "within",
    "choices",
    "optional",
    "key",
    "seas",
    "emit_default",
)


def option(
    default: Any,
    doc: str,
    *,
    unit: str = "",
    allowed: str = "",
    check: Check | None = None,
    kind: type = object,
    within: Interval | None = None,
    choices: tuple[str, ...] | None = None,
    optional: bool = False,
    key: str | None = None,
    seas: tuple[str, ...] | None = None,
    emit_default: bool = True,
) -> Any:
    """A dataclass field carrying its documentation, its type, its range and its check.

    Parameters
    ----------
    default : object
        The default value (an array is shared by every instance: make it read-only).
    doc : str
        What the field does, what ``None`` means where allowed.
    unit, allowed, check, kind, within, choices, optional
        See the module docstring.
    key, seas, emit_default
        A scenario key's file name, sea types and whether its default is written.
    """
    meta = {
        "doc": doc,
        "unit": unit,
        "allowed": allowed,
        "check": check,
        "kind": kind,
        "within": within,
        "choices": choices,
        "optional": optional,
        "key": key,
        "seas": seas,
        "emit_default": emit_default,
    }
    if isinstance(default, np.ndarray):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


def _optional(check: Check) -> Check:
    return lambda name, value: None if value is None else check(name, value)


def real(
    default: float | None,
    doc: str,
    *,
    unit: str = "",
    within: Interval = ANY,
    optional: bool = False,
    allowed: str = "",
    **where: Any,
) -> Any:
    """A finite number in ``within`` (or None when ``optional``).

    ``allowed`` describes a range that is checked later, against the problem (``within`` is
    then the part that can be checked alone). ``where``: ``key``, ``seas``, ``emit_default``.
    """

    def check(name: str, value: Any) -> float:
        return validate.real(name, value, within, unit)

    allowed = allowed or within.describe() or "finite"
    if optional:
        allowed, check = f"{allowed} or None", _optional(check)  # type: ignore[assignment]
    return option(
        default,
        doc,
        unit=unit,
        allowed=allowed,
        check=check,
        kind=float,
        within=within,
        optional=optional,
        **where,
    )


def integer(
    default: int | None,
    doc: str,
    *,
    unit: str = "",
    within: Interval = ANY,
    optional: bool = False,
    **where: Any,
) -> Any:
    """An integer in ``within`` (or None when ``optional``)."""

    def check(name: str, value: Any) -> int:
        return validate.integer(name, value, within, unit)

    allowed = f"integer {within.describe()}".rstrip()
    if optional:
        allowed, check = f"{allowed} or None", _optional(check)  # type: ignore[assignment]
    return option(
        default,
        doc,
        unit=unit,
        allowed=allowed,
        check=check,
        kind=int,
        within=within,
        optional=optional,
        **where,
    )


def flag(default: bool, doc: str, **where: Any) -> Any:
    """True or False."""
    return option(default, doc, allowed="True or False", check=validate.boolean, kind=bool, **where)


def choice(
    default: str | None, doc: str, choices: Iterable[str], *, optional: bool = False, **where: Any
) -> Any:
    """One of the strings ``choices`` (or None when ``optional``)."""
    known = tuple(choices)

    def check(name: str, value: Any) -> str:
        return validate.choice(name, value, known)

    allowed = validate.choice_text(known)
    if optional:
        allowed, check = f"{allowed} or None", _optional(check)  # type: ignore[assignment]
    return option(
        default,
        doc,
        allowed=allowed,
        check=check,
        kind=str,
        choices=known,
        optional=optional,
        **where,
    )


def text(default: str, doc: str, **where: Any) -> Any:
    """A string (a scenario's name or description)."""

    def check(name: str, value: Any) -> str:
        if not isinstance(value, str):
            raise ParameterError(name, value, "a string")
        return value

    return option(default, doc, allowed="a string", check=check, kind=str, **where)


def check_names(kind: str, owner: str, given: Iterable[str], allowed: Iterable[str]) -> None:
    """Reject names ``owner`` (a ``kind``: controller, estimator) does not know, with a
    "did you mean" (:class:`~finroll.errors.UnknownNameError`)."""
    allowed = list(allowed)
    for key in given:
        if key not in allowed:
            raise UnknownNameError(f"option of {kind} {owner!r}", key, allowed)


@dataclass_transform(frozen_default=True, kw_only_default=True)
def options_class(cls: type[T]) -> type[T]:
    """Make an :class:`Options` subclass a frozen, keyword-only dataclass."""
    return dataclass(frozen=True, kw_only=True, eq=False)(cls)


@dataclass(frozen=True)
class OptionInfo:
    """One option as ``finroll controllers NAME`` shows it (all fields are text)."""

    name: str
    default: str
    unit: str
    allowed: str
    doc: str


@options_class
class Options:
    """Base of every controller's and estimator's options (one without options uses it as is).

    Subclasses are decorated with :func:`options_class` and declare their fields with the
    helpers of this module; a subclass that checks several fields together extends
    ``__post_init__`` (calling this one first). ``KIND`` names the owner in messages.
    """

    KIND = "controller"

    def __post_init__(self) -> None:
        for f in fields(self):
            check = f.metadata.get("check")
            if check is not None:
                object.__setattr__(self, f.name, check(f.name, getattr(self, f.name)))

    @classmethod
    def names(cls) -> list[str]:
        """The option names, in declaration order."""
        return [f.name for f in fields(cls)]

    @classmethod
    def parse(cls: type[T], owner: str, options: Mapping[str, Any]) -> T:
        """Options from keyword arguments; unknown names raise ``UnknownNameError``."""
        check_names(cls.KIND, owner, options, cls.names())  # type: ignore[attr-defined]
        return cls(**options)

    def replace(self: T, **changes: Any) -> T:
        """A copy with ``changes`` applied (checked again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    def to_dict(self) -> dict[str, Any]:
        """Option name -> value (arrays as they are)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def describe(cls) -> list[OptionInfo]:
        """Every option with its default, unit, allowed values and doc, as text."""
        defaults = cls()
        return [
            OptionInfo(
                f.name,
                _shown(getattr(defaults, f.name)),
                f.metadata.get("unit", ""),
                f.metadata.get("allowed", ""),
                f.metadata.get("doc", ""),
            )
            for f in fields(cls)
        ]


def _shown(value: Any) -> str:
    """A default as text: ``diag(1, 0.1, 0.1)`` for a diagonal matrix, ``%g`` for floats."""
    if isinstance(value, np.ndarray):
        if value.ndim == 2 and np.array_equal(value, np.diag(np.diag(value))):
            if np.all(value == value[0, 0]):
                return f"{value[0, 0]:g} I{value.shape[0]}"
            return "diag(" + ", ".join(f"{v:g}" for v in np.diag(value)) + ")"
        return np.array2string(value, precision=4, separator=", ")
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value) if isinstance(value, str) else str(value)
