"""The layer rule of ARCHITECTURE.md, checked on the source: lower layers never import higher ones.

import-linter cannot see the subpackages that setuptools maps in from the
top-level folders (tools/, graphs/, eval/) in an editable install, so this
test walks the source with ``ast`` and the same mapping pyproject.toml uses.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = {"eif_agent": "eif_agent", "tools": "eif_agent.tools", "graphs": "eif_agent.graphs",
           "prompts": "eif_agent.prompts", "eval": "eif_agent.eval"}
# low -> high; a module may import its own layer and any lower one
LAYERS = [
    ("eif_agent.errors", "eif_agent.prompts"),
    ("eif_agent.envs",),
    ("eif_agent.perception",),
    ("eif_agent.mapping",),
    ("eif_agent.models", "eif_agent.training"),
    ("eif_agent.tools",),
    ("eif_agent.graphs",),
    ("eif_agent.eval", "eif_agent.benchmarks"),
    ("eif_agent.cli",),
]


def layer_of(module: str) -> int | None:
    for i, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    return None


def modules() -> list[tuple[str, Path]]:
    out = []
    for folder, package in FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out.append((".".join([package, *parts]), path))
    return out


def imported(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return {n for n in names if n.startswith("eif_agent")}


def test_every_module_has_a_layer() -> None:
    unplaced = [m for m, _ in modules() if m != "eif_agent" and layer_of(m) is None]
    assert not unplaced, f"add these to LAYERS (and ARCHITECTURE's table): {unplaced}"


def test_no_upward_imports() -> None:
    violations = []
    for module, path in modules():
        own = layer_of(module)
        if own is None:
            continue
        for name in imported(path):
            other = layer_of(name)
            if other is not None and other > own:
                violations.append(f"{module} ({path.relative_to(ROOT)}) imports higher layer {name}")
    assert not violations, "\n".join(violations)
