"""Test records for system identification: command and measured displacement at a rate fs.

A record is what the lab saves after a BLWN test (Section 5 of the paper): the displacement
command sent to the servo-controller and the measured actuator displacement, sampled at
``fs`` Hz, optionally labelled with the specimen condition ("0.0A", "2.5A", ...).

File formats
------------
CSV (``.csv``, ``.txt``, ``.dat``)
    Delimiter: comma, semicolon, tab or whitespace (detected from the first data line).
    Lines starting with ``#`` are comments. A first line with a non-numeric field is a header.
    Columns are chosen as follows:

    1. ``columns=(c, m)`` (CLI ``--columns``): 0-based indices or header names.
    2. A header naming the columns: ``command`` (also ``cmd``, ``u``, ``input``, ``reference``)
       and ``measured`` (also ``meas``, ``y``, ``output``, ``response``, ``displacement``),
       case-insensitive.
    3. Exactly two columns (after dropping a header column called ``t`` or ``time``): the
       first is the command, the second the measurement.

    Anything else (three unnamed columns, say) is refused rather than guessed.
NumPy (``.npy``)
    An N x 2 array (command, measured); an N x K array needs ``columns``.

Size: a record file is a regular file of at most :data:`MAX_RECORD_BYTES` (1 GiB), with lines
of at most :data:`ffgen.files.columns.MAX_LINE_BYTES`; anything else (a FIFO, a device, a
folder, a larger file) is refused before it is read. Reading streams the file in blocks into
preallocated arrays of the two chosen columns: about 16 bytes per sample, linear time.

Validation (:class:`~ffgen.errors.DataFileError`): unreadable file, ragged rows (mismatched
column lengths), non-finite values, fewer than :data:`MIN_SAMPLES` samples, a constant (e.g.
all-zero) command or measurement. Whether a record is long enough for a given Welch segment
is checked by :func:`check_segment`, which raises :class:`~ffgen.errors.IdentificationError`.

Examples
--------
>>> import numpy as np
>>> t = np.arange(4000) / 2000.0
>>> rec = Record.from_arrays(np.sin(7 * t), 0.9 * np.sin(7 * t - 0.1), fs=2000, label="demo")
>>> rec.n_samples, rec.duration
(4000, 2.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain
from pathlib import Path

import numpy as np

from ffgen.checks import positive_number
from ffgen.errors import DataFileError, IdentificationError
from ffgen.files.columns import (
    CHUNK_BYTES,
    count_text_lines,
    npy_header,
    read_npy_columns,
    text_blocks,
)
from ffgen.files.limits import MiB, check_regular_file
from ffgen.progress import progress

__all__ = [
    "Record",
    "read_record",
    "check_segment",
    "MIN_SAMPLES",
    "MIN_SEGMENTS",
    "MAX_RECORD_BYTES",
]

#: Largest record file ffgen reads (CSV or .npy): 1 GiB, about 20 million CSV rows of two
#: full-precision numbers (almost 3 hours at 2 kHz); a larger file is refused before reading.
MAX_RECORD_BYTES = 1024 * MiB
MIN_SAMPLES = 16
MIN_SEGMENTS = 4  # Welch averages needed for a coherence worth reading

_COMMAND_NAMES = ("command", "cmd", "u", "input", "reference")
_MEASURED_NAMES = ("measured", "meas", "y", "output", "response", "displacement")
_TIME_NAMES = ("t", "time")
_CSV_SUFFIXES = (".csv", ".txt", ".dat")


@dataclass(frozen=True, eq=False)
class Record:
    """One identification test: command and measured displacement sampled at ``fs``.

    Attributes
    ----------
    command, measured : numpy.ndarray
        Equal-length float arrays (SI units, m).
    fs : float
        Sampling rate in Hz.
    label : str
        Specimen condition or record name (defaults to the file stem).
    source : str
        Where the record came from (a path, or "arrays").
    """

    command: object
    measured: object
    fs: float
    label: str = "record"
    source: str = "arrays"

    @classmethod
    def from_arrays(
        cls, command, measured, fs, label: str = "record", source: str = "arrays"
    ) -> Record:
        """Validate two equal-length sequences into a record (see the module docstring)."""
        fs = positive_number(fs, "sampling rate", DataFileError)
        where = source if source != "arrays" else f"record {label!r}"
        try:
            cmd = np.asarray(command, dtype=float)
            meas = np.asarray(measured, dtype=float)
        except (TypeError, ValueError):
            raise DataFileError(f"{where}: command and measured must be numbers") from None
        if cmd.ndim != 1 or meas.ndim != 1:
            raise DataFileError(f"{where}: command and measured must be 1-D sequences")
        if cmd.size != meas.size:
            raise DataFileError(
                f"{where}: mismatched lengths (command {cmd.size}, measured {meas.size} samples)"
            )
        if cmd.size < MIN_SAMPLES:
            raise DataFileError(f"{where}: {cmd.size} samples; at least {MIN_SAMPLES} needed")
        for what, x in (("command", cmd), ("measured", meas)):
            bad = np.flatnonzero(~np.isfinite(x))
            if bad.size:
                raise DataFileError(
                    f"{where}: {what} has a non-finite value (NaN or inf) at "
                    f"sample {bad[0]} ({bad.size} in all)"
                )
        if np.all(cmd == cmd[0]):
            raise DataFileError(
                f"{where}: command is constant ({cmd[0]:g}); the record has no excitation"
            )
        if np.all(meas == meas[0]):
            raise DataFileError(
                f"{where}: measured displacement is constant ({meas[0]:g}); "
                "is the channel connected?"
            )
        cmd.setflags(write=False)
        meas.setflags(write=False)
        return cls(cmd, meas, fs, str(label), str(source))

    @property
    def n_samples(self) -> int:
        return int(self.command.size)

    @property
    def duration(self) -> float:
        """Length in seconds (n_samples / fs)."""
        return self.n_samples / self.fs

    def rms(self) -> tuple[float, float]:
        """RMS of command and measured displacement (after removing the mean)."""
        return (float(np.std(self.command)), float(np.std(self.measured)))


def check_segment(record: Record, nperseg: int, noverlap: int) -> int:
    """Number of Welch segments of ``record``; raise when fewer than :data:`MIN_SEGMENTS`.

    Parameters
    ----------
    record : Record
        The test record.
    nperseg : int
        Welch segment length in samples.
    noverlap : int
        Samples shared by consecutive segments.
    """
    step = nperseg - noverlap
    n_seg = 0 if record.n_samples < nperseg else 1 + (record.n_samples - nperseg) // step
    if n_seg < MIN_SEGMENTS:
        needed = nperseg + (MIN_SEGMENTS - 1) * step
        raise IdentificationError(
            f"{record.source if record.source != 'arrays' else record.label}: "
            f"{record.n_samples} samples are too few for segments of {nperseg} samples "
            f"({n_seg} segment(s); at least {MIN_SEGMENTS}, i.e. {needed} samples, needed); "
            "use a shorter segment or a longer record"
        )
    return n_seg


def read_record(
    path, fs, label: str | None = None, columns=None, *, progress: bool = False
) -> Record:
    """Read a test record from a CSV or .npy file.

    The file must be a regular file of at most :data:`MAX_RECORD_BYTES`; it is read in blocks
    into two preallocated arrays (command, measured), so reading holds little more than the
    record itself (16 bytes per sample) and takes time linear in the file's size.

    Parameters
    ----------
    path : str or Path
        The file (see the module docstring for the formats and how columns are chosen).
    fs : float
        Sampling rate in Hz (records carry no time base of their own).
    label : str, optional
        Specimen condition; defaults to the file stem.
    columns : (int or str, int or str), optional
        Command and measured columns: 0-based indices, or header names for a CSV file.
    progress : bool
        Show a progress bar on stderr while a CSV file is read (:func:`ffgen.progress.progress`).

    Returns
    -------
    Record
    """
    path = Path(path)
    fs = positive_number(fs, "sampling rate", DataFileError)
    label = path.stem if label is None else str(label)
    if columns is not None:
        columns = _check_columns(columns, path)
    size = check_regular_file(path, MAX_RECORD_BYTES, "record file", DataFileError)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        command, measured = _read_npy(path, columns)
    elif suffix in _CSV_SUFFIXES:
        command, measured = _read_csv(path, columns, size, progress)
    else:
        raise DataFileError(
            f"{path}: unknown record format {suffix or '(no suffix)'!r}; use .csv/.txt/.dat or .npy"
        )
    return Record.from_arrays(command, measured, fs, label, str(path))


def _check_columns(columns, path):
    if isinstance(columns, str) or len(columns) != 2:
        raise DataFileError(f"{path}: columns must be a pair (command, measured)")
    out = []
    for c in columns:
        if isinstance(c, bool):
            raise DataFileError(f"{path}: bad column {c!r}")
        if isinstance(c, int):
            if c < 0:
                raise DataFileError(f"{path}: column index {c} must be >= 0")
            out.append(c)
        else:
            out.append(str(c).strip())
    if out[0] == out[1]:
        raise DataFileError(f"{path}: command and measured columns are the same ({out[0]!r})")
    return tuple(out)


def _read_npy(path, columns):
    shape, dtype = npy_header(path)
    if len(shape) != 2 or shape[1] < 2:
        raise DataFileError(
            f"{path}: expected an N x 2 array (command, measured), found shape {shape}"
        )
    if dtype.kind not in "iuf":
        raise DataFileError(f"{path}: array must be real numbers, found dtype {dtype}")
    if columns is None:
        if shape[1] != 2:
            raise DataFileError(
                f"{path}: {shape[1]} columns; say which are command and "
                "measured (columns / --columns)"
            )
        columns = (0, 1)
    for c in columns:
        if not isinstance(c, int):
            raise DataFileError(f"{path}: a .npy array has no column names; use indices")
        if c >= shape[1]:
            raise DataFileError(f"{path}: column {c} out of range ({shape[1]} columns)")
    return read_npy_columns(path, columns)


# -- CSV ------------------------------------------------------------------------------------
def _data_lines(block):
    """The lines of a block that hold data: not blank, not a # comment."""
    return [line for line in block if (s := line.lstrip()) and s[0] != "#"]


def _read_csv(path, columns, size, show):
    rows = count_text_lines(path, "CSV record")
    try:
        with open(path, encoding="utf-8-sig") as fh:
            return _parse_csv(fh, path, columns, rows, (size // CHUNK_BYTES + 1, show))
    except OSError as exc:
        raise DataFileError(f"cannot read record {str(path)!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise DataFileError(f"{path}: not a text (UTF-8) file") from None


def _parse_csv(fh, path, columns, rows, bar):
    """(command, measured) of the CSV text in ``fh`` with at most ``rows`` rows; ``bar`` is
    (expected blocks, show a progress bar)."""
    blocks = (
        (number, block, _data_lines(block))
        for number, block in progress(text_blocks(fh), bar[0], "reading", bar[1], "block")
    )
    first_block = next((b for b in blocks if b[2]), None)
    if first_block is None:
        raise DataFileError(f"{path}: no data")
    start, first_lines, lines = first_block
    delimiter = _delimiter(lines[0])
    first = _split(lines[0], delimiter)
    header = None
    if not all(_is_number(f) for f in first):
        header = [f.strip().strip('"').strip("'") for f in first]
    n_cols = len(header) if header else len(first)
    idx = _choose_columns(header, n_cols, columns, path)
    command, measured = np.empty(rows), np.empty(rows)
    done = 0
    for number, block, data in chain(
        [(start, first_lines, lines[1:] if header else lines)], blocks
    ):
        if not data:
            continue
        values = _parse_block(data, delimiter, n_cols)
        if values is None:
            _raise_row_error(
                path, number, block, header is not None and number == start, done, delimiter, n_cols
            )
        m = values.shape[0]
        command[done : done + m] = values[:, idx[0]]
        measured[done : done + m] = values[:, idx[1]]
        done += m
    if done == 0:
        raise DataFileError(f"{path}: a header but no data")
    command.resize(done, refcheck=False)  # in place: the arrays own their memory
    measured.resize(done, refcheck=False)
    return command, measured


def _parse_block(lines, delimiter, n_cols):
    """The numbers of some data lines as an (m, n_cols) array, or None if any line is bad."""
    try:
        values = np.loadtxt(lines, delimiter=delimiter, ndmin=2, dtype=float, comments=None)
    except ValueError:
        return None
    return values if values.shape[1] == n_cols else None


def _raise_row_error(path, number, block, has_header, done, delimiter, n_cols):
    """Find the first bad line of a block that did not parse and say what is wrong with it."""
    row = done
    skip_header = has_header  # the block that holds the header line
    for offset, line in enumerate(block):
        if not ((s := line.lstrip()) and s[0] != "#"):
            continue
        if skip_header:
            skip_header = False
            continue
        row += 1
        fields = _split(line, delimiter)
        where = f"{path}: line {number + offset} (data row {row})"
        if len(fields) != n_cols:
            raise DataFileError(
                f"{where} has {len(fields)} columns, {n_cols} expected (mismatched column lengths)"
            )
        for field in fields:
            if not _is_number(field):
                raise DataFileError(f"{where}: {field.strip()[:40]!r} is not a number")
    raise DataFileError(
        f"{path}: lines {number}-{number + len(block) - 1} cannot be read as numbers"
    )


def _delimiter(line: str):
    for d in (",", ";", "\t"):
        if d in line:
            return d
    return None  # whitespace


def _split(line: str, delimiter):
    return line.split(delimiter) if delimiter else line.split()


def _is_number(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True


def _choose_columns(header, n_cols, columns, path):
    """(command index, measured index) by the rules of the module docstring."""
    if columns is not None:
        idx = []
        for c in columns:
            if isinstance(c, int):
                if c >= n_cols:
                    raise DataFileError(f"{path}: column {c} out of range ({n_cols} columns)")
                idx.append(c)
            else:
                names = [h.lower() for h in header] if header else []
                if c.lower() not in names:
                    raise DataFileError(
                        f"{path}: no column named {c!r}"
                        + (
                            f" (columns: {', '.join(header)})"
                            if header
                            else " (the file has no header)"
                        )
                    )
                idx.append(names.index(c.lower()))
        return tuple(idx)
    if header:
        names = [h.lower() for h in header]
        cmd = [i for i, h in enumerate(names) if h in _COMMAND_NAMES]
        meas = [i for i, h in enumerate(names) if h in _MEASURED_NAMES]
        if len(cmd) == 1 and len(meas) == 1:
            return cmd[0], meas[0]
        rest = [i for i, h in enumerate(names) if h not in _TIME_NAMES]
        if len(rest) == 2 and not cmd and not meas:
            return rest[0], rest[1]
        raise DataFileError(
            f"{path}: cannot tell command and measured apart among columns "
            f"{', '.join(header)}; name them 'command' and 'measured' or give "
            "columns / --columns"
        )
    if n_cols == 2:
        return 0, 1
    raise DataFileError(
        f"{path}: {n_cols} columns and no header; say which are command and "
        "measured (columns / --columns)"
    )
