"""Measured frequency responses (FRFs) of the PLANT, read from and written to CSV.

A file holds the measured response G(j 2 pi f) of the servo-hydraulic plant (command in,
displacement out), not of the controller; ``ffgen fit --frf`` inverts it. One header row names
the columns, which are recognised case-insensitively (spaces, brackets and dashes are read as
``_``, so ``Frequency [Hz]`` is ``frequency_hz``):

* frequency (Hz): ``f``, ``freq``, ``frequency``, ``f_hz``, ``freq_hz``, ``frequency_hz``,
  ``hz``;
* real and imaginary part: ``re``, ``real`` and ``im``, ``imag``, ``imaginary``;
* magnitude, linear: ``mag``, ``magnitude``, ``abs``, ``gain``;
* magnitude in dB (20 log10): ``mag_db``, ``magnitude_db``, ``gain_db``, ``db``;
* phase in degrees: ``phase``, ``phase_deg``, ``deg``; in radians: ``phase_rad``, ``rad``.

A file has a frequency column and either re+im or a magnitude (linear or dB) + phase (degrees
unless the header says ``rad``). Lines starting with ``#`` and blank lines are ignored;
extra columns are ignored. Frequencies must be finite, >= 0 and strictly increasing; every
value finite. Anything else raises :class:`~ffgen.errors.DataFileError` naming the line.

Examples
--------
>>> import io
>>> frf = parse_frf_csv(io.StringIO("freq_hz,re,im\\n1,0.5,-0.5\\n2,0.25,-0.75\\n"))
>>> frf.values[1]
(0.25-0.75j)
>>> frf.layout
'reim'
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ffgen.errors import DataFileError
from ffgen.files.atomic import write_atomic
from ffgen.files.limits import MiB, check_regular_file

__all__ = [
    "FrequencyResponse",
    "read_frf_csv",
    "parse_frf_csv",
    "write_frf_csv",
    "MAX_ROWS",
    "MAX_FRF_BYTES",
]

#: Most frequency points a file may hold.
MAX_ROWS = 1_000_000
#: Largest FRF file ffgen reads: 64 MiB, room for MAX_ROWS rows of three full-precision numbers.
MAX_FRF_BYTES = 64 * MiB

_ALIASES = {
    "freq": ("f", "freq", "frequency", "f_hz", "freq_hz", "frequency_hz", "hz"),
    "re": ("re", "real"),
    "im": ("im", "imag", "imaginary"),
    "mag": ("mag", "magnitude", "abs", "gain"),
    "mag_db": ("mag_db", "magnitude_db", "gain_db", "db"),
    "phase_deg": ("phase", "phase_deg", "deg"),
    "phase_rad": ("phase_rad", "rad"),
}


@dataclass(frozen=True)
class FrequencyResponse:
    """A measured plant frequency response.

    Attributes
    ----------
    f_hz : tuple of float
        Frequencies in Hz, strictly increasing, >= 0.
    values : tuple of complex
        G(j 2 pi f) of the plant at those frequencies.
    name : str
        Short label (the file's stem).
    source : str
        Where it came from (the path).
    layout : str
        Column layout read: "reim", "magphase" (linear magnitude) or "dbphase".
    """

    f_hz: tuple
    values: tuple
    name: str = "frf"
    source: str = ""
    layout: str = "reim"
    meta: tuple = field(default=(), compare=False)

    def __post_init__(self):
        if len(self.f_hz) != len(self.values):
            raise DataFileError("FRF: frequencies and values differ in length")

    @property
    def f(self):
        """Frequencies as a numpy array (Hz)."""
        return np.array(self.f_hz, dtype=float)

    @property
    def response(self):
        """Values as a complex numpy array."""
        return np.array(self.values, dtype=complex)


def _canonical(header: str) -> str:
    text = re.sub(r"[\s\[\]()\-/]+", "_", header.strip().lower())
    return text.strip("_")


def _column_roles(header: list[str], where: str) -> dict:
    roles = {}
    for index, raw in enumerate(header):
        key = _canonical(raw)
        for role, names in _ALIASES.items():
            if key in names and role not in roles:
                roles[role] = index
    if "freq" not in roles:
        raise DataFileError(
            f"{where}: no frequency column (header needs one of "
            f"{', '.join(_ALIASES['freq'])}); found {', '.join(header)}"
        )
    if "re" in roles and "im" in roles:
        return {"layout": "reim", "freq": roles["freq"], "x": roles["re"], "y": roles["im"]}
    phase = "phase_deg" if "phase_deg" in roles else "phase_rad" if "phase_rad" in roles else None
    mag = "mag" if "mag" in roles else "mag_db" if "mag_db" in roles else None
    if mag and phase:
        return {
            "layout": "dbphase" if mag == "mag_db" else "magphase",
            "freq": roles["freq"],
            "x": roles[mag],
            "y": roles[phase],
            "radians": phase == "phase_rad",
        }
    raise DataFileError(
        f"{where}: needs columns re+im or magnitude+phase "
        f"(e.g. 'freq_hz,re,im' or 'freq_hz,mag_db,phase_deg'); "
        f"found {', '.join(header)}"
    )


def _number(text: str, what: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise DataFileError(f"{where}: {what} {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise DataFileError(f"{where}: {what} is {text.strip()} (NaN and infinity are refused)")
    return value


def parse_frf_csv(stream, name: str = "frf", source: str = "<stream>") -> FrequencyResponse:
    """Parse CSV text (an open text stream) into a :class:`FrequencyResponse`, row by row.

    Parameters
    ----------
    stream : text stream
        Open CSV text with a header row (see the module docstring for the columns).
    name : str
        The name of the response.
    source : str
        Where the text comes from, for the messages (``source:line``).
    """
    roles = header = None
    needed = 0
    f, values = [], []
    try:
        for line, row in enumerate(csv.reader(stream), start=1):
            if not row or not any(c.strip() for c in row) or row[0].lstrip().startswith("#"):
                continue
            where = f"{source}:{line}"
            if roles is None:
                header, roles = row, _column_roles(row, where)
                needed = max(roles["freq"], roles["x"], roles["y"]) + 1
                continue
            if len(row) < needed:
                raise DataFileError(f"{where}: {len(row)} columns, {needed} expected")
            freq = _number(row[roles["freq"]], "frequency", where)
            x = _number(row[roles["x"]], header[roles["x"]].strip(), where)
            y = _number(row[roles["y"]], header[roles["y"]].strip(), where)
            if freq < 0:
                raise DataFileError(f"{where}: negative frequency {freq}")
            if f and freq <= f[-1]:
                raise DataFileError(
                    f"{where}: frequencies must increase strictly ({freq} after {f[-1]})"
                )
            f.append(freq)
            values.append(_complex(x, y, roles))
            if len(f) > MAX_ROWS:
                raise DataFileError(f"{source}: more than {MAX_ROWS} rows")
    except csv.Error as exc:
        raise DataFileError(f"{source}: not a CSV file ({exc})") from None
    if roles is None:
        raise DataFileError(f"{source}: empty FRF file (a header row and data rows are needed)")
    if len(f) < 2:
        raise DataFileError(f"{source}: at least two frequency points are needed")
    return FrequencyResponse(tuple(f), tuple(values), name, source, roles["layout"])


def _complex(x: float, y: float, roles: dict) -> complex:
    if roles["layout"] == "reim":
        return complex(x, y)
    mag = 10.0 ** (x / 20.0) if roles["layout"] == "dbphase" else x
    phase = y if roles.get("radians") else math.radians(y)
    return complex(mag * math.cos(phase), mag * math.sin(phase))


def read_frf_csv(path) -> FrequencyResponse:
    """Read a measured plant FRF from a CSV file (see the module docstring for the columns).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file; its stem names the response.

    Raises
    ------
    DataFileError
        A missing file, one that is not a regular file or larger than :data:`MAX_FRF_BYTES`,
        or malformed content.
    """
    path = Path(path)
    if not os.path.lexists(path):
        raise DataFileError(f"cannot read FRF file {str(path)!r}: no such file")
    check_regular_file(path, MAX_FRF_BYTES, "FRF file", DataFileError)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            return parse_frf_csv(fh, name=path.stem, source=str(path))
    except OSError as exc:
        raise DataFileError(f"cannot read FRF file {str(path)!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise DataFileError(f"{path}: not a UTF-8 text file") from None


def write_frf_csv(path, f_hz, values, layout: str = "reim") -> None:
    """Write an FRF as CSV in one of the layouts "reim", "magphase" or "dbphase", atomically.

    Numbers are written with ``repr`` so that a "reim" file reads back bit for bit.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file to write.
    f_hz : array_like of float
        Frequencies in Hz.
    values : array_like of complex
        The plant's response at ``f_hz``.
    layout : {"reim", "magphase", "dbphase"}
        Real and imaginary parts, magnitude and phase in degrees, or magnitude in dB and phase.
    """
    f = np.asarray(f_hz, dtype=float)
    h = np.asarray(values, dtype=complex)
    if f.shape != h.shape or f.ndim != 1:
        raise DataFileError("write_frf_csv: f_hz and values must be 1-D of equal length")
    headers = {
        "reim": ("freq_hz", "re", "im"),
        "magphase": ("freq_hz", "mag", "phase_deg"),
        "dbphase": ("freq_hz", "mag_db", "phase_deg"),
    }
    if layout not in headers:
        raise DataFileError(f"write_frf_csv: layout must be one of {', '.join(headers)}")
    text = io.StringIO()
    out = csv.writer(text, lineterminator="\n")
    out.writerow(headers[layout])
    for fk, hk in zip(f, h):
        if layout == "reim":
            x, y = hk.real, hk.imag
        else:
            x = abs(hk) if layout == "magphase" else 20.0 * math.log10(abs(hk))
            y = math.degrees(math.atan2(hk.imag, hk.real))
        out.writerow((repr(float(fk)), repr(float(x)), repr(float(y))))
    write_atomic(path, text.getvalue(), error=DataFileError)
