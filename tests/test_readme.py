"""The README's usage section runs as written: every Python block and every shell line,
in order, in a fresh folder with a copy of scripts/ (the lines the README marks ``long``
shortened as it says), and every TOML block is a valid sweep file."""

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


@pytest.mark.slow
def test_every_block_of_the_usage_section_runs_as_written(tmp_path):
    shutil.copytree(ROOT / "scripts", tmp_path / "scripts")
    env = dict(os.environ, MPLBACKEND="Agg",
               PATH=os.pathsep.join([str(Path(sys.executable).parent),
                                     os.environ.get("PATH", "")]))
    for n, (kind, block) in enumerate(_usage_blocks()):
        if kind == "python":
            script = tmp_path / f"block_{n}.py"
            script.write_text(block)
            res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                                 capture_output=True, text=True, timeout=900)
            assert res.returncode == 0, (block, res.stderr[-2000:])
        elif kind == "sh":
            for line in _shell_lines(block):
                res = subprocess.run(line, shell=True, cwd=tmp_path, env=env,
                                     capture_output=True, text=True, timeout=900)
                assert res.returncode == 0, (line, res.stderr[-2000:])
    for made in ("run.nc", "b.nc", "c.nc", "map.nc", "frf.nc", "history.png", "anim.gif",
                 "resonance.png", "bifurcation.png", "fit.json", "fit.png", "case_c.png"):
        assert (tmp_path / made).is_file(), made
