"""Which step a long command is in, and a heartbeat that says so on stderr.

Library code marks its long steps (``with progress.step("fitting the base model"): ...``); this costs a
lock and a list append, and nothing is printed unless a :class:`Heartbeat` runs. The ``suwave`` command runs
one: from 2 s on, every 10 s, it writes one line to stderr, ``suwave compare: 12 s, fitting the base model
(3 trials)``, on a terminal as in a CI log (plain lines, no cursor tricks). A command that draws its own live
progress display (``suwave run`` on a terminal) calls :func:`live` so that the two do not mix.
``SUWAVE_PROGRESS=0`` turns the heartbeat off.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from typing import Iterator, TextIO

__all__ = ["step", "status", "current", "live", "Heartbeat"]

_lock = threading.Lock()
_stack: list[str] = []
_live = threading.Event()


def _after_fork_in_child() -> None:
    """A forked worker (``compare.diagnose.pool``) gets a fresh lock: the heartbeat thread may have held it."""
    global _lock
    _lock = threading.Lock()


os.register_at_fork(after_in_child=_after_fork_in_child)


@contextlib.contextmanager
def step(text: str) -> Iterator[None]:
    """Mark ``text`` as the running step for the duration of the block (steps nest; the innermost shows)."""
    with _lock:
        _stack.append(text)
        depth = len(_stack)
    try:
        yield
    finally:
        with _lock:
            del _stack[depth - 1:]


def status(text: str) -> None:
    """Replace the innermost step's text (for loops: ``status(f"drop {i}/{n}")``); nothing outside a step
    (a :class:`Heartbeat` opens one), so library use without a heartbeat keeps no state."""
    with _lock:
        if _stack:
            _stack[-1] = text


def current() -> str | None:
    """The innermost running step, or None."""
    with _lock:
        return _stack[-1] if _stack else None


def live(on: bool = True) -> None:
    """Say that a live progress display is on screen (the heartbeat then stays quiet)."""
    (_live.set if on else _live.clear)()


class Heartbeat:
    """A daemon thread printing ``<name>: <elapsed> s, <step>`` every ``every`` s after ``first`` s.

    Use as a context manager around a command. Nothing is printed for commands shorter than ``first``.
    """

    def __init__(self, name: str, first: float = 2.0, every: float = 10.0, stream: TextIO | None = None) -> None:
        self.name, self.first, self.every = name, first, every
        self.stream = stream
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = 0.0

    def __enter__(self) -> "Heartbeat":
        with _lock:
            self._depth = len(_stack)
            _stack.append("running")  # the command's own step, which status() updates
        if os.environ.get("SUWAVE_PROGRESS", "1") != "0":
            self._t0 = time.monotonic()
            self._thread = threading.Thread(target=self._run, name="suwave-heartbeat", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        with _lock:
            del _stack[self._depth:]

    def _run(self) -> None:
        wait = self.first
        while not self._stop.wait(wait):
            wait = self.every
            if _live.is_set():
                continue
            what = current()
            stream = self.stream or sys.stderr
            try:
                stream.write(f"{self.name}: {time.monotonic() - self._t0:.0f} s, {what}\n")
                stream.flush()
            except (OSError, ValueError):  # a closed pipe or stream: stay quiet
                return
