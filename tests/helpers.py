"""Small helpers shared by the tests (not references: those live in tests/baselines.py)."""

import contextlib
import io
import runpy
import sys
from pathlib import Path
from types import SimpleNamespace

from numba import njit

from sweep._kernels.record import FORCED_VIBRATION, Model
from sweep._kernels.regions import make_region


def region(k, xo, s, m, c, ffmax, f0=0.0, omega=0.0, phase=0.0, ramp=(0.0, 0.0)):
    """The kernels' region record for spring (k, xo), direction s and the given model
    constants (the springs of the model record do not enter a region's constants);
    ``ramp``: a force ramp[0] + ramp[1] t [N, N/s] instead of the harmonic one."""
    model = Model(float(m), 0.0, 0.0, 0.0, float(c), float(ffmax), float(f0), float(omega))
    return _forced_region(model, float(k), float(xo), float(s), float(phase),
                          (float(ramp[0]), float(ramp[1])))


@njit(cache=True)
def _forced_region(model, k, xo, s, phase, ramp):
    # the forcing code as a constant, as the kernels pass it (from Python numba would
    # take it for a plain integer)
    return make_region(FORCED_VIBRATION, model, k, xo, s, phase, ramp)


def run_on_terminal(cmd):
    """Start ``cmd`` with its standard error on a pseudo-terminal, as in an interactive
    shell (where progress bars are drawn): (process, the terminal's reading end)."""
    import fcntl
    import os
    import pty
    import struct
    import subprocess
    import termios

    master, slave = pty.openpty()
    # a terminal of 24 x 100 characters (a new pseudo-terminal has no size)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    return proc, master


def read_terminal(master, until=None, timeout=600.0):
    """What a pseudo-terminal received, up to the text ``until`` (or its end)."""
    import os
    import select
    import time

    deadline = time.time() + timeout
    out = b""
    while time.time() < deadline:
        ready, _, _ = select.select([master], [], [], 0.5)
        if not ready:
            continue
        try:
            data = os.read(master, 4096)
        except OSError:  # the other end closed
            break
        if not data:
            break
        out += data
        if until is not None and until.encode() in out:
            break
    return out.decode(errors="replace")


def run_command(command, *args, cwd=None):
    """A console command run in this process as its ``main(argv)``, with what it prints
    captured: an object with ``returncode``, ``stdout`` and ``stderr``, as
    ``subprocess.run(..., capture_output=True, text=True)`` returns.  ``command`` is
    ``"sweep"`` or ``"identify"``; numba's thread count is restored afterwards."""
    import numba

    from identify.cli import main as identify_main
    from sweep.cli import main as sweep_main

    main = {"sweep": sweep_main, "identify": identify_main}[command]
    out, err = io.StringIO(), io.StringIO()
    argv, threads = sys.argv, numba.get_num_threads()
    sys.argv = [command, *map(str, args)]
    try:
        with contextlib.ExitStack() as stack:
            if cwd is not None:
                stack.enter_context(contextlib.chdir(cwd))
            stack.enter_context(contextlib.redirect_stdout(out))
            stack.enter_context(contextlib.redirect_stderr(err))
            try:
                code = main([str(a) for a in args])
            except SystemExit as exit_:  # argparse's errors and --help
                code = exit_.code if isinstance(exit_.code, int) else int(exit_.code is not None)
    finally:
        sys.argv = argv
        numba.set_num_threads(threads)
    return SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


#: The scripts folder (the tests run its scripts; they import nothing from it).
SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def run_script(monkeypatch, name, *argv, as_main=True):
    """``scripts/<name>`` run as ``python scripts/<name> ARGV...`` runs it (its folder
    first on the import path, ``sys.argv`` set), in this process; with ``as_main`` False
    only loaded.  Returns the script's namespace."""
    monkeypatch.syspath_prepend(str(SCRIPTS))
    monkeypatch.setattr(sys, "argv", [name, *map(str, argv)])
    return runpy.run_path(str(SCRIPTS / name), run_name="__main__" if as_main else "<run_path>")


def measures(var) -> bool:
    """Whether a file's variable measures something, and so carries units: not a word
    (a status, a kind) and not an index (cycle, event, case, point, curve)."""
    from sweep._names import INDEX_DIMS

    return var.dtype.kind not in "OUS" and var.name not in (*INDEX_DIMS, "point", "curve")
