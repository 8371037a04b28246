"""Ctrl-C during an ``auvtrack`` command: always exit status 130, never a half-written file.

:class:`InterruptGuard` is active for the duration of a command. Its SIGINT handler
records the interrupt and raises KeyboardInterrupt, which unwinds the command (the C++
core checks for signals while it integrates, so a long run stops promptly); the file
being written is then removed by :func:`auvtrack._output.output_file`, which writes every
output to a temporary name and renames it into place only when complete.

Python cannot raise out of a garbage-collection callback, a ``__del__`` method or a
weakref callback: a KeyboardInterrupt raised there is "ignored" (reported to
``sys.unraisablehook``) and the command would go on and end with status 0. The guard
therefore keeps the record, and the command's status is 130 whenever an interrupt was
recorded, however the command ended; such swallowed interrupts are not reported as
tracebacks on stderr either (the command's one-line message says it was interrupted).
After the command, :meth:`InterruptGuard.settle` stops the raising, so a second Ctrl-C
while the error message is printed is only recorded.
"""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType
from typing import Any, Optional


class InterruptGuard:
    """``with InterruptGuard() as guard:`` -- SIGINT sets ``guard.interrupted`` (and raises
    KeyboardInterrupt until :meth:`settle` is called). Installed only in the main thread
    (elsewhere Python does not deliver signals, and the guard only records KeyboardInterrupts
    swallowed as unraisable exceptions)."""

    def __init__(self) -> None:
        self.interrupted = False
        self._raising = True
        self._previous_handler: Any = None
        self._previous_hook: Any = None
        self._installed = False

    def _handler(self, signum: int, frame: Optional[FrameType]) -> None:
        self.interrupted = True
        if self._raising:
            raise KeyboardInterrupt

    def _unraisable(self, unraisable: Any) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt) or (
            isinstance(unraisable.exc_type, type)
            and issubclass(unraisable.exc_type, KeyboardInterrupt)
        ):
            self.interrupted = True  # swallowed by Python; the exit status still says so
            return
        self._previous_hook(unraisable)

    def check(self) -> None:
        """Raise KeyboardInterrupt if an interrupt was recorded (one that Python swallowed
        in a callback): the command must not report success."""
        if self.interrupted:
            raise KeyboardInterrupt

    def settle(self) -> None:
        """From now on an interrupt is only recorded (the command has ended; its status
        and message are being reported)."""
        self._raising = False

    def __enter__(self) -> InterruptGuard:
        self._previous_hook = sys.unraisablehook
        sys.unraisablehook = self._unraisable
        if (
            threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN  # e.g. nohup: respected
        ):
            self._previous_handler = signal.signal(signal.SIGINT, self._handler)
            self._installed = True
        return self

    def __exit__(self, *exc: Any) -> None:
        self._raising = False
        if self._installed:
            previous = self._previous_handler
            signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)
            self._installed = False
        sys.unraisablehook = self._previous_hook
