"""Bounded reading: every user file is a regular file checked for size before it is read.

A FIFO, a device such as /dev/zero or a folder is refused without opening it for reading, so
ffgen can neither hang on nor exhaust memory with what a user names as an input.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

__all__ = ["check_regular_file", "read_bytes_limited", "MiB"]

MiB = 1 << 20


def check_regular_file(path, limit: int, what: str, error: type[Exception]) -> int:
    """The size of ``path`` in bytes; ``error`` unless it is a regular file of at most ``limit``.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    limit : int
        The largest size accepted, in bytes.
    what : str
        What the file is, for the message.
    error : type of Exception
        The exception raised for a missing, irregular or too large file.
    """
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise error(f"{what} {str(path)!r} not found") from None
    except OSError as exc:
        raise error(f"cannot read {what} {str(path)!r}: {exc.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise error(f"{what} {str(path)!r} is {kind}")
    if info.st_size > limit:
        raise error(
            f"{what} {str(path)!r} is {info.st_size / MiB:.1f} MiB, more than the "
            f"{limit / MiB:g} MiB ffgen reads"
        )
    return info.st_size


def read_bytes_limited(path, limit: int, what: str, error: type[Exception]) -> bytes:
    """The content of a regular file of at most ``limit`` bytes (see :func:`check_regular_file`).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    limit : int
        The largest size accepted, in bytes.
    what : str
        What the file is, for the message.
    error : type of Exception
        The exception raised for a missing, irregular or too large file.
    """
    check_regular_file(path, limit, what, error)
    try:
        with open(Path(path), "rb") as fh:
            data = fh.read(limit + 1)  # the file may grow between stat and read
    except OSError as exc:
        raise error(f"cannot read {what} {str(path)!r}: {exc.strerror}") from None
    if len(data) > limit:
        raise error(f"{what} {str(path)!r} is larger than the {limit / MiB:g} MiB ffgen reads")
    return data
