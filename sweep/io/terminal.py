"""What both commands share: a parser whose errors are one line (an unknown flag named
with its sub-command and the nearest known one), option values that are negative
numbers in any notation, output to a pipe that may close early, and how a command ends
on an error or a signal (one line, exit 2, 130 or 143)."""

from __future__ import annotations

import argparse
import difflib
import os
import re
import signal
import sys
from collections.abc import Callable, Sequence

from ..signals import SIGNAL_STATUS

#: A negative number in any notation argparse would take for an option (-1e-2, -.5e3).
_NEGATIVE = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.IGNORECASE)


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2, and
    that takes flags by their whole names only (``--omega`` is no abbreviation of
    ``--omega-start``: a prefix that grows ambiguous as flags are added breaks scripts)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # noqa: D102 - argparse's hook
        self.exit(2, f"{self.prog}: error: {message}\n")

    def parse_args(self, args=None, namespace=None):  # noqa: D102 - argparse's hook
        parsed, unknown = self.parse_known_args(args, namespace)
        if unknown:
            parser = self._chosen(parsed)
            flags = [f for action in parser._actions for f in action.option_strings]
            near = difflib.get_close_matches(unknown[0].split("=")[0], flags, n=1)
            parser.error(f"unrecognized arguments: {' '.join(unknown)}"
                         + (f" (did you mean {near[0]}?)" if near else ""))
        return parsed

    def _chosen(self, parsed) -> argparse.ArgumentParser:
        """The sub-command's parser the arguments chose (this one when none)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                chosen = action.choices.get(getattr(parsed, action.dest, None))
                if chosen is not None:
                    return chosen._chosen(parsed) if hasattr(chosen, "_chosen") else chosen
        return self


def join_negative_values(argv: Sequence[str]) -> list[str]:
    """``--v0 -1e-2`` as ``--v0=-1e-2``: argparse reads a token like -1e-2 as an option
    (it knows only -1 and -1.5 as numbers), so a negative number after an option that
    takes a value is joined to it."""
    out: list[str] = []
    for token in argv:
        if (out and _NEGATIVE.match(token) and out[-1].startswith("--")
                and "=" not in out[-1]):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def print_quietly(text: str) -> None:
    """Print ``text`` to standard output; a reader that closed the pipe (``| head``) ends
    it quietly (the rest goes nowhere, no traceback at exit)."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


#: The signal that ended the running command (None while none has come).
_received: int | None = None


def interrupted() -> bool:
    """Whether SIGINT or SIGTERM came while the command ran (a library may have swallowed
    the KeyboardInterrupt it raised: numba's compiler does)."""
    return _received is not None


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt again for an interrupt that a library swallowed (numba's
    compiler runs Python callbacks whose exceptions it ignores; Dask's shutdown): the
    command stops at the next such check and writes no file."""
    if interrupted():
        raise KeyboardInterrupt


def _on_signal(signum, frame):
    global _received
    _received = signum
    raise KeyboardInterrupt


def _quiet_about_interrupts(unraisable) -> None:
    """sys.unraisablehook while a command runs: the KeyboardInterrupt of a signal that
    landed in a callback whose exceptions a library ignores says nothing (it is raised
    again at the next check); anything else is reported as Python would."""
    if not (interrupted() and issubclass(unraisable.exc_type, KeyboardInterrupt)):
        sys.__unraisablehook__(unraisable)


def run_command(prog: str, work: Callable[[], None]) -> int:
    """Run ``work`` as the command ``prog``: SIGINT and SIGTERM raise KeyboardInterrupt
    inside it; a ValueError ends it with one line and status 2, an interrupt with one line
    and 130 (SIGINT) or 143 (SIGTERM).  The caller's handlers come back after it."""
    global _received
    _received = None
    handlers = {sig: signal.signal(sig, _on_signal) for sig in SIGNAL_STATUS}
    hook, sys.unraisablehook = sys.unraisablehook, _quiet_about_interrupts
    try:
        work()
        raise_if_interrupted()
    except KeyboardInterrupt:
        return _ended_by_signal(prog)
    except Exception as err:
        # a library may turn the interrupt into an error of its own: a KeyboardInterrupt
        # raised in a dataclass's __set_name__ while pandas imports is a RuntimeError
        if interrupted():
            return _ended_by_signal(prog)
        if not isinstance(err, ValueError):
            raise
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2
    finally:
        _received = None  # a later call in the same session starts uninterrupted
        sys.unraisablehook = hook
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
    return 0


def _ended_by_signal(prog: str) -> int:
    print(f"{prog}: interrupted", file=sys.stderr)
    return SIGNAL_STATUS.get(_received, SIGNAL_STATUS[signal.SIGINT])


def exit_with(status: int) -> None:
    """Leave with ``status``; after a signal at once, without the interpreter's teardown of
    numba, xarray and the libraries under them (about half a second), which a user who
    stopped the command should not wait for.  By then the command has removed its partial
    file and said that it was interrupted."""
    if status in SIGNAL_STATUS.values():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)
