"""Where the dashboard keeps its studies: one SQLite file per study name, in a user cache
directory (`studies_dir()`), never the package folder.
"""

from __future__ import annotations

import re
from pathlib import Path

from ...model.cache_dir import cache_dir
from .errors import TuneError

NAME = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


def studies_dir() -> Path:
    """The package's user cache directory (model/cache_dir.py), under studies/."""
    return cache_dir("studies")


def check_name(name: str) -> str:
    if not NAME.match(name):
        raise TuneError("a study name is 1 to 64 letters, digits, '-' or '_'")
    return name


def storage_url(name: str, folder: Path | None = None) -> str:
    """One SQLite file per study (sessions writing different studies never wait on one lock)."""
    folder = folder or studies_dir()
    folder.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{(folder / f'{check_name(name)}.db').resolve()}"


def stored_studies(folder: Path | None = None) -> list[str]:
    folder = folder or studies_dir()
    return sorted(p.stem for p in folder.glob("*.db")) if folder.is_dir() else []
