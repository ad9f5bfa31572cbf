"""Where the package keeps what it computes for later: one user cache directory, never the
package folder (read-only once installed)."""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir(*parts: str) -> Path:
    """$SCALING_PLANE_CACHE, else $XDG_CACHE_HOME/scaling-plane, else ~/.cache/scaling-plane;
    with `parts` appended (`cache_dir("numba")`, `cache_dir("studies")`). Nothing is created."""
    root = os.environ.get("SCALING_PLANE_CACHE") or Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "scaling-plane"
    return Path(root).joinpath(*parts)
