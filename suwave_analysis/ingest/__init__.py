"""Ingest: every supported file format into one :class:`~suwave_analysis.data.Recording` model.

One module per format registers an ingester (see :mod:`.registry`); :func:`read` detects the format
from content. Sidecars and campaigns (docs/model.md §6) are in :mod:`.campaign`.
"""

from .registry import detect, get, names, read, register

__all__ = ["read", "detect", "get", "names", "register"]
