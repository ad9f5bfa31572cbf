"""numba, set up once for every compiled loop of the policies (`_dp`, `_kernels`).

Importing this module imports numba (about half a second with its cache): only the
code paths that pay it back do, so a small run or the CLI on a preset never loads it.
"""

from __future__ import annotations

from pathlib import Path

from ..model.cache_dir import cache_dir as user_cache_dir


def cache_dir() -> Path:
    """Where numba keeps the compiled loops unless NUMBA_CACHE_DIR says otherwise: the package's
    user cache directory (model/cache_dir.py), under numba/."""
    return user_cache_dir("numba")


import numba  # noqa: E402
from numba import njit  # noqa: E402, F401  (re-exported for the kernels)

# numba takes the cache directory of a cached function when the function is declared; a NUMBA_CACHE_DIR
# the user set wins. Nothing is changed in the environment of this or any child process.
if not numba.config.CACHE_DIR:
    numba.config.CACHE_DIR = str(cache_dir())
