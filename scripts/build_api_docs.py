"""Build the API reference (HTML, with pdoc) of the core package: every public module of the model,
data, policies, analysis and figures layers and the command line; not the Streamlit face (ui/),
whose page modules run when imported.

    python3 scripts/build_api_docs.py [--out docs/api]

The test command builds it too (tests/project/test_api_docs.py), so a docstring that breaks it fails CI.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pdoc  # noqa: E402

LAYERS = ("model", "data", "policies", "analysis", "figures")


def modules() -> list[str]:
    """The package, each layer and each public module in it, and the CLI.

    pdoc walks a package's submodules itself unless the package lists its names in `__all__`
    (policies and figures re-export theirs): those submodules are named here.
    """
    names = ["scaling_plane"]
    for layer in LAYERS:
        names.append(f"scaling_plane.{layer}")
        package = importlib.import_module(f"scaling_plane.{layer}")
        getattr(package, "load_all", lambda: None)()  # a package that resolves its names lazily binds them
        if hasattr(package, "__all__"):
            names += [f"{package.__name__}.{m.name}" for m in pkgutil.iter_modules(package.__path__)
                      if not m.name.startswith("_")]
    return [*names, "scaling_plane.cli"]


def build(out: Path) -> list[Path]:
    pdoc.render.configure(docformat="markdown", footer_text="Scaling Plane", search=True)
    pdoc.pdoc(*modules(), output_directory=out)
    return sorted(out.rglob("*.html"))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "api")
    pages = build(ap.parse_args().out)
    print(f"wrote {len(pages)} pages to {ap.parse_args().out}")
