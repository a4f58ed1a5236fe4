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
