"""Records checked before a fit (``docs/identification.md``, "Records checked before
fitting"): units of t, x and a against d2x/dt2, the sensor frames of several records, and
an interrupted fit that ends in one line.

Records come from the simulator over seeded random oscillators (asymmetric springs,
friction on and off, forced and free) with white noise of a stated fraction of each
signal's RMS."""

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import identify
from identify.checks import EdgesSeen, acceleration_scale, check_frames, frame_offsets, \
    in_units
from identify.data import check_signals
from sweep import Params, simulate


def rms(s):
    return float(np.sqrt(np.mean(s * s)))


def scene(seed, forced=False):
    """A random oscillator with its gap's lower edge in the data's frame and a start."""
    r = np.random.default_rng(seed)
    p = Params(m=r.uniform(0.5, 2.0), k1=r.uniform(2.0, 30.0), k2=r.uniform(2.0, 30.0),
               l=r.uniform(0.2, 1.5), c=r.uniform(0.02, 0.3),
               ffmax=float(r.choice([0.0, r.uniform(0.05, 0.3)])),
               f0=r.uniform(2.0, 8.0) if forced else 0.0, omega=r.uniform(1.0, 4.0))
    return p, r.uniform(-1.0, 1.0), r.uniform(1.0, 2.5)


def record(p, gap, x0, seed, level, t_end=20.0, below=False):
    """Noisy (t, x, a, f) of a run from x0 above the gap's upper edge (below its lower
    one with ``below``), x in the data's frame."""
    start = -x0 if below else p.l + x0
    ds = simulate(p, start, 0.0, t_end=t_end, dt=1e-3)
    rng = np.random.default_rng(seed)

    def noisy(s):
        return s + level * rms(s) * rng.standard_normal(s.size)

    t = ds.t.values
    f = p.f0 * np.cos(p.omega * t) if p.f0 > 0 else None
    return {"t": t, "x": noisy(ds.x.values + gap), "a": noisy(ds.a.values), "f": f}


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("level", [0.0, 0.01, 0.05])
def test_the_scale_of_a_against_d2x_is_one_in_si_and_holds_its_interval(seed, level):
    p, gap, x0 = scene(seed, forced=seed % 2 == 1)
    rec = record(p, gap, x0, seed, level)
    for factor in (1.0, 1.03):
        found = acceleration_scale(check_signals(rec["t"], rec["x"], factor * rec["a"]))
        assert found.decidable
        # 4 standard errors: 36 intervals, none may miss; 1e-4 for the second difference,
        # which is x'' averaged over two steps (measured: 1.2e-5 at most without noise)
        assert abs(found.scale - factor) <= 4.0 * found.stderr + 1e-4, (found, factor)
        assert found.stderr <= 2e-3


@pytest.mark.parametrize("mistake,keyword,likely", [
    ("t in ms", {"time_unit": "ms"}, "time in ms (--time-unit ms"),
    ("x in mm", {"x_unit": "mm"}, "x in mm (--x-unit mm"),
    ("a in g", {"a_unit": "g"}, "a in g (--a-unit g"),
])
@pytest.mark.parametrize("seed", [1, 2])
def test_a_record_in_other_units_is_refused_with_the_flag_that_fixes_it(mistake, keyword,
                                                                         likely, seed):
    p, gap, x0 = scene(seed, forced=seed == 1)
    rec = record(p, gap, x0, seed, 0.01)
    t, x, a = rec["t"], rec["x"], rec["a"]
    t, x, a = {"t in ms": (t * 1e3, x, a), "x in mm": (t, x * 1e3, a),
               "a in g": (t, x, a / 9.80665)}[mistake]
    with pytest.raises(ValueError, match=r"a is [0-9.e+-]+ times d2x/dt2.*likely " +
                       likely.replace("(", r"\(")):
        identify.fit(t, x, a, m=p.m, f=rec["f"], output_error=False)
    # the same arrays with their units named fit as the SI record does
    named = identify.fit(t, x, a, m=p.m, f=rec["f"], output_error=False, **keyword)
    si = identify.fit(rec["t"], rec["x"], rec["a"], m=p.m, f=rec["f"], output_error=False)
    for name in ("k1", "k2", "c", "x_gap"):
        if si[name].identifiable:
            assert math.isclose(named[name].value, si[name].value, rel_tol=1e-6,
                                abs_tol=1e-9), name


def test_a_calibration_factor_of_a_few_percent_is_a_note_with_its_interval():
    p, gap, x0 = scene(4)
    rec = record(p, gap, x0, 4, 0.01)
    result = identify.fit(rec["t"], rec["x"], 1.03 * rec["a"], m=p.m, output_error=False)
    note = next(n for n in result.notes if "times d2x/dt2" in n)
    low, high = (float(v) for v in note.split("[")[1].split("]")[0].split(", "))
    assert low <= 1.03 <= high and high - low < 0.01
    clean = identify.fit(rec["t"], rec["x"], rec["a"], m=p.m, output_error=False)
    assert not any("times d2x/dt2" in n for n in clean.notes)


def test_unknown_units_are_refused_by_name():
    p, gap, x0 = scene(0)
    rec = record(p, gap, x0, 0, 0.01, t_end=2.0)
    with pytest.raises(ValueError, match="x_unit .* must be one of m, cm, mm"):
        identify.fit(rec["t"], rec["x"], rec["a"], m=p.m, x_unit="furlong")


def test_velocity_follows_the_units_of_x_and_time():
    sig = check_signals(np.arange(20.0), np.ones(20), np.ones(20), v=np.ones(20))
    si = in_units(sig, time_unit="ms", x_unit="mm", a_unit="g")
    assert si.v[0] == pytest.approx(1.0) and si.t[1] == pytest.approx(1e-3)
    assert si.x[0] == pytest.approx(1e-3) and si.a[0] == pytest.approx(9.80665)


def pair(seed, level):
    """Two records of one random rig, one from above the gap and one from below, of
    different lengths."""
    p, gap, x0 = scene(seed)
    r = np.random.default_rng(seed + 1000)
    return p, gap, [record(p, gap, x0, 2 * seed, level, t_end=round(r.uniform(10, 20), 1)),
                    record(p, gap, r.uniform(1.0, 2.5), 2 * seed + 1, level,
                           t_end=round(r.uniform(10, 20), 1), below=True)]


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("level", [0.01, 0.05])
def test_records_in_one_frame_are_fitted_and_a_shifted_one_is_refused(seed, level):
    p, gap, records = pair(seed, level)
    result = identify.fit_records(records, p.m, output_error=False)
    assert not any(result.offsets)
    shifted = [records[0], dict(records[1], x=records[1]["x"] + 0.4)]
    with pytest.raises(ValueError, match=r"record 1 puts the gap's edge x_\w+ at .* "
                                         r"\+0\.[34]\d* m apart.*--own-offsets"):
        identify.fit_records(shifted, p.m, output_error=False)
    own = identify.fit_records(shifted, p.m, output_error=False, own_offsets=True)
    assert own.offsets[0] == 0.0 and own.offsets[1] == pytest.approx(-0.4, abs=0.03)
    for name in ("x_gap", "x_upper", "k1", "k2"):
        assert own[name].value == pytest.approx(result[name].value, rel=0.03, abs=0.02)


def test_own_offsets_need_an_edge_both_records_determine():
    # one record shows only the upper edge, the other only the lower one
    seen = [EdgesSeen("up.csv", {"x_upper": (0.5, 1e-3)}, 0.01),
            EdgesSeen("down.csv", {"x_gap": (-0.2, 1e-3)}, 0.01)]
    with pytest.raises(ValueError, match="down.csv and up.csv determine no gap edge in common"):
        frame_offsets(seen)
    assert "could not be compared" in check_frames(seen)
    both = [EdgesSeen("a", {"x_gap": (0.1, 1e-3), "x_upper": (1.1, 1e-3)}, 0.01),
            EdgesSeen("b", {"x_gap": (0.3, 1e-3), "x_upper": (1.32, 1e-3)}, 0.01)]
    assert frame_offsets(both) == pytest.approx([0.0, -0.21])


@pytest.mark.slow
def test_an_interrupted_two_record_fit_ends_in_one_line(tmp_path):
    """SIGINT 0.5 to 3 s into a fit of two forced records (numba kernels, scipy, the
    output error), and 4 and 9 s into one that compiles its kernels: exit 130 and one
    line each time, never signal 11, no file."""
    p = Params(m=1.0, k1=12.0, k2=4.0, l=0.8, c=0.1, ffmax=0.2, f0=6.0, omega=3.0)
    paths = []
    for i in range(2):
        rec = record(p, -0.3, 0.5 + 0.3 * i, i, 0.01, t_end=20.0)
        rng = np.random.default_rng(10 + i)
        f = rec["f"] + 0.01 * rms(rec["f"]) * rng.standard_normal(rec["f"].size)
        path = tmp_path / f"r{i}.csv"
        np.savetxt(path, np.column_stack([rec["t"], rec["x"], rec["a"], f]), delimiter=",",
                   header="t,x,a,f", comments="")
        paths.append(str(path))
    out = tmp_path / "fit.json"
    env = os.environ | {"OPENBLAS_NUM_THREADS": "1"}
    # the last two compile from nothing (an empty cache): the signal comes in numba's
    # compiler, which ignores exceptions raised in its callbacks
    cold = {**env, "NUMBA_CACHE_DIR": str(tmp_path / "cold")}
    for delay, run_env in [*((d, env) for d in np.linspace(0.5, 3.0, 10)),
                           (4.0, cold), (9.0, cold)]:
        proc = subprocess.Popen([sys.executable, "-c", "from identify.cli import command; "
                                 "command()", *paths, "--m", "1", "-o", str(out)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                env=run_env)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 130, (delay, proc.returncode, err[-2000:])
        # one line, after the notice of a compilation where the cache is empty
        *before, last = err.strip().splitlines()
        assert last == "identify: interrupted", (delay, err[-2000:])
        assert all(line.startswith("identify: compiling") for line in before), err
        assert not out.exists()
    proc = subprocess.Popen([sys.executable, "-c", "from identify.cli import command; "
                             "command()", *paths, "--m", "1", "-o", str(out)],
                            stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(2.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143 and err.strip() == "identify: interrupted", err[-2000:]


def test_csv_files_as_other_tools_write_them_read_as_the_plain_one(tmp_path):
    """Semicolons with decimal commas, tabs, and ISO 8601 timestamps in the time column
    give the plain CSV file's signals (timestamps to the nanosecond), each with a note;
    a header of one column, and a value that is no number, are one line each."""
    t = np.arange(2000) * 1e-3
    x, a = np.cos(2.0 * t), -4.0 * np.cos(2.0 * t)
    rows = [tuple(map(float, r)) for r in zip(t, x, a)]
    plain = tmp_path / "plain.csv"
    plain.write_text("t,x,a\n" + "".join(f"{r[0]!r},{r[1]!r},{r[2]!r}\n" for r in rows))
    (tmp_path / "semi.csv").write_text("t;x;a\n" + "".join(
        f"{r[0]!r};{r[1]!r};{r[2]!r}\n".replace(".", ",") for r in rows))
    (tmp_path / "tab.csv").write_text("t\tx\ta\n" + "".join(
        f"{r[0]!r}\t{r[1]!r}\t{r[2]!r}\n" for r in rows))
    stamps = np.datetime64("2026-12-22T14:05:00.125", "ns") + np.arange(2000) * \
        np.timedelta64(1_000_000, "ns")
    (tmp_path / "iso.csv").write_text("t,x,a\n" + "".join(
        f"{s},{r[1]!r},{r[2]!r}\n" for s, r in zip(stamps, rows)))
    reference = identify.load(plain)
    for name, note in (("semi.csv", "semicolons"), ("tab.csv", "tabs"),
                       ("iso.csv", "timestamps")):
        sig = identify.load(tmp_path / name)
        np.testing.assert_allclose(sig.t, reference.t, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(sig.x, reference.x)
        np.testing.assert_array_equal(sig.a, reference.a)
        assert any(note in n for n in sig.notes), (name, sig.notes)
    (tmp_path / "pipes.csv").write_text("t|x|a\n0|1|2\n")
    with pytest.raises(ValueError, match="names one column.*commas, semicolons or tabs"):
        identify.load(tmp_path / "pipes.csv")
    (tmp_path / "word.csv").write_text("t;x;a\n0;1;2\n0,001;one;2\n")
    with pytest.raises(ValueError, match="not a number.*'one'.*separator ';'"):
        identify.load(tmp_path / "word.csv")
