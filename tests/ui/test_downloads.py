"""A download never reruns the page.

A download button that reruns the script on click (Streamlit's default, on_click="rerun")
re-registers every figure button drawn when pressed (a callable `data`) under a new id, so a
figure button pressed while that rerun is in flight asks for an id that is gone and its file
never arrives ("Deferred file ... not found" in the server log). That was the What if page's
lost PNG: its Sweep CSV button reran the page. Nothing on a page changes when a file is
downloaded, so every download button passes on_click="ignore".
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
UI = ROOT / "scaling_plane" / "ui"
SOURCES = sorted([*UI.rglob("*.py"), *(ROOT / "pages").glob("*.py")])  # the ui layer and the page files


def reruns(source: str) -> list[int]:
    """Lines of download_button calls that do not pass on_click="ignore"."""
    bad = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", None)) == "download_button":
            ignore = [k for k in node.keywords if k.arg == "on_click" and isinstance(k.value, ast.Constant)
                      and k.value.value == "ignore"]
            if not ignore:
                bad.append(node.lineno)
    return bad


def test_the_check_catches_a_download_that_reruns():
    assert reruns('st.download_button("a", b"x")\nrow.download_button("b", b"y", on_click="rerun")') == [1, 2]
    assert reruns('st.download_button("a", b"x", on_click="ignore")') == []


def test_every_download_button_of_the_dashboard_ignores_its_click():
    found = {str(p.relative_to(ROOT)): reruns(p.read_text()) for p in SOURCES}
    assert sum("download_button" in p.read_text() for p in SOURCES) >= 6  # the walk sees the pages
    assert {f: lines for f, lines in found.items() if lines} == {}
