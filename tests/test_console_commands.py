"""Each console command as a shell runs it: the installed entry point in a process of its
own, its exit status, its one-line error and the file it writes.  The rest of the suite
calls the commands' ``main(argv)`` in-process (``helpers.run_command``)."""

import subprocess
import sys
from pathlib import Path

import pytest

#: Where the install put the console scripts (beside the interpreter of the environment).
BIN = Path(sys.executable).parent


def console(name, *args, cwd):
    path = BIN / name
    assert path.exists(), f"{path} is missing: install the project (the README's commands)"
    return subprocess.run([str(path), *map(str, args)], capture_output=True, text=True,
                          timeout=600, cwd=cwd)


@pytest.mark.parametrize("command, args, needle", [
    ("sweep", ["simulate", "--c", "-1"], "sweep simulate: error: c must be >= 0"),
    ("sweep", ["map", "missing.toml"], "sweep map: error: cannot read sweep file"),
    ("sweep", ["response", "missing.toml"], "sweep response: error: cannot read sweep file"),
    ("sweep", ["continue", "missing.toml"], "sweep continue: error: cannot read sweep file"),
    ("sweep", ["plot", "missing.nc"], "sweep plot: error:"),
    ("identify", ["missing.csv", "--m", "1"], "identify: error:"),
])
def test_a_bad_input_is_one_line_exit_2_and_no_file(tmp_path, command, args, needle):
    res = console(command, *args, "-o", "out.nc" if command == "sweep" else "out.json",
                  cwd=tmp_path)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and lines[0].startswith(needle), res.stderr
    assert not list(tmp_path.iterdir())


def test_a_run_its_picture_and_its_fit_from_the_shell(tmp_path):
    res = console("sweep", "simulate", "--c", "0.1", "--ffmax", "0.2", "--x0", "3",
                  "--t-end", "10", "-o", "run.nc", cwd=tmp_path)
    assert res.returncode == 0 and (tmp_path / "run.nc").exists(), res.stderr
    res = console("sweep", "plot", "run.nc", "-o", "run.png", cwd=tmp_path)
    assert res.returncode == 0 and (tmp_path / "run.png").stat().st_size > 10_000, res.stderr
    res = console("identify", "run.nc", "-o", "fit.json", cwd=tmp_path)
    assert res.returncode == 0 and (tmp_path / "fit.json").exists(), res.stderr
    assert "ffmax" in res.stdout


#: Runs long enough to be interrupted at any of the moments of the test, and each one's
#: definition file (none: the command's flags say it all).
LONG_RUNS = {
    "sweep map": (["map", "long.toml", "--threads", "1"],
                  "[sweep]\nx0 = {start = 1.5, stop = 5.0, num = 2000}\n"
                  "[run]\nt_end = 100.0\ndt = 1e-4\nmethod = 'rk4'\n"),
    "sweep simulate": (["simulate", "--f0", "1", "--omega", "1.3", "--c", "0.05", "--ffmax",
                        "0.05", "--t-end", "1e6", "--events-only"], None),
    "sweep response": (["response", "long.toml", "--threads", "1"],
                       "[params]\nf0 = 1.0\nc = 0.2\nffmax = 0.1\n"
                       "[sweep]\nomega = {start = 0.5, stop = 4.0, num = 3000}\n"),
    "sweep continue": (["continue", "long.toml"],
                       "[params]\nf0 = 1.0\nc = 0.2\nffmax = 0.1\n"
                       "[continuation]\nparameter = 'omega'\nstart = 4.0\nstop = 0.5\n"
                       "step = 0.0002\nmax_points = 100000\n"
                       "[sweep]\nl = [0.0, 0.25, 0.5, 0.75, 1.0, 1.5]\n"),
    "identify": (["record.csv", "--m", "1", "--intervals", "bootstrap", "--n-boot", "2000"],
                 None),
}


def _noisy_free_record(path):
    import numpy as np

    from sweep import Params, simulate

    ds = simulate(Params(m=1.0, k1=4.0, k2=8.0, l=0.5, c=0.1, ffmax=0.1), 3.0, t_end=20.0)
    rng = np.random.default_rng(0)
    x, a = (s + 0.01 * np.std(s) * rng.standard_normal(s.size) for s in (ds.x.values,
                                                                        ds.a.values))
    np.savetxt(path, np.column_stack([ds.t.values, x, a]), delimiter=",",
               header="t,x,a", comments="")


@pytest.mark.slow
@pytest.mark.parametrize("name", list(LONG_RUNS))
def test_a_signal_at_any_moment_ends_a_command_in_one_line(tmp_path, name):
    """SIGINT and SIGTERM 0.2, 0.5, 1, 2 and 5 s into each command, as a shell starts
    it (from its first moment, while Python imports the command's modules, through
    compilation or a cache load, to the run): exit 130 or 143, the one line
    "... interrupted" at the end, no traceback, no signal 11, no file left."""
    import signal
    import time

    args, definition = LONG_RUNS[name]
    if definition is not None:
        (tmp_path / "long.toml").write_text(definition)
    if name == "identify":
        _noisy_free_record(tmp_path / "record.csv")
    before = sorted(p.name for p in tmp_path.iterdir())
    command = name.split()[0]
    out = "out.nc" if command == "sweep" else "out.json"
    for sig, status in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        for delay in (0.2, 0.5, 1.0, 2.0, 5.0):
            proc = subprocess.Popen([str(BIN / command), *args, "-o", out], cwd=tmp_path,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                    text=True)
            time.sleep(delay)
            assert proc.poll() is None, (name, delay, "ended before the signal")
            proc.send_signal(sig)
            _, err = proc.communicate(timeout=120)
            assert proc.returncode == status, (name, sig, delay, proc.returncode, err[-2000:])
            # what came before (a compile notice) stays; the end is one line
            assert err.strip().splitlines()[-1].endswith(": interrupted"), (name, sig, delay,
                                                                          err[-2000:])
            assert "Traceback" not in err and "Fatal" not in err, (name, sig, delay, err)
            assert sorted(p.name for p in tmp_path.iterdir()) == before, (name, sig, delay)
