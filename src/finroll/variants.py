"""Controller variants: a controller with its options and its estimator, under a label.

Wherever a controller is named (``finroll run``, ``compare``, ``at-sea``, ``tune``) an entry
may be a *variant*: a registered controller (or an installed plugin, or ``module:Class``)
with options and the estimator it is given, under a label of its own, so that one comparison
holds two variants of one controller. The syntax, one entry::

    [LABEL=]CONTROLLER[[KEY=VALUE;KEY=VALUE;...]]

e.g. ``mpc-qp``, ``mpc-qp[N=30]``, ``mpc-qp+kf=mpc-qp[estimator=kalman;wave_estimate=true]``,
``pl-sea=phase-lead[omega=sea]``. A list separates entries by commas (a comma inside
``[...]``, ``{...}`` or quotes does not separate)::

    --controllers "phase-lead,mpc-qp,mpc-qp+kf=mpc-qp[estimator=kalman;wave_estimate=true]"

``KEY`` is one of the controller's options (``finroll controllers NAME``) or ``estimator``
(a registered estimator, ``finroll estimators``; absent: the scenario's). ``VALUE`` is a TOML
value (``true``, ``20``, ``0.1``, ``"text"``, ``[1, 0.1, 0.1]``, ``{Q = [1, 0, 0], R = 1}``)
or a bare word (``bryson``, ``sea``, ``kalman``), read as text. ``LABEL`` is printable text of
at most 60 characters without spaces or any of ``= [ ] { } , ; " '``; without one the label
is the entry as :func:`format_variant` prints it (the name alone when it has no settings).

``--set LABEL.OPTION=VALUE`` (repeatable) sets one option of the entry of that label, the
same as writing it inside its brackets. Every name and value is checked before anything runs
(:func:`finroll.variant_runs.check_variant`); each error is one line that quotes the entry and
names its bad part.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from finroll.errors import FinrollError

__all__ = [
    "ESTIMATOR_KEY",
    "Variant",
    "VariantError",
    "apply_settings",
    "check_unique",
    "format_value",
    "format_variant",
    "format_variants",
    "parse_value",
    "parse_variant",
    "parse_variants",
]

#: The setting that names the estimator, beside the controller's options.
ESTIMATOR_KEY = "estimator"
#: Longest label [characters].
MAX_LABEL = 60
_LABEL_FORBIDDEN = set(" =[]{},;\"'")
_BARE_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_.+-]*\Z")
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_OPEN, _CLOSE = "[{", "]}"


class VariantError(FinrollError):
    """A controller entry that cannot be read or cannot work (a usage error)."""


@dataclass(frozen=True)
class Variant:
    """One controller entry: what to build, with which options and estimator, under what label.

    Attributes
    ----------
    controller : str
        Registered name, installed plugin, or ``"package.module:Class"``.
    options : tuple of (str, value)
        Controller options, sorted by name (plain TOML values).
    estimator : str or None
        Registered estimator name; None: the scenario's ``[estimator]`` (``ideal`` unless it
        says otherwise).
    label : str
        The label given; empty: :attr:`name` is the entry as printed.
    tuned : str or None
        Where the options came from when they were read from a ``tuned.toml`` (reports
        label the run as tuned); None otherwise.
    """

    controller: str
    options: tuple[tuple[str, Any], ...] = ()
    estimator: str | None = None
    label: str = ""
    tuned: str | None = field(default=None, compare=False)

    @property
    def name(self) -> str:
        """The run's label: the given one, else the entry as printed without a label."""
        return self.label or format_variant(self, with_label=False)

    @property
    def options_dict(self) -> dict[str, Any]:
        """The options as a dict (a fresh one)."""
        return dict(self.options)

    @property
    def settings(self) -> dict[str, Any]:
        """The options with the estimator, as written between the brackets."""
        out = {} if self.estimator is None else {ESTIMATOR_KEY: self.estimator}
        return {**out, **self.options_dict}

    def with_options(self, **changes: Any) -> Variant:
        """A copy with ``changes`` merged into the options (sorted again)."""
        merged = {**self.options_dict, **changes}
        return replace(self, options=tuple(sorted(merged.items())))


# Reading -------------------------------------------------------------------------------------
def _split(text: str, sep: str, where: str) -> list[str]:
    """``text`` split at ``sep`` outside brackets, braces and quotes."""
    parts, depth, quote, start = [], [], "", 0
    i = 0
    while i < len(text):
        c = text[i]
        if quote:
            if c == "\\" and quote == '"':
                i += 1
            elif c == quote:
                quote = ""
        elif c in "\"'":
            quote = c
        elif c in _OPEN:
            depth.append(_CLOSE[_OPEN.index(c)])
        elif c in _CLOSE:
            if not depth or depth.pop() != c:
                raise VariantError(f"{where}: unmatched {c!r} at character {i + 1}")
        elif c == sep and not depth:
            parts.append(text[start:i])
            start = i + 1
        i += 1
    if quote:
        raise VariantError(f"{where}: unclosed quote {quote}")
    if depth:
        raise VariantError(f"{where}: {len(depth)} bracket(s) not closed ({''.join(depth)!r})")
    parts.append(text[start:])
    return parts


def parse_value(text: str, where: str) -> Any:
    """A setting's value: a TOML value, else a bare word (text)."""
    text = text.strip()
    if not text:
        raise VariantError(f"{where}: no value after '='")
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        pass
    if _BARE_WORD.match(text):
        return text
    raise VariantError(
        f'{where}: {text!r} is neither a TOML value (true, 20, 0.1, "text", [1, 2]) '
        "nor a bare word (letters, digits, _ . + -)"
    )


def _check_label(label: str, where: str) -> str:
    bad = sorted({c for c in label if c in _LABEL_FORBIDDEN})
    if not label:
        raise VariantError(f"{where}: empty label before '='")
    if bad or not label.isprintable() or len(label) > MAX_LABEL:
        what = f"contains {' '.join(repr(c) for c in bad)}" if bad else "is not printable text"
        if not bad and len(label) > MAX_LABEL:
            what = f"is longer than {MAX_LABEL} characters"
        raise VariantError(
            f"{where}: label {label!r} {what} (a label is printable, at most {MAX_LABEL} "
            "characters, without spaces or = [ ] { } , ; \" ')"
        )
    return label


def _settings(body: str, where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if not body.strip():
        raise VariantError(f"{where}: empty [] (leave the brackets out for no settings)")
    for part in _split(body, ";", where):
        key, eq, value = part.partition("=")
        key = key.strip()
        if not eq:
            raise VariantError(f"{where}: setting {part.strip()!r} is not KEY=VALUE")
        if not _KEY.match(key):
            raise VariantError(f"{where}: {key!r} is not an option name")
        if key in out:
            raise VariantError(f"{where}: {key} is set twice")
        out[key] = parse_value(value, f"{where}: {key}")
    return out


def parse_variant(text: str, where: str = "--controllers") -> Variant:
    """One entry ``[LABEL=]CONTROLLER[[KEY=VALUE;...]]``.

    Syntax only: see :func:`~finroll.variant_runs.check_variant` for the names and options.

    Raises
    ------
    VariantError
        One line quoting the entry and naming what is wrong in it.
    """
    entry = text.strip()
    here = f"{where} {entry!r}"
    if not entry:
        raise VariantError(f"{where}: an empty controller entry")
    head, bracket, rest = entry.partition("[")
    settings: dict[str, Any] = {}
    if bracket:
        if not rest.endswith("]"):
            raise VariantError(f"{here}: the settings must end the entry with ']'")
        inner = rest[:-1]
        _split("[" + inner + "]", ",", here)  # balanced brackets and quotes, or an error
        settings = _settings(inner, here)
    elif "]" in entry:
        raise VariantError(f"{here}: ']' without '['")
    label, eq, name = head.partition("=")
    if not eq:
        label, name = "", head
    else:
        _check_label(label.strip(), here)
    name, label = name.strip(), label.strip()
    if not name:
        raise VariantError(f"{here}: no controller name")
    if any(c.isspace() for c in name) or any(c in name for c in "={},;\"'"):
        raise VariantError(f"{here}: {name!r} is not a controller name (finroll controllers)")
    estimator = settings.pop(ESTIMATOR_KEY, None)
    if estimator is not None and not isinstance(estimator, str):
        raise VariantError(f"{here}: estimator = {estimator!r}: give an estimator name")
    return Variant(name, tuple(sorted(settings.items())), estimator, label)


def parse_variants(text: str, where: str = "--controllers") -> list[Variant]:
    """A comma-separated list of entries; labels must differ.

    Raises
    ------
    VariantError
        For a bad entry, no entry at all, or two entries of one label.
    """
    entries = [e for e in _split(text, ",", f"{where} {text.strip()!r}") if e.strip()]
    if not entries:
        raise VariantError(f"{where}: give at least one controller")
    variants = [parse_variant(e, where) for e in entries]
    check_unique(variants, where)
    return variants


def check_unique(variants: Sequence[Variant], where: str = "--controllers") -> None:
    """VariantError when two entries run under one label."""
    seen: set[str] = set()
    for v in variants:
        if v.name in seen:
            raise VariantError(
                f"{where}: two entries are labelled {v.name!r}; give one a label (LABEL=...)"
            )
        seen.add(v.name)


# Printing ------------------------------------------------------------------------------------
def format_value(value: Any) -> str:
    """A setting's value as :func:`parse_value` reads it back (TOML; a plain word bare)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        plain = _BARE_WORD.match(value) and value not in ("true", "false", "inf", "nan")
        return value if plain else json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {format_value(v)}" for k, v in value.items()) + "}"
    raise VariantError(f"cannot write {type(value).__name__} {value!r} as a setting")


def format_variant(variant: Variant, with_label: bool = True) -> str:
    """The entry as text, settings in a fixed order (estimator first, then options by name);
    :func:`parse_variant` reads it back equal."""
    body = ";".join(f"{k}={format_value(v)}" for k, v in variant.settings.items())
    text = variant.controller + (f"[{body}]" if body else "")
    if with_label and variant.label and variant.label != text:
        return f"{variant.label}={text}"
    return text


def format_variants(variants: Iterable[Variant]) -> str:
    """Entries joined by commas (a ``--controllers`` value)."""
    return ",".join(format_variant(v) for v in variants)


# --set ---------------------------------------------------------------------------------------
def apply_settings(
    variants: Sequence[Variant], settings: Iterable[str], where: str = "--set"
) -> list[Variant]:
    """``variants`` with each ``LABEL.OPTION=VALUE`` of ``settings`` applied.

    ``OPTION`` may be ``estimator``. Raises VariantError for a setting that is not of that
    form or names a label the run does not have.
    """
    out = list(variants)
    for text in settings:
        target, eq, value = text.partition("=")
        label, dot, key = target.strip().rpartition(".")
        here = f"{where} {text!r}"
        if not eq or not dot or not label:
            raise VariantError(f"{here}: expected LABEL.OPTION=VALUE (e.g. mpc-qp.N=30)")
        if not _KEY.match(key):
            raise VariantError(f"{here}: {key!r} is not an option name")
        hits = [i for i, v in enumerate(out) if v.name == label]
        if not hits:
            known = ", ".join(v.name for v in out)
            raise VariantError(f"{here}: no controller labelled {label!r} in this run ({known})")
        parsed = parse_value(value, here)
        for i in hits:
            v = out[i]
            if key == ESTIMATOR_KEY:
                if not isinstance(parsed, str):
                    raise VariantError(f"{here}: give an estimator name")
                out[i] = replace(v, estimator=parsed, label=v.name)
            else:
                out[i] = replace(v.with_options(**{key: parsed}), label=v.name)
    return out
