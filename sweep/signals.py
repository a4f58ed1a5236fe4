"""SIGINT and SIGTERM held back where an exception raised by their handler would do harm:
inside numba's compiler and its cache (a KeyboardInterrupt there is swallowed by a
callback and leaves a half-built library that fails later with "no compiled object
yet"), and in calls that must finish once begun (a kernel's dispatch, which can crash
with signal 11; a cluster half started).

A held signal is recorded by a handler that only notes it, and sent again once the
outermost hold ends, to the handler that was there before.  Masking the signal instead
would not do: a process with other threads (numba's workers, Dask's, a test runner's)
gets it in one of them, and Python runs its handler in the main thread all the same.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

#: The signals that end a command.
HELD = (signal.SIGINT, signal.SIGTERM)
#: The exit status of a command ended by a signal: the shell's 128 + its number.
SIGNAL_STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}

_depth = 0  # how many holds are open in the main thread
_before: dict[int, object] = {}  # the handlers the outermost hold replaced
_pending: list[int] = []  # the signals that came while held, in order


def _note(signum, frame) -> None:
    _pending.append(signum)


def _hold() -> None:
    global _depth
    _depth += 1
    if _depth == 1:
        _pending.clear()
        _before.update({sig: signal.signal(sig, _note) for sig in HELD})


def _release() -> None:
    global _depth
    _depth -= 1
    if _depth == 0:
        for sig, handler in _before.items():
            signal.signal(sig, handler)
        _before.clear()
        if _pending:
            signal.raise_signal(_pending[0])


def _in_main_thread() -> bool:
    """Python runs signal handlers in the main thread only (and sets them only there)."""
    return threading.current_thread() is threading.main_thread()


@contextmanager
def signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM held back for the block when it runs in the main thread; blocks
    nest, and the first signal that came is delivered when the outermost one ends."""
    if not _in_main_thread():
        yield
        return
    _hold()
    try:
        yield
    finally:
        _release()


def hold_signals_while_compiling() -> None:
    """Hold the signals while numba's compiler lock is held in the main thread (it is
    taken around every compilation and every load from the cache on disk, and again
    inside); registered once per process by the modules that define jitted functions,
    when they are imported."""
    global _registered
    if _registered:
        return
    from numba.core import event

    class HeldWhileCompiling(event.Listener):
        def on_start(self, _):
            if _in_main_thread():
                _hold()

        def on_end(self, _):
            if _in_main_thread() and _depth > 0:
                _release()

    event.register("numba:compiler_lock", HeldWhileCompiling())
    _registered = True


_registered = False


def end_at_once_on_signals(prog: str) -> None:
    """Until a command sets its own handlers, SIGINT and SIGTERM end the process at once
    with one line and 128 + the signal: a console command calls this before it imports
    anything more (its modules, numpy, numba), so that no moment of its start ends in a
    traceback.  Nothing is open yet that would need closing."""

    def end(signum, frame):
        sys.stderr.write(f"{prog}: interrupted\n")
        sys.stderr.flush()
        os._exit(SIGNAL_STATUS[signum])

    for sig in HELD:
        signal.signal(sig, end)
