"""Trial handling shared by the thrust and impact fits: paths or Trial records in, failures collected."""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..errors import FitError, SuwaveError
from ..ingest.campaign import Trial, iter_data_files, load_trials, read_trial

__all__ = ["as_trials", "failure_dict", "nothing_fitted_reason", "name_table"]

NAME_MIN_WIDTH = 28  #: narrowest name column of a console table [characters]
NAME_MAX_WIDTH = 64  #: widest; a longer name gets a line of its own [characters]


def failure_dict(file: str, error: BaseException) -> dict[str, str]:
    """The ``{"file", "error"}`` record of a failed trial (JSON ``failures`` list)."""
    return {"file": str(file), "error": str(error)}


def as_trials(trials: Iterable[Trial | str | PathLike] | Trial | str | PathLike, kind: str,
              overrides: Mapping[str, Any] | None = None, skipped: list[tuple[str, str]] | None = None
              ) -> tuple[list[Trial], list[tuple[str, SuwaveError]]]:
    """Normalise ``trials`` to Trial records of ``kind`` plus the failures met on the way.

    Parameters
    ----------
    trials : Trial, path, or iterable of them
        Trial records are used as they are; paths (files or campaign directories) are loaded with
        :func:`~suwave_analysis.ingest.campaign.load_trials` (``on_error="collect"``). A file whose kind
        is given nowhere (no sidecar, campaign or directory name) is read as ``kind``; files of another
        kind found in a directory are skipped, named ones are failures. Trials with ``companions`` come
        back aligned (:func:`~.clocks.align_trial`); one that cannot be is a failure.
    kind : str
        ``"thrust"`` or ``"impact"``; trials of another kind are failures.
    overrides : mapping, optional
        Sidecar keys for the files loaded here.
    skipped : list, optional
        Receives ``(file, kind)`` of every trial of another kind skipped in a directory.

    Returns
    -------
    (list of Trial, list of (str, SuwaveError))
        The trials, and the files that failed with their errors.
    """
    if isinstance(trials, (str, PathLike)) or hasattr(trials, "recording"):
        trials = [trials]
    items: list[Trial] = []
    failures: list[tuple[str, SuwaveError]] = []
    paths: list[Path] = []
    for t in trials:
        if isinstance(t, (str, PathLike)):
            paths.append(Path(t))
        else:
            items.append(t)
    skip_other: set[str] = set()
    if paths:

        loaded, bad = load_trials(paths, dict(overrides or {}), on_error="collect")
        # files in a campaign directory that are of another kind are not this fit's business
        skip_other = {str(f) for p in paths if p.is_dir() for f in iter_data_files([p])}
        items.extend(loaded)
        for p, err in bad:
            # a file with no kind anywhere: the command itself says which kind it is
            try:
                items.append(read_trial(p, {**dict(overrides or {}), "kind": kind}))
            except SuwaveError as exc:
                failures.append((str(p), exc))
    kept = []
    for t in items:
        if getattr(t, "kind", kind) != kind:
            # a flight log's segments of another kind are not this fit's business either
            if str(t.path) in skip_other or getattr(t, "segment", None) is not None:
                if skipped is not None:
                    skipped.append((str(t.path), str(t.kind)))
                continue
            failures.append((str(t.path), FitError(f"{t.path}: trial kind is {t.kind!r}; expected {kind!r}",
                                                   trial=str(t.path))))
        else:
            kept.append(t)
    from .clocks import align_trials  # companions (other recordings of a trial) onto the trial's clock

    return align_trials(kept, failures), failures


def nothing_fitted_reason(kind: str, n_trials: int, failures: list[Any], skipped: list[tuple[str, str]]) -> str:
    """Why a batch gave no result, in one line (for the CLI's error when nothing could be fitted)."""
    if failures:
        return f"all {len(failures)} trial(s) failed (listed above)"
    if skipped:
        kinds: dict[str, int] = {}
        for _, k in skipped:
            kinds[k] = kinds.get(k, 0) + 1
        found = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items()))
        return f"none of the {len(skipped)} trials is a{'n' if kind[0] in 'aeiou' else ''} {kind} trial (found {found})"
    if n_trials == 0:
        return "no data files found in the given paths"
    return "no trial gave a result"


def name_table(title: str, header: str, rows: Sequence[tuple[str, str]], min_width: int = NAME_MIN_WIDTH,
               max_width: int = NAME_MAX_WIDTH) -> list[str]:
    """Lines of a console table whose first column names a trial, every name shown whole.

    Parameters
    ----------
    title, header : str
        Heading of the name column, and the rest of the heading line.
    rows : sequence of (name, cells)
        A trial's name and the rest of its line, already formatted.
    min_width, max_width : int
        The name column is as wide as the longest name within ``max_width`` (at least ``min_width``);
        a longer name is printed on a line of its own and its cells follow under an empty name.

    Returns
    -------
    list of str
        The table's lines.
    """
    w = max([min_width, len(title)] + [len(n) for n, _ in rows if len(n) <= max_width])
    lines = [f"{title:<{w}} {header}"]
    for name, cells in rows:
        if len(name) > w:
            lines.append(name)
            name = ""
        lines.append(f"{name:<{w}} {cells}")
    return lines
