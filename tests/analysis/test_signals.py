"""Reference signals: BLWN that starts and ends at rest, user reference files."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ffgen.analysis import signals
from ffgen.analysis.signals import (
    MAX_SAMPLES,
    blwn,
    check_length,
    read_reference,
    rest_problem,
    smootherstep,
    taper,
)
from ffgen.cli import main
from ffgen.errors import DataFileError, EvaluationError
from ffgen.files import columns as columns_module


def test_blwn_rms_rest_and_reproducible():
    x = blwn((0, 5), 0.254e-3, 20.0, seed=3, fs=2000.0)
    assert x.size == 40000
    assert np.sqrt(np.mean(x**2)) == pytest.approx(0.254e-3, rel=1e-12)
    assert x[0] == 0 and x[-1] == 0
    # velocity and acceleration (finite differences) start at zero too
    v = np.diff(x) * 2000.0
    a = np.diff(v) * 2000.0
    assert abs(v[0]) < 1e-6 * np.max(np.abs(v)) and abs(a[0]) < 1e-3 * np.max(np.abs(a))
    assert np.array_equal(x, blwn((0, 5), 0.254e-3, 20.0, seed=3, fs=2000.0))
    assert not np.array_equal(x, blwn((0, 5), 0.254e-3, 20.0, seed=4, fs=2000.0))


def test_blwn_energy_is_in_the_band():
    fs = 1000.0
    x = blwn((2, 8), 1.0, 40.0, seed=0, fs=fs)
    spectrum = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(x.size, 1 / fs)
    inside = spectrum[(f >= 1.5) & (f <= 8.5)].sum()  # taper leakage is narrow
    assert inside / spectrum.sum() > 0.99
    assert spectrum[f > 12].sum() / spectrum.sum() < 1e-4


def test_blwn_bad_input():
    with pytest.raises(EvaluationError, match="Nyquist"):
        blwn((0, 600), 1e-3, 10, 0, fs=1000.0)
    with pytest.raises(EvaluationError, match="low < high"):
        blwn((5, 5), 1e-3, 10, 0, fs=1000.0)
    with pytest.raises(EvaluationError, match="rms"):
        blwn((0, 5), -1.0, 10, 0, fs=1000.0)
    with pytest.raises(EvaluationError, match="no frequency bin"):
        blwn((0.01, 0.02), 1e-3, 1.0, 0, fs=1000.0)


def test_smootherstep_ends():
    s = np.array([0.0, 1.0])
    assert np.array_equal(smootherstep(s), s)
    h = 1e-4  # slope and curvature vanish at 0: the ramp grows like 10 s^3
    assert smootherstep(h) == pytest.approx(10 * h**3, rel=1e-3)


def test_read_csv_and_npy(tmp_path):
    values = np.sin(np.linspace(0, 3, 50)) ** 2 * 1e-3
    csv = tmp_path / "ref.csv"
    csv.write_text("\n".join(repr(float(v)) for v in values) + "\n\n")
    assert np.array_equal(read_reference(csv), values)
    npy = tmp_path / "ref.npy"
    np.save(npy, values)
    assert np.array_equal(read_reference(npy), values)
    np.save(npy, values.reshape(-1, 1))
    assert np.array_equal(read_reference(npy), values)


@pytest.mark.parametrize(
    "content, message",
    [
        ("", "empty"),
        ("\n\n", "empty"),
        ("desired\n" + "0.0\n" * 20, "line 1: 'desired' is not a number"),
        ("0.0\n" * 5 + "abc\n" + "0.0\n" * 20, "line 6"),
        ("0.0\n" * 5 + "nan\n" + "0.0\n" * 20, "sample 6"),
        ("0.0\n" * 5 + "inf\n" + "0.0\n" * 20, "sample 6"),
        ("0.0,1.0\n" * 20, "2 columns"),
        ("0.0 1.0\n" * 20, "2 columns"),
        ("0.0\n" * 5, "at least"),
    ],
)
def test_bad_csv(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(DataFileError, match=message):
        read_reference(path)


def test_bad_npy_and_missing(tmp_path):
    path = tmp_path / "bad.npy"
    np.save(path, np.zeros((30, 2)))
    with pytest.raises(DataFileError, match="shape"):
        read_reference(path)
    np.save(path, np.zeros(30, complex))
    with pytest.raises(DataFileError, match="real numbers"):
        read_reference(path)
    path.write_bytes(b"not an npy file")
    with pytest.raises(DataFileError, match="npy"):
        read_reference(path)
    with pytest.raises(DataFileError, match="not found"):
        read_reference(tmp_path / "missing.csv")
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81" * 10)
    with pytest.raises(DataFileError):
        read_reference(binary)


def test_rest_problem_and_taper():
    fs = 1000.0
    t = np.arange(2000) / fs
    assert "starts at" in rest_problem(1e-3 * np.cos(2 * np.pi * t), fs)
    moving = 1e-3 * np.sin(2 * np.pi * t)
    assert "moving" in rest_problem(moving, fs)
    assert rest_problem(taper(moving, fs, 0.5, ends="start"), fs) is None
    assert rest_problem(blwn((0, 5), 1e-3, 10.0, 0, fs), fs) is None
    tapered = taper(moving, fs, 0.5, ends="start")
    assert np.array_equal(tapered[500:], moving[500:])  # only the start is touched


# -- limits: bounded files, records ffgen can simulate -----------------------------------------
@pytest.mark.parametrize("special", ["/dev/zero", "fifo", "folder"])
def test_reference_must_be_a_regular_file(tmp_path, special):
    path = {
        "/dev/zero": Path("/dev/zero"),
        "fifo": tmp_path / "r.csv",
        "folder": tmp_path / "d.csv",
    }[special]
    if special == "fifo":
        os.mkfifo(path)  # opening it for reading would block until a writer comes
    elif special == "folder":
        path.mkdir()
    with pytest.raises(DataFileError, match="not a regular file|is a folder"):
        read_reference(path)
    out = subprocess.run(
        [sys.executable, "-m", "ffgen", "track", "avgA", "--reference", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and out.stdout == "" and out.stderr.count("\n") == 1


def test_reference_size_and_length_limits(tmp_path, monkeypatch):
    path = tmp_path / "r.csv"
    path.write_text("0.0\n" * 40)
    monkeypatch.setattr(signals, "MAX_REFERENCE_BYTES", 100)
    with pytest.raises(DataFileError, match="MiB ffgen reads"):
        read_reference(path)
    monkeypatch.setattr(signals, "MAX_REFERENCE_BYTES", 1 << 20)
    monkeypatch.setattr(signals, "MAX_SAMPLES", 30)
    with pytest.raises(DataFileError, match="more than the 30"):
        read_reference(path)
    np.save(tmp_path / "r.npy", np.zeros(40))
    with pytest.raises(DataFileError, match="more than the 30"):
        read_reference(tmp_path / "r.npy")


def test_reference_csv_in_many_blocks(tmp_path, monkeypatch):
    monkeypatch.setattr(columns_module, "CHUNK_BYTES", 500)
    values = np.sin(np.linspace(0, 3, 2000)) ** 2 * 1e-3
    lines = [repr(float(v)) for v in values]
    lines[1500] += ","  # a trailing comma is allowed, in any block
    path = tmp_path / "r.csv"
    path.write_text("\n".join(lines) + "\n")
    assert np.array_equal(read_reference(path), values)
    lines[1700] = "0.0 1.0"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFileError, match="line 1701 has 2 columns"):
        read_reference(path)


def test_runaway_blwn_is_refused_before_allocating():
    import tracemalloc

    tracemalloc.start()
    try:
        with pytest.raises(EvaluationError, match=r"2e\+12 samples, more than the 5e\+07"):
            blwn((0, 5), 0.254e-3, 1e9, 0, 2000.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1_000_000  # bytes: nothing of the 2e12 samples was allocated
    with pytest.raises(EvaluationError, match="shorter"):
        check_length(MAX_SAMPLES + 1, 2000.0, "a record", "use a shorter one")
    check_length(1000, 2000.0, "a record", "use a shorter one")


def test_cli_runaway_blwn_exits_2_with_the_limit(capsys):
    assert main(["track", "avgA", "--blwn", "0-5,0.000254,1e9,0"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert "5e+07 samples" in err and "shorter duration" in err
