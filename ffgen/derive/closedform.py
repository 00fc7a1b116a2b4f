"""Normalize raw discretized polynomials into closed forms and exact values.

:func:`ffgen.derive.discretize.discretize` returns B(w), A(w) with A[0] != 1, over either a SymPy
polynomial ring (fast path: Tustin without prewarp, or FIR designs) or SymPy expressions
(matched pole-zero, prewarped Tustin: they need exp/tan). Here both become

* closed forms b_k = B_k / A_0 as SymPy expressions in the model coefficients and dt, and
* exact values: those same polynomials evaluated at the model's exact coefficients.
"""

from __future__ import annotations

from fractions import Fraction

import sympy as sp

from ffgen.derive.exact import to_fraction, to_rational

__all__ = ["finish_ring", "finish_expr"]


def _evaluate(elem, point) -> Fraction:
    """A ring element at exact Fraction values (much faster than PolyElement.evaluate)."""
    total = Fraction(0)
    for monom, coeff in elem.terms():
        term = to_fraction(coeff)
        for v, e in zip(point, monom):
            if e:
                term *= v**e
        total += term
    return total


def _ring_expr(elem, symbols, dt, clear_power):
    """Expression of a ring element in ``symbols`` + inverse dt, times dt**clear_power."""
    terms = []
    for monom, coeff in elem.terms():
        factors = [to_rational(coeff)]
        factors += [s**e for s, e in zip(symbols, monom[:-1]) if e]
        factors.append(dt ** (clear_power - monom[-1]))
        terms.append(sp.Mul(*factors))
    return sp.Add(*terms)


def finish_ring(raw, gens, symbols, dt, values, clear_power):
    """Closed forms and exact values from ring polynomials.

    ``gens`` are the ring generators (model coefficients then 1/dt), ``symbols`` the SymPy
    symbols standing for all but the last, ``values`` the exact value of every generator and
    ``clear_power`` the power of dt that clears 1/dt from A_0 (the degree m of N for Tustin).
    """
    point = [to_fraction(v) for v in values]
    a0 = raw.a[0]
    a0_value = _evaluate(a0, point)
    a0_expr = _ring_expr(a0, symbols, dt, clear_power)
    monomial = len(a0.terms()) == 1

    def closed(elem):
        if elem == 0:
            return sp.Integer(0)
        expr = _ring_expr(elem, symbols, dt, clear_power)
        if monomial:  # e.g. b_0 when m = 0: divide term by term, as Eq. 34 is written
            return sp.Add(*[t / a0_expr for t in sp.Add.make_args(expr)])
        return expr / a0_expr

    def exact(elem):
        return to_rational(_evaluate(elem, point) / a0_value)

    return (tuple(closed(e) for e in raw.b), tuple(closed(e) for e in raw.a),
            tuple(exact(e) for e in raw.b), tuple(exact(e) for e in raw.a))


def finish_expr(raw, values, clear):
    """Closed forms and exact values from SymPy expressions (``clear`` tidies powers of dt)."""
    a0 = sp.expand(raw.a[0] * clear)

    def closed(expr):
        if a0 == 1:
            return sp.expand(expr)
        if not a0.is_Add:
            return sp.expand(expr * clear / a0)
        return sp.expand(expr * clear) / a0

    b = tuple(closed(e) for e in raw.b)
    a = tuple(closed(e) for e in raw.a)
    return b, a, tuple(e.xreplace(values) for e in b), tuple(e.xreplace(values) for e in a)
