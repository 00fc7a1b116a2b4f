"""The bad-data policy of the emitted code (docs/safety.md, issue 21 items 2 and 6): every
input sample that is not finite or beyond its limit is replaced by the last good one, the
step's command is held, counted and flagged; a non-finite command discards the step; an
optional command limit clips. C under ASan/UBSan and the generated Python module, against an
independent reference: scipy.signal.lfilter of the substituted input.
"""

from __future__ import annotations

import importlib.util
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import lfilter

import ffgen
from ffgen.backends import c as cgen
from ffgen.backends import python as pygen

DRIVER = Path(__file__).parents[1] / "drivers" / "bad_data.c"
SANITIZE = ["-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-ffp-contract=off", "-O1"]
BAD = {50: math.nan, 120: math.inf, 121: -math.inf, 200: 1e300}
BAD_INPUT, BAD_COMMAND, CLIPPED, BAD_DESIGN = 1, 2, 4, 8


def designs():
    fir = ffgen.design("avgA", fs=2000, method="bdm", accuracy=2)
    iir = ffgen.design(
        "avgA",
        fs=2000,
        method="lowpass",
        lowpass_order=3,
        lowpass_cutoff_hz=100.0,
        name="ff_avgA_lp3",
    )
    return {"fir": fir, "iir": iir}


def signal(n=300):
    t = np.arange(n) / 2000.0
    return 0.01 * np.sin(2 * np.pi * 5 * t) * np.minimum(t / 0.02, 1.0)


def with_bad(x, bad=BAD):
    x = [float(v) for v in x]
    for i, v in bad.items():
        x[i] = v
    return x


def substituted(x, bad):
    """The input with each bad sample replaced by the previous good one (0 before any)."""
    out, good = [], 0.0
    for i, v in enumerate(x):
        good = good if i in bad else v
        out.append(good)
    return np.array(out)


def held_reference(y, bad):
    """The reference outputs with the held command at each bad step."""
    out, held = [], 0.0
    for i, v in enumerate(y):
        held = held if i in bad else v
        out.append(held)
    return np.array(out)


def build(tmp_path: Path, name, files, flags=()):
    folder = tmp_path / name
    folder.mkdir(parents=True, exist_ok=True)
    for fname, text in files.items():
        (folder / fname).write_text(text)
    exe = folder / "bad_data"
    cmd = ["gcc", *STRICT, *SANITIZE, f"-DCTRL={name}", f'-DCTRL_HEADER="{name}.h"']
    cmd += [f"-I{folder}", *flags, str(DRIVER), str(folder / f"{name}.c"), "-o", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return exe


def drive(exe, tmp_path, x, *args):
    path = tmp_path / "input.txt"
    path.write_text("".join(f"{float(v)!r}\n" for v in x))
    res = subprocess.run([str(exe), str(path), *args], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.split("\n")
    rows = [line.split() for line in lines[: len(x)]]
    u = np.array([float.fromhex(r[0]) for r in rows])
    flags = [int(r[1]) for r in rows]
    return u, flags, [int(v) for v in lines[len(x)].split()]


def close(got, ref):
    scale = max(1.0, float(np.max(np.abs(ref))))
    return float(np.max(np.abs(got - ref))) <= 1e-9 * scale


@pytest.mark.parametrize("which", ["fir", "iir"])
def test_c_bad_samples_are_held_counted_and_never_enter_the_state(tool, which, tmp_path):
    tool("gcc")
    ff = designs()[which]
    exe = build(tmp_path, ff.name, cgen.render(ff))
    x = with_bad(signal())
    u, flags, (status, bad_inputs, bad_commands, clips) = drive(exe, tmp_path, x)
    assert np.all(np.isfinite(u))
    ref = held_reference(lfilter(ff.b, ff.a, substituted(x, BAD)), BAD)
    assert close(u, ref)
    for i in BAD:  # the held command: the last good one, bit for bit
        assert u[i] == u[i - 1] if i - 1 not in BAD else u[i] == u[i - 2]
    assert [i for i, f in enumerate(flags) if f & BAD_INPUT] == sorted(BAD)
    assert (bad_inputs, bad_commands, clips, status) == (len(BAD), 0, 0, 0)


def test_c_overflowing_command_discards_the_step(tool, tmp_path):
    tool("gcc")
    ff = designs()["fir"]
    NAME = ff.name.upper()
    exe = build(tmp_path, ff.name, cgen.render(ff), [f"-D{NAME}_X_DESIRED_LIMIT=1e308"])
    x = [float(v) for v in signal()]
    x[100] = 1e306  # within the raised limit: b0 * x overflows to inf
    u, flags, (_, bad_inputs, bad_commands, _) = drive(exe, tmp_path, x)
    assert np.all(np.isfinite(u))
    assert flags[100] == BAD_COMMAND and u[100] == u[99]
    # the step never happened: the rest is the filter on the input without sample 100
    ref = lfilter(ff.b, ff.a, np.delete(np.array(x), 100))
    assert close(np.delete(u, 100), ref)
    assert (bad_inputs, bad_commands) == (0, 1)


def test_c_command_limit_clips_and_counts(tool, tmp_path):
    tool("gcc")
    ff = designs()["fir"]
    exe = build(tmp_path, ff.name, cgen.render(ff))
    x = signal()
    ref = lfilter(ff.b, ff.a, x)
    limit = 0.5 * float(np.max(np.abs(ref)))
    u, flags, (_, _, _, clips) = drive(exe, tmp_path, list(x), repr(limit))
    assert np.max(np.abs(u)) <= limit
    assert close(u, np.clip(ref, -limit, limit))
    clipped = np.abs(ref) > limit
    assert clips == int(np.sum(clipped))
    assert [bool(f & CLIPPED) for f in flags] == list(clipped)


def bank_files():
    d = designs()
    return cgen.render_bank("ff_bad_bank", [d["fir"], d["iir"]], ["fir", "lp"]), d["fir"]


@pytest.mark.parametrize("start", ["garbage", "badindex"])
def test_c_bank_index_never_reads_out_of_bounds(tool, start, tmp_path):
    tool("gcc")
    files, first = bank_files()
    exe = build(tmp_path, "ff_bad_bank", files, ["-DCTRL_BANK"])
    x = with_bad(signal())
    u, flags, (_, bad_inputs, _, _) = drive(exe, tmp_path, x, "-", start)
    # design 0 replaces the bad index: from rest at 0, the first design's response (to the
    # substituted input, held at the bad samples)
    assert np.all(np.isfinite(u))
    assert close(u, held_reference(lfilter(first.b, first.a, substituted(x, BAD)), BAD))
    assert [i for i, f in enumerate(flags) if f & BAD_INPUT] == sorted(BAD)
    assert bad_inputs == len(BAD)
    if start == "badindex":
        assert flags[0] == BAD_DESIGN and not any(f & BAD_DESIGN for f in flags[1:])


def load_module(tmp_path, ff):
    ((name, text),) = pygen.render(ff).items()
    path = tmp_path / name
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("which", ["fir", "iir"])
def test_python_module_follows_the_same_policy(tool, which, tmp_path):
    tool("gcc")
    ff = designs()[which]
    exe = build(tmp_path, ff.name, cgen.render(ff))
    x = with_bad(signal())
    u_c, flags_c, (_, bad_c, _, _) = drive(exe, tmp_path, x)
    ctrl = load_module(tmp_path, ff).Controller()
    u_py, flags_py = [], []
    for v in x:
        u_py.append(ctrl.step(v))
        flags_py.append(ctrl.status)
    assert np.array_equal(np.array(u_py), u_c)  # bit for bit
    assert flags_py == flags_c and ctrl.bad_inputs == bad_c == len(BAD)
    ctrl.init()
    ctrl.u_limit = 1e-3
    assert max(abs(v) for v in ctrl.filter(signal())) <= 1e-3 and ctrl.clips > 0


# -- the adaptive controller (issue 21 item 1) ---------------------------------------------------

ADAPTIVE_DRIVER = Path(__file__).parents[1] / "drivers" / "adaptive_bad_data.c"


def adaptive_build(tmp_path, adf, flags=()):
    from ffgen.backends.adaptive import render_c
    from ffgen.derive.naming import macro_prefix

    folder = tmp_path / adf.name
    folder.mkdir(parents=True, exist_ok=True)
    for fname, text in render_c(adf).items():
        (folder / fname).write_text(text)
    exe = folder / "adaptive_bad_data"
    NAME = macro_prefix(adf.name)
    cmd = ["gcc", *STRICT, *SANITIZE, f"-DCTRL={adf.name}", f'-DCTRL_HEADER="{adf.name}.h"']
    cmd += [f"-DN_ARGS={adf.given + 2}", f"-DCTRL_N_TERMS={NAME}_N_TERMS", f"-I{folder}"]
    cmd += [*flags, str(ADAPTIVE_DRIVER), str(folder / f"{adf.name}.c"), "-o", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return exe


def adaptive_drive(exe, tmp_path, rows):
    path = tmp_path / "rows.txt"
    path.write_text("".join(" ".join(repr(float(v)) for v in r) + "\n" for r in rows))
    res = subprocess.run([str(exe), str(path)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    u = np.array([float.fromhex(line.split()[0]) for line in lines[: len(rows)]])
    flags = [int(line.split()[1]) for line in lines[: len(rows)]]
    theta = [float.fromhex(v) for v in lines[len(rows)].split()]
    return u, flags, theta, [int(v) for v in lines[len(rows) + 1].split()]


def adaptive_rows(n=4000):
    path = Path(__file__).parents[1] / "support" / "adaptive_cases.py"
    spec = importlib.util.spec_from_file_location("ffgen_tests_adaptive_cases", path)
    cases = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cases)
    xs, xm = cases.loop_signals()
    return [[float(xs[0, i]), float(xm[i])] for i in range(n)]


def runner_run(adf, rows):
    from ffgen.analysis.adaptive_step import AdaptiveRunner

    r = AdaptiveRunner(adf)
    u = [r.step(row[:-1], row[-1]) for row in rows]
    return np.array(u), r


@pytest.mark.parametrize("law", ["gradient", "rls"])
def test_adaptive_bad_x_and_xm_never_poison_theta(tool, law, tmp_path):
    from ffgen.designers.adaptive import design_adaptive

    tool("gcc")
    adf = design_adaptive("avgA", 2000.0, law=law, name=f"ad_bad_{law}")
    clean = adaptive_rows()
    rows = [list(r) for r in clean]
    bad = {1000: (1, math.inf), 1500: (1, 1e200), 2000: (1, math.nan), 2500: (0, math.nan)}
    for i, (col, v) in bad.items():
        rows[i][col] = v
    exe = adaptive_build(tmp_path, adf)
    u, flags, theta, (bad_inputs, bad_commands, _, _, updates) = adaptive_drive(exe, tmp_path, rows)
    assert np.all(np.isfinite(u)) and all(math.isfinite(t) for t in theta)
    assert bool(np.all(np.abs(u) <= adf.u_max))
    u_clean, r_clean = runner_run(adf, clean)
    for i, (col, _) in bad.items():
        assert flags[i] & BAD_INPUT
        if col == 0:  # a bad x: the held command
            assert u[i] == u[i - 1]
    # a bad x_m alone does not hold the command: u_i does not read x_m,i (no feedthrough),
    # so at the first bad sample the command is the clean run's
    assert u[1000] != u[999] and close(u[1000:1001], u_clean[1000:1001])
    assert (bad_inputs, bad_commands) == (len(bad), 0) and updates > 0
    # the Python model follows the same policy: the same commands and theta
    u_ref, r = runner_run(adf, rows)
    assert close(u, u_ref) and np.allclose(theta, r.theta, rtol=1e-10, atol=0)
    assert r.bad_inputs == len(bad)
    # the adaptation goes on after the bad samples (a NaN in a regression filter stopped it)
    assert updates >= 0.9 * r_clean.updates


def test_adaptive_update_that_could_overflow_is_skipped(tool, tmp_path):
    from ffgen.derive.naming import macro_prefix
    from ffgen.designers.adaptive import design_adaptive

    tool("gcc")
    adf = design_adaptive("avgA", 2000.0, law="gradient", name="ad_bad_skip")
    rows = adaptive_rows(3000)
    rows[1500][1] = 1e200  # accepted below: the limit of xm raised to 1e308
    exe = adaptive_build(tmp_path, adf, [f"-D{macro_prefix(adf.name)}_XM_LIMIT=1e308"])
    u, flags, theta, (bad_inputs, _, skipped, _, _) = adaptive_drive(exe, tmp_path, rows)
    assert np.all(np.isfinite(u)) and all(math.isfinite(t) for t in theta)
    assert bad_inputs == 0 and skipped > 0 and any(f & 16 for f in flags)


def test_default_displacement_limit_is_the_simulations():
    from ffgen.analysis.bad_data import LIMIT_M
    from ffgen.analysis.simulate import MAX_DISPLACEMENT_M

    assert LIMIT_M["double"] == MAX_DISPLACEMENT_M


# -- LQG and FF+LQG (issue 21 item 3) ----------------------------------------------------------

PAIR_DRIVER = Path(__file__).parents[1] / "drivers" / "pair_bad_data.c"


def pair_build(tmp_path, unit, files, sources):
    folder = tmp_path / unit
    folder.mkdir(parents=True, exist_ok=True)
    for fname, text in files.items():
        (folder / fname).write_text(text)
    exe = folder / "pair_bad_data"
    cmd = ["gcc", *STRICT, *SANITIZE, f"-DCTRL={unit}", f'-DCTRL_HEADER="{unit}.h"']
    cmd += [f"-I{folder}", str(PAIR_DRIVER), *(str(folder / s) for s in sources), "-o", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return exe


def pair_drive(exe, tmp_path, pairs, *args):
    path = tmp_path / "pairs.txt"
    path.write_text("".join(f"{float(d)!r} {float(m)!r}\n" for d, m in pairs))
    res = subprocess.run([str(exe), str(path), *args], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    u = np.array([float.fromhex(line.split()[0]) for line in lines[: len(pairs)]])
    flags = [int(line.split()[1]) for line in lines[: len(pairs)]]
    return u, flags, int(lines[len(pairs)])


FS = 2000.0


def pulse(n=3000):
    """A displacement pulse whose feedforward command exceeds the limit for a while."""
    t = np.arange(n) / FS
    on = (t > 0.2) & (t < 0.45)
    return np.where(on, 0.025 * (1 - np.cos(2 * np.pi * (t - 0.2) / 0.25)), 0.0)


def clipped_loop(plant, ref, limit, anti_windup):
    """The loop of Fig. 3 with the command clipped to +-limit: feedforward (lfilter) plus the
    LQG model on the ZOH plant; with ``anti_windup`` the estimator is told the applied command.
    Returns the applied commands and the measurements."""
    from ffgen.designers.lqg import _zoh, design_lqg

    ff = ffgen.design("avgA", fs=FS)
    lqg = design_lqg("avgA", FS)
    A, B, C, _ = _zoh(plant, FS)
    u_ff = lfilter(ff.b, ff.a, ref)
    x = np.zeros(A.shape[0])
    applied, measured = [], []
    for i, r in enumerate(ref):
        y = float((C @ x).ravel()[0])
        u = u_ff[i] + lqg.step(r, y)
        ua = min(max(u, -limit), limit)
        if anti_windup:
            lqg.applied(ua - u)
        x = A @ x + B.ravel() * ua
        applied.append(ua)
        measured.append(y)
    return np.array(applied), np.array(measured), u_ff


def pinned_ms(applied, u_ff, limit):
    """How long the command stays at the limit after the feedforward alone left it (ms)."""
    last_ff = np.nonzero(np.abs(u_ff) >= limit)[0][-1]
    last = np.nonzero(np.abs(applied) >= limit * (1 - 1e-12))[0][-1]
    return (last - last_ff) / FS * 1e3


def test_lqg_anti_windup_releases_the_actuator():
    ref = pulse()
    ff = ffgen.design("avgA", fs=FS)
    limit = 0.5 * float(np.max(np.abs(lfilter(ff.b, ff.a, ref))))
    before, _, u_ff = clipped_loop("2.5A", ref, limit, anti_windup=False)
    after, _, _ = clipped_loop("2.5A", ref, limit, anti_windup=True)
    # measured here: about 94 ms pinned without, 5.5 ms with the estimator told the truth
    assert pinned_ms(before, u_ff, limit) > 50.0
    assert pinned_ms(after, u_ff, limit) < 10.0


def test_c_ffl_clips_with_anti_windup_as_the_model(tool, tmp_path):
    from ffgen.backends.lqg import render, render_ffl
    from ffgen.designers.lqg import design_lqg

    tool("gcc")
    ff = ffgen.design("avgA", fs=FS)
    lqg = design_lqg("avgA", FS, name=f"{ff.name}_lqg")
    files = {**cgen.render(ff), **render(lqg), **render_ffl(ff, lqg)}
    unit = f"{ff.name}_ffl"
    exe = pair_build(tmp_path, unit, files, [f"{ff.name}.c", f"{lqg.name}.c", f"{unit}.c"])
    ref = pulse()
    limit = 0.5 * float(np.max(np.abs(lfilter(ff.b, ff.a, ref))))
    applied, measured, _ = clipped_loop("2.5A", ref, limit, anti_windup=True)
    # replayed on the loop's measurements, the C unit sends the loop's commands
    u, flags, clips = pair_drive(exe, tmp_path, list(zip(ref, measured)), repr(limit))
    assert close(u, applied) and np.max(np.abs(u)) <= limit
    assert clips == sum(bool(f & CLIPPED) for f in flags) > 0
    # bad samples: held, flagged, never non-finite
    pairs = list(zip(ref, measured))
    for i, v in ((700, math.nan), (900, math.inf), (1100, -1e300)):
        pairs[i] = (v, pairs[i][1]) if i != 900 else (pairs[i][0], v)
    u, flags, _ = pair_drive(exe, tmp_path, pairs, repr(limit))
    assert np.all(np.isfinite(u)) and np.max(np.abs(u)) <= limit
    for i in (700, 900, 1100):
        assert u[i] == u[i - 1] and flags[i] & BAD_INPUT


def test_c_lqg_bad_samples_match_the_model(tool, tmp_path):
    from ffgen.backends.lqg import render
    from ffgen.designers.lqg import design_lqg

    tool("gcc")
    lqg = design_lqg("avgA", FS, name="lqg_bad")
    exe = pair_build(tmp_path, lqg.name, render(lqg), [f"{lqg.name}.c"])
    ref = pulse(1500)
    _, measured, _ = clipped_loop("2.5A", ref, 1e9, anti_windup=False)
    pairs = [list(p) for p in zip(ref, measured)]
    bad = {300: (0, math.nan), 301: (1, math.inf), 600: (1, 1e300)}
    for i, (col, v) in bad.items():
        pairs[i][col] = v
    free = design_lqg("avgA", FS, name="lqg_bad")
    limit = 0.5 * max(abs(free.step(d, m)) for d, m in zip(ref, measured))
    u, flags, _ = pair_drive(exe, tmp_path, pairs, repr(limit))
    model = design_lqg("avgA", FS, name="lqg_bad")
    model.set_u_limit(limit)
    u_ref = [model.step(d, m) for d, m in pairs]
    assert np.all(np.isfinite(u)) and close(u, np.array(u_ref))
    assert model.counts["bad_inputs"] == len(bad) and model.counts["clips"] > 0
    # the independent reference: the model on the substituted input, held at the bad steps
    clean = design_lqg("avgA", FS, name="lqg_bad")
    clean.set_u_limit(limit)
    # each input's bad sample replaced by that input's previous good one
    columns = [np.array([p[k] for p in pairs]) for k in (0, 1)]
    for k in (0, 1):
        columns[k] = substituted(columns[k], {i for i, (col, _) in bad.items() if col == k})
    subst = list(zip(*columns))
    u_sub = held_reference(np.array([clean.step(d, m) for d, m in subst]), bad)
    assert close(u, u_sub)


# -- a controller on x and its derivatives (SourcedFeedforward) --------------------------------


def test_sourced_bad_samples_in_c_and_python(tool, tmp_path):
    from ffgen.backends.update_generated import sources

    tool("gcc")
    ff = sources()  # the avgA plant at 2000 Hz on x, x', x''
    exe = build(tmp_path, ff.name, cgen.render(ff), ["-DN_ARGS=3"])
    t = np.arange(300) / ff.fs
    w = 2 * np.pi * 5
    columns = [0.01 * np.sin(w * t), 0.01 * w * np.cos(w * t), -0.01 * w**2 * np.sin(w * t)]
    bad = {50: (1, math.nan), 80: (2, math.inf), 120: (0, 1e300), 121: (2, -math.inf)}
    fed = [c.copy() for c in columns]
    for i, (col, v) in bad.items():
        fed[col][i] = v
    rows = list(zip(*fed))
    path = tmp_path / "rows.txt"
    path.write_text("".join(" ".join(repr(float(v)) for v in r) + "\n" for r in rows))
    res = subprocess.run([str(exe), str(path)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    u = np.array([float.fromhex(line.split()[0]) for line in lines[: len(rows)]])
    status, bad_inputs, _, _ = (int(v) for v in lines[len(rows)].split())
    # reference: each input's bad sample replaced by its previous good one, the parts summed
    ref = sum(
        lfilter(part.b, part.a, substituted(fed[k], {i for i, (c, _) in bad.items() if c == k}))
        for k, part in enumerate(ff.parts)
    )
    ref = held_reference(ref, bad)
    assert np.all(np.isfinite(u)) and close(u, ref)
    assert bad_inputs == len(bad) and status == 0
    ctrl = load_module(tmp_path, ff).Controller()
    assert np.array_equal(np.array([ctrl.step(*r) for r in rows]), u)  # bit for bit
    assert ctrl.bad_inputs == len(bad)


def test_generated_adaptive_and_lqg_modules_follow_their_models(tmp_path):
    from ffgen.backends.adaptive import render_python
    from ffgen.backends.lqg import render_python as render_lqg
    from ffgen.designers.adaptive import design_adaptive
    from ffgen.designers.lqg import design_lqg

    adf = design_adaptive("avgA", 2000.0, law="gradient", name="ad_mod_bad")
    rows = adaptive_rows(2500)
    for i, col, v in ((500, 1, math.inf), (900, 1, 1e200), (1300, 0, math.nan)):
        rows[i][col] = v
    ((name, text),) = render_python(adf).items()
    (tmp_path / name).write_text(text)
    spec = importlib.util.spec_from_file_location(name[:-3], tmp_path / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    ctrl = module.Controller()
    u = [ctrl.step(*r) for r in rows]
    u_ref, r = runner_run(adf, rows)
    assert np.array_equal(np.array(u), u_ref) and ctrl.bad_inputs == r.bad_inputs == 3
    assert all(math.isfinite(v) for v in ctrl.theta())

    lqg = design_lqg("avgA", FS, name="lqg_mod_bad")
    ((name, text),) = render_lqg(lqg).items()
    (tmp_path / name).write_text(text)
    spec = importlib.util.spec_from_file_location(name[:-3], tmp_path / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    gen = next(v for k, v in vars(module).items() if isinstance(v, type) and k != "float")()
    ref = pulse(800)
    _, measured, _ = clipped_loop("2.5A", ref, 1e9, anti_windup=False)
    pairs = [[d, m] for d, m in zip(ref, measured)]
    pairs[300][0], pairs[400][1] = math.nan, math.inf
    gen.u_limit = 1e-4
    lqg.set_u_limit(1e-4)
    got = [gen.step(d, m) for d, m in pairs]
    assert np.array_equal(np.array(got), np.array([lqg.step(d, m) for d, m in pairs]))
    assert gen.bad_inputs == lqg.counts["bad_inputs"] == 2 and gen.clips == lqg.counts["clips"]
