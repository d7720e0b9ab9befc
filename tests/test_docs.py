"""docs/architecture.md stays true: every file it names exists and every ``file: name`` it cites is defined there."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "architecture.md"


def _defined(path: Path) -> set[str]:
    """Top-level functions/classes/assignments and the methods of classes (as ``Class.method`` and ``method``)."""
    names: set[str] = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            names.add(node.name)
        if isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    names |= {item.name, f"{node.name}.{item.name}"}
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    names.add(f"{node.name}.{item.target.id}")
        if isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names |= {t.id for t in targets if isinstance(t, ast.Name)}
    return names


def _resolve(ref: str) -> Path:
    p = ROOT / ref
    return (
        p
        if p.exists() or ref.startswith(("legged_gait/", "resources/", "tests/", "docs/"))
        else ROOT / "legged_gait" / ref
    )


def test_architecture_doc_names_only_real_files_and_symbols():
    text = DOC.read_text()
    refs = re.findall(r"`([\w/]+\.(?:py|xml|npz|md))(?::\s*([^`]+))?`", text)
    assert len(refs) > 30  # the equation table is there
    missing = []
    for ref, symbols in refs:
        path = _resolve(ref)
        if not path.exists():
            missing.append(ref)
            continue
        if symbols and path.suffix == ".py":
            defined = _defined(path)
            missing += [f"{ref}: {s}" for s in (x.strip() for x in symbols.split(",")) if s not in defined]
    assert not missing, f"docs/architecture.md cites what does not exist: {missing}"


USER_DOCS = ("README.md", "docs/training.md", "docs/results/gpu_gaits/README.md")


def test_user_docs_describe_training_on_any_gpu_machine_not_the_projects_infrastructure():
    """Notes about this project's own build infrastructure (the package bundle, its device tool, a folder beside
    the repository) live in docs/contributing.md, which names no path outside the repository (issue 34, item 7)."""
    for doc in USER_DOCS:
        text = (ROOT / doc).read_text().lower()
        for phrase in ("../shared", "shared/gpu", "device tool", "package bundle", "bundle installed"):
            assert phrase not in text, f"{doc} mentions {phrase!r}: that belongs in docs/contributing.md"
    training = (ROOT / "docs" / "training.md").read_text()
    assert "### Training on a GPU machine" in training and "docs/contributing.md" in training
    contributing = (ROOT / "docs" / "contributing.md").read_text()
    assert "Running a piece" in contributing and "package bundle" in contributing
    outside = re.findall(r"(?<![\w.])(\.\./[\w./-]+|/tmp/[\w./-]*|/work/[\w./-]*|~/[\w./-]+)", contributing)
    assert not outside, f"docs/contributing.md names paths outside the repository: {outside}"
