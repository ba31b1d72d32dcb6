"""Variants checked and turned into runs: names and values before anything runs, labels.

:func:`check_variant` checks an entry of :mod:`finroll.variants` against the controller
registry, the controller's options class and the estimator registry; :func:`run_entries`
turns the controllers of a comparison (names, classes or variants) into what each run is
built from.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from finroll.errors import FinrollError
from finroll.variants import Variant, VariantError, check_unique, format_variant, parse_variant

__all__ = ["as_variants", "check_variant", "check_variants", "controller_label", "run_entries"]


# Checking ------------------------------------------------------------------------------------
def _options_class(controller: str) -> Any:
    from finroll.controllers.registry import spec

    s = spec(controller)
    if s.missing():
        return None  # cannot be built here; its run says so
    return getattr(s.load(), "Options", None)


def check_variant(variant: Variant, where: str = "--controllers") -> Variant:
    """``variant`` if its controller, estimator and every option value are valid.

    The controller must be registered (or a loadable ``module:Class``), the estimator
    registered, and the options accepted by the controller's options class (a controller
    without one, a plugin of the protocol only, checks them when it is built).

    Raises
    ------
    VariantError
        One line: the entry, and the name or value that is wrong with its allowed values.
    """
    from finroll.estimation.registry import check_estimator_name

    here = f"{where} {format_variant(variant)!r}"
    try:
        cls = _options_class(variant.controller)
        if variant.estimator is not None:
            check_estimator_name(variant.estimator)
        if cls is not None:
            cls.parse(variant.controller, variant.options_dict)
    except FinrollError as exc:
        raise VariantError(f"{here}: {exc}") from None
    return variant


def check_variants(variants: Sequence[Variant], where: str = "--controllers") -> list[Variant]:
    """Every entry checked (:func:`check_variant`) and the labels distinct."""
    check_unique(variants, where)
    return [check_variant(v, where) for v in variants]


def as_variants(entries: Iterable[str | Variant]) -> list[Variant]:
    """Names or variants as variants (a plain name: the controller with its defaults)."""
    return [e if isinstance(e, Variant) else parse_variant(e) for e in entries]


# Runs ----------------------------------------------------------------------------------------
def controller_label(controller: str | type | Variant) -> str:
    """The label of a run: a name as given, a variant by its label, a class by its ``name``
    (else its class name)."""
    if isinstance(controller, str):
        return controller
    if isinstance(controller, Variant):
        return controller.name
    name = getattr(controller, "name", None)
    return name if isinstance(name, str) and name else controller.__name__


def run_entries(
    controllers: str | type | Variant | Sequence[str | type | Variant],
    options: Mapping[str, Mapping[str, Any]],
) -> dict[str, tuple[str | type, dict[str, Any], str | None]]:
    """Label -> (controller, options, estimator) of the runs of a comparison.

    ``options`` are per label; a variant's own options are laid over them. An entry given
    twice runs once; two different entries of one label are an error. Unknown controller
    names fail here, with a suggestion.
    """
    from finroll.controllers.registry import spec

    if isinstance(controllers, str | type | Variant):
        controllers = [controllers]
    out: dict[str, tuple[str | type, dict[str, Any], str | None]] = {}
    seen: dict[str, Any] = {}
    for c in controllers:
        label = controller_label(c)
        if label in seen:
            if seen[label] == c:
                continue
            raise FinrollError(f"controllers: two controllers are labelled {label!r}")
        seen[label] = c
        given = dict(options.get(label, {}))
        if isinstance(c, Variant):
            spec(c.controller)
            out[label] = (c.controller, {**given, **c.options_dict}, c.estimator)
        else:
            if isinstance(c, str):
                spec(c)
            out[label] = (c, given, None)
    return out
