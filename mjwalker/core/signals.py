"""Termination signals handled like Ctrl-C.

Inside :func:`handled`, SIGTERM (what ``timeout``, CI runners and ``docker stop`` send) and SIGHUP
(a closed terminal) raise :class:`Terminated`, a ``KeyboardInterrupt``, so every path that cleans
up after Ctrl-C (no partial files, ``learn --out`` saving what was learnt) runs for them too.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

HANDLED = (signal.SIGTERM, signal.SIGHUP)
_received: list[int] = []  # the signal that ended the current block, if any


class Terminated(KeyboardInterrupt):
    """Raised by SIGTERM or SIGHUP inside :func:`handled`."""


def _raise(signum: int, frame: object) -> None:
    for other in HANDLED:  # one is enough: let the cleanup it starts finish
        signal.signal(other, signal.SIG_IGN)
    _received.append(signum)
    raise Terminated(signal.Signals(signum).name)


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`Terminated` inside the block (main thread only)."""
    _received.clear()
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, _raise) for signum in HANDLED}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back inside the block: one that comes meanwhile acts, with
    the handler it would have met, as the block ends. For steps that must not be cut in two, such
    as creating a temporary file or starting a child process and taking charge of it. (Python runs
    signal handlers in the main thread only, so elsewhere there is nothing to hold back.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    held = (signal.SIGINT, *HANDLED)
    previous = {signum: signal.signal(signum, lambda n, _: pending.append(n)) for signum in held}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)
        for signum in pending:
            signal.raise_signal(signum)


def exit_code() -> int:
    """The shell's code for the signal that ended the block: 128 + its number (SIGINT: 130)."""
    return 128 + (_received[-1] if _received else signal.SIGINT)


def name() -> str:
    """The signal that ended the block, as a name ("SIGINT" for Ctrl-C)."""
    return signal.Signals(_received[-1]).name if _received else "SIGINT"
