"""Small helpers shared by the tests (not references: those live in scripts/baselines)."""

from sweep._kernels.record import Model
from sweep._kernels.regions import make_region


def region(k, xo, s, m, c, ffmax, f0=0.0, omega=0.0, phase=0.0, ramp=(0.0, 0.0)):
    """The kernels' region record for spring (k, xo), direction s and the given model
    constants (the springs of the model record do not enter a region's constants);
    ``ramp``: a force ramp[0] + ramp[1] t [N, N/s] instead of the harmonic one."""
    model = Model(float(m), 0.0, 0.0, 0.0, float(c), float(ffmax), float(f0), float(omega))
    return make_region(model, float(k), float(xo), float(s), float(phase),
                       (float(ramp[0]), float(ramp[1])))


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
