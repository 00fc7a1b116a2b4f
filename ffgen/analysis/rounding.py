"""What rounding does to a controller's step: the error models behind the precision report.

The exact taps of a design and their backward-difference weights, the taps as the code rounds
them, the impulse response, and the two causes of error (the realization's arithmetic and the
input's own rounding through the noise gain) in expectation and worst case.
:mod:`ffgen.analysis.precision` turns them into the report and the rules.
"""

from __future__ import annotations

import math
from fractions import Fraction
from math import comb

import numpy as np

from ffgen.derive.exact import decimal_fraction
from ffgen.lti import impulse_response, noise_gain  # impulse_response: re-exported

__all__ = [
    "UNIT_ROUNDOFF",
    "REALIZATIONS",
    "exact_taps",
    "difference_weights",
    "rounded_taps",
    "impulse_response",
    "input_error",
    "rounding_error",
    "realization_error",
    "rounded_dc_gain",
]

UNIT_ROUNDOFF = {"float": 2.0**-24, "double": 2.0**-53}
"""Unit roundoff u of IEEE binary32 and binary64 (round to nearest): |fl(v) - v| <= u |v|."""

REALIZATIONS = ("direct", "difference")
"""How the step is evaluated: expanded taps b_k, or weights w_k of backward differences."""

_SIGMA = 1.0 / math.sqrt(3.0)  # a relative rounding error uniform on [-u, u] has RMS u/sqrt(3)


# -- exact taps and their backward-difference form ---------------------------------------------


def exact_taps(ff) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...]]:
    """``(b, a)`` as Fractions: the design's exact values, or its floats when it has none
    (a fitted design *is* its floats).

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design.
    """
    if ff.b_exact is not None and ff.a_exact is not None:
        return (tuple(map(decimal_fraction, ff.b_exact)), tuple(map(decimal_fraction, ff.a_exact)))
    return tuple(map(Fraction, ff.b)), tuple(map(Fraction, ff.a))


def difference_weights(b) -> tuple:
    """The taps of B(z^-1) in powers of ``nabla = 1 - z^-1``: ``B = sum_k w_k nabla^k``.

    ``w_k = (-1)^k sum_{n >= k} C(n, k) b_n`` (substitute z^-1 = 1 - nabla); exact for exact
    input (Fractions, SymPy numbers or expressions), ``w_0 = B(1)``. For a FIR BDM design
    ``w_k`` collects the backward-difference coefficients of every derivative stencil (the
    series of ``(-ln(1 - nabla))^j`` truncated at the accuracy) times its weight
    d_j/(n_0 dt^j), d_j and n_j the coefficients of s^j in the plant's D(s) and N(s).

    Parameters
    ----------
    b : sequence
        Taps b_0, b_1, ... of B(z^-1) (Fractions, SymPy numbers or expressions).

    Examples
    --------
    >>> difference_weights([3, -4, 1])          # 3 - 4 z^-1 + z^-2 = nabla^2 + 2 nabla
    (0, 2, 1)
    """
    n = len(b)
    return tuple((-1) ** k * sum(comb(j, k) * b[j] for j in range(k, n)) for k in range(n))


def rounded_taps(values, precision: str) -> list[Fraction]:
    """Exact values rounded once to double (and then to float): what the code multiplies by.

    Parameters
    ----------
    values : sequence of Fraction
        The exact taps.
    precision : {"double", "float"}
        The arithmetic of the code.
    """
    doubles = [float(v) for v in values]
    if precision == "float":
        with np.errstate(over="ignore"):  # beyond the float range: infinite, refused later
            doubles = [float(v) for v in np.asarray(doubles, np.float32)]
    if not all(map(math.isfinite, doubles)):
        raise OverflowError("a coefficient is out of the range of " + precision)
    return [Fraction(v) for v in doubles]


# -- impulse response and the two error causes ---------------------------------------------------


def input_error(h, precision: str, magnitude: float, dc_gain: float) -> tuple[float, float]:
    """Expected and worst-case relative command error from the input's own rounding.

    Each input sample carries a relative error uniform on [-u, u] (RMS u/sqrt(3)); through
    B/A that is ``u/sqrt(3) |X| sqrt(sum h^2)`` RMS and at most ``u |X| sum|h|``, relative to
    ``|Y| = |DC gain * X|`` (to |X| when the DC gain is 0).

    Parameters
    ----------
    h : ndarray
        Impulse response of B/A.
    precision : {"double", "float"}
        The arithmetic of the code.
    magnitude : float
        The input's magnitude |X|.
    dc_gain : float
        B(1)/A(1).
    """
    u, x = UNIT_ROUNDOFF[precision], abs(float(magnitude))
    scale = abs(dc_gain * x) if abs(dc_gain * x) > 1e-300 else x
    return (
        _SIGMA * u * x * noise_gain(h) / scale,
        u * x * float(np.sum(np.abs(h))) / scale,
    )


def rounding_error(
    b, a, precision: str, magnitude: float = 1.0, *, realization="direct", exact=None
) -> tuple[float, float]:
    """Expected and worst-case relative error of the command from rounding.

    First order in the unit roundoff u; each rounding an independent relative error uniform on
    [-u, u] (standard deviation u/sqrt(3)). The step evaluates, left to right,
    ``u = c_0 v_0 + ... - a_1 u_1 - ... - a_na u_na`` with every x near X and every u near
    Y = DC gain * X: the direct form multiplies the taps b_k by x_{i-k}, the difference form
    the weights w_k by nabla^k x_i (0 for k >= 1 in this regime: exact differences of nearby
    samples, so only w_0 X remains). Sources: (1) the input's rounding, :func:`input_error`;
    (2) the coefficients' rounding, a fixed DC shift: statistically, RMS
    sigma sqrt(sum (c_k v_k)^2 + sum (a_k Y)^2) / |A(1)|, or with ``exact`` (the exact
    ``(b, a)``) the actual DC error of the rounded coefficients, computed exactly; (3) every
    product |c_j v_j| and partial sum |S_j| (j >= 1), white per step, through 1/A (impulse
    response g): sigma sqrt(sum of squares) sqrt(sum g^2). The expected error is the RMS of
    the sum over |Y|; the worst case replaces root-sum-squares by sums of magnitudes. For a
    FIR design in direct form the worst case is about u times the cancellation ratio.

    Parameters
    ----------
    b, a : sequence of float
        The filter, ascending powers of z^-1.
    precision : {"double", "float"}
        The arithmetic of the code.
    magnitude : float
        The input's magnitude |X|.
    realization : {"direct", "difference"}
        How the step is evaluated.
    exact : tuple, optional
        The exact taps ``(b, a)`` as Fractions (:func:`exact_taps`), for the coefficient error.

    Returns
    -------
    expected, bound : float
        Relative to |Y|; ``(inf, inf)`` when A is unstable, relative to |X| when Y = 0.
    """
    h, stable = impulse_response(b, a)
    if not stable:
        return math.inf, math.inf
    dc = (
        float(sum(map(Fraction, exact[0])) / sum(map(Fraction, exact[1])))
        if exact
        else float(np.sum(np.asarray(b, float)) / np.sum(np.asarray(a, float)))
    )
    parts = realization_error(b, a, precision, magnitude, realization, exact, dc)
    inp = input_error(h, precision, magnitude, dc)
    return math.hypot(parts[0], inp[0]), parts[1] + inp[1]


def realization_error(b, a, precision, magnitude, realization, exact, dc):
    """Expected and worst-case relative error of the step's arithmetic (2. and 3. above).

    Parameters
    ----------
    b, a : sequence of float
        The filter, ascending powers of z^-1.
    precision : {"double", "float"}
        The arithmetic of the code.
    magnitude : float
        The input's magnitude |X|.
    realization : {"direct", "difference"}
        How the step is evaluated.
    exact : tuple
        The exact taps ``(b, a)`` as Fractions.
    dc : float
        The DC gain B(1)/A(1).
    """
    u = UNIT_ROUNDOFF[precision]
    b, a = np.asarray(b, float), np.asarray(a, float)
    g = impulse_response([1.0], a)[0]
    x = float(magnitude)
    y = dc * x
    scale = abs(y) if abs(y) > 1e-300 else abs(x)
    if realization == "difference":
        # w_0 = B(1), the sum of the exact taps (the other weights are not needed: O(n^2))
        first = float(sum(exact[0])) if exact else float(np.sum(b))
        coeffs, values = np.r_[first, -a[1:]], np.r_[x, np.full(len(a) - 1, y)]
    else:
        coeffs = np.r_[b, -a[1:]]
        values = np.r_[np.full(len(b), x), np.full(len(a) - 1, y)]
    terms = coeffs * values
    step = np.r_[np.abs(terms), np.abs(np.cumsum(terms)[1:])]
    if exact:
        coef_rms = coef_worst = abs(rounded_dc_gain(exact, precision, realization) - dc) * abs(x)
    else:
        coef = np.abs(terms) / abs(float(np.sum(a)))
        coef_rms, coef_worst = (
            _SIGMA * u * math.sqrt(float(np.sum(coef**2))),
            u * float(np.sum(coef)),
        )
    # the rounding of every step, white, through 1/A: its noise gain
    rms = math.hypot(coef_rms, _SIGMA * u * math.sqrt(float(np.sum(step**2))) * noise_gain(g))
    worst = coef_worst + u * float(np.sum(step)) * float(np.sum(np.abs(g)))
    return rms / scale, worst / scale


def rounded_dc_gain(exact, precision, realization) -> float:
    """The DC gain the code computes: its rounded coefficients' B(1)/A(1), in exact arithmetic.

    Parameters
    ----------
    exact : tuple
        The exact taps ``(b, a)`` as Fractions.
    precision : {"double", "float"}
        The arithmetic of the code.
    realization : {"direct", "difference"}
        How the step is evaluated.
    """
    b, a = exact
    try:
        den = sum(rounded_taps(a, precision))
        num = (
            rounded_taps([sum(b)], precision)[0]  # w_0 = B(1), the exact taps' sum
            if realization == "difference"
            else sum(rounded_taps(b, precision))
        )
        return float(num / den)
    except (OverflowError, ZeroDivisionError):
        return math.inf
