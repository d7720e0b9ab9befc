"""The configuration reference's walker: every field of a config dataclass tree, its type, default, bound and meaning.

``python -m legged_gait.scripts.config_reference`` applies it to the env and train configs and the registered tasks
(``docs/config_reference.md``; ``tests/test_config_reference.py`` checks that the committed page is its output). The
meaning of a field is what its source says about it: the comment on its line and the comment lines right above it,
or a string literal right below it (an attribute docstring); a section's text is the first paragraph of its
dataclass's docstring. Bounds come from the ``Annotated`` metadata (`legged_gait.utils.config`: ``Ge``, ``Gt``,
``Le``, ``Lt``, ``Ordered``, ``NonEmpty``, ``AllowInf``) and ``Literal`` choices. Defaults are those of the given
instance (``EnvCfg()``, ``TrainCfg()``: the paper's values); the tasks' values that differ are listed beside them.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import io
import json
import re
import textwrap
import tokenize
import types
import typing
from collections.abc import Iterator
from typing import Annotated, Any, Literal, get_args, get_origin, get_type_hints

from legged_gait.utils.config import AllowInf, Bound, NonEmpty, Ordered, _Compare, to_dict


@functools.cache
def _class_field_comments(cls: type) -> dict[str, str]:
    """Comments of the fields declared in ``cls``'s own body: ``{name: text}``."""
    try:
        source = textwrap.dedent(inspect.getsource(cls))
    except (OSError, TypeError):
        return {}
    comments: dict[int, str] = {}
    code_lines: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            comments[tok.start[0]] = tok.string.lstrip("#").strip()
        elif tok.type not in (tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER):
            code_lines.add(tok.start[0])
    body = ast.parse(source).body[0]
    assert isinstance(body, ast.ClassDef)
    out: dict[str, str] = {}
    stmts = body.body
    for i, stmt in enumerate(stmts):
        if not (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)):
            continue
        above: list[str] = []
        line = stmt.lineno - 1
        while line in comments and line not in code_lines:  # comment-only lines right above the field
            above.insert(0, comments[line])
            line -= 1
        end = stmt.end_lineno or stmt.lineno
        trailing = [comments[n] for n in range(stmt.lineno, end + 1) if n in comments]
        doc = []
        nxt = stmts[i + 1] if i + 1 < len(stmts) else None
        if isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str):
            doc = [" ".join(nxt.value.value.split())]
        text = " ".join(part for part in (*above, *trailing, *doc) if part)
        if text:
            out[stmt.target.id] = text
    return out


def field_comments(cls: type) -> dict[str, str]:
    """The comments of every field of dataclass ``cls``, its base classes' included (a subclass's own win)."""
    out: dict[str, str] = {}
    for base in reversed(cls.__mro__):
        if dataclasses.is_dataclass(base):
            out.update(_class_field_comments(base))
    return out


def _short(tp: Any) -> str:
    """A readable name of an annotation without its ``Annotated`` metadata (``tuple[float, float]``)."""
    origin = get_origin(tp)
    if origin is Annotated:
        return _short(get_args(tp)[0])
    if origin is Literal:
        return " | ".join(dict.fromkeys(type(a).__name__ for a in get_args(tp)))
    if origin in (typing.Union, types.UnionType):
        args = get_args(tp)
        named = [_short(a) for a in args if a is not type(None)]
        return " | ".join(named) + (" | None" if type(None) in args else "")
    if origin is not None:
        args = get_args(tp)
        name = getattr(origin, "__name__", str(origin))
        if not args:
            return name
        return f"{name}[{', '.join('...' if a is Ellipsis else _short(a) for a in args)}]"
    return getattr(tp, "__name__", str(tp))


def _bounds(tp: Any) -> list[str]:
    """The declared bounds and choices of an annotation, as text (``>= 0``, ``one of a, b``, ``low <= high``)."""
    out: list[str] = []
    origin = get_origin(tp)
    if origin is Annotated:
        base, *metadata = get_args(tp)
        out += _bounds(base)
        for m in metadata:
            if isinstance(m, _Compare):
                limit = m.limit
                out.append(f"{m.op} {limit:g}" if isinstance(limit, float) else f"{m.op} {limit!r}")
            elif isinstance(m, Ordered):
                out.append("low <= high")
            elif isinstance(m, NonEmpty):
                out.append("not empty")
            elif isinstance(m, AllowInf):
                out.append("inf allowed")
            elif isinstance(m, Bound):
                out.append(repr(m))
    elif origin is Literal:
        out.append("one of " + ", ".join(str(a) for a in get_args(tp)))
    elif origin in (typing.Union, types.UnionType):
        for a in get_args(tp):
            out += _bounds(a)
    elif origin in (list, tuple, dict):
        for a in get_args(tp):
            if a is not Ellipsis:
                out += _bounds(a)
    return out


def _value(x: Any) -> str:
    """A default as compact JSON text (YAML would write the same values), whole."""
    x = to_dict(x)
    try:
        text = json.dumps(x, allow_nan=True)
    except TypeError:
        text = repr(x)
    return text


def _cell(text: str, code: bool = False) -> str:
    """One table cell: one line, ``|`` escaped; in text (not ``code``) a ``<`` that would open an HTML tag as
    ``&lt;`` (``model_<it>.pt``)."""
    one = " ".join(str(text).split()).replace("|", "\\|")
    return one if code else re.sub(r"<(?=[A-Za-z/!])", "&lt;", one)


@dataclasses.dataclass
class FieldDoc:
    """One row of the reference: dotted ``path``, ``type``, ``default``, ``bounds``, ``meaning``, and the values
    of the registered tasks that differ from the default (``{task: value}``)."""

    path: str
    type: str
    default: str
    bounds: str
    meaning: str
    tasks: dict[str, str] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class SectionDoc:
    """A dataclass of the tree: ``path`` (dotted, '' for the root), its class name, docstring summary, rows."""

    path: str
    cls_name: str
    summary: str
    rows: list[FieldDoc]


def _summary(cls: type) -> str:
    doc = inspect.getdoc(cls) or ""
    if doc.startswith(f"{cls.__name__}("):  # dataclass's generated signature: no docstring
        return ""
    return " ".join(doc.split("\n\n")[0].split())


def _get(cfg: Any, path: str) -> Any:
    for part in path.split(".") if path else ():
        cfg = cfg[part] if isinstance(cfg, dict) else getattr(cfg, part)
    return cfg


def sections(root: Any, prefix: str = "", tasks: dict[str, Any] | None = None) -> Iterator[SectionDoc]:
    """The sections of config tree ``root`` (an instance), depth first; nested dataclass fields are their own
    sections, dicts of dataclasses one section per key. ``tasks``: {task name: its instance of the same tree}."""
    tasks = tasks or {}
    cls = type(root)
    hints = get_type_hints(cls, include_extras=True)
    comments = field_comments(cls)
    rows: list[FieldDoc] = []
    children: list[tuple[str, Any, dict[str, Any]]] = []
    for f in dataclasses.fields(root):
        value = getattr(root, f.name)
        path = f"{prefix}.{f.name}" if prefix else f.name
        task_values = {name: getattr(cfg, f.name) for name, cfg in tasks.items()}
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            children.append((path, value, task_values))
            continue
        if isinstance(value, dict) and value and all(dataclasses.is_dataclass(v) for v in value.values()):
            for key, item in value.items():
                sub = {n: v[key] for n, v in task_values.items() if isinstance(v, dict) and key in v}
                children.append((f"{path}.{key}", item, sub))
            continue
        tp = hints.get(f.name, Any)
        differs = {n: _value(v) for n, v in task_values.items() if to_dict(v) != to_dict(value)}
        rows.append(
            FieldDoc(path, _short(tp), _value(value), ", ".join(_bounds(tp)), comments.get(f.name, ""), differs)
        )
    yield SectionDoc(prefix, cls.__name__, _summary(cls), rows)
    for path, value, task_values in children:
        yield from sections(value, path, task_values)


def section_table(section: SectionDoc, root_label: str) -> list[str]:
    """The Markdown lines of one section: a heading, the class summary and a table of its fields."""
    title = f"`{root_label}.{section.path}`" if section.path else f"`{root_label}` (top level)"
    lines = [f"### {title}: `{section.cls_name}`", ""]
    if section.summary:
        lines += [section.summary, ""]
    if not section.rows:
        return lines
    lines += ["| field | type | default | bound | meaning |", "| --- | --- | --- | --- | --- |"]
    for r in section.rows:
        name = r.path.rsplit(".", 1)[-1]
        default = f"`{_cell(r.default, code=True)}`"
        if r.tasks:
            default += "<br>" + "<br>".join(f"{t}: `{_cell(v, code=True)}`" for t, v in r.tasks.items())
        lines.append(f"| `{name}` | {_cell(r.type)} | {default} | {_cell(r.bounds)} | {_cell(r.meaning)} |")
    return [*lines, ""]
