"""The code's shape, checked: no function over about fifty lines without its reason in its
docstring, and docs/architecture.md names every module, so the map cannot fall behind the tree."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCES = sorted([*(ROOT / "scaling_plane").rglob("*.py"), *(ROOT / "pages").glob("*.py"), ROOT / "app.py"])
LONGEST = 52
"""About fifty lines: a function longer than this says in its docstring why it stays whole."""


def test_no_function_is_long_without_a_reason():
    long = []
    for path in SOURCES:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                doc = (ast.get_docstring(node) or "").lower()
                if lines > LONGEST and "stays whole" not in doc and "long because" not in doc:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines} lines)")
    assert not long, "\n".join(long)


def test_the_architecture_page_names_every_module():
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    missing = [p.relative_to(ROOT).as_posix() for p in SOURCES
               if p.name != "__init__.py" and p.parent.name != "pages" and f"`{p.name}`" not in text
               and f"`{p.stem}`" not in text and f"{p.parent.name}/{p.name}" not in text]
    assert not missing, missing
