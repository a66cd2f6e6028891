"""The check registry: a check is a named, versioned function of a :class:`Target` and its settings.

A check declares the trial kinds it applies to; for a kind it does not apply to, or when the channels it
needs are absent, it reports ``skip`` ("not applicable") rather than failing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator, Mapping

from ..kinds.registry import declared
from .findings import Finding, Status
from .target import Target

__all__ = ["Check", "register_check", "CHECKS", "Emit", "DeclaredKinds"]


class Emit:
    """Builds findings for one (target, check) pair, with the check's severity applied to failures."""

    def __init__(self, target: Target, check: "Check", severity: str) -> None:
        self.target, self.check, self.severity = target, check, severity
        self.findings: list[Finding] = []

    def _add(self, status: Status, message: str, **kw: Any) -> None:
        self.findings.append(Finding(self.target.display, self.check.name, self.check.version, status, message, **kw))

    def fail(self, message: str, **kw: Any) -> None:
        """A failed check, downgraded to a warning when the rules set ``severity = "warn"``."""
        self._add("fail" if self.severity == "fail" else "warn", message, **kw)

    def warn(self, message: str, **kw: Any) -> None:
        """A warning (never a failure, whatever the severity)."""
        self._add("warn", message, **kw)

    def ok(self, message: str, **kw: Any) -> None:
        """A passed check."""
        self._add("pass", message, **kw)

    def skip(self, message: str) -> None:
        """A check that does not apply (``message`` says why)."""
        self._add("skip", message)


@dataclass(frozen=True)
class DeclaredKinds:
    """The trial kinds whose declaration sets ``attribute`` (:func:`~suwave_analysis.kinds.registry.declared`).

    A check's ``kinds`` for a kind-specific check (``range``, ``schema``: the kinds declaring a data layout),
    read from the registry when the check runs, so a new kind that declares it is checked too.
    """

    attribute: str

    def __iter__(self) -> Iterator[str]:
        return iter(declared(self.attribute))

    def __contains__(self, kind: object) -> bool:
        return kind in declared(self.attribute)


@dataclass(frozen=True)
class Check:
    """A registered check.

    Attributes
    ----------
    name, version : str, int
        Identity in findings and JUnit (``name@version``).
    kinds : tuple of str or DeclaredKinds
        Trial kinds it applies to (``"any"`` for all, including unknown).
    needs : str
        The data it needs, for the "not applicable" message and the docs.
    func : callable
        ``func(target, settings, emit)``; it may assume the target's recording is present unless
        ``needs_recording`` is False.
    """

    name: str
    version: int
    kinds: tuple[str, ...] | DeclaredKinds
    needs: str
    func: Callable[[Target, Mapping[str, Any], Emit], None]
    needs_recording: bool = True
    doc: str = ""

    def run(self, target: Target, settings: Mapping[str, Any]) -> list[Finding]:
        """The check's findings for ``target`` with its ``settings``: skipped when it does not apply."""
        emit = Emit(target, self, str(settings.get("severity", "fail")))
        if "any" not in self.kinds and target.kind not in self.kinds:
            emit.skip(f"not applicable to {target.kind or 'an unknown kind'} (applies to {', '.join(self.kinds)})")
        elif self.needs_recording and target.recording is None:
            emit.skip("not applicable: the file could not be read")
        else:
            self.func(target, settings, emit)
            if not emit.findings:
                emit.skip(f"not applicable: needs {self.needs}")
        return emit.findings


CHECKS: dict[str, Check] = {}


def register_check(name: str, version: int, kinds: Iterable[str] | DeclaredKinds = ("any",),
                   needs: str = "a recording", needs_recording: bool = True) -> Callable:
    """Decorator registering ``func(target, settings, emit)`` as a check.

    Parameters
    ----------
    name : str
        The check's name (a table of the rules file).
    version : int
        Its version, bumped when what it tests changes.
    kinds : iterable of str or DeclaredKinds
        The trial kinds it applies to (``"any"``, ``"flight"``, or the kinds declaring an attribute).
    needs : str
        The data it needs, for the "not applicable" message.
    needs_recording : bool
        Whether it needs the recording (a sidecar check does not).

    Returns
    -------
    callable
        The decorator (it returns the function unchanged).
    """

    def deco(func: Callable) -> Callable:
        ks = kinds if isinstance(kinds, DeclaredKinds) else tuple(kinds)
        CHECKS[name] = Check(name, version, ks, needs, func, needs_recording,
                             (func.__doc__ or "").strip().splitlines()[0] if func.__doc__ else "")
        return func

    return deco
