"""The API reference builds (pdoc, scripts/build_api_docs.py) without a warning, and documents every
public name of the package's top level with its docstring, so the reference cannot rot."""

from __future__ import annotations

import html
import inspect
import re
import warnings
from pathlib import Path

import pytest

import scaling_plane
from scripts import build_api_docs

pytestmark = pytest.mark.slow  # builds the whole API reference with pdoc once


def text(page: Path) -> str:
    return html.unescape(re.sub(r"<[^>]+>", " ", page.read_text(encoding="utf-8")))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("api")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # pdoc warns of unresolvable modules and duplicates
        pages = build_api_docs.build(out)
    return out, pages


def test_the_reference_builds_without_warnings_and_covers_every_layer(reference):
    out, pages = reference
    names = {p.relative_to(out).as_posix() for p in pages}
    for layer in build_api_docs.LAYERS:
        assert f"scaling_plane/{layer}.html" in names
    assert {"scaling_plane/analysis/sweep.html", "scaling_plane/policies/local_search.html",
            "scaling_plane/model/scenario.html", "scaling_plane.html"} <= names
    assert not any(n.startswith("scaling_plane/ui") for n in names), "the Streamlit face is not API"


def test_every_top_level_name_is_documented_with_its_docstring(reference):
    top = " ".join(text(reference[0] / "scaling_plane.html").split())
    for name in scaling_plane.__all__:
        obj = getattr(scaling_plane, name)
        assert re.search(rf"\b{re.escape(name)}\b", top), name
        doc = inspect.getdoc(obj) if (inspect.isclass(obj) or inspect.isfunction(obj)) else None
        if doc:
            first = " ".join(doc.split("\n\n")[0].split())[:60]
            assert " ".join(re.sub(r"`", "", first).split()) in top.replace("`", ""), (name, first)
