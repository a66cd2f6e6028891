"""A fingerprint of the installed code, so cached results follow code edits, not only version bumps.

With an editable install the package version stays the same while the code changes; a cache keyed on
``__version__`` alone would then hand back results computed by the old code. The fingerprint hashes
every ``*.py`` and ``*.toml`` file of the package (byte-compiled files and other data are not code).
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

from .. import __version__

__all__ = ["code_fingerprint"]

_PACKAGE_DIR = Path(__file__).resolve().parent.parent
_SUFFIXES = (".py", ".toml")


@functools.lru_cache(maxsize=8)
def code_fingerprint(root: str | os.PathLike[str] | None = None) -> str:
    """``"<version>+<sha256>"`` of the package code; computed once per process and root.

    The sha256 runs over the package version, then, for every ``*.py`` and ``*.toml`` file under
    ``root`` in sorted order of its POSIX path relative to ``root``, that path and the file's bytes
    (each length-prefixed, so moving bytes between a name and a content cannot collide).

    Parameters
    ----------
    root : path, optional
        Package directory to hash; default the installed ``suwave_analysis`` directory.

    Returns
    -------
    str
        ``__version__``, ``"+"``, and 64 hex digits.
    """
    base = _PACKAGE_DIR if root is None else Path(root)
    files = sorted((p.relative_to(base).as_posix(), p) for p in base.rglob("*")
                   if p.suffix in _SUFFIXES and p.is_file())
    h = hashlib.sha256()
    version = __version__.encode("utf-8")
    h.update(len(version).to_bytes(8, "little") + version)
    for rel, path in files:
        if "__pycache__" in rel.split("/"):
            continue
        for chunk in (rel.encode("utf-8"), path.read_bytes()):
            h.update(len(chunk).to_bytes(8, "little") + chunk)
    return f"{__version__}+{h.hexdigest()}"
