"""Conversions between the exact number types of a design, and the one rounding to double.

A :class:`~ffgen.derive.plant.Plant` holds :class:`fractions.Fraction` coefficients in
descending powers of s; the derivation works on SymPy Rationals (or polynomial-ring
coefficients) in ascending powers; a :class:`~ffgen.derive.feedforward.DiscreteFeedforward`
carries floats rounded once from the exact values. Every conversion between them is here.

Examples
--------
>>> to_rational(Fraction(3, 4))
3/4
>>> ascending_rationals((Fraction(1), Fraction(5, 2), Fraction(0)))
(0, 5/2, 1)
>>> to_float(sp.Rational(1, 3)) == 1 / 3
True
>>> decimal_fraction(sp.sqrt(2)) == Fraction("1.414213562373095048801688724209698078570")
True
"""

from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp

from ffgen.errors import DesignError

__all__ = [
    "EVAL_DIGITS",
    "to_rational",
    "to_fraction",
    "ascending_rationals",
    "decimal_fraction",
    "to_float",
]

EVAL_DIGITS = 40  # working precision (significant digits) for values that are not rational


def to_rational(value) -> sp.Rational:
    """An exact rational (Fraction, int, SymPy or polynomial-ring coefficient) as a SymPy
    Rational.

    Parameters
    ----------
    value : Fraction, int, sympy.Rational or ring coefficient
        The exact number.
    """
    return sp.Rational(int(value.numerator), int(value.denominator))


def to_fraction(value) -> Fraction:
    """An exact rational (SymPy Rational, int, polynomial-ring coefficient) as a Fraction.

    Parameters
    ----------
    value : sympy.Rational, int or ring coefficient
        The exact number.
    """
    return Fraction(int(value.numerator), int(value.denominator))


def ascending_rationals(coeffs_desc) -> tuple:
    """Fractions in descending powers (a Plant's) as SymPy Rationals in ascending powers.

    Parameters
    ----------
    coeffs_desc : sequence of Fraction
        Coefficients in descending powers.
    """
    return tuple(to_rational(c) for c in reversed(coeffs_desc))


def decimal_fraction(value) -> Fraction:
    """A real SymPy number as a Fraction: exact when rational, else its value at
    :data:`EVAL_DIGITS` significant digits.

    An imaginary part below that precision (relative to the real part: the residue of
    complex-conjugate roots, as in matched pole-zero) is dropped; a larger one is an error,
    since the coefficients of a real controller are real.

    Parameters
    ----------
    value : sympy.Expr
        A real number (possibly with a negligible imaginary residue).
    """
    if value.is_Rational:
        return to_fraction(value)
    re_part, im_part = sp.N(value, EVAL_DIGITS).as_real_imag()
    if abs(im_part) > sp.Float(10) ** (-(EVAL_DIGITS - 10)) * max(1, abs(re_part)):
        raise DesignError("internal error: a discrete coefficient is complex")
    return Fraction(str(re_part))


_HINT = "rescale the model (its gain or its time unit), or lower fs or the accuracy order"


def to_float(value, name: str = "a value", hint: str = _HINT) -> float:
    """An exact SymPy number rounded once to the nearest double.

    Rationals are rounded correctly; other values are evaluated at :data:`EVAL_DIGITS`
    digits first (:func:`decimal_fraction`). A value beyond the range of a double is a
    :class:`~ffgen.errors.DesignError` naming it as ``name``, with ``hint`` on what to change.

    Parameters
    ----------
    value : sympy.Expr
        The exact number.
    name : str
        What the value is, for the message when it overflows a double.
    hint : str
        What to change, for that message.
    """
    return _rounded(decimal_fraction(value), name, hint)


def _rounded(value: Fraction, name: str, hint: str) -> float:
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        digits = len(str(abs(value.numerator))) - len(str(value.denominator))
        raise DesignError(
            f"{name} is about {'-' if value < 0 else ''}1e{digits}, beyond the "
            f"range of a double (1.8e308); {hint}"
        )
    return x
