"""Findings: the outcome of one check on one file, and the report that collects them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Mapping

__all__ = ["Status", "Finding", "ValidationReport"]

Status = Literal["pass", "fail", "warn", "skip"]


@dataclass(frozen=True)
class Finding:
    """One check applied to one file.

    Attributes
    ----------
    file : str
        The file checked (as given on the command line).
    check : str
        Check name, e.g. ``"sampling_rate"``.
    version : int
        Check version: bumped whenever its logic or defaults change, so CI history stays comparable.
    status : {"pass", "fail", "warn", "skip"}
        ``skip`` means not applicable (the channels it needs are absent).
    message : str
        One line for people.
    value, limit : float or str, optional
        What was measured and the limit it was held to.
    unit : str
        Unit of value and limit (SI).
    line : int, optional
        1-based line of the file the finding points at (CSV files), for annotations.
    location : str, optional
        Any other place: ``"byte 4096"``, ``"t = 1.250 s"``, ``"table IMU[0]"``.
    channel : str, optional
        ``"table/column"`` concerned.
    details : mapping, optional
        Further named figures of the check (JSON-ready: numbers, strings, or a mapping of them), e.g. the
        fraction of each marker's frames under water for ``gaps``.
    """

    file: str
    check: str
    version: int
    status: Status
    message: str
    value: float | str | None = None
    limit: float | str | None = None
    unit: str = ""
    line: int | None = None
    location: str | None = None
    channel: str | None = None
    details: Mapping[str, Any] | None = None

    @property
    def check_id(self) -> str:
        """``<check>@<version>``, the check's name in JUnit XML and annotations."""
        return f"{self.check}@{self.version}"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form of the finding."""
        out = {k: getattr(self, k) for k in ("file", "check", "version", "status", "message", "value",
                                              "limit", "unit", "line", "location", "channel")}
        if self.details:
            out["details"] = dict(self.details)
        return out


@dataclass
class ValidationReport:
    """All findings of one ``suwave validate`` run."""

    findings: list[Finding] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0

    @property
    def failed(self) -> list[Finding]:
        """The failed findings."""
        return [f for f in self.findings if f.status == "fail"]

    @property
    def exit_code(self) -> int:
        """0 when every check passed (warnings and skips allowed), 1 when any failed."""
        return 1 if self.failed else 0

    def counts(self) -> dict[str, int]:
        """Number of findings per status (pass, fail, warn, skip)."""
        out = {"pass": 0, "fail": 0, "warn": 0, "skip": 0}
        for f in self.findings:
            out[f.status] += 1
        return out

    def by_file(self) -> dict[str, list[Finding]]:
        """The findings grouped by file (every validated file, even without findings)."""
        out: dict[str, list[Finding]] = {name: [] for name in self.files}
        for f in self.findings:
            out.setdefault(f.file, []).append(f)
        return out

    def to_dict(self) -> dict[str, Any]:
        """The ``suwave validate --json`` document."""
        return {
            "passed": self.exit_code == 0,
            "exit_code": self.exit_code,
            "counts": self.counts(),
            "files": self.files,
            "elapsed_s": self.elapsed_s,
            "findings": [f.to_dict() for f in self.findings],
        }

    def text(self, verbose: bool = False) -> str:
        """Human-readable: one line per failure/warning (every finding with ``verbose``) and a summary."""
        lines = []
        for f in self.findings:
            if f.status in ("fail", "warn") or verbose:
                where = f.file + (f":{f.line}" if f.line else "") + (f" ({f.location})" if f.location else "")
                lines.append(f"{f.status.upper():4s} {f.check_id:22s} {where}: {f.message}")
        c = self.counts()
        lines.append(f"{len(self.files)} files, {len(self.findings)} checks: {c['pass']} passed, "
                     f"{c['fail']} failed, {c['warn']} warnings, {c['skip']} not applicable "
                     f"({self.elapsed_s:.1f} s)")
        return "\n".join(lines)
