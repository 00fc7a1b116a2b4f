"""Reading test records (CSV, .npy): column choice, labels and every kind of bad input."""

import os
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from ffgen.errors import DataFileError, FFGenError, IdentificationError
from ffgen.files import columns as columns_module
from ffgen.files import records as records_module
from ffgen.files.columns import MAX_LINE_BYTES
from ffgen.files.records import MIN_SAMPLES, MIN_SEGMENTS, Record, check_segment, read_record

N = 200


@pytest.fixture
def columns():
    rng = np.random.default_rng(3)
    u = rng.standard_normal(N) * 1e-4
    y = 0.5 * u + rng.standard_normal(N) * 1e-6
    t = np.arange(N) / 2000.0
    return t, u, y


def write_rows(path, rows, header=None, sep=","):
    lines = [sep.join(header)] if header else []
    lines += [sep.join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_csv_with_header_named_columns(tmp_path, columns):
    t, u, y = columns
    # measured first: the header, not the position, decides
    path = write_rows(tmp_path / "r.csv", zip(y, u), header=("Measured", "Command"))
    rec = read_record(path, fs=2000)
    np.testing.assert_array_equal(rec.command, u)  # repr round-trips exactly
    np.testing.assert_array_equal(rec.measured, y)
    assert rec.label == "r" and rec.fs == 2000.0 and rec.n_samples == N
    assert rec.duration == pytest.approx(N / 2000.0)


@pytest.mark.parametrize(
    "header", [("time", "u", "y"), ("t", "cmd", "displacement"), ("t", "a", "b")]
)
def test_csv_time_column_and_aliases(tmp_path, columns, header):
    t, u, y = columns
    path = write_rows(tmp_path / "r.csv", zip(t, u, y), header=header)
    rec = read_record(path, fs=2000, label="2.5A")
    np.testing.assert_array_equal(rec.command, u)
    np.testing.assert_array_equal(rec.measured, y)
    assert rec.label == "2.5A"


@pytest.mark.parametrize("sep", [",", ";", "\t", " "])
def test_csv_without_header_two_columns_any_delimiter(tmp_path, columns, sep):
    _, u, y = columns
    path = write_rows(tmp_path / "r.txt", zip(u, y), sep=sep)
    text = "# BLWN test, 0.0 A\n\n" + path.read_text()
    path.write_text(text)
    rec = read_record(path, fs=1000)
    np.testing.assert_array_equal(rec.command, u)
    np.testing.assert_array_equal(rec.measured, y)


def test_csv_with_utf8_bom(tmp_path, columns):
    _, u, y = columns
    path = tmp_path / "r.csv"
    write_rows(path, zip(u, y), header=("command", "measured"))
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    np.testing.assert_array_equal(read_record(path, 2000).command, u)


def test_three_unnamed_columns_refused_then_chosen(tmp_path, columns):
    t, u, y = columns
    path = write_rows(tmp_path / "r.csv", zip(t, u, y))
    with pytest.raises(DataFileError, match="3 columns and no header"):
        read_record(path, 2000)
    rec = read_record(path, 2000, columns=(1, 2))
    np.testing.assert_array_equal(rec.command, u)
    named = write_rows(tmp_path / "n.csv", zip(t, u, y), header=("a", "in", "out"))
    with pytest.raises(DataFileError, match="cannot tell command and measured"):
        read_record(named, 2000)
    rec = read_record(named, 2000, columns=("IN", "out"))
    np.testing.assert_array_equal(rec.measured, y)
    with pytest.raises(DataFileError, match="no column named 'x'"):
        read_record(named, 2000, columns=("x", "out"))
    with pytest.raises(DataFileError, match="out of range"):
        read_record(named, 2000, columns=(0, 5))
    with pytest.raises(DataFileError, match="the same"):
        read_record(named, 2000, columns=(1, 1))


def test_npy_record(tmp_path, columns):
    t, u, y = columns
    np.save(tmp_path / "r.npy", np.column_stack([u, y]))
    rec = read_record(tmp_path / "r.npy", 2000)
    np.testing.assert_array_equal(rec.command, u)
    np.testing.assert_array_equal(rec.measured, y)
    np.save(tmp_path / "w.npy", np.column_stack([t, u, y]))
    with pytest.raises(DataFileError, match="3 columns"):
        read_record(tmp_path / "w.npy", 2000)
    np.testing.assert_array_equal(read_record(tmp_path / "w.npy", 2000, columns=(1, 2)).measured, y)


@pytest.mark.parametrize(
    "array", [np.zeros(N), np.zeros((N, 1)), np.zeros((N, 2), complex), np.array([["a", "b"]] * N)]
)
def test_npy_bad_shapes_and_types(tmp_path, array):
    np.save(tmp_path / "r.npy", array)
    with pytest.raises(DataFileError):
        read_record(tmp_path / "r.npy", 2000)


def test_npy_pickled_object_refused(tmp_path):
    np.save(tmp_path / "r.npy", np.array([{"a": 1}] * 3, dtype=object), allow_pickle=True)
    with pytest.raises(DataFileError, match="npy"):
        read_record(tmp_path / "r.npy", 2000)


def test_mismatched_column_lengths(tmp_path, columns):
    _, u, y = columns
    path = write_rows(tmp_path / "r.csv", zip(u, y), header=("command", "measured"))
    lines = path.read_text().splitlines()
    lines[7] = lines[7].split(",")[0]  # data row 7 loses its measured value
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFileError, match="mismatched column lengths") as info:
        read_record(path, 2000)
    assert "row" in str(info.value)
    with pytest.raises(DataFileError, match="mismatched lengths"):
        Record.from_arrays(u, y[:-1], 2000)


def test_non_finite_values(tmp_path, columns):
    _, u, y = columns
    y = y.copy()
    y[17] = np.nan
    path = write_rows(tmp_path / "r.csv", zip(u, y))
    with pytest.raises(DataFileError, match="measured has a non-finite value .* sample 17"):
        read_record(path, 2000)
    u = u.copy()
    u[3] = np.inf
    with pytest.raises(DataFileError, match="command has a non-finite"):
        Record.from_arrays(u, columns[2], 2000)


@pytest.mark.parametrize("value", [0.0, 1e-3])
def test_constant_command_refused(value, columns):
    _, _, y = columns
    with pytest.raises(DataFileError, match="command is constant"):
        Record.from_arrays(np.full(N, value), y, 2000)


def test_constant_measurement_refused(columns):
    _, u, _ = columns
    with pytest.raises(DataFileError, match="measured displacement is constant"):
        Record.from_arrays(u, np.zeros(N), 2000)


def test_too_few_samples(columns):
    _, u, y = columns
    k = MIN_SAMPLES - 1
    with pytest.raises(DataFileError, match=f"{k} samples"):
        Record.from_arrays(u[:k], y[:k], 2000)


def test_check_segment_counts_welch_segments(columns):
    _, u, y = columns
    rec = Record.from_arrays(u, y, 2000)
    # N = 200, segment 64, overlap 32: 1 + (200 - 64) // 32 = 5 segments
    assert check_segment(rec, 64, 32) == 5
    assert MIN_SEGMENTS == 4
    with pytest.raises(IdentificationError, match=r"\(3 segment"):
        check_segment(rec, 64, 0)  # 1 + 136 // 64 = 3 segments without overlap
    with pytest.raises(IdentificationError, match="too few for segments of 128"):
        check_segment(rec, 128, 64)  # 1 + 72 // 64 = 2 segments
    with pytest.raises(IdentificationError, match="too few"):
        check_segment(rec, 400, 200)


@pytest.mark.parametrize("fs", [0, -1, float("nan"), float("inf"), "fast", True])
def test_bad_sampling_rate(fs, columns):
    _, u, y = columns
    with pytest.raises(DataFileError, match="sampling rate"):
        Record.from_arrays(u, y, fs)


def test_file_problems(tmp_path):
    with pytest.raises(DataFileError, match="not found"):
        read_record(tmp_path / "missing.csv", 2000)
    (tmp_path / "r.xlsx").write_text("x")
    with pytest.raises(DataFileError, match="unknown record format"):
        read_record(tmp_path / "r.xlsx", 2000)
    (tmp_path / "empty.csv").write_text("# only a comment\n\n")
    with pytest.raises(DataFileError, match="no data"):
        read_record(tmp_path / "empty.csv", 2000)
    (tmp_path / "head.csv").write_text("command,measured\n")
    with pytest.raises(DataFileError, match="header but no data"):
        read_record(tmp_path / "head.csv", 2000)
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(DataFileError, match="UTF-8"):
        read_record(tmp_path / "bin.csv", 2000)
    (tmp_path / "word.csv").write_text("command,measured\n1,2\n3,oops\n" + "1,2\n" * 20)
    with pytest.raises(DataFileError, match="oops"):
        read_record(tmp_path / "word.csv", 2000)


def test_errors_are_ffgen_errors():
    assert issubclass(DataFileError, FFGenError) and issubclass(IdentificationError, FFGenError)


# -- bounded, streamed reading ----------------------------------------------------------------
def _cli(*argv, timeout=60):
    """``python -m ffgen`` in a fresh process; a hang fails the test instead of stalling it."""
    return subprocess.run(
        [sys.executable, "-m", "ffgen", *map(str, argv)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize("special", ["/dev/zero", "fifo", "folder"])
def test_only_regular_files_are_read(tmp_path, special):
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
        read_record(path, 2000)
    out = _cli("identify", path, "--fs", 2000, "--poles", 3)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "record file" in out.stderr


def test_size_limit_is_checked_before_reading(tmp_path, columns, monkeypatch):
    _, u, y = columns
    path = write_rows(tmp_path / "r.csv", zip(u, y))
    monkeypatch.setattr(records_module, "MAX_RECORD_BYTES", path.stat().st_size - 1)
    with pytest.raises(DataFileError, match="MiB ffgen reads"):
        read_record(path, 2000)
    np.save(tmp_path / "r.npy", np.column_stack([u, y]))
    monkeypatch.setattr(records_module, "MAX_RECORD_BYTES", 100)
    with pytest.raises(DataFileError, match="MiB ffgen reads"):
        read_record(tmp_path / "r.npy", 2000)


def test_a_file_without_line_breaks_is_refused_before_decoding(tmp_path):
    path = tmp_path / "r.csv"
    path.write_bytes(b"1" * (MAX_LINE_BYTES + 10))
    with pytest.raises(DataFileError, match="longer than 64 KiB"):
        read_record(path, 2000)


def test_csv_read_in_many_blocks(tmp_path, monkeypatch):
    """Values and the line named in an error are right across block boundaries."""
    monkeypatch.setattr(columns_module, "CHUNK_BYTES", 1000)
    rng = np.random.default_rng(7)
    u, y = rng.standard_normal(3000), rng.standard_normal(3000)
    lines = ["# a comment", "command,measured"]
    for k, (a, b) in enumerate(zip(u, y)):
        lines.append(f"{float(a)!r},{float(b)!r}")
        if k % 500 == 0:
            lines += ["", "# gap"]
    path = tmp_path / "r.csv"
    path.write_text("\n".join(lines) + "\n")
    rec = read_record(path, 2000)
    np.testing.assert_array_equal(rec.command, u)
    np.testing.assert_array_equal(rec.measured, y)
    bad = lines[:]
    bad[2500] = "1.0,oops"
    path.write_text("\n".join(bad) + "\n")
    with pytest.raises(DataFileError, match=r"line 2501 .*'oops' is not a number"):
        read_record(path, 2000)
    bad[2500] = "1.0"
    path.write_text("\n".join(bad) + "\n")
    with pytest.raises(DataFileError, match=r"line 2501 .*mismatched column lengths"):
        read_record(path, 2000)


def test_csv_reader_memory_is_about_the_record(tmp_path, monkeypatch):
    """Peak memory of reading <= 3x the record's binary size (16 bytes a row); reading the
    whole text and splitting it into lines took about 24x."""
    monkeypatch.setattr(columns_module, "CHUNK_BYTES", 1 << 16)
    n = 200_000
    rng = np.random.default_rng(1)
    data = np.column_stack([rng.standard_normal(n), rng.standard_normal(n)])
    path = tmp_path / "r.csv"
    np.savetxt(path, data, delimiter=",", fmt="%.17g", header="command,measured", comments="")
    tracemalloc.start()
    try:
        rec = read_record(path, 2000)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    np.testing.assert_array_equal(rec.command, data[:, 0])
    assert peak <= 3 * 16 * n


@pytest.mark.parametrize("order", ["C", "F"])
def test_npy_columns_read_in_chunks_any_layout(tmp_path, monkeypatch, order):
    monkeypatch.setattr(columns_module, "CHUNK_BYTES", 256)
    rng = np.random.default_rng(2)
    data = np.asarray(rng.standard_normal((1000, 3)), order=order).astype(">f8")
    np.save(tmp_path / "r.npy", data)
    rec = read_record(tmp_path / "r.npy", 2000, columns=(2, 0))
    np.testing.assert_array_equal(rec.command, data[:, 2].astype(float))
    np.testing.assert_array_equal(rec.measured, data[:, 0].astype(float))


def test_truncated_npy_is_refused(tmp_path, columns):
    _, u, y = columns
    path = tmp_path / "r.npy"
    np.save(path, np.column_stack([u, y]))
    path.write_bytes(path.read_bytes()[:-8])
    with pytest.raises(DataFileError, match="truncated"):
        read_record(path, 2000)


def test_error_in_the_block_after_the_header(tmp_path, monkeypatch):
    """The header alone in the first block: the first data line is still a data line."""
    monkeypatch.setattr(columns_module, "CHUNK_BYTES", 16)
    path = tmp_path / "r.csv"
    path.write_text("command,measured\n" + "1.0,x\n" + "1.0,2.0\n" * 20)
    with pytest.raises(DataFileError, match=r"line 2 \(data row 1\): 'x' is not a number"):
        read_record(path, 2000)
