"""Measured FRF files: layouts, header detection, validation."""

import cmath
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ffgen.errors import DataFileError
from ffgen.files import atomic as atomic_module
from ffgen.files import frf as frf_module
from ffgen.files.frf import FrequencyResponse, parse_frf_csv, read_frf_csv, write_frf_csv


def _write(tmp_path, text, name="frf.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_reim_round_trip_is_bit_exact(tmp_path):
    rng = np.random.default_rng(1)
    f = np.linspace(0.0, 50.0, 37)
    h = rng.normal(size=37) + 1j * rng.normal(size=37)
    write_frf_csv(tmp_path / "x.csv", f, h)
    frf = read_frf_csv(tmp_path / "x.csv")
    assert frf.layout == "reim" and frf.name == "x"
    assert np.array_equal(frf.f, f) and np.array_equal(frf.response, h)


@pytest.mark.parametrize("layout", ["magphase", "dbphase"])
def test_magnitude_phase_layouts_read_back(tmp_path, layout):
    f = np.linspace(0.5, 50.0, 20)
    h = 0.9 * np.exp(-1j * 2 * np.pi * f * 0.01)
    write_frf_csv(tmp_path / "x.csv", f, h, layout=layout)
    frf = read_frf_csv(tmp_path / "x.csv")
    assert frf.layout == layout
    assert np.allclose(frf.response, h, rtol=0, atol=1e-13)


def test_values_by_hand(tmp_path):
    # Magnitude 2 at +90 degrees is 2j; -6.0206 dB at 180 degrees is about -0.5.
    a = read_frf_csv(_write(tmp_path, "freq_hz,mag,phase_deg\n0,1,0\n1,2,90\n"))
    assert a.values[1] == pytest.approx(2j, abs=1e-15)
    b = read_frf_csv(
        _write(
            tmp_path,
            "Frequency [Hz], Magnitude (dB), Phase (deg)\n1, -6.020599913279624, 180\n2,0,0\n",
            "b.csv",
        )
    )
    assert b.layout == "dbphase"
    assert b.values[0] == pytest.approx(-0.5, abs=1e-15)
    c = read_frf_csv(_write(tmp_path, "f,gain,phase_rad\n1,3,%r\n2,1,0\n" % (math.pi / 2), "c.csv"))
    assert c.values[0] == pytest.approx(3j, abs=1e-15)


def test_comments_blank_lines_and_extra_columns(tmp_path):
    text = "# measured 2026-01-01\n\nnote,FREQ,Re,Im\nx,1,0.5,-0.5\n\n# gap\ny,2,0.25,-1\n"
    frf = read_frf_csv(_write(tmp_path, text))
    assert frf.f_hz == (1.0, 2.0)
    assert frf.values == (complex(0.5, -0.5), complex(0.25, -1))


def test_parse_from_stream():
    import io

    frf = parse_frf_csv(io.StringIO("hz,real,imag\n0,1,0\n10,0,1\n"))
    assert isinstance(frf, FrequencyResponse)
    assert cmath.isclose(frf.values[1], 1j)


@pytest.mark.parametrize(
    "text, words",
    [
        ("freq_hz,re\n1,2\n2,3\n", r"re\+im or magnitude\+phase"),
        ("re,im\n1,2\n2,3\n", "no frequency column"),
        ("freq_hz,re,im\n2,1,0\n1,1,0\n", "increase strictly"),
        ("freq_hz,re,im\n1,1,0\n1,1,0\n", "increase strictly"),
        ("freq_hz,re,im\n1,nan,0\n2,1,0\n", "NaN"),
        ("freq_hz,re,im\n1,1,inf\n2,1,0\n", "NaN and infinity"),
        ("freq_hz,re,im\n1,abc,0\n2,1,0\n", "not a number"),
        ("freq_hz,re,im\n-1,1,0\n2,1,0\n", "negative frequency"),
        ("freq_hz,re,im\n1,1\n2,1,0\n", "columns"),
        ("freq_hz,re,im\n1,1,0\n", "at least two"),
        ("", "empty"),
    ],
)
def test_malformed_files_raise_data_file_error(tmp_path, text, words):
    with pytest.raises(DataFileError, match=words):
        read_frf_csv(_write(tmp_path, text))


def test_error_names_the_line(tmp_path):
    with pytest.raises(DataFileError, match=r"frf\.csv:4"):
        read_frf_csv(_write(tmp_path, "freq_hz,re,im\n1,1,0\n2,1,0\n3,NaN,0\n"))


def test_missing_file(tmp_path):
    with pytest.raises(DataFileError, match="cannot read"):
        read_frf_csv(tmp_path / "absent.csv")


def test_write_rejects_bad_layout(tmp_path):
    with pytest.raises(DataFileError, match="layout"):
        write_frf_csv(tmp_path / "x.csv", [1.0], [1.0], layout="polar")


# -- bounded reading, atomic writing ---------------------------------------------------------
@pytest.mark.parametrize("special", ["/dev/zero", "fifo", "folder"])
def test_only_regular_files_are_read(tmp_path, special):
    path = {
        "/dev/zero": Path("/dev/zero"),
        "fifo": tmp_path / "f.csv",
        "folder": tmp_path / "d.csv",
    }[special]
    if special == "fifo":
        os.mkfifo(path)  # opening it for reading would block until a writer comes
    elif special == "folder":
        path.mkdir()
    with pytest.raises(DataFileError, match="not a regular file|is a folder"):
        read_frf_csv(path)


@pytest.mark.parametrize("special", ["/dev/zero", "fifo"])
def test_cli_fit_frf_from_a_device_or_fifo_exits_2(tmp_path, special):
    path = "/dev/zero" if special == "/dev/zero" else tmp_path / "f.csv"
    if special == "fifo":
        os.mkfifo(path)
    out = subprocess.run(
        [sys.executable, "-m", "ffgen", "fit", "avgA", "--taps", "5", "--frf", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "not a regular file" in out.stderr


def test_size_limit(tmp_path, monkeypatch):
    path = _write(tmp_path, "freq_hz,re,im\n1,1,0\n2,1,0\n")
    monkeypatch.setattr(frf_module, "MAX_FRF_BYTES", 10)
    with pytest.raises(DataFileError, match="MiB ffgen reads"):
        read_frf_csv(path)


def test_a_huge_field_is_a_data_file_error(tmp_path):
    path = _write(tmp_path, "freq_hz,re,im\n1,1," + "9" * 200_000 + "\n2,1,0\n")
    with pytest.raises(DataFileError, match="not a CSV file"):
        read_frf_csv(path)


def test_write_is_atomic(tmp_path, monkeypatch):
    """A write that fails leaves the old file as it was and no temporary file behind."""
    path = tmp_path / "x.csv"
    write_frf_csv(path, [1.0, 2.0], [1.0, 0.5j])
    before = path.read_bytes()

    def refuse(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic_module.os, "replace", refuse)
    with pytest.raises(DataFileError, match="No space left"):
        write_frf_csv(path, [1.0, 2.0, 3.0], [2.0, 1.0, 0.5])
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["x.csv"]
