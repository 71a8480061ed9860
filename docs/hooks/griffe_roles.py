"""Griffe extension: hsplan's reST-flavoured docstrings as mkdocstrings Markdown.

hsplan's docstrings cross-reference with Sphinx roles (``:class:`~hsplan.errors.ConfigError```,
``:func:`plan```, ``:mod:`.ompl_peers```) and show code after a ``::`` paragraph. Once the
package is loaded this extension rewrites, in every docstring:

- a role whose target exists in hsplan (absolute, relative to the docstring's scope as Python
  resolves names, or ``.sibling``) into an *optional* cross-reference: a link where the target
  is documented on these pages, plain code where it is internal and not rendered;
- a role whose target lies outside hsplan (``numpy.random.Generator``) into plain code;
- a role whose hsplan target does not exist (a renamed or removed object) into an ordinary
  cross-reference, which autorefs reports as unresolved: ``mkdocs build --strict`` fails on it;
- ``text::`` followed by an indented block into ``text:`` and a fenced code block.

Used from ``mkdocs.yml`` (``plugins: mkdocstrings: handlers: python: options: extensions``).
"""

from __future__ import annotations

import importlib.util
import re
import textwrap
from typing import Any

import griffe

_ROLE = re.compile(
    r":(?:py:)?(?P<role>class|func|meth|mod|attr|data|obj|exc|const|type):"
    r"`(?P<tilde>~?)(?P<body>[^`]+)`"
)
_EXPLICIT = re.compile(r"^(?P<title>.*?)\s*<(?P<target>[^<>]+)>$", re.DOTALL)
_LITERAL = re.compile(
    r"(?P<lead>[^\n]*?)(?P<space>\s?)::\n(?P<blank>[ \t]*\n)+(?P<block>(?:[ \t]+[^\n]*\n?|[ \t]*\n)+)"
)


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles and literal blocks in the docstrings of a loaded package."""

    def __init__(self, package: str = "hsplan") -> None:
        super().__init__()
        self.package = package

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if pkg.name != self.package:
            return
        for obj in _walk(pkg):
            docstring = obj.docstring
            if docstring is None:
                continue
            docstring.value = self.rewrite(obj, docstring.value, loader)

    def rewrite(self, obj: griffe.Object, text: str, loader: griffe.GriffeLoader) -> str:
        """One docstring's text with its roles and literal blocks rewritten."""
        return _ROLE.sub(lambda m: self._ref(obj, m, loader), _literal_blocks(text))

    def _ref(self, obj: griffe.Object, match: re.Match[str], loader: griffe.GriffeLoader) -> str:
        body = match["body"].strip()
        explicit = _EXPLICIT.match(body)
        title, target = (explicit["title"], explicit["target"]) if explicit else (None, body)
        target = target.lstrip("~")
        if title is None:
            title = target.rsplit(".", 1)[-1] if match["tilde"] else target.lstrip(".")
        full = _resolve(obj, target, loader)
        if full is None:
            if _external(target, self.package):
                return f"`{title}`"  # outside hsplan: not checked, not linked
            # An hsplan name that does not exist: a broken reference, reported by autorefs.
            return f"[`{title}`][{target}]"
        return f'<autoref identifier="{full}" optional><code>{title}</code></autoref>'


def _external(target: str, package: str) -> bool:
    """Whether a role names something of another package (``numpy.random.Generator``,
    ``importlib.resources``): dotted, and its first part an importable module that is not
    hsplan."""
    first, dot, _ = target.partition(".")
    if not dot or not first or first == package:
        return False
    try:
        return importlib.util.find_spec(first) is not None
    except (ImportError, ValueError):
        return False


def _walk(obj: griffe.Object) -> Any:
    yield obj
    for member in obj.members.values():
        if member.is_alias:
            continue
        yield from _walk(member)  # type: ignore[arg-type]


def _exists(path: str, loader: griffe.GriffeLoader) -> bool:
    try:
        found = loader.modules_collection.get_member(path)
    except Exception:  # a missing or unresolvable member alike
        return False
    return found is not None


def _resolve(obj: griffe.Object, target: str, loader: griffe.GriffeLoader) -> str | None:
    """The full path of a role's target as seen from ``obj``'s docstring, if it exists."""
    if target.startswith("."):
        module = obj.module
        base = module.path if module.is_package else (module.parent.path if module.parent else "")
        full = f"{base}{target}"
        return full if _exists(full, loader) else None
    if _exists(target, loader):
        return target
    first, _, rest = target.partition(".")
    try:
        start = obj.resolve(first)
    except Exception:  # griffe's NameResolutionError, or an alias it cannot follow
        return None
    full = f"{start}.{rest}" if rest else start
    return full if _exists(full, loader) else None


def _literal_blocks(text: str) -> str:
    """reST ``paragraph::`` + indented block -> ``paragraph:`` + a fenced code block."""

    def fence(match: re.Match[str]) -> str:
        lead = match["lead"]
        lead = f"{lead}:" if lead.strip() else ""
        block = textwrap.dedent(match["block"]).strip("\n")
        language = "toml" if block.lstrip().startswith("[") else "python"
        return f"{lead}\n\n```{language}\n{block}\n```\n\n"

    return _LITERAL.sub(fence, text)
