"""Where numba's on-disk cache of compiled kernels goes: the user's cache directory, never the package.

numba writes ``cache=True`` functions next to their source (``__pycache__`` inside the installed
package) unless ``NUMBA_CACHE_DIR`` names another place. Files written there are not in pip's record of
the install, so ``pip uninstall`` leaves them behind, and the leftover folder then hides a later editable
install (``cannot import name '__version__' from 'suwave_analysis' (unknown location)``). This module is
imported before any ``cache=True`` function is compiled (:mod:`._kernels` imports it first) and points
numba at, in order:

1. ``NUMBA_CACHE_DIR`` when the user set it (left as it is);
2. ``$SUWAVE_CACHE_DIR/numba`` when ``SUWAVE_CACHE_DIR`` is set;
3. ``<user cache dir>/numba`` (:func:`platformdirs.user_cache_dir`, e.g. ``~/.cache/suwave-analysis/numba``).

numba keys each cached function by the full path of its source file, so an installed copy and an
editable checkout never share entries.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["ENV_VAR", "cache_dir", "configure"]

ENV_VAR = "SUWAVE_CACHE_DIR"  #: overrides the user cache directory (numba's cache goes to ``$SUWAVE_CACHE_DIR/numba``)


def cache_dir() -> Path:
    """The directory numba's cache goes to (see the module docstring for the order of precedence)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    if os.environ.get(ENV_VAR):
        return Path(os.environ[ENV_VAR]) / "numba"
    from platformdirs import user_cache_dir

    return Path(user_cache_dir("suwave-analysis", appauthor=False)) / "numba"


def configure() -> Path:
    """Point numba's cache at :func:`cache_dir` (environment for child processes, and numba's live config).

    Returns the directory. Called once at import of :mod:`._kernels`, before anything is compiled.
    """
    path = cache_dir()
    os.environ["NUMBA_CACHE_DIR"] = str(path)  # Dask workers and subprocesses inherit it
    from numba.core import config

    config.CACHE_DIR = str(path)
    return path


CACHE_DIR = configure()
