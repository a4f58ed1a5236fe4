"""The README's usage section runs as written: every Python block and every shell line,
in order, in three parts that each run in a fresh folder with a copy of scripts/ (the
lines the README marks ``long`` shortened as it says), and every TOML block is a valid
sweep file."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sweep.io import config

ROOT = Path(__file__).resolve().parents[1]


def _usage_blocks():
    text = (ROOT / "README.md").read_text()
    usage = text[text.index("## Using it"):text.index("## Documentation")]
    return re.findall(r"```(\w+)\n(.*?)```", usage, flags=re.S)


def _shell_lines(block):
    """The block's commands, continuation lines joined; ``long`` lines shortened."""
    joined = block.replace("\\\n", " ")
    for line in joined.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if re.search(r"#.*\blong\b", line):
            command = line.split("#")[0]
            if " simulate " in command:
                command = re.sub(r"--t-end \S+", "--t-end 100", command)
            elif " response " in command:
                command += " --max-periods 200"
            line = command
        yield line


def test_the_usage_section_has_python_shell_and_toml_blocks():
    kinds = [kind for kind, _ in _usage_blocks()]
    assert kinds.count("python") >= 2 and kinds.count("sh") >= 2 and "toml" in kinds


def test_every_toml_block_is_a_valid_sweep_file():
    for kind, block in _usage_blocks():
        if kind == "toml":
            assert config.parse(block, "the README").axes


def _writes(line):
    """The file a shell line writes (its ``-o``), or None."""
    found = re.search(r"(?:^|\s)-o\s+(\S+)", line)
    return found.group(1) if found else None


def _part(name):
    """The steps of one part of the usage section, in order: ("python", code) or ("sh",
    line).  The parts are the first Python block (the API), the first shell block (the
    sweep commands) and identification (the second Python block and the second shell
    block), which first runs the lines of the first shell block that write a file it
    reads; each runs in a folder of its own, so the three run side by side."""
    blocks = _usage_blocks()
    python = [block for kind, block in blocks if kind == "python"]
    shell = [list(_shell_lines(block)) for kind, block in blocks if kind == "sh"]
    if name == "the sweep API":
        return [("python", python[0])]
    if name == "the sweep commands":
        return [("sh", line) for line in shell[0]]
    later = python[1] + "\n".join(shell[1])
    needed = [line for line in shell[0]
              if _writes(line) and re.search(rf"(?<![\w.]){re.escape(_writes(line))}\b", later)]
    return ([("sh", line) for line in needed] + [("python", python[1])]
            + [("sh", line) for line in shell[1]])


#: What each part leaves behind, among others.
MADE = {"the sweep API": ("case_c.png", "grid.png", "big.nc", "branch.png", "curves.png",
                          "basins.png"),
        "the sweep commands": ("run.nc", "b.nc", "c.nc", "map.nc", "frf.nc", "history.png",
                               "anim.gif", "resonance.png", "bifurcation.png", "branch.nc",
                               "chaos.png", "basins.png"),
        "identification": ("data.csv", "forced.csv", "fit.json", "fit.png", "joint.json")}


def test_the_parts_hold_every_step_of_the_usage_section():
    every = []
    for kind, block in _usage_blocks():
        if kind == "python":
            every.append(("python", block))
        elif kind == "sh":
            every.extend(("sh", line) for line in _shell_lines(block))
    assert set(step for name in MADE for step in _part(name)) == set(every)
    borrowed = [step for step in _part("identification") if step in _part("the sweep commands")]
    assert [_writes(line) for _, line in borrowed] == ["run.nc", "forced.nc"]


@pytest.mark.slow
@pytest.mark.parametrize("name", list(MADE))
def test_every_block_of_the_usage_section_runs_as_written(tmp_path, name):
    shutil.copytree(ROOT / "scripts", tmp_path / "scripts")
    env = dict(os.environ, MPLBACKEND="Agg",
               PATH=os.pathsep.join([str(Path(sys.executable).parent),
                                     os.environ.get("PATH", "")]))
    for n, (kind, step) in enumerate(_part(name)):
        if kind == "python":
            script = tmp_path / f"block_{n}.py"
            script.write_text(step)
            res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                                 capture_output=True, text=True, timeout=900)
        else:
            res = subprocess.run(step, shell=True, cwd=tmp_path, env=env,
                                 capture_output=True, text=True, timeout=900)
        assert res.returncode == 0, (step, res.stderr[-2000:])
    for made in MADE[name]:
        assert (tmp_path / made).is_file(), made
