"""docs/architecture.md's claims about the import graph, checked on the source (``ast``, no import of the package).

* The layers of `LAYERS` import only down the list (a package imports itself and the layers below it; the ground
  floor, ``utils``, ``robots`` and ``gaits``, imports nothing of the package).
* No circle: the runtime imports between modules (``if TYPE_CHECKING:`` blocks left out) form no cycle.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "legged_gait"

#: bottom to top; a layer may import the layers before it (docs/architecture.md, "Layers")
LAYERS: tuple[tuple[str, ...], ...] = (
    ("utils", "robots", "gaits"),  # the ground floor: nothing of the package, not each other
    ("sim",),
    ("motion",),
    ("envs",),
    ("algo",),
    ("tasks",),
    ("analysis",),
    ("scripts",),
)
RANK = {name: i for i, names in enumerate(LAYERS) for name in names}


def _module_name(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _runtime_imports(tree: ast.AST, modules: set[str]) -> set[str]:
    """Package modules imported at run time (anywhere but under ``if TYPE_CHECKING:``)."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("legged_gait"))
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("legged_gait"):
            base = node.module or ""
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in modules)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def import_graph() -> dict[str, set[str]]:
    """module -> the package modules it imports at run time."""
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    modules = set(paths)
    return {m: _runtime_imports(ast.parse(p.read_text()), modules) & modules - {m} for m, p in paths.items()}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_every_layer_is_listed_in_the_doc_and_here():
    on_disk = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir() if p.suffix == ".py" or p.is_dir()}
    on_disk -= {"__init__", "__pycache__"}
    assert on_disk == set(RANK), "a package folder or module is missing from LAYERS (and docs/architecture.md)"
    doc = (REPO / "docs" / "architecture.md").read_text()
    listed = re.findall(r"^\| `legged_gait/(\w+)(?:/|\.py)` \|", doc, re.M)
    assert listed == [name for names in reversed(LAYERS) for name in names], "docs/architecture.md's layer table"


def test_imports_only_go_down():
    upward = []
    for module, imported in import_graph().items():
        src = _layer(module)
        if src not in RANK:  # legged_gait/__init__.py
            continue
        for target in imported:
            dst = _layer(target)
            if dst == src or dst not in RANK:
                continue
            if RANK[dst] >= RANK[src]:  # the same floor (other than itself) or above
                upward.append(f"{module} -> {target}")
    assert not upward, "imports that do not go down the layers:\n" + "\n".join(sorted(upward))


def test_no_import_circle():
    graph = import_graph()
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n) :] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "import circles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_envs_import_no_learner_and_sim_builds_no_subclass():
    graph = import_graph()
    assert not any(t.startswith("legged_gait.algo") for m, ts in graph.items() if _layer(m) == "envs" for t in ts)
    batch_sim = ast.parse((PACKAGE / "sim" / "batch_sim.py").read_text())
    assert not any(isinstance(n, ast.FunctionDef) and n.name == "__new__" for n in ast.walk(batch_sim))
