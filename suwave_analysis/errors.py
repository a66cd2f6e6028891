"""The error hierarchy.

Every error the package raises on purpose is a :class:`SuwaveError`. Each subclass also inherits the
builtin a caller would naturally catch (``ValueError`` for bad input, ``KeyError`` for a missing
channel, ...), keeps its structured fields as attributes, pickles (batch workers send errors back
across processes) and formats a one-line message that says *where* (file, line or byte offset,
time), *what was found* and *what was expected*.

>>> err = FormatError("trial.csv", "row 5", found="'abc'", expected="a number")
>>> str(err)
"trial.csv: row 5: found 'abc', expected a number"
>>> isinstance(err, ValueError)
True
"""

from __future__ import annotations

from os import PathLike
from typing import Any

__all__ = [
    "SuwaveError",
    "InputError",
    "FormatError",
    "UnknownFormatError",
    "SchemaError",
    "ChannelNotFoundError",
    "ParameterError",
    "ModelError",
    "FitError",
    "UnknownKindError",
    "PipelineError",
]


class SuwaveError(Exception):
    """Base of every error raised by suwave-analysis.

    Parameters
    ----------
    message : str
        What went wrong, in one line.
    **fields
        Structured context (``path``, ``location``, ``found``, ``expected``, ``trial``, ...), kept as
        attributes so that programs need not parse the message.
    """

    def __init__(self, message: str, **fields: Any) -> None:
        super().__init__(message)
        self.message = message
        self.fields = fields
        for key, value in fields.items():
            setattr(self, key, value)

    def __reduce__(self):  # pickle through the generic constructor, whatever the subclass signature
        return (_rebuild, (type(self), self.message, self.fields))

    def __str__(self) -> str:
        return self.message


def _rebuild(cls: type[SuwaveError], message: str, fields: dict[str, Any]) -> SuwaveError:
    err = SuwaveError.__new__(cls)
    SuwaveError.__init__(err, message, **fields)
    return err


def _where(path: str | PathLike[str] | None, location: str | None) -> str:
    parts = [str(p) for p in (path, location) if p not in (None, "")]
    return ": ".join(parts)


class InputError(SuwaveError, ValueError):
    """An input file (or its content) is not what it must be.

    Parameters
    ----------
    path : str or PathLike
        The file.
    location : str, optional
        Where in it: ``"line 12"``, ``"row 5, column 'Thrust (N)'"``, ``"byte 4096"``, ``"t = 1.25 s"``.
    found : str, optional
        What was found there.
    expected : str, optional
        What was expected instead.
    problem : str, optional
        A short description used when found/expected do not say it all.
    """

    def __init__(
        self,
        path: str | PathLike[str] | None,
        location: str | None = None,
        *,
        found: str | None = None,
        expected: str | None = None,
        problem: str | None = None,
        **fields: Any,
    ) -> None:
        bits = [b for b in (_where(path, location), problem) if b]
        detail = ", ".join(
            b for b in (f"found {found}" if found is not None else None,
                        f"expected {expected}" if expected is not None else None) if b
        )
        message = ": ".join(bits + ([detail] if detail else []))
        super().__init__(
            message,
            path=None if path is None else str(path),
            location=location,
            found=found,
            expected=expected,
            problem=problem,
            **fields,
        )


class FormatError(InputError):
    """The file is of a known format but its content is malformed."""


class UnknownFormatError(InputError):
    """No registered ingester recognises the file."""


class SchemaError(InputError):
    """A TOML document (sidecar, campaign, pipeline, rules) breaks its schema: unknown key, wrong type."""


class ChannelNotFoundError(SuwaveError, KeyError):
    """A table or channel that a caller asked for is not in the recording.

    Parameters
    ----------
    name : str
        What was asked for.
    available : sequence of str
        What there is.
    where : str, optional
        The recording (path) or table searched.
    """

    def __init__(self, name: str, available: Any = (), where: str | None = None) -> None:
        avail = sorted(available)
        shown = ", ".join(avail[:20]) + (" ..." if len(avail) > 20 else "")
        prefix = f"{where}: " if where else ""
        super().__init__(
            f"{prefix}no channel or table {name!r}; available: {shown or 'none'}",
            name=name, available=tuple(avail), where=where,
        )

    __str__ = SuwaveError.__str__  # KeyError would add quotes


class ParameterError(SuwaveError, ValueError):
    """A model parameter is unknown, out of its bounds, has bad bounds, or clashes with another."""


class ModelError(SuwaveError, RuntimeError):
    """A model cannot be built or simulated (bad effect, integration failure)."""


class UnknownKindError(SuwaveError, ValueError):
    """A trial or model kind that no module of ``suwave_analysis.kinds`` declares.

    Parameters
    ----------
    kind : str
        What was asked for.
    available : sequence of str
        The registered kinds.
    where : str, optional
        Who asked (a file, a command, a model).
    """

    def __init__(self, kind: Any, available: Any = (), where: str | None = None) -> None:
        avail = tuple(sorted(available))
        prefix = f"{where}: " if where else ""
        super().__init__(f"{prefix}unknown kind {kind!r}; expected one of {', '.join(map(repr, avail)) or 'none'}",
                         kind=kind, available=avail, where=where)


class FitError(SuwaveError, RuntimeError):
    """A fit cannot be run or did not converge; names the trial and what is missing."""


class PipelineError(SuwaveError, RuntimeError):
    """A pipeline run failed as a whole (not a single trial, which is reported and skipped)."""
