"""Content-hash cache and atomic output files.

A step's cache key is the sha256 of: the sha256 of every input it reads (the data file, its sidecar
``<stem>.toml`` and every ``campaign.toml`` above it), the overrides, the step's kind, name and settings,
and the code fingerprint (:func:`.fingerprint.code_fingerprint`: the package version and a hash of the
package's code, so an edit under an editable install invalidates the cache). A rerun with the same key reuses the stored result (JSON under
``<out>/.cache/``) unless ``--force``. Failed steps are never cached, so a rerun retries them.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["atomic_write", "jsonable", "dumps", "hash_key", "Cache"]


def _file_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_FILE_MODE = _file_mode()


def atomic_write(path: str | os.PathLike[str], data: bytes | str, *, fsync: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file in the same directory, then ``os.replace``.

    A reader sees either the old file or the complete new one, never a partial file. ``fsync`` also
    flushes the bytes to disk before the rename (skipped for cache entries, which are re-validated).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, _FILE_MODE)  # mkstemp makes 0600; outputs are ordinary files (0666 minus the umask)
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def jsonable(obj: Any) -> Any:
    """Plain JSON values: numpy scalars/arrays, paths, tuples, sets; NaN and inf become None."""
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, (str, int, float, bool)) or obj is None:
        return obj
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if hasattr(obj, "to_dict"):
        return jsonable(obj.to_dict())
    return str(obj)


def dumps(obj: Any, indent: int | None = 2) -> str:
    """JSON text of ``obj`` made JSON-safe (:func:`jsonable`: NaN and infinities become null)."""
    return json.dumps(jsonable(obj), indent=indent, allow_nan=False, sort_keys=False)


def hash_key(*parts: Any) -> str:
    """sha256 of the canonical JSON of ``parts``."""
    text = json.dumps(jsonable(list(parts)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class Cache:
    """Results stored as JSON files ``<root>/<section>/<key>.json``."""

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root)

    def _path(self, section: str, key: str) -> Path:
        return self.root / section / f"{key}.json"

    def get(self, section: str, key: str) -> dict[str, Any] | None:
        """The cached value of ``key`` in ``section``, or None when absent or unreadable."""
        try:
            return json.loads(self._path(section, key).read_text(encoding="utf-8"))
        except (FileNotFoundError, json.JSONDecodeError, UnicodeDecodeError):
            return None

    def put(self, section: str, key: str, value: Mapping[str, Any]) -> None:
        """Cache ``value`` under ``key`` in ``section`` (written atomically)."""
        atomic_write(self._path(section, key), dumps(value, indent=None), fsync=False)
