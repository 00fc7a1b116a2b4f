"""The offline command for a known trajectory (ffgen.analysis.offline, ffgen command)."""

import json
import math
import re

import numpy as np
import pytest
from scipy.linalg import expm

from ffgen.analysis.offline import offline_command
from ffgen.cli import main
from ffgen.derive.plant import Plant
from ffgen.errors import FFGenError

FS = 1000.0
PLANT = Plant.from_string("1/(1e-6*s^2 + 2e-3*s + 1)")  # 159 Hz, damping 1


def _reference(n=6000, f0=3.0):
    """At rest at both ends: a sin^4 window times a 3 Hz sine (and its exact derivatives)."""
    t = np.arange(n) / FS
    span = t[-1]
    s = np.pi * t / span
    win, win1 = np.sin(s) ** 4, 4 * np.sin(s) ** 3 * np.cos(s) * np.pi / span
    carrier = np.sin(2 * np.pi * f0 * t)
    x = 1e-3 * win * carrier
    v = 1e-3 * (win1 * carrier + win * 2 * np.pi * f0 * np.cos(2 * np.pi * f0 * t))
    return x, v


def _simulate_zoh(plant, u, fs):
    """The plant driven by u held over each sample, from rest: an independent ZOH sampling
    (controllable canonical form, the matrix exponential of the augmented system)."""
    den = np.array(plant.den_float) / float(plant.den_float[0])
    num = np.array(plant.num_float) / float(plant.den_float[0])
    n = den.size - 1
    a = np.zeros((n, n))
    a[0] = -den[1:]
    a[1:, :-1] = np.eye(n - 1)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a / fs
    aug[0, n] = 1.0 / fs
    phi = expm(aug)
    c = np.zeros(n)
    c[n - num.size :] = num
    x, y = np.zeros(n), np.zeros(u.size)
    for k in range(u.size):
        y[k] = c @ x
        x = phi[:n, :n] @ x + phi[:n, n] * u[k]
    return y


def test_plant_follows_the_reference_within_the_bound():
    x, v = _reference()
    cmd = offline_command(PLANT, x, FS, cutoff_hz=100.0)
    y = _simulate_zoh(PLANT, cmd.u, FS)
    err = np.max(np.abs(y - x))
    assert err <= cmd.error["band_residual_peak"] + 1e-12
    assert err < 1e-6 * np.max(np.abs(x))  # the residual is tiny at 100 Hz
    assert cmd.error["simulated_peak_error"] == pytest.approx(err, rel=1e-3, abs=1e-15)
    assert np.max(np.abs(cmd.derivatives[0] - v)) < 1e-8 * np.max(np.abs(v))


def test_a_low_cutoff_leaves_the_residual_it_reports():
    x, _ = _reference(f0=20.0)
    cmd = offline_command(PLANT, x, FS, cutoff_hz=12.0)
    y = _simulate_zoh(PLANT, cmd.u, FS)
    resid = np.sqrt(np.mean((y - x) ** 2))
    assert resid > 1e-2 * np.sqrt(np.mean(x**2))  # 20 Hz is beyond the band
    assert resid == pytest.approx(cmd.error["band_residual_rms"], rel=1e-3)


@pytest.mark.parametrize("bad", ["start", "end", "nan", "short"])
def test_bad_references_are_refused(bad):
    x, _ = _reference()
    if bad == "start":
        x = x[1500:]
    elif bad == "end":
        x = x[:4500]
    elif bad == "nan":
        x[10] = math.nan
    else:
        x = x[:8]
    with pytest.raises(FFGenError):
        offline_command(PLANT, x, FS)


def test_cli_writes_the_command(tmp_path, capsys):
    x, _ = _reference()
    ref = tmp_path / "ref.csv"
    np.savetxt(ref, x)
    out = tmp_path / "cmd.csv"
    code = main(
        [
            "command",
            str(ref),
            "--model",
            "1/(1e-6*s^2 + 2e-3*s + 1)",
            "--fs",
            "1000",
            "--out",
            str(out),
            "--cutoff",
            "100",
            "--format",
            "json",
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["cutoff_hz"] == 100.0 and "ZOH" in summary["method"]
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    header = out.read_text().splitlines()[0].split(",")
    assert header == ["t_s", "x_m", "dx1", "dx2", "u"]
    y = _simulate_zoh(PLANT, table[:, -1], FS)
    assert np.max(np.abs(y - x)) < 1e-9


@pytest.mark.parametrize("bad", ["start", "nan"])
def test_cli_bad_reference_exits_2_and_writes_nothing(bad, tmp_path, capsys):
    x, _ = _reference()
    if bad == "start":
        x = x[1500:]
    ref = tmp_path / "ref.csv"
    text = "\n".join(repr(float(v)) for v in x)
    if bad == "nan":
        text = text.replace(repr(float(x[5])), "nan", 1)
    ref.write_text(text + "\n")
    out = tmp_path / "cmd.csv"
    code = main(["command", str(ref), "--model", "1/(s+1)", "--fs", "1000", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    "scale, model, match",
    [
        (1e307, "avgA", "beyond 1e\\+100 m"),
        (1e90, "1e-250/((s+100)*(s+200)*(s+300))", "overflows a double"),
    ],
)
def test_cli_refuses_what_would_write_nan(scale, model, match, tmp_path, capsys):
    """A reference near 1e308 wrote NaN with exit 0: refused, nothing written."""
    x, _ = _reference()
    ref = tmp_path / "ref.npy"
    np.save(ref, scale * x / np.max(np.abs(x)))
    out = tmp_path / "cmd.csv"
    args = ["command", str(ref), "--model", model, "--fs", "1000", "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and re.search(match, err), err
    assert not out.exists()
