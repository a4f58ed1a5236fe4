"""Seeded fuzz over the inputs people write: a small definition of each command and a
short CSV record, mutated (keys dropped, duplicated and misspelled; values of the
wrong type, huge, tiny, negative, NaN, inf and empty; files truncated, stray binary
bytes, other separators and encodings).  Every run ends with 0 or 2 (130 where a
mutation made a run too long to wait for, stopped by an interrupt), never with an
exception, and leaves no file but a whole one."""

import os
import signal

import numpy as np
import pytest

from identify.cli import main as identify_main
from sweep.cli import main as sweep_main

pytestmark = pytest.mark.slow

DEFINITIONS = {
    "map": "[params]\nc = 0.3\nffmax = 0.1\n[sweep]\nx0 = {start = 1.5, stop = 5.0, num = 6}\n"
           "l = [0.0, 1.0]\n[run]\nt_end = 10.0\ndt = 1e-3\nmax_cycles = 20\n",
    "response": "[params]\nf0 = 1.0\nc = 0.2\nffmax = 0.1\n"
                "[sweep]\nomega = {start = 1.0, stop = 3.0, num = 4}\n[run]\ntransient = 10\n",
    "continue": "[params]\nf0 = 1.0\nc = 0.2\nffmax = 0.1\nl = 0.5\n[continuation]\n"
                "parameter = 'omega'\nstart = 2.3\nstop = 2.0\nstep = 0.05\n",
}
#: Values a mutation puts in place of one.
VALUES = ['"abc"', "true", "1e308", "1e-308", "-1", "nan", "inf", "-inf", '""', "[]", "{}",
          "0", "10000000000", "[1, 2]", '"1.0"']
#: Seconds a run may take before it is stopped (an input that asks for a long run).
PATIENCE = 20


def _record() -> str:
    t = np.arange(3000) * 1e-3
    rng = np.random.default_rng(5)
    x = 2.0 * np.cos(2.0 * t) * np.exp(-0.2 * t) + 0.01 * rng.standard_normal(t.size)
    a = -4.0 * x + 0.04 * rng.standard_normal(t.size)
    return "t,x,a\n" + "".join(f"{ti!r},{xi!r},{ai!r}\n" for ti, xi, ai in
                               zip(t.tolist(), x.tolist(), a.tolist()))


def _mutate_toml(text: str, rng) -> bytes:
    lines = text.splitlines()
    i = int(rng.integers(len(lines)))
    kind = int(rng.integers(8))
    if kind == 0:  # a key or table dropped
        del lines[i]
    elif kind == 1:  # duplicated
        lines.insert(i, lines[i])
    elif kind == 2 and "=" in lines[i]:  # a key misspelled
        key, rest = lines[i].split("=", 1)
        lines[i] = key.strip()[:-1] + "x =" + rest
    elif kind in (3, 4) and "=" in lines[i]:  # a value replaced
        lines[i] = lines[i].split("=", 1)[0] + "= " + str(rng.choice(VALUES))
    elif kind == 5:  # truncated
        return "\n".join(lines).encode()[:int(rng.integers(1, len(text)))]
    elif kind == 6:  # stray bytes
        raw = "\n".join(lines).encode()
        at = int(rng.integers(len(raw)))
        return raw[:at] + bytes(rng.integers(0, 256, 4, dtype=np.uint8)) + raw[at:]
    else:  # another encoding
        return "\n".join(lines).encode("utf-16")
    return ("\n".join(lines) + "\n").encode()


def _mutate_csv(text: str, rng) -> bytes:
    lines = text.splitlines()
    kind = int(rng.integers(9))
    i = int(rng.integers(1, len(lines)))
    if kind == 0:
        lines = [line.replace(",", str(rng.choice([";", "|", " ", "\t"]))) for line in lines]
    elif kind == 1:
        cells = lines[i].split(",")
        cells[int(rng.integers(len(cells)))] = str(rng.choice(["nan", "inf", "", "abc",
                                                               "1e308", "-0"]))
        lines[i] = ",".join(cells)
    elif kind == 2:  # a row cut short
        lines[i] = lines[i][:int(rng.integers(len(lines[i])))]
    elif kind == 3:  # no header
        lines = lines[1:]
    elif kind == 4:  # a column named twice
        lines[0] = "t,x,x"
    elif kind == 5:
        return ("\n".join(lines)).encode()[:int(rng.integers(1, 200))]
    elif kind == 6:
        raw = "\n".join(lines).encode()
        at = int(rng.integers(len(raw)))
        return raw[:at] + b"\x00\xff\xfe" + raw[at:]
    elif kind == 7:
        return "\n".join(lines).encode("utf-16")
    else:  # time running backwards in one place
        t, rest = lines[i].split(",", 1)
        lines[i] = f"{-float(t)},{rest}"
    return ("\n".join(lines) + "\n").encode()


def _run_with_patience(run) -> int:
    """``run()``, stopped by SIGINT (the command's own interrupt) after PATIENCE s."""
    previous = signal.signal(signal.SIGALRM, lambda *_: os.kill(os.getpid(), signal.SIGINT))
    signal.alarm(PATIENCE)
    try:
        return run()
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("command", ["map", "response", "continue", "identify"])
def test_mutated_inputs_end_in_0_or_2_and_leave_no_partial_file(tmp_path, command, capsys):
    rng = np.random.default_rng(sum(map(ord, command)))
    base = _record() if command == "identify" else DEFINITIONS[command]
    mutate = _mutate_csv if command == "identify" else _mutate_toml
    statuses = []
    for k in range(24):
        folder = tmp_path / f"run{k}"
        folder.mkdir()
        source = folder / ("record.csv" if command == "identify" else "input.toml")
        source.write_bytes(mutate(base, rng))
        out = folder / ("fit.json" if command == "identify" else "out.nc")
        if command == "identify":
            argv = [str(source), "--m", "1", "-o", str(out)]
            status = _run_with_patience(lambda: identify_main(argv))
        else:
            argv = [command, str(source), "-o", str(out), "--quiet"]
            status = _run_with_patience(lambda: sweep_main(argv))
        err = capsys.readouterr().err
        assert status in (0, 2, 130), (command, k, status, source.read_bytes()[:300], err)
        if status == 2:
            assert err.strip().splitlines()[-1].startswith(
                ("sweep", "identify")), (command, k, err)
        assert sorted(p.name for p in folder.iterdir()) == sorted(
            [source.name] + ([out.name] if status == 0 else [])), (command, k, status)
        statuses.append(status)
    # the mutations reach the checks, not only the parser
    assert statuses.count(2) >= 8, statuses
