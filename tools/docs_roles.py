"""A Griffe extension for the docs site: the docstrings' Sphinx roles as cross-references.

finroll's numpydoc docstrings cite other objects with Sphinx roles (``:func:`~finroll.x.f```,
``:class:`Scenario```, ``:mod:`.weights```). mkdocstrings reads Markdown, so this extension
rewrites each role, once the package is loaded, into a mkdocs-autorefs link
``[`f`][finroll.x.f]`` to the object's canonical path, resolved in the scope of the docstring's
object as Python would (imports included). A target that resolves but has no entry on an API
page (a private helper, the CLI, an attribute without a docstring) stays inline code. A target
that does not exist is a stale reference: it is logged as a warning, so
``mkdocs build --strict`` fails and names it.

A relative target is read as an import from the docstring's module (``.problem`` beside it,
``..weights`` one package up). Built-in names (``ValueError``) stay inline code. Options
(``mkdocs.yml``): ``documented``, the module prefixes that have an API page.

The API pages show the public API only (``filters: public``: what each module's ``__all__``
exports); this extension also takes special methods (``__call__``, ``__repr__``; not the
``__init__`` merged into its class) out of it, and links a role only to a public object.
"""

from __future__ import annotations

import builtins
import logging
import re
from typing import Any

import griffe

_ROLE = re.compile(r":(?:py:)?(func|class|meth|mod|attr|data|exc|obj|const):`(~?)([^`]+)`")
_LOG = logging.getLogger("mkdocs.plugins.finroll_roles")


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles in every docstring of the package into autorefs links."""

    def __init__(self, documented: list[str] | None = None) -> None:
        self.documented = tuple(documented or ())

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **_: Any) -> None:
        for obj in _walk(pkg):
            if obj.is_special and obj.name != "__init__" and not obj.is_module:
                obj.public = False  # the API pages list the public API: no __call__, __repr__
            if obj.docstring is not None:
                obj.docstring.value = _ROLE.sub(
                    lambda m, o=obj: self._link(o, loader, m), obj.docstring.value
                )

    def _link(self, obj: griffe.Object, loader: griffe.GriffeLoader, m: re.Match[str]) -> str:
        short, target = m.group(2) == "~", m.group(3).strip()
        title = target.rsplit(".", 1)[-1] if short else target.lstrip(".")
        explicit = re.fullmatch(r"(.+?)\s*<([^>]+)>", target)  # :meth:`title <target>`
        if explicit:
            title, target = explicit.group(1), explicit.group(2)
        if target.partition(".")[0] in vars(builtins):  # ValueError, dict.get
            return f"`{title}`"
        path = _resolve(obj, loader, target)
        if path is None:
            where = f"{obj.filepath}:{obj.lineno}" if obj.lineno else str(obj.path)
            _LOG.warning("%s: %s does not resolve to an object of finroll", where, m.group(0))
            return f"`{title}`"
        public = not any(part.startswith("_") for part in path.split("."))
        if public and path.startswith(self.documented) and _rendered(loader, path):
            return f"[`{title}`][{path}]"
        return f"`{title}`"


def _walk(obj: griffe.Object) -> list[griffe.Object]:
    out = [obj]
    for member in obj.members.values():
        if not member.is_alias:
            out.extend(_walk(member))
    return out


def _module(obj: griffe.Object) -> griffe.Object:
    while not obj.is_module and obj.parent is not None:
        obj = obj.parent
    return obj


def _canonical(loader: griffe.GriffeLoader, path: str) -> str | None:
    try:
        found = loader.modules_collection.get_member(path)
    except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
    try:
        return found.final_target.path if found.is_alias else found.path
    except (griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None


def _rendered(loader: griffe.GriffeLoader, path: str) -> bool:
    """An object has an entry when it and its parents are public (the API pages show the
    public API only: what ``__all__`` exports) and, for an attribute, it has a docstring
    (or a ``#:`` comment)."""
    found = loader.modules_collection.get_member(path)
    obj: griffe.Object | None = found
    while obj is not None and not obj.is_module:
        if not obj.is_public:
            return False
        obj = obj.parent
    return not found.is_attribute or found.docstring is not None


def _resolve(obj: griffe.Object, loader: griffe.GriffeLoader, target: str) -> str | None:
    """The canonical path of ``target`` cited in ``obj``'s docstring, or None."""
    if target.startswith("."):  # relative to the docstring's package, as in an import
        module = _module(obj)
        dots = len(target) - len(target.lstrip("."))
        base = module.path.split(".")
        base = base[: len(base) - dots + (1 if module.is_init_module else 0)]
        return _canonical(loader, ".".join([*base, target.lstrip(".")]))
    if target.startswith("finroll"):
        return _canonical(loader, target)
    head, _, rest = target.partition(".")
    scope: griffe.Object | None = obj
    while scope is not None:  # the object's own members first, then its parents'
        try:
            full = scope.resolve(head)
        except griffe.NameResolutionError:
            return None
        path = _canonical(loader, f"{full}.{rest}" if rest else full)
        if path is not None:
            return path
        scope = scope.parent
    return None
