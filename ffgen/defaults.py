"""The package defaults: one table of the values ffgen assumes when a caller gives none.

Modelled on python-control's ``control/config.py``: :data:`defaults` maps documented keys
(``'ffgen.fs'``, ``'converter.bits'``, ...) to values; a function whose argument is None (or a
dataclass field left out) reads the table when it is called, so changing an entry changes what
the API uses from then on. :func:`set_defaults` changes entries (unknown keys refused),
:func:`reset_defaults` restores the table below, and :func:`use_defaults` changes entries for
the duration of a ``with`` block.

>>> from ffgen.defaults import defaults, use_defaults
>>> defaults["ffgen.fs"]
2000.0
>>> with use_defaults({"ffgen.fs": 4096.0}):
...     defaults["ffgen.fs"]
4096.0
>>> defaults["ffgen.fs"]
2000.0

The RTHS benchmark's converters (``ffgen/rths/kernel.c``) are compiled with the converter
entries' values; a test checks that they agree with this table.
"""

from __future__ import annotations

import dataclasses
from contextlib import contextmanager

__all__ = [
    "defaults",
    "DOCUMENTATION",
    "set_defaults",
    "reset_defaults",
    "use_defaults",
    "default_field",
]

_TABLE = {
    # key: (value, what it is)
    "ffgen.fs": (2000.0, "sampling rate of a design, in Hz (the paper's 2 kHz)"),
    "converter.bits": (18, "bits of the A/D and D/A converters"),
    "converter.range_v": (3.8, "range +-V of the converters, in volts"),
    "converter.stroke_m": (
        0.1524,
        "displacement at the converters' full scale, in m (the paper's +-152.4 mm stroke): "
        "the default scaling is stroke_m / range_v metres per volt",
    ),
    "evaluation.band_hz": (
        50.0,
        "upper edge in Hz of the band a controller is judged over against the continuous "
        "inverse (design errors, frequency figures of merit)",
    ),
    "fit.band_hz": (
        50.0,
        "upper edge in Hz of a fit's default band at the rate ffgen.fs, scaled with fs",
    ),
    "noise.band_hz": ((0.0, 20.0), "band (low, high) in Hz of the in-band model error"),
    "reference.band_hz": ((0.0, 5.0), "band (low, high) in Hz of the default BLWN reference"),
    "reference.rms_m": (
        0.254e-3,
        "RMS in m of the default BLWN reference (the paper's identification RMS, 0.254 mm)",
    ),
    "reference.seconds": (60.0, "length in s of the default BLWN reference of ffgen track"),
    "precision.input_magnitude_m": (0.01, "displacement magnitude of the precision report, m"),
    "precision.double_bound": (
        1e-6,
        "largest expected relative command error accepted in double code",
    ),
    "precision.float_bound": (
        1e-4,
        "largest expected relative command error accepted in float code",
    ),
    "precision.noise_warn_fraction": (
        0.01,
        "share of the D/A half-range that input noise may take before ffgen generate warns",
    ),
}

DOCUMENTATION = {key: doc for key, (_, doc) in _TABLE.items()}
"""What each key of :data:`defaults` means (its units included)."""

defaults = {key: value for key, (value, _) in _TABLE.items()}
"""The current defaults, key -> value (see :data:`DOCUMENTATION`)."""


def default_field(key: str):
    """A dataclass field whose default is read from :data:`defaults` when an instance is made.

    Parameters
    ----------
    key : str
        A key of the table, e.g. ``"ffgen.fs"``.
    """
    _check_keys((key,))
    return dataclasses.field(default_factory=lambda: defaults[key])


def _check_keys(keys) -> None:
    unknown = [k for k in keys if k not in _TABLE]
    if unknown:
        raise KeyError(f"unknown default {unknown[0]!r} (known: {', '.join(_TABLE)})")


def set_defaults(changes: dict | None = None, /, **keywords) -> None:
    """Change entries of :data:`defaults`.

    Parameters
    ----------
    changes : dict, optional
        Entries by their full key, e.g. ``{"ffgen.fs": 4096.0}``.
    **keywords
        Entries by key with the dot written as a double underscore, e.g.
        ``ffgen__fs=4096.0``.

    Raises
    ------
    KeyError
        A key that is not in the table (nothing is changed).
    """
    merged = dict(changes or {})
    merged.update({k.replace("__", "."): v for k, v in keywords.items()})
    _check_keys(merged)
    defaults.update(merged)


def reset_defaults() -> None:
    """Restore every entry of :data:`defaults` to the value documented in this module."""
    defaults.clear()
    defaults.update({key: value for key, (value, _) in _TABLE.items()})


@contextmanager
def use_defaults(changes: dict):
    """Change entries of :data:`defaults` for the duration of a ``with`` block.

    Parameters
    ----------
    changes : dict
        Entries by their full key, e.g. ``{"converter.bits": 16}``.

    Raises
    ------
    KeyError
        A key that is not in the table (nothing is changed).
    """
    _check_keys(changes)
    saved = dict(defaults)
    defaults.update(changes)
    try:
        yield defaults
    finally:
        defaults.clear()
        defaults.update(saved)
