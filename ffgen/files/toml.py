"""Reading a TOML file: bounded (see :mod:`ffgen.files.limits`), UTF-8, one-line errors."""

from __future__ import annotations

import sys

from ffgen.files.limits import MiB, read_bytes_limited

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser from PyPI
    import tomli as tomllib

__all__ = ["read_toml", "MAX_TOML_BYTES"]

MAX_TOML_BYTES = 1 * MiB
"""A TOML file (design file, plant file, frame, controller) larger than 1 MiB is refused unread."""


def read_toml(path, what: str, error: type[Exception], limit: int = MAX_TOML_BYTES) -> dict:
    """The tables of the TOML file ``path``; ``error`` (one line) if it cannot be read.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.
    what : str
        What the file is, for the message ("design file").
    error : type of Exception
        The exception raised (one line) when the file cannot be read or parsed.
    limit : int
        The largest file size accepted, in bytes.
    """
    data = read_bytes_limited(path, limit, what, error)
    try:
        return tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise error(f"{path}: not a text file (not UTF-8)") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML ({exc})") from None
