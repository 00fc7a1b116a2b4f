"""Checks of user-given numbers shared by every layer: one implementation of each.

Each check raises the error type its caller names (a DesignError from a design, a FitError from
a fit, ...), so the message can say what is wrong without the layers importing each other.
"""

from __future__ import annotations

import math
import numbers

__all__ = ["positive_number", "number_in", "integer_in", "frequency_band"]


def positive_number(value, what: str, error: type[Exception]) -> float:
    """``value`` as a float when it is a finite number > 0 (not a bool), else ``error``.

    Parameters
    ----------
    value : object
        The number given: a real number or its text (a bool is refused).
    what : str
        What the number is, for the message ("sampling rate").
    error : type of Exception
        The exception raised when ``value`` is not a finite number > 0.
    """
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, str)):
        raise error(f"{what} must be a number, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{what} must be a number, got {value!r}") from None
    if not (math.isfinite(out) and out > 0):
        raise error(f"{what} must be positive and finite, got {value!r}")
    return out


def number_in(
    value,
    what: str,
    error: type[Exception],
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """``value`` as a float when it is a finite real number (not a bool) within the bounds
    (``None``: unbounded; ``*_open``: the bound itself excluded), else ``error``.

    Parameters
    ----------
    value : object
        The number given: a real number (a bool or text is refused).
    what : str
        What the number is, for the message.
    error : type of Exception
        The exception raised when ``value`` is not a finite number within the bounds.
    low, high : float, optional
        The bounds; None: unbounded on that side.
    low_open, high_open : bool
        Exclude the bound itself (an open interval on that side).

    >>> number_in(0.5, "forgetting factor", ValueError, 0.0, 1.0, low_open=True)
    0.5
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise error(f"{what} must be a number, got {value!r}")
    out = float(value)
    below = low is not None and (out <= low if low_open else out < low)
    above = high is not None and (out >= high if high_open else out > high)
    if not math.isfinite(out) or below or above:
        if high is None:
            span = "" if low is None else f" {'>' if low_open else '>='} {low:g}"
        else:
            left, right = "(" if low_open else "[", ")" if high_open else "]"
            span = f" in {left}{'-inf' if low is None else f'{low:g}'}, {high:g}{right}"
        raise error(f"{what} must be a finite number{span}, got {value!r}")
    return out


def integer_in(value, what: str, low: int, high: int | None, error: type[Exception]) -> int:
    """``value`` when it is an integer (not a bool) in ``low..high`` (``high`` None: no bound).

    Parameters
    ----------
    value : object
        The integer given (an int or numpy integer; a bool is refused).
    what : str
        What the integer is, for the message ("number of taps").
    low : int
        The smallest value accepted.
    high : int or None
        The largest value accepted; None: no upper bound.
    error : type of Exception
        The exception raised when ``value`` is not an integer in ``low..high``.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise error(f"{what} must be an integer, got {value!r}")
    value = int(value)
    if value < low or (high is not None and value > high):
        span = f">= {low}" if high is None else f"in {low}..{high}"
        raise error(f"{what} must be {span}, got {value}")
    return value


def frequency_band(
    band, f_max: float, error: type[Exception], limit: str = "the Nyquist frequency"
) -> tuple[float, float]:
    """``(low, high)`` in Hz with ``0 <= low < high <= f_max``, else ``error``.

    ``limit`` names what ``f_max`` is in the message (the Nyquist frequency, the data's highest
    frequency, ...).

    Parameters
    ----------
    band : sequence of two numbers
        ``(low, high)`` in Hz.
    f_max : float
        The highest frequency allowed for ``high`` (Hz).
    error : type of Exception
        The exception raised when the band is malformed or out of range.
    limit : str
        What ``f_max`` is, for the message.
    """
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError, OverflowError):
        raise error(f"band must be two numbers (low, high) in Hz, got {band!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
        raise error(f"band {lo:g}..{hi:g} Hz is invalid (need 0 <= low < high)")
    if hi > f_max * (1 + 1e-12):
        raise error(f"band {lo:g}..{hi:g} Hz goes beyond {limit}, {f_max:g} Hz")
    return lo, hi
