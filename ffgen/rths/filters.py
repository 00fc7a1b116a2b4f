"""The loop's fixed filters and their state-space form: the sample controller's phase lead and
PI, the PI feedback, by Tustin from decimal values, and the companion realisation the linear
loop (:mod:`ffgen.rths.linear`) and the predictions (:mod:`ffgen.rths.auto`) use.

A PI has an integrator, which ffgen's C backend refuses (it needs a finite DC gain); the loop
runs it in incremental form: the emitted FIR ``b0 + b1 z^-1`` and the glue's running sum.
"""

from __future__ import annotations

import math
from fractions import Fraction

from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.errors import RTHSError
from ffgen.lti import discrete_tf2ss, state_space_response
from ffgen.rths.model import FS

__all__ = [
    "LEAD",
    "PI_GAINS",
    "tustin_first_order",
    "pi_increment",
    "companion",
    "companion_response",
]

LEAD = ("50.83163360273612", "8570.397339444286", "1", "8570.397339444286")
"""The sample controller's phase lead G_T(s) = (b1 s + b0) / (a1 s + a0): b1, b0, a1, a0."""
PI_GAINS = (2.0, 95.0)
"""The sample controller's PI G_C(s) = (Kp s + Ki) / s: Kp, Ki."""


def tustin_first_order(b1, b0, a1, a0, fs: float = FS):
    """b, a (ascending powers of z^-1) of (b1 s + b0)/(a1 s + a0) by Tustin.

    s = 2 fs (1 - z^-1)/(1 + z^-1), computed exactly from the decimal values and rounded once.

    Parameters
    ----------
    b1, b0, a1, a0 : float or str
        Coefficients of the continuous filter (a str is read as an exact decimal).
    fs : float
        Sampling rate in Hz (default the loop's 4096 Hz).

    Returns
    -------
    b, a : tuple of float
    """
    b1, b0, a1, a0 = (Fraction(str(v)) for v in (b1, b0, a1, a0))
    c = 2 * Fraction(repr(float(fs)))
    lead = a1 * c + a0
    b = ((b1 * c + b0) / lead, (b0 - b1 * c) / lead)
    a = (Fraction(1), (a0 - a1 * c) / lead)
    return tuple(float(v) for v in b), tuple(float(v) for v in a)


def pi_increment(kp: float, ki: float, name: str) -> DiscreteFeedforward:
    """The FIR b0 + b1 z^-1 whose running sum is the Tustin PI (Kp s + Ki)/s.

    Parameters
    ----------
    kp, ki : float
        Proportional and integral gains.
    name : str
        Name of the filter (its C symbols).
    """
    b, _ = tustin_first_order(kp, ki, 1, 0)
    if not all(math.isfinite(v) for v in b) or b[0] + b[1] == 0:
        raise RTHSError(f"PI gains Kp = {kp!r}, Ki = {ki!r} give no usable controller")
    return DiscreteFeedforward(
        b=b,
        a=(1.0,),
        fs=FS,
        method="tustin",
        name=name,
        info=(("note", "increment of a PI; the loop sums it"),),
    )


def companion(b, a):
    """(A, B, C, D) of B(z^-1)/A(z^-1) in controllable canonical form, with B and C as
    vectors and D a float (:func:`ffgen.lti.discrete_tf2ss`).

    Parameters
    ----------
    b, a : sequence of float
        Numerator and denominator, ascending powers of z^-1.
    """
    A, B, C, D = discrete_tf2ss(b, a)
    return A, B[:, 0], C[0], float(D[0, 0])


def companion_response(abcd, f_hz, fs: float = FS):
    """C (z I - A)^-1 B + D at z = e^{j 2 pi f / fs} of a single-input filter (A, B, C, D)
    (:func:`ffgen.lti.state_space_response`).

    Parameters
    ----------
    abcd : tuple
        (A, B, C, D) as :func:`companion` gives them.
    f_hz : array_like
        Frequencies in Hz.
    fs : float
        Sampling rate in Hz.
    """
    return state_space_response(*abcd, f_hz, fs)
