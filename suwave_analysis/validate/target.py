"""What a check looks at: one input file, read as far as it can be, with its resolved trial settings."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..data import Recording
from ..errors import SuwaveError
from ..ingest.campaign import Trial
from ..kinds.registry import kind_names

__all__ = ["Target", "collect_targets", "FLIGHT_FORMATS"]

FLIGHT_FORMATS = {"mavlink", "tlog", "dataflash", "mcap", "ulog"}
#: files in a campaign directory that are not recordings
NOT_DATA = {".toml", ".md", ".txt", ".json", ".xml", ".html", ".png", ".svg", ".pdf", ".py", ".yaml", ".yml",
            ".dumped", ".gitattributes", ".parquet"}


@dataclass
class Target:
    """One file under validation.

    Attributes
    ----------
    path : Path
        The file.
    display : str
        How findings name it (the path as the user gave it, relative where possible).
    recording : Recording or None
        The data, when it could be read.
    error : SuwaveError or None
        Why it could not be read.
    sidecar_error : SuwaveError or None
        A sidecar/campaign schema problem (the data may still have been read).
    kind : str or None
        ``takeoff``/``impact``/``thrust`` from the trial, ``flight`` for autopilot/ROS logs.
    config : mapping
        Resolved trial settings (sidecar > campaign.toml > defaults); empty when unknown.
    """

    path: Path
    display: str
    recording: Recording | None = None
    error: SuwaveError | None = None
    sidecar_error: SuwaveError | None = None
    kind: str | None = None
    config: Mapping[str, Any] = field(default_factory=dict)
    trial: Trial | None = None

    @cached_property
    def data_line0(self) -> int | None:
        """1-based line number of the first data row of a CSV file (None for binary formats)."""
        return _first_data_line(self.path)

    def line_of_row(self, row: int) -> int | None:
        """Line of the ``row``-th data row (0-based), for annotations; None when unknown."""
        first = self.data_line0
        return None if first is None else first + int(row)


_NUM = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")


def _first_data_line(path: Path) -> int | None:
    try:
        raw = path.read_bytes()[: 1 << 20]
    except OSError:
        return None
    if b"\x00" in raw[:4096]:
        return None
    text = raw.decode("utf-8-sig", errors="replace")
    for i, line in enumerate(re.split(r"\r\n|\r|\n", text), start=1):
        cells = [c for c in re.split(r"[,;\t]", line) if c.strip()]
        if len(cells) >= 2 and all(_NUM.match(c) for c in cells):
            return i
    return None


def _data_files(paths: Iterable[str | Path]) -> list[tuple[Path, str, str | None]]:
    """``(file, display, selector)`` of every data file under ``paths`` (``LOG#SELECTOR`` keeps its selector)."""
    from ..ingest.campaign import split_selector

    out = []
    for raw in paths:
        p, sel = split_selector(raw)
        if p.is_dir():
            for f in sorted(q for q in p.rglob("*") if q.is_file()):
                if f.suffix.lower() in NOT_DATA or f.name.startswith(".") or f.name == "campaign.toml":
                    continue
                out.append((f, str(f), None))
        else:
            out.append((p, str(p), sel))
    return out


def collect_targets(paths: Iterable[str | Path], segment: str | None = None) -> list[Target]:
    """Read every data file under ``paths`` (files or campaign directories) as far as possible.

    Nothing here raises for a bad file: the problem is kept on the target for the checks to report.
    Missing paths raise :class:`~suwave_analysis.errors.InputError` (a usage error, exit code 2). A flight
    log is checked whole, unless segments are chosen (``LOG#SELECTOR`` or ``segment``, a path's own selector
    winning): then each chosen segment is a target of its kind, shown as ``LOG#impact2``.
    """
    from ..errors import InputError
    from ..ingest import read
    from ..ingest.campaign import load_trials, split_selector

    targets = []
    for p in paths:
        if not split_selector(p)[0].exists():
            raise InputError(p, problem="no such file or directory", expected="a data file or campaign directory")
    files = _data_files(paths)
    if not files:  # an empty campaign must not turn CI green
        raise InputError(", ".join(str(p) for p in paths), problem="no data files found",
                         expected="at least one recording (sidecars, campaign.toml and notes are not data)")
    for path, display, sel in files:
        chosen = sel or segment
        try:
            trials, failures = load_trials([f"{path}#{chosen}" if chosen else path], on_error="collect")
        except SuwaveError as exc:
            trials, failures = [], [(path, exc)]
        if trials and getattr(trials[0], "segment", None) is not None:
            if chosen:  # the chosen segments, each a trial of its kind
                targets += [_segment_target(path, display, t) for t in trials]
                continue
            trials, failures = [], []  # a flight log is checked whole; its segments are trials of their own
        tgt = Target(path=path, display=display)
        if trials:
            trial = trials[0]
            tgt.trial, tgt.recording, tgt.kind = trial, trial.recording, trial.kind
            tgt.config = dict(trial.config)
        else:
            err = failures[0][1] if failures else None
            try:
                tgt.recording = read(path)
            except SuwaveError as exc:
                tgt.error = exc
            if tgt.recording is not None:  # the data is fine: what failed is the sidecar or the kind
                tgt.sidecar_error = err
                hint = path.parent.name if path.parent.name in kind_names() else None
                tgt.kind = hint or tgt.recording.kind  # so that the data checks still run
                if tgt.recording.format in FLIGHT_FORMATS:  # autopilot/ROS logs need no trial kind
                    tgt.kind, tgt.sidecar_error = "flight", None
        targets.append(tgt)
    return targets


def _segment_target(path: Path, display: str, trial: Trial) -> Target:
    return Target(path=path, display=f"{display}#{trial.segment.label}", recording=trial.recording, kind=trial.kind,
                  config=dict(trial.config), trial=trial)
