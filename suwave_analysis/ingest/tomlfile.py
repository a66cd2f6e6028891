"""One reader for every TOML file the package takes: sidecars, campaigns, pipelines and rules.

:func:`read_toml` reads UTF-8 with or without a byte-order mark (files saved by Windows editors have
one) and reports a syntax error with its line and column, as
:class:`~suwave_analysis.errors.SchemaError` ``"<file>: line 3, column 9: found invalid TOML (...),
expected a TOML document"``; a file that cannot be read is an :class:`~suwave_analysis.errors.InputError`.

>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "bad.toml"
>>> _ = p.write_text("a = 1\\nb = [1, 2\\n", encoding="utf-8")
>>> read_toml(p)
Traceback (most recent call last):
...
suwave_analysis.errors.SchemaError: ...bad.toml: end of document: found invalid TOML (Unclosed array), expected a TOML document
"""

from __future__ import annotations

import re
import tomllib
from os import PathLike
from pathlib import Path
from typing import Any

from ..errors import InputError, SchemaError

__all__ = ["read_toml", "parse_toml"]

_AT = re.compile(r"\s*\(at (line (\d+), column (\d+)|end of document)\)")


def parse_toml(text: str, path: str | PathLike[str]) -> dict[str, Any]:
    """Parse TOML ``text`` read from ``path`` (named in errors); syntax errors give line and column."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = _AT.search(str(exc))
        where = None if m is None else ("end of document" if m.group(2) is None
                                        else f"line {m.group(2)}, column {m.group(3)}")
        reason = _AT.sub("", str(exc))
        raise SchemaError(path, where, found=f"invalid TOML ({reason})", expected="a TOML document") from None


def read_toml(path: str | PathLike[str], what: str = "TOML file") -> dict[str, Any]:
    """Read and parse the TOML file ``path`` (UTF-8, a byte-order mark allowed).

    Parameters
    ----------
    path : path
        The file.
    what : str
        What it is, for the message when it cannot be read (``"pipeline file"``, ``"rules file"``).

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    InputError
        The file cannot be read.
    SchemaError
        It is not UTF-8 (the byte offset given) or not TOML (line and column given).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(path, problem=f"cannot read the {what}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SchemaError(path, f"byte {exc.start}", found="bytes that are not UTF-8",
                          expected="a UTF-8 TOML file") from None
    return parse_toml(text, path)
