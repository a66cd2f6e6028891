"""The data files of a pipeline's inputs, their sidecars and campaigns (what the cache keys hash)."""

from __future__ import annotations

from fnmatch import fnmatch
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..errors import SuwaveError
from ..ingest.campaign import (companion_files, find_log_segments, is_flight_log, iter_data_files, segment_trials,
                               split_selector)

__all__ = ["discover", "sidecars_of", "campaign_of", "relname", "companions_of"]


def discover(inputs: Sequence[Path], exclude: Sequence[str] = ()) -> list[tuple[Path, Path]]:
    """Data files under ``inputs`` as ``(file, input_root)``, in sorted order per input.

    The rules are the campaign loader's (:func:`suwave_analysis.ingest.campaign.iter_data_files`):
    directories are recursed; sidecars, ``campaign.toml``, README/notes and hidden files are not data, nor
    are the files another file names in ``companions``.
    ``exclude`` globs are matched against the path relative to its input and against the file name.
    """
    out: list[tuple[Path, Path]] = []
    seen: set[Path] = set()
    for root in inputs:
        root = Path(root)
        base = root if root.is_dir() else root.parent
        files = iter_data_files([root])
        comps = companion_files(files)  # another trial's companion is not a trial
        for f in files:
            if f.resolve() in comps:
                continue
            f = f.resolve()
            rel = str(f.relative_to(base)) if base in f.parents else f.name
            if f in seen or any(fnmatch(rel, pat) or fnmatch(f.name, pat) for pat in exclude):
                continue
            seen.add(f)
            out.append((f, base))
    return out


def relname(path: Path, root: Path) -> str:
    """A trial's name when stems repeat: its path from above the input, without suffix."""
    try:
        return str(path.relative_to(root.parent).with_suffix("")).replace("\\", "/")
    except ValueError:
        return str(path.with_suffix("")).replace("\\", "/")


def sidecars_of(path: Path, root: Path) -> list[Path]:
    """The sidecar ``<stem>.toml`` of ``path`` and every ``campaign.toml`` from its directory up to ``/``.

    (The campaign loader takes the nearest ``campaign.toml`` at or above the file, so all are hashed.)
    """
    found = []
    side = path.with_suffix(".toml")
    if side.is_file():
        found.append(side)
    d = path.parent
    while True:
        camp = d / "campaign.toml"
        if camp.is_file():
            found.append(camp)
        if d == d.parent:
            break
        d = d.parent
    return found


def companions_of(path: Path) -> list[Path]:
    """The ``companions`` of a data file that exist.

    They are other recordings of its trial: their content is part of the trial's cache key, since the
    comparison aligns them.

    Parameters
    ----------
    path : Path
        The data file; relative companion names are taken against its folder.

    Returns
    -------
    list of Path
        The named companions that are files (none when the file's configuration cannot be resolved).
    """
    from ..ingest.campaign import resolve_config

    try:
        names = resolve_config(path, require_kind=False).config.get("companions") or ()
    except SuwaveError:
        return []
    found = [p if p.is_absolute() else path.parent / p for p in map(Path, names)]
    return [p for p in found if p.is_file()]


def campaign_of(path: Path, root: Path) -> Path:
    """The campaign a file belongs to: the nearest directory above it with a campaign.toml, else its input."""
    d = path.parent
    while d == root or root in d.parents:
        if (d / "campaign.toml").is_file():
            return d
        if d == root:
            break
        d = d.parent
    return root


def segment_units(path: Path, overrides: Mapping[str, Any], logs: dict[Path, dict[str, Any]] | None = None
                  ) -> list[tuple[Path, str | None]]:
    """``[(path, None)]`` for a lab file; for a flight log ``[(LOG#<kind><n>, "<kind><n>"), ...]``, one per
    segment its selector (``inputs.paths = ["flight.bin#impact1-4"]``, or a ``segment`` key) chooses.

    A log without segments stays one unit (its load fails with the reason). With ``logs``, each flight log
    read gets its :func:`~.timeline.log_entry` there (the report's timeline).
    """
    from ..ingest import segments as seg
    from .timeline import log_entry

    base, sel = split_selector(path)
    if sel is None and not is_flight_log(base):
        return [(path, None)]
    ov = dict(overrides) or None
    try:
        loaded = find_log_segments(base, ov)
    except SuwaveError:
        return [(path, None)]
    res, rec, found = loaded
    selector = sel or res.config.get("segment")
    try:
        trials = segment_trials(base, ov, sel, loaded=loaded)
    except SuwaveError:
        trials = []
    if logs is not None:
        logs[base] = log_entry(base, rec, found, [t.segment.label for t in trials], selector, res.kind,
                               None if found else seg.refusal(rec))
    if not trials:
        return [(path, None)]
    return [(Path(f"{base}#{t.segment.label}"), t.segment.label) for t in trials]
