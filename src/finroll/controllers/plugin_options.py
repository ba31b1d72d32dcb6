"""The options of any controller class: its ``Options`` class, or else its constructor.

A built-in controller declares its options as an :class:`~finroll.controllers.options.Options`
class; a plugin may simply take keyword arguments (``__init__(self, problem, gain=1.0)``).
:func:`constructor_options` lists either for ``finroll controllers NAME``, and
:func:`check_option_names` refuses a misspelt option of either before anything runs (an
:class:`~finroll.errors.UnknownNameError` with a "did you mean": exit 2 on the command
line), where the plugin itself would have raised a ``TypeError`` only when it was built.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any

from finroll.controllers.options import OptionInfo
from finroll.errors import UnknownNameError

__all__ = ["check_option_names", "constructor_options", "option_names"]


def _parameters(cls: type) -> list[inspect.Parameter] | None:
    """The constructor's parameters after ``problem``; None when it cannot be inspected."""
    try:
        params = list(inspect.signature(cls).parameters.values())
    except (TypeError, ValueError):  # a builtin or C extension without a signature
        return None
    return params[1:]  # the first is the ControlProblem


def option_names(cls: type) -> list[str] | None:
    """The option names ``cls`` accepts; None when it takes any (``**options``, no
    ``Options`` class) or its constructor cannot be inspected."""
    options = getattr(cls, "Options", None)
    if options is not None and hasattr(options, "names"):
        return list(options.names())
    params = _parameters(cls)
    if params is None or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    keyword = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return [p.name for p in params if p.kind in keyword]


def constructor_options(cls: type) -> tuple[list[OptionInfo], bool]:
    """``(options, open)``: what ``finroll controllers NAME`` lists, and whether the class also
    takes options it does not name (``**options``).

    From its ``Options`` class when it has one (:meth:`~finroll.fields.Options.describe`), else from
    its constructor's signature: each keyword parameter with its default (``required`` when it has
    none) and its annotation as the allowed values.
    """
    options = getattr(cls, "Options", None)
    if options is not None and hasattr(options, "describe"):
        return list(options.describe()), False
    params = _parameters(cls) or []
    infos = []
    for p in params:
        if p.kind in (inspect.Parameter.VAR_KEYWORD, inspect.Parameter.VAR_POSITIONAL):
            continue
        default = "required" if p.default is inspect.Parameter.empty else repr(p.default)
        annotation = "" if p.annotation is inspect.Parameter.empty else _annotation(p.annotation)
        infos.append(OptionInfo(p.name, default, "", annotation, "(from the constructor)"))
    takes_more = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params)
    return infos, takes_more


def _annotation(annotation: Any) -> str:
    return annotation if isinstance(annotation, str) else getattr(annotation, "__name__", "")


def check_option_names(label: str, cls: type, options: Mapping[str, Any]) -> None:
    """Refuse option names that ``cls`` does not take.

    Raises
    ------
    UnknownNameError
        Naming the option, the controller and the known names (with a "did you mean").
    """
    known = option_names(cls)
    if known is None:
        return
    for key in options:
        if key not in known:
            raise UnknownNameError(f"option of controller {label!r}", key, known)
