"""MkDocs hook: the reference pages generated from the code at build time.

``cli.md`` is rendered from the typer application (every command, its usage, help and a table
of its arguments and options, as ``hsplan COMMAND --help`` shows them) and ``formats.md`` from
the JSON Schemas that ``hsplan schema`` prints (every model of the scene, robot, bench and
result files as a table; a field without a description in the schema takes its ``#:``
comment). Both are virtual files (``File.generated``, MkDocs >= 1.6) that replace the short
placeholders of the same names in ``docs/`` (which say so on GitHub): nothing generated is
committed, and a renamed option or field shows up in the next build.

Registered under ``hooks:`` in ``mkdocs.yml``. A failure to import hsplan fails the build.
"""

from __future__ import annotations

import enum
import html
import importlib
import inspect
import pkgutil
import re
import sys
import textwrap
from collections.abc import Iterator
from typing import Any

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files

# --------------------------------------------------------------------------- Markdown helpers

_CODE_SPAN = re.compile(r"(``?)(.+?)\1", re.DOTALL)
_SPECIAL = re.compile(r"([\\*_\[\]|#])")


def _escape_text(text: str) -> str:
    """Plain text made literal in Markdown: no emphasis, links, raw HTML or table cells."""
    return _SPECIAL.sub(r"\\\1", html.escape(text, quote=False))


_ROLE = re.compile(r":(?:py:)?[a-z]+:`(~?)([^`]+)`")


def inline(text: str) -> str:
    """Help or description text as one line of Markdown: code spans (single or reST double
    backticks, Sphinx roles) stay code, everything else is literal; safe inside a table cell."""
    text = _ROLE.sub(lambda m: f"`{m[2].rsplit('.', 1)[-1] if m[1] else m[2]}`", text)
    out: list[str] = []
    last = 0
    for match in _CODE_SPAN.finditer(text):
        out.append(_escape_text(text[last : match.start()]))
        out.append(code(match.group(2)))
        last = match.end()
    out.append(_escape_text(text[last:]))
    return " ".join("".join(out).split())


def code(text: str) -> str:
    """A code span that survives a table cell (pipes escaped) and backticks inside."""
    text = " ".join(str(text).split()).replace("|", "\\|")
    fence = "``" if "`" in text else "`"
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def paragraphs(text: str) -> str:
    """A help text as Markdown paragraphs. Click's conventions hold: ``\\f`` ends the help,
    and a paragraph that starts with a ``\\b`` line is kept as it is (a literal block)."""
    text = inspect.cleandoc(text.split("\f")[0])
    blocks = []
    for block in re.split(r"\n\s*\n", text):
        if block.lstrip().startswith("\b"):
            body = block.lstrip()[1:].strip("\n")
            blocks.append(f"```text\n{body}\n```")
        elif block.strip():
            blocks.append(inline(block))
    return "\n\n".join(blocks)


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell or " " for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def number(value: Any) -> str:
    """A number as people write it: 604,800, 0.5, 1e-06, 2^63 - 1."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int) and value == 2**63 - 1:
        return "2^63 - 1"
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        value = int(value)
    if isinstance(value, int):
        return f"{value:,}" if abs(value) >= 10_000 else str(value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


# --------------------------------------------------------------------------- the CLI reference


def load_cli() -> Any:
    """The typer app with every command registered: every module of ``hsplan.cli`` imported
    (``hsplan/cli/__init__.py`` imports them; a new module is picked up here all the same)."""
    package = importlib.import_module("hsplan.cli")
    for module in pkgutil.iter_modules(package.__path__):
        importlib.import_module(f"hsplan.cli.{module.name}")
    return importlib.import_module("hsplan.cli.base").app


def _anchor(path: list[str]) -> str:
    return "-".join(path)


def _subcommands(command: Any, ctx: Any) -> Iterator[tuple[str, Any]]:
    if not hasattr(command, "list_commands"):
        return
    for name in command.list_commands(ctx):
        sub = command.get_command(ctx, name)
        if sub is not None and not getattr(sub, "hidden", False):
            yield name, sub


def _param_type(param: Any, ctx: Any) -> str:
    """What the value is: the metavar or the type (choices joined by |), and its range."""
    argument = getattr(param, "param_type_name", "") == "argument"
    if getattr(param, "is_flag", False) and not getattr(param, "count", False):
        text = "flag"
    elif getattr(param, "metavar", None) and not argument:
        text = param.metavar
    elif callable(getattr(param, "display_type", None)):  # typer >= 0.24 (its own click)
        text = param.display_type(ctx)
    else:  # click's parameter types
        choices = getattr(param.type, "choices", None)
        text = "|".join(map(str, choices)) if choices else param.type.name
    out = code(text.strip("<>").replace(" range", ""))
    low = getattr(param, "min", getattr(getattr(param, "type", None), "min", None))
    high = getattr(param, "max", getattr(getattr(param, "type", None), "max", None))
    if low is not None and high is not None:
        out += f", {number(low)} to {number(high)}"
    elif low is not None:
        out += f", at least {number(low)}"
    elif high is not None:
        out += f", at most {number(high)}"
    if getattr(param, "multiple", False):
        out += ", repeatable"
    elif getattr(param, "nargs", 1) == -1:
        out += ", one or more"
    return out


def _param_default(param: Any, ctx: Any) -> str:
    if getattr(param, "required", False):
        return "required"
    show = getattr(param, "show_default", None)
    if isinstance(show, str):
        return inline(show)
    try:
        value = param.get_default(ctx, call=False)
    except TypeError:  # older click: no ``call``
        value = param.default
    if callable(value):
        return "computed"
    if isinstance(value, enum.Enum):
        value = value.value
    if value is None or value == () or value == []:
        return ""
    if getattr(param, "is_flag", False):
        return "on" if value else ""
    if isinstance(value, list | tuple):
        return code(", ".join(map(str, value)))
    return code(repr(value) if value == "" else number(value))


def _param_name(param: Any) -> str:
    if getattr(param, "param_type_name", "") == "argument":
        return code(param.metavar or param.name)
    names = [*param.opts]
    secondary = [*getattr(param, "secondary_opts", [])]
    text = ", ".join(code(n) for n in names)
    if secondary:
        text += " / " + ", ".join(code(n) for n in secondary)
    return text


def render_command(command: Any, ctx: Any, path: list[str], level: int) -> list[str]:
    """One command as Markdown: heading (anchor ``hsplan-plan``), usage, help, parameters,
    then its subcommands one level down."""
    pieces = command.collect_usage_pieces(ctx)
    usage = " ".join([ctx.command_path, *pieces])
    out = [
        f"{'#' * level} `{' '.join(path)}` {{ #{_anchor(path)} }}",
        "",
        f"```text\n{usage}\n```",
        "",
    ]
    if command.help:
        out += [paragraphs(command.help), ""]
    rows = []
    for param in command.get_params(ctx):
        if getattr(param, "hidden", False) or param.name == "help":
            continue
        rows.append(
            [
                _param_name(param),
                _param_type(param, ctx),
                _param_default(param, ctx),
                inline(param.help or "") if getattr(param, "help", None) else "",
            ]
        )
    if rows:
        out += [table(["name", "type", "default", "help"], rows), ""]
    if getattr(command, "epilog", None):
        out += [paragraphs(command.epilog), ""]
    subs = list(_subcommands(command, ctx))
    if subs and len(path) > 1:
        out += [
            "Subcommands: "
            + ", ".join(f"[`{' '.join([*path, n])}`](#{_anchor([*path, n])})" for n, _ in subs)
            + ".",
            "",
        ]
    for name, sub in subs:
        sub_ctx = sub.make_context(name, [], parent=ctx, resilient_parsing=True)
        out += render_command(
            sub, sub_ctx, [*path, name], min(level + 1, 3) if len(path) > 1 else 2
        )
    return out


CLI_HEADER = """\
# CLI reference

Generated from the command line itself (the typer application in `hsplan/cli/`) when these
pages are built, so it lists exactly the commands, arguments and options of this version;
`hsplan COMMAND --help` prints the same. [Using the commands](commands.md) explains what the
commands do and how they fit together. Every command also takes `--help`. In the tables,
*default* is the value used when the option is not given (empty: none, or as the help says).

"""


def first_sentence(text: str) -> str:
    """The first sentence of a help text's first paragraph (the command table's summary)."""
    first = re.split(r"\n\s*\n", inspect.cleandoc((text or "").split("\f")[0]))[0]
    first = " ".join(first.replace("\b", "").split())
    match = re.search(r"(?<!e\.g)(?<!i\.e)\.(\s|$)", first)
    return first[: match.start() + 1] if match else first


def cli_reference() -> str:
    import typer.main

    app = load_cli()
    root = typer.main.get_command(app)
    name = app.info.name or "hsplan"
    ctx = root.make_context(name, [], resilient_parsing=True)
    summary = []
    for sub_name, sub in _subcommands(root, ctx):
        sub_ctx = sub.make_context(sub_name, [], parent=ctx, resilient_parsing=True)
        first = first_sentence(sub.help)
        summary.append([f"[`{name} {sub_name}`](#{_anchor([name, sub_name])})", inline(first)])
        for inner, inner_command in _subcommands(sub, sub_ctx):
            summary.append(
                [
                    f"[`{name} {sub_name} {inner}`](#{_anchor([name, sub_name, inner])})",
                    inline(first_sentence(inner_command.help)),
                ]
            )
    body = [CLI_HEADER, table(["command", "what it does"], summary), ""]
    body += render_command(root, ctx, [name], 2)
    return "\n".join(body).rstrip() + "\n"


# --------------------------------------------------------------------------- the file formats

#: The formats, in the order of the page: (kind, title, the prose page about it).
FORMATS = [
    ("scene", "Scene files", "scenes.md"),
    ("robot", "Robot configs", "robots.md"),
    ("bench", "Bench files", "bench.md"),
    ("result", "Result files", "motion.md"),
]


def _items(n: int) -> str:
    return f"{number(n)} item" if n == 1 else f"{number(n)} items"


def field_comments(model: type) -> dict[str, str]:
    """The ``#:`` comments of a model's fields (above the field or after it on its line): the
    descriptions of fields that have no ``Field(description=...)``, as the API pages show."""
    import ast

    comments: dict[str, str] = {}
    for cls in reversed(model.__mro__):
        if not cls.__module__.startswith("hsplan."):
            continue  # pydantic's and the standard library's bases have no fields of ours
        try:
            source = textwrap.dedent(inspect.getsource(cls))
        except (OSError, TypeError):
            continue
        lines = source.splitlines()
        tree = ast.parse(source)
        if not tree.body or not isinstance(tree.body[0], ast.ClassDef):
            continue
        for node in tree.body[0].body:
            if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                target = node.target.id
            elif (
                isinstance(node, ast.Assign)
                and len(node.targets) == 1
                and isinstance(node.targets[0], ast.Name)
            ):
                target = node.targets[0].id  # an enum member
            else:
                continue
            above = []
            row = node.lineno - 2
            while row >= 0 and lines[row].strip().startswith("#:"):
                above.insert(0, lines[row].strip()[2:].strip())
                row -= 1
            trailing = lines[node.end_lineno - 1].partition("#:")[2].strip()
            text = " ".join(above) or trailing
            if text:
                comments[target] = text
    return comments


def models_of(root: type) -> dict[str, type]:
    """Every pydantic model and enum a model's fields refer to, by class name (the schema's
    ``$defs`` keys), the root included."""
    import typing

    from pydantic import BaseModel

    found: dict[str, type] = {}

    def visit(annotation: Any) -> None:
        if isinstance(annotation, type) and (
            issubclass(annotation, BaseModel) or issubclass(annotation, enum.Enum)
        ):
            if annotation.__name__ in found:
                return
            found[annotation.__name__] = annotation
            if issubclass(annotation, BaseModel):
                for field in annotation.model_fields.values():
                    visit(field.annotation)
            return
        for arg in typing.get_args(annotation):
            visit(arg)

    visit(root)
    return found


class SchemaPage:
    """Renders one JSON Schema (pydantic's) with its ``$defs`` as Markdown tables."""

    def __init__(self, kind: str, schema: dict[str, Any], root: type | None = None) -> None:
        self.kind = kind
        self.schema = schema
        self.defs: dict[str, Any] = schema.get("$defs", {})
        self.models = models_of(root) if root is not None else {}

    def anchor(self, name: str) -> str:
        return f"{self.kind}-{name.lower()}"

    def ref(self, ref: str) -> str:
        name = ref.rsplit("/", 1)[-1]
        if name not in self.defs:
            raise KeyError(f"schema {self.kind}: unresolved $ref {ref}")
        return f"[{name}](#{self.anchor(name)})"

    @staticmethod
    def bounds(node: dict[str, Any]) -> str:
        """Numeric, length and count constraints as an interval or a phrase."""
        low, high = node.get("minimum"), node.get("maximum")
        xlow, xhigh = node.get("exclusiveMinimum"), node.get("exclusiveMaximum")
        parts = []
        if (low is not None or xlow is not None) and (high is not None or xhigh is not None):
            left = f"\\[{number(low)}" if low is not None else f"({number(xlow)}"
            right = f"{number(high)}\\]" if high is not None else f"{number(xhigh)})"
            parts.append(f"in {left}, {right}")
        else:
            for key, sign in (
                ("minimum", ">="),
                ("exclusiveMinimum", ">"),
                ("maximum", "<="),
                ("exclusiveMaximum", "<"),
            ):
                if node.get(key) is not None:
                    parts.append(f"{sign} {number(node[key])}")
        if "minLength" in node or "maxLength" in node:
            parts.append(
                f"length {node.get('minLength', 0)} to {node['maxLength']}"
                if "maxLength" in node
                else f"length >= {node['minLength']}"
            )
        if "pattern" in node:
            parts.append(f"matching {code(node['pattern'])}")
        return ", ".join(parts)

    def type_of(self, node: dict[str, Any]) -> str:
        """A schema node's type as Markdown: models linked, unions with ``or``."""
        if "$ref" in node:
            return self.ref(node["$ref"])
        if "const" in node:
            return code(repr(node["const"]) if isinstance(node["const"], str) else node["const"])
        if "enum" in node:
            return "one of " + ", ".join(code(v) for v in node["enum"])
        for key in ("anyOf", "oneOf"):
            if key in node:
                options = [self.type_of(o) for o in node[key]]
                return " or ".join(dict.fromkeys(options))
        kind = node.get("type")
        if isinstance(kind, list):
            text = " or ".join(kind)
        elif kind == "array":
            text = self.array(node)
        elif kind == "object":
            extra = node.get("additionalProperties")
            if isinstance(extra, dict):
                text = f"mapping of string to {self.type_of(extra)}"
            else:
                text = "mapping"
        elif kind is not None:
            text = {"null": "null", "integer": "integer", "number": "number"}.get(kind, kind)
        elif "allOf" in node and len(node["allOf"]) == 1:
            return self.type_of(node["allOf"][0])
        else:
            text = "any"
        bound = self.bounds(node) if kind != "array" else ""
        if not bound:
            return text
        return f"{text} {bound}" if bound.startswith("in ") else f"{text}, {bound}"

    def array(self, node: dict[str, Any]) -> str:
        prefix = node.get("prefixItems")
        count = ""
        if prefix:
            items = [self.type_of(p) for p in prefix]
            if len(set(items)) == 1:
                return f"{len(items)} x {items[0]}"
            return "[" + ", ".join(items) + "]"
        low, high = node.get("minItems"), node.get("maxItems")
        if low is not None and high is not None:
            count = f", {low} to {high} items" if low != high else f", {_items(low)}"
        elif low is not None:
            count = f", at least {_items(low)}"
        elif high is not None:
            count = f", at most {_items(high)}"
        items = node.get("items")
        inner = self.type_of(items) if isinstance(items, dict) else "any"
        return f"list of {inner}{count}"

    def default(self, node: dict[str, Any], required: bool) -> str:
        if required or "default" not in node:
            return ""
        value = node["default"]
        if value is None:
            return "null"
        if isinstance(value, bool):
            return code(str(value).lower())
        if isinstance(value, str):
            return code(repr(value)) if value == "" else code(value)
        if isinstance(value, int | float):
            return code(number(value))
        import json

        return code(json.dumps(value))

    def model(self, name: str, node: dict[str, Any], level: int, anchor: str) -> list[str]:
        out = [f"{'#' * level} {name} {{ #{anchor} }}", ""]
        if node.get("description"):
            out += [inline(node["description"]), ""]
        model = self.models.get(name)
        comments = field_comments(model) if model is not None else {}
        if "enum" in node:
            members = {}
            if isinstance(model, type) and issubclass(model, enum.Enum):
                members = {m.value: comments.get(m.name, "") for m in model}
            if any(members.values()):
                rows = [[code(v), inline(members.get(v, ""))] for v in node["enum"]]
                out += [table(["value", "meaning"], rows), ""]
            else:
                out += ["One of " + ", ".join(code(v) for v in node["enum"]) + ".", ""]
            return out
        properties = node.get("properties", {})
        required = set(node.get("required", []))
        rows = []
        for field, sub in properties.items():
            rows.append(
                [
                    code(field),
                    self.type_of(sub),
                    self.default(sub, field in required),
                    "yes" if field in required else "",
                    inline(sub.get("description") or comments.get(field, "")),
                ]
            )
        if rows:
            out += [table(["field", "type", "default", "required", "description"], rows), ""]
        if node.get("additionalProperties") is False:
            out += ["Other keys are refused.", ""]
        return out

    def render(self, title: str, prose: str) -> list[str]:
        out = [
            f"## {title} {{ #{self.kind} }}",
            "",
            f"`hsplan schema {self.kind}` prints this schema as JSON; [{title.lower()}]({prose}) "
            "explains the format.",
            "",
        ]
        root = dict(self.schema)
        root_name = root.get("title", self.kind)
        out += self.model(root_name, root, 3, self.anchor(root_name))
        for name in sorted(self.defs):
            out += self.model(name, self.defs[name], 4, self.anchor(name))
        return out


FORMATS_HEADER = """\
# File formats

Generated from the JSON Schemas of the file formats (`hsplan schema scene|robot|bench|result`,
the pydantic models in `hsplan/config/`, `hsplan/bench/spec.py` and
`hsplan/planning/result.py`) when these pages are built. Every model refuses keys it does not
list unless it says otherwise. YAML inputs are validated against these models when read; a
result file is written with exactly these keys. Lengths are in metres, angles in radians,
times in seconds; an interval `[a, b]` includes its ends, `(a, b]` excludes `a`.

The prose pages explain the formats: [scenes](scenes.md), [real worlds](worlds.md),
[robots](robots.md), [benches](bench.md) and [results](motion.md).

"""


#: The model each schema is made from (for the ``#:`` comments of its fields).
ROOTS = {
    "scene": ("hsplan.config.scene", "Scene"),
    "robot": ("hsplan.config.robot", "RobotConfig"),
    "bench": ("hsplan.bench.spec", "BenchSpec"),
    "result": ("hsplan.planning.result", "PlanResult"),
}


def formats_reference() -> str:
    schema_module = importlib.import_module("hsplan.cli.schema")
    body = [FORMATS_HEADER]
    for kind, title, prose in FORMATS:
        schema = schema_module.schema_of(schema_module.SchemaKind(kind))
        module, name = ROOTS[kind]
        root = getattr(importlib.import_module(module), name, None)
        body += SchemaPage(kind, schema, root).render(title, prose)
    return "\n".join(body).rstrip() + "\n"


# --------------------------------------------------------------------------- the hook


def on_files(files: Files, config: MkDocsConfig) -> Files:
    # `mkdocs serve` rebuilds in the same process: import hsplan afresh, so that a changed
    # command or format shows up without a restart.
    for module in [m for m in sys.modules if m == "hsplan" or m.startswith("hsplan.")]:
        del sys.modules[module]
    for name, render in (("cli.md", cli_reference), ("formats.md", formats_reference)):
        existing = files.get_file_from_path(name)
        if existing is not None:
            files.remove(existing)
        files.append(File.generated(config, name, content=render()))
    return files
