"""SIGTERM handled as Ctrl-C: what ``timeout``, batch schedulers and ``kill`` send stops a run
the way Ctrl-C does (a :class:`KeyboardInterrupt`, which py-pde's Controller turns into a clean
stop), and the caller can tell which of the two it was."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

#: Exit codes of a process stopped by a signal, as a shell reports them (128 + number).
EXIT_CODES = {"SIGINT": 128 + signal.SIGINT, "SIGTERM": 128 + signal.SIGTERM}


class Terminated(KeyboardInterrupt):
    """Raised by SIGTERM where Ctrl-C raises KeyboardInterrupt."""


def interrupt_name(err: BaseException | None) -> str:
    """``"SIGTERM"`` for a :class:`Terminated`, else ``"SIGINT"`` (Ctrl-C)."""
    return "SIGTERM" if isinstance(err, Terminated) else "SIGINT"


class SignalRecord:
    """The name of the last interrupting signal seen inside :func:`sigterm_as_interrupt`."""

    def __init__(self):
        self.received: str | None = None


@contextmanager
def sigterm_as_interrupt() -> Iterator[SignalRecord]:
    """For the block, SIGTERM raises :class:`Terminated` (a KeyboardInterrupt); the previous
    handler is put back afterwards. Outside the main thread (where Python cannot set signal
    handlers) the block runs unchanged."""
    record = SignalRecord()
    if threading.current_thread() is not threading.main_thread():
        yield record
        return

    def terminate(signum, frame):
        record.received = "SIGTERM"
        raise Terminated("SIGTERM")

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield record
    finally:
        signal.signal(signal.SIGTERM, previous)
