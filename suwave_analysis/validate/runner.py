"""Run every enabled check on every file: the library behind ``suwave validate``."""

from __future__ import annotations

import time
from os import PathLike
from pathlib import Path
from typing import Callable, Iterable

from . import checks_data  # noqa: F401  (registers the data checks)
from .checks import CHECKS, Check, Emit
from .findings import Finding, ValidationReport
from .rules import Rules, load_rules
from .target import Target, collect_targets

__all__ = ["validate"]

Progress = Callable[[int, int, str], None]


def _segment_label(t: Target) -> str | None:
    seg = getattr(t.trial, "segment", None)
    return None if seg is None else str(seg.label)


def _duplicates(targets: list[Target], rules: Rules) -> list[Finding]:
    """Same content hash twice in one run: the later files fail, naming the first (the segments of one log share
    its hash: a segment repeats only as the same segment)."""
    seen: dict[tuple[str, str | None], Target] = {}
    out = []
    dup = Check("duplicate", 1, ("any",), "file content", lambda *a: None, needs_recording=False)
    for t in targets:
        settings = rules.get(t.kind, "duplicate")
        if not settings.get("enabled", True):
            continue
        emit = Emit(t, dup, str(settings.get("severity", "fail")))
        digest = t.recording.sha256 if t.recording is not None else None
        if digest is None:
            emit.skip("not applicable: the file could not be read")
        elif (digest, _segment_label(t)) in seen:
            emit.fail(f"same content (sha256 {digest[:12]}…) as {seen[digest, _segment_label(t)].display}",
                      value=digest[:16])
        else:
            seen[digest, _segment_label(t)] = t
            emit.ok(f"unique content (sha256 {digest[:12]}…)")
        out += emit.findings
    return out


def validate(
    paths: Iterable[str | PathLike[str]],
    rules: Rules | str | PathLike[str] | None = None,
    baseline: str | PathLike[str] | None = None,
    progress: Progress | None = None,
    segment: str | None = None,
) -> ValidationReport:
    """Validate files and campaign directories.

    Parameters
    ----------
    paths : iterable of path-like
        Files or campaign directories (recursed).
    rules : Rules or path, optional
        Rules object or TOML file; the packaged defaults otherwise.
    baseline : path, optional
        A ``results.json`` of ``suwave run`` or a ``suwave fit --json`` output: enables the model gates.
    progress : callable, optional
        ``progress(done, total, file)`` after each file.
    segment : str, optional
        Flight logs: validate these segments (``"impact2"``, ``"impact1-4,thrust"``), each as a trial of its kind,
        instead of the log as a whole (``LOG#SELECTOR`` paths choose per log, and win).

    Returns
    -------
    ValidationReport
        ``.exit_code`` is 0 when every check passed and 1 when any failed.
    """
    t0 = time.perf_counter()
    rules = rules if isinstance(rules, Rules) else load_rules(rules)
    targets = collect_targets(list(paths), segment)
    report = ValidationReport(files=[t.display for t in targets])
    for i, target in enumerate(targets):
        for check in CHECKS.values():
            settings = rules.get(target.kind, check.name)
            if settings.get("enabled", True):
                report.findings += check.run(target, settings)
        if progress:
            progress(i + 1, len(targets), target.display)
    report.findings += _duplicates(targets, rules)
    if baseline is not None or rules.enabled(None, "missing_effect"):
        from .checks_model import model_gates

        report.findings += model_gates(targets, rules, Path(baseline) if baseline else None)
    report.elapsed_s = time.perf_counter() - t0
    return report
