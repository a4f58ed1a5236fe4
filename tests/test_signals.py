"""Signals held where an interrupt would do harm, and commands that end in one line when
a library swallowed the interrupt."""

import os
import signal

import numba
import pytest
from numba.core import event

from sweep.io.terminal import SIGNAL_STATUS, run_command
from sweep.signals import HELD, hold_signals_while_compiling, signals_held


def test_held_blocks_nest_and_deliver_the_first_signal_when_the_outermost_ends():
    got = []

    def handler(signum, frame):
        got.append(signum)

    previous = {sig: signal.signal(sig, handler) for sig in HELD}
    try:
        with signals_held():
            with signals_held():
                os.kill(os.getpid(), signal.SIGTERM)
            os.kill(os.getpid(), signal.SIGINT)
            assert got == []  # the inner block's end did not release the outer one
        assert got == [signal.SIGTERM]
        assert all(signal.getsignal(sig) is handler for sig in HELD)
        os.kill(os.getpid(), signal.SIGINT)
        assert got == [signal.SIGTERM, signal.SIGINT]
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def test_a_held_interrupt_in_a_session_ends_as_keyboard_interrupt():
    """With Python's own SIGINT handler (a notebook, a script) the held interrupt is the
    KeyboardInterrupt it always was, raised when the block ends."""
    # set here: a process started in the background of a shell inherits SIGINT ignored
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    done = []
    try:
        with pytest.raises(KeyboardInterrupt):
            with signals_held():
                os.kill(os.getpid(), signal.SIGINT)
                done.append(True)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)
    assert done == [True]


def test_a_signal_sent_while_numba_compiles_arrives_after_the_compilation():
    """A SIGINT sent from inside a compilation (by a listener registered after ours) is
    handled once the compiler lock is released, not inside the compiler."""
    hold_signals_while_compiling()
    order = []

    class SendWhileCompiling(event.Listener):
        def on_start(self, ev):
            order.append("compiling")
            os.kill(os.getpid(), signal.SIGINT)
            order.append("sent")

        def on_end(self, ev):
            order.append("compiled")

    def handler(signum, frame):
        order.append("handled")

    previous = signal.signal(signal.SIGINT, handler)
    try:
        @numba.njit
        def twice(x):
            return 2.0 * x

        with event.install_listener("numba:compile", SendWhileCompiling()):
            assert twice(1.5) == 3.0
    finally:
        signal.signal(signal.SIGINT, previous)
    assert order == ["compiling", "sent", "compiled", "handled"], order


def test_an_interrupt_a_library_swallowed_still_ends_the_command(capsys):
    """The KeyboardInterrupt raised in a callback whose exceptions are ignored (as numba's
    compiler ignores them): the command says nothing of it, stops at the end and exits
    130, and the next command in the same session starts uninterrupted."""
    import ctypes

    ignored = ctypes.CFUNCTYPE(None)(lambda: os.kill(os.getpid(), signal.SIGINT))
    finished = []

    def work():
        ignored()  # the handler's KeyboardInterrupt is lost at the C boundary
        finished.append(True)

    assert run_command("demo", work) == SIGNAL_STATUS[signal.SIGINT]
    assert finished == [True]
    assert capsys.readouterr().err.strip() == "demo: interrupted"
    assert run_command("demo", lambda: None) == 0


@pytest.mark.parametrize("sig", sorted(HELD))
def test_a_command_ended_by_a_signal_gives_the_shells_status(sig, capsys):
    def work():
        os.kill(os.getpid(), sig)

    assert run_command("demo", work) == 128 + sig
    assert capsys.readouterr().err.strip() == "demo: interrupted"


def test_an_interrupt_a_library_turned_into_its_own_error_ends_the_command(capsys):
    """A KeyboardInterrupt raised while a class is built (pandas' dataclasses as it
    imports) comes out as a RuntimeError: still one line and 130; the same error
    without a signal is the error it is."""
    from dataclasses import dataclass, field

    class Interrupting:
        def __set_name__(self, owner, name):
            os.kill(os.getpid(), signal.SIGINT)

    def work():
        @dataclass
        class Handles:
            created: Interrupting = field(default=Interrupting())

    assert run_command("demo", work) == SIGNAL_STATUS[signal.SIGINT]
    assert capsys.readouterr().err.strip() == "demo: interrupted"

    def failing():
        raise RuntimeError("not an interrupt")

    with pytest.raises(RuntimeError, match="not an interrupt"):
        run_command("demo", failing)
