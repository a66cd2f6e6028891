"""The ingester registry: one entry per file format, detected from content.

An ingester is any object with a ``name``, ``extensions``, a ``sniff(head, path)`` method returning a
confidence in [0, 1] from the first bytes of the file, and a ``read(path, **options)`` method returning
a :class:`~suwave_analysis.data.Recording` (or raising a :class:`~suwave_analysis.errors.SuwaveError`).
Built-in ingesters register themselves when their module is imported; third parties register through
the entry-point group ``suwave_analysis.ingesters``.
"""

from __future__ import annotations

import importlib
import threading
from os import PathLike
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from ..data import Recording
from ..errors import InputError, UnknownFormatError

__all__ = ["Ingester", "register", "get", "names", "detect", "read", "SNIFF_BYTES"]

SNIFF_BYTES = 8192  #: how much of a file ``sniff`` sees

# Modules of the built-in ingesters, imported on first use (keeps ``import suwave_analysis`` light).
_BUILTIN_MODULES = [
    "suwave_analysis.ingest.vicon",
    "suwave_analysis.ingest.accel",
    "suwave_analysis.ingest.thrust_stand",
    "suwave_analysis.ingest.mavlink",
    "suwave_analysis.ingest.dataflash",
    "suwave_analysis.ingest.mcap",
    "suwave_analysis.ingest.ulog",
    "suwave_analysis.ingest.matlab",
    "suwave_analysis.ingest.endaq",
]

_REGISTRY: dict[str, "Ingester"] = {}
_loaded = False


@runtime_checkable
class Ingester(Protocol):
    """What a file-format plug-in provides."""

    name: str
    extensions: tuple[str, ...]

    def sniff(self, head: bytes, path: Path) -> float:
        """Confidence in [0, 1] that ``head`` (the first :data:`SNIFF_BYTES` bytes) is this format."""

    def read(self, path: Path, **options: Any) -> Recording:
        """Read the whole file."""


def register(ingester: Ingester) -> Ingester:
    """Add an ingester under its ``name`` (a later registration of the same name replaces it)."""
    _REGISTRY[ingester.name] = ingester
    return ingester


_LOAD_LOCK = threading.RLock()  # threads (e.g. dask threaded workers) wait until loading has finished
_loading = False


def _load() -> None:
    global _loaded, _loading
    if _loaded:
        return
    with _LOAD_LOCK:  # re-entrant: a module that calls the registry while it is imported passes
        if _loaded or _loading:
            return
        _loading = True
        try:
            for mod in _BUILTIN_MODULES:
                try:
                    importlib.import_module(mod)
                except ModuleNotFoundError as exc:  # a format whose module is not in this build
                    if exc.name != mod:
                        raise
            from importlib.metadata import entry_points  # only when a format is looked up

            for ep in entry_points(group="suwave_analysis.ingesters"):
                register(ep.load()())
        finally:
            _loaded, _loading = True, False


def names() -> list[str]:
    """Registered format names."""
    _load()
    return sorted(_REGISTRY)


def get(name: str) -> Ingester:
    """The ingester registered as ``name``."""
    _load()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownFormatError(None, problem=f"unknown format {name!r}",
                                 expected=f"one of {', '.join(sorted(_REGISTRY))}") from None


def detect(path: str | PathLike[str]) -> Ingester:
    """Pick the ingester for ``path`` from its content (the extension only breaks ties)."""
    _load()
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError as exc:
        raise InputError(path, problem=f"cannot open: {exc.strerror or exc}") from None
    if not head:
        raise UnknownFormatError(path, "byte 0", found="an empty file", expected="a recording")
    ext = path.suffix.lower()
    scored = []
    for ing in _REGISTRY.values():
        score = float(ing.sniff(head, path))
        if score > 0:
            scored.append((score + (0.05 if ext in ing.extensions else 0.0), ing.name, ing))
    if not scored:
        raise UnknownFormatError(
            path, "byte 0", found=f"content starting {head[:24]!r}",
            expected=f"one of the formats {', '.join(sorted(_REGISTRY))}",
        )
    scored.sort(key=lambda s: (-s[0], s[1]))
    return scored[0][2]


def read(path: str | PathLike[str], format: str | None = None, **options: Any) -> Recording:
    """Read one file into a :class:`Recording`.

    Parameters
    ----------
    path : str or PathLike
        The file; it is opened read-only and never modified.
    format : str, optional
        Force an ingester by name instead of detecting it.
    **options
        Passed to the ingester's ``read``.

    Returns
    -------
    Recording
        What the detected (or named) format's ingester read.
    """
    ing = get(format) if format else detect(path)
    return ing.read(Path(path), **options)
