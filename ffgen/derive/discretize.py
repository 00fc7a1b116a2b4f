"""Discretize a continuous controller num(s)/den(s) into B(w)/A(w), w = z^-1.

Improper case (Eqs. 12-13): the proper part P/N and the filters a_{m+j} s^m / N are
discretized by Tustin or matched pole-zero (they share N, hence one denominator A), and each
derivative s^j is replaced by a causal stencil S_j(w)/dt^j (BDM or CDM):

    B(w) = P~(w) + sum_j H~_j(w) S_j(w) / dt^j,       A(w) = N~(w).

With m = 0 the filters are constants and the result is an FIR (Eqs. 31 and 34).
Proper case: the whole num/den is discretized directly.

Everything is exact and symbolic (ascending coefficient lists), so one code path yields the
closed forms; :mod:`ffgen.derive.closedform` normalizes them and substitutes the model's values.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ffgen.derive.inverse import split_improper
from ffgen.derive.polynomials import padd, pmul, ppow
from ffgen.derive.stencils import stencil
from ffgen.errors import DesignError

__all__ = ["Discretized", "discretize", "tustin_constant"]


@dataclass(frozen=True)
class Discretized:
    b: tuple  # B(w) coefficients, ascending powers of w = z^-1
    a: tuple  # A(w) coefficients (not normalized: see ffgen.derive.closedform)
    stencils: tuple  # the Stencil used for each derivative term


ONE_MINUS_W = [sp.Integer(1), sp.Integer(-1)]
ONE_PLUS_W = [sp.Integer(1), sp.Integer(1)]


def tustin_constant(dt, prewarp_hz=None):
    """c in s = c (1 - w)/(1 + w): 2/dt, or w_p / tan(w_p dt / 2) with prewarping at f_p.

    Parameters
    ----------
    dt : sympy.Expr or Fraction
        The sampling interval in s.
    prewarp_hz : float, optional
        Prewarp frequency f_p in Hz; None or 0: no prewarping.
    """
    if not prewarp_hz:
        return 2 / dt
    wp = 2 * sp.pi * sp.nsimplify(prewarp_hz, rational=True)
    return wp / sp.tan(wp * dt / 2)


def _tustin(q, degree, c):
    """q(c (1-w)/(1+w)) (1+w)^degree for ascending q of degree <= degree."""
    out = [sp.Integer(0)]
    for k, qk in enumerate(q):
        if qk != 0:
            term = pmul(ppow(ONE_MINUS_W, k), ppow(ONE_PLUS_W, degree - k))
            out = padd(out, [qk * c**k * t for t in term])
    return out


def _matched(q, den, dt, pole_syms, zero_syms):
    """Matched pole-zero image of q/den, gain matched to the lowest-order term at s = 0.

    Poles p -> e^{p dt}, finite zeros likewise, zeros at infinity -> w = -1; zeros at the
    origin (trailing zeros of q) map to (1 - w) and the gain matches q_r s^r / den(0).
    """
    r = next(i for i, c in enumerate(q) if c != 0)
    excess = (len(den) - 1) - (len(q) - 1)
    numer = pmul(ppow(ONE_MINUS_W, r), ppow(ONE_PLUS_W, excess))
    gain = q[r] / den[0] / dt**r / 2**excess
    for z in zero_syms:
        numer = pmul(numer, [sp.Integer(1), -sp.exp(z * dt)])
        gain = gain / (1 - sp.exp(z * dt))
    for p in pole_syms:
        gain = gain * (1 - sp.exp(p * dt))
    return [gain * t for t in numer]


def _matched_den(pole_syms, dt):
    out = [sp.Integer(1)]
    for p in pole_syms:
        out = pmul(out, [sp.Integer(1), -sp.exp(p * dt)])
    return out


def discretize(
    num,
    den,
    *,
    c,
    inv_dt,
    dt=None,
    derivative_method="bdm",
    accuracy=2,
    discretization="tustin",
    pole_syms=(),
    zero_syms=(),
) -> Discretized:
    """Raw B(w), A(w) for the ascending continuous controller num/den; A[0] is not yet 1.

    The coefficients may be SymPy expressions or elements of a SymPy polynomial ring (the fast
    path for Tustin): only +, * and powers are used, except for matched pole-zero, which
    needs ``dt`` and SymPy expressions for e^{p dt}. ``c`` is the Tustin constant
    (:func:`tustin_constant`), ``inv_dt`` stands for 1/dt. For matched pole-zero,
    ``pole_syms`` stand for the roots of ``den`` and ``zero_syms`` for the nonzero roots of
    the proper numerator (P, or num when the inverse is proper).

    Parameters
    ----------
    num, den : sequence
        The continuous controller's numerator and denominator, ascending powers of s (SymPy
        expressions or ring elements).
    c : object
        The Tustin constant (:func:`tustin_constant`), exact or symbolic.
    inv_dt : object
        What stands for 1/dt in the stencils.
    dt : sympy.Expr, optional
        The sampling interval (needed by matched pole-zero for e^{p dt}).
    derivative_method : {"bdm", "cdm"}
        The stencils of the derivative terms.
    accuracy : int
        BDM accuracy order.
    discretization : {"tustin", "matched"}
        How the proper parts are discretized.
    pole_syms, zero_syms : tuple of sympy.Symbol
        Matched pole-zero: symbols of the roots of ``den`` and of the nonzero roots of the proper
        numerator.
    """
    n, m = len(num) - 1, len(den) - 1
    if discretization not in ("tustin", "matched"):
        raise DesignError(f"unknown discretization {discretization!r} (tustin or matched)")
    matched = discretization == "matched" and m > 0

    def proper(q):
        return _matched(q, den, dt, pole_syms, zero_syms) if matched else _tustin(q, m, c)

    a = _matched_den(pole_syms, dt) if matched else _tustin(den, m, c)
    if n <= m:
        return Discretized(tuple(proper(list(num))), tuple(a), ())
    split = split_improper(num, den)
    b = proper(list(split.proper_num))
    if matched:  # a_{m+j} s^m / N: m zeros at the origin, no finite ones
        h = _matched([0] * m + [sp.Integer(1)], den, dt, pole_syms, ())
    else:
        h = [c**m * t for t in ppow(ONE_MINUS_W, m)]
    used = []
    for j, coeff in split.terms:
        st = stencil(derivative_method, j, accuracy)
        used.append(st)
        s_j = [w * inv_dt**j for w in st.padded(len(st.weights))]
        b = padd(b, [coeff * t for t in pmul(h, s_j)])
    return Discretized(tuple(b), tuple(a), tuple(used))
