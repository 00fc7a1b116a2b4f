"""Numeric columns from user files, read in bounded chunks: .npy arrays and text lines.

The primitives under :mod:`ffgen.files.records` (test records) and
:func:`ffgen.analysis.signals.read_reference` (reference displacements):

* :func:`npy_header` and :func:`read_npy_columns` read a .npy header, then only the wanted
  columns, :data:`CHUNK_BYTES` at a time (never the whole array, never pickle);
* :func:`count_text_lines` counts the lines of a text file in binary chunks, so a reader can
  preallocate its arrays, and refuses a line longer than :data:`MAX_LINE_BYTES` (a binary file
  or one without line breaks) before anything is decoded;
* :func:`text_blocks` yields whole lines about :data:`CHUNK_BYTES` characters at a time.

Callers check first that the path is a regular file of bounded size
(:func:`ffgen.files.limits.check_regular_file`). Errors are
:class:`~ffgen.errors.DataFileError`.
"""

from __future__ import annotations

import os

import numpy as np

from ffgen.errors import DataFileError
from ffgen.files.limits import MiB

__all__ = [
    "npy_header",
    "read_npy_columns",
    "count_text_lines",
    "text_blocks",
    "MAX_LINE_BYTES",
    "CHUNK_BYTES",
]

#: Longest line of a text file ffgen reads; a longer one (a binary file, a file without line
#: breaks) is refused before it is decoded.
MAX_LINE_BYTES = 64 * 1024
#: Files are read this much at a time.
CHUNK_BYTES = 4 * MiB


def npy_header(path):
    """``(shape, dtype)`` of a .npy file, read from its header alone.

    Parameters
    ----------
    path : str or os.PathLike
        The .npy file.

    Raises
    ------
    DataFileError
        Not a .npy file, an unsupported version, or an object array (which needs pickle).
    """
    try:
        with open(path, "rb") as fh:
            shape, _, dtype, _ = _npy_layout(fh, path)
    except OSError as exc:
        raise DataFileError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    return shape, dtype


def _npy_layout(fh, path):
    try:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise ValueError(f"format version {version[0]}.{version[1]} is not supported")
    except (ValueError, EOFError) as exc:
        raise DataFileError(f"{path}: not a readable .npy array ({exc})") from None
    if dtype.hasobject:
        raise DataFileError(
            f"{path}: not a readable .npy array (an object array, which "
            "needs pickle; ffgen reads numbers only)"
        )
    return shape, fortran, dtype, fh.tell()


def read_npy_columns(path, columns):
    """Columns of a 1-D or 2-D numeric .npy array as float64 arrays, read in chunks.

    Only the wanted columns are kept (a 1-D array is column 0), and the file is read
    :data:`CHUNK_BYTES` at a time, so memory is the output plus one chunk. The caller checks
    shape and dtype first (:func:`npy_header`) and the size of the file
    (:func:`ffgen.files.limits.check_regular_file`).

    Parameters
    ----------
    path : str or os.PathLike
        The .npy file (1-D, or 2-D with samples in rows).
    columns : sequence of int
        The 0-based column indices to keep, in the order returned.
    """
    try:
        with open(path, "rb") as fh:
            shape, fortran, dtype, offset = _npy_layout(fh, path)
            n = int(shape[0])
            width = 1 if len(shape) == 1 else int(shape[1])
            size = dtype.itemsize
            available = os.fstat(fh.fileno()).st_size - offset
            if available < n * width * size:
                raise DataFileError(
                    f"{path}: the .npy array is truncated ({available} bytes "
                    f"of data for shape {shape})"
                )
            out = [np.empty(n) for _ in columns]
            if fortran or width == 1:
                for column, c in zip(out, columns):
                    fh.seek(offset + c * n * size)
                    step = max(1, CHUNK_BYTES // size)
                    for a in range(0, n, step):
                        m = min(step, n - a)
                        column[a : a + m] = np.frombuffer(fh.read(m * size), dtype, m)
            else:
                step = max(1, CHUNK_BYTES // (width * size))
                for a in range(0, n, step):
                    m = min(step, n - a)
                    block = np.frombuffer(fh.read(m * width * size), dtype, m * width)
                    block = block.reshape(m, width)
                    for column, c in zip(out, columns):
                        column[a : a + m] = block[:, c]
    except DataFileError:
        raise
    except OSError as exc:
        raise DataFileError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    except ValueError as exc:  # the file shrank while it was read
        raise DataFileError(f"{path}: not a readable .npy array ({exc})") from None
    return out


def count_text_lines(path, what: str) -> int:
    """Number of lines of a text file (for preallocation), read in binary chunks.

    Raises DataFileError when a line is longer than :data:`MAX_LINE_BYTES` (a binary file,
    or one without line breaks), before any of it is decoded.

    Parameters
    ----------
    path : str or os.PathLike
        The text file.
    what : str
        What the file is, for the message.
    """
    lines, run = 0, 0
    try:
        with open(path, "rb") as fh:
            while chunk := fh.read(CHUNK_BYTES):
                breaks = np.flatnonzero(np.frombuffer(chunk, np.uint8) == 10)
                if breaks.size:
                    longest = max(run + int(breaks[0]), int(np.max(np.diff(breaks), initial=0)) - 1)
                    run = len(chunk) - int(breaks[-1]) - 1
                else:
                    longest, run = run + len(chunk), run + len(chunk)
                if max(longest, run) > MAX_LINE_BYTES:
                    raise DataFileError(
                        f"{path}: a line near line {lines + 1} is longer than "
                        f"{MAX_LINE_BYTES // 1024} KiB; is this a {what}?"
                    )
                lines += int(breaks.size)
    except OSError as exc:
        raise DataFileError(f"cannot read {str(path)!r}: {exc.strerror}") from None
    return lines + 1


def text_blocks(fh):
    """``(number of the block's first line, lines)`` of a text stream, about
    :data:`CHUNK_BYTES` characters at a time (whole lines, line breaks kept).

    Parameters
    ----------
    fh : text stream
        An open text file, read from its current position.
    """
    number = 1
    while block := fh.readlines(CHUNK_BYTES):
        yield number, block
        number += len(block)
