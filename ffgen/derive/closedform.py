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

__all__ = ["finish_ring", "finish_expr", "expand"]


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


def _ring_expr(elem, symbols, dt, clear_power, divisor=None):
    """Expression of a ring element in ``symbols`` + inverse dt, times dt**clear_power.

    With ``divisor`` = (coefficient, monomial) of a one-term ring element, the expression of
    ``elem / divisor`` instead, divided term by term: the same canonical products SymPy
    forms for ``term / divisor``, built directly (``clear_power`` cancels).
    """
    if divisor is None:
        lead, shift = Fraction(1), (0,) * (len(symbols) + 1)
    else:
        lead, shift, clear_power = to_fraction(divisor[0]), divisor[1], 0
    terms = []
    for monom, coeff in elem.terms():
        factors = [to_rational(to_fraction(coeff) / lead)]
        factors += [s ** (e - f) for s, e, f in zip(symbols, monom[:-1], shift[:-1]) if e != f]
        factors.append(dt ** (clear_power - monom[-1] + shift[-1]))
        terms.append(sp.Mul(*factors))
    return sp.Add(*terms)


def finish_ring(raw, gens, symbols, dt, values, clear_power):
    """Closed forms and exact values from ring polynomials.

    ``gens`` are the ring generators (model coefficients then 1/dt), ``symbols`` the SymPy
    symbols standing for all but the last, ``values`` the exact value of every generator and
    ``clear_power`` the power of dt that clears 1/dt from A_0 (the degree m of N for Tustin).

    Parameters
    ----------
    raw : Discretized
        Raw B(w), A(w) as ring polynomials (A[0] not yet 1).
    gens : tuple
        The ring's generators: the model coefficients, then 1/dt.
    symbols : tuple of sympy.Symbol
        The symbols standing for all generators but the last.
    dt : sympy.Symbol
        The sampling interval's symbol.
    values : dict
        The exact value of every generator.
    clear_power : int
        The power of dt that clears 1/dt from A_0.
    """
    point = [to_fraction(v) for v in values]
    a0 = raw.a[0]
    a0_value = _evaluate(a0, point)
    a0_terms = a0.terms()
    a0_expr = _ring_expr(a0, symbols, dt, clear_power)
    # e.g. b_0 when m = 0: divide term by term, as Eq. 34 is written
    divisor = (a0_terms[0][1], a0_terms[0][0]) if len(a0_terms) == 1 else None

    def closed(elem):
        if elem == 0:
            return sp.Integer(0)
        if divisor is not None:
            return _ring_expr(elem, symbols, dt, clear_power, divisor)
        return _ring_expr(elem, symbols, dt, clear_power) / a0_expr

    def exact(elem):
        return to_rational(_evaluate(elem, point) / a0_value)

    return (
        tuple(closed(e) for e in raw.b),
        tuple(closed(e) for e in raw.a),
        tuple(exact(e) for e in raw.b),
        tuple(exact(e) for e in raw.a),
    )


def finish_expr(raw, values, clear):
    """Closed forms and exact values from SymPy expressions (``clear`` tidies powers of dt).

    Parameters
    ----------
    raw : Discretized
        Raw B(w), A(w) as SymPy expressions (A[0] not yet 1).
    values : dict
        Exact values of the symbols in the expressions.
    clear : sympy.Expr
        The factor (a power of dt) that tidies A_0.
    """
    products = {}
    a0 = expand(raw.a[0] * clear, products)

    def closed(expr):
        if a0 == 1:
            return expand(expr, products)
        if not a0.is_Add:
            return expand(expr * clear / a0, products)
        return expand(expr * clear, products) / a0

    b = tuple(closed(e) for e in raw.b)
    a = tuple(closed(e) for e in raw.a)
    rule = _factor_values(b + a, values)
    return b, a, tuple(e.xreplace(rule) for e in b), tuple(e.xreplace(rule) for e in a)


def _factor_values(exprs, values) -> dict:
    """``values`` plus every factor of every term of ``exprs`` already substituted.

    ``xreplace`` replaces a subexpression found in its rule by the rule's value and rebuilds
    the rest from the substituted arguments, so substituting each repeated factor (an
    exp(p dt), a denominator) once gives the very same results as substituting the symbols
    everywhere, without evaluating those factors again in every term.
    """
    rule = dict(values)
    for expr in exprs:
        for term in sp.Add.make_args(expr):
            for factor in sp.Mul.make_args(term):
                if factor not in rule and not factor.is_Atom:
                    rule[factor] = factor.xreplace(rule)
    return rule


# -- sympy.expand, faster for the discretized coefficients ----------------------------------
def _is_atom(x) -> bool:
    """A factor that expand leaves alone: a number, a symbol to an integer power, or exp of
    a product of those."""
    if x.is_Rational or type(x) is sp.Symbol:
        return True
    if type(x) is sp.Pow:
        return type(x.base) is sp.Symbol and x.exp.is_Integer
    if type(x) is sp.exp:
        arg = x.args[0]
        return (
            _is_atom(arg)
            if type(arg) is not sp.Mul
            else all(
                f.is_Rational
                or type(f) is sp.Symbol
                or (type(f) is sp.Pow and type(f.base) is sp.Symbol and f.exp.is_Integer)
                for f in arg.args
            )
        )
    return False


def _is_flat_sum(x) -> bool:
    """A sum of products of atoms."""
    return type(x) is sp.Add and all(
        _is_atom(t) or (type(t) is sp.Mul and all(_is_atom(f) for f in t.args)) for t in x.args
    )


def expand(expr, products=None):
    """``sympy.expand(expr)``, the same expression, in a fraction of the time for the sums the
    discretization builds: products of atoms (:func:`_is_atom`), sums of such products, and
    such sums to the power -1.

    ``expand`` distributes every product over its sums and collects the terms; for those
    factors nothing else applies (no powers of sums, no exp of a sum), so each term is the
    canonical product of its atoms, formed here directly, with the expansions of repeated
    products of sums kept in ``products``. A term with a sum in its denominator is, as
    ``expand`` leaves it, its expanded numerator over its whole denominator multiplied out.
    Any other term goes to ``sympy.expand`` itself.

    Parameters
    ----------
    expr : sympy.Expr
        The expression to expand.
    products : dict, optional
        A cache of expanded products of sums, shared between calls on related expressions.
    """
    products = {} if products is None else products
    out = []
    for term in sp.Add.make_args(expr):
        done = _expand_term(term, products)
        out.append(sp.expand(term) if done is None else done)
    return sp.Add(*out)


def _expand_term(term, products):
    """``expand`` of one term of a sum, or None when the term is not of the shapes here."""
    if _is_atom(term):
        return term
    if type(term) is not sp.Mul:
        return None
    plain, sums, over_sum, factors = [], [], False, []
    for f in term.args:
        if type(f) is sp.Add:  # expand works from the inside out
            f = _flat(f, products)
            if f is None:
                return None
            sums.append(f)
        elif type(f) is sp.Pow and f.exp == -1 and type(f.base) is sp.Add:
            base = _flat(f.base, products)
            if base is None:
                return None
            f, over_sum = sp.Pow(base, -1), True
        elif _is_atom(f):
            plain.append(f)
        else:
            return None
        factors.append(f)
    if not over_sum:
        return _product(plain, tuple(sums), products) if sums else term
    numer, denom = [], []  # as sympy.simplify.radsimp.fraction splits the term
    for f in factors:
        if type(f) is sp.Pow and f.exp.is_negative:
            denom.append(f.base if f.exp == -1 else sp.Pow(f.base, -f.exp))
        elif f.is_Rational and not f.is_Integer:
            numer += [sp.Integer(f.p)] if f.p != 1 else []
            denom.append(sp.Integer(f.q))
        elif type(f) is sp.exp and f.as_numer_denom()[1] is not sp.S.One:
            return None
        else:
            numer.append(f)
    n = _product(*_split(numer), products)
    d = _product(*_split(denom), products)
    n_terms = sp.Add.make_args(n)
    if type(d) is not sp.Add or n == d or not all(_no_denominator(t) for t in n_terms):
        return None  # a case where expand would go on: leave it to expand
    inverse = sp.Pow(d, -1)
    return sp.Add(*[sp.Mul(t, inverse) for t in n_terms])


def _flat(x, products):
    """The sum ``x`` expanded, if that is a flat sum (:func:`_is_flat_sum`), else None."""
    if not _is_flat_sum(x):
        x = expand(x, products)
    return x if _is_flat_sum(x) else None


def _split(factors):
    return [f for f in factors if type(f) is not sp.Add], tuple(
        f for f in factors if type(f) is sp.Add
    )


def _product(plain, sums, products):
    """The expanded product of atoms ``plain`` and flat sums ``sums``."""
    if not sums:
        return sp.Mul(*plain)
    if sums not in products:
        products[sums] = _distribute(sums)
    head = sp.Mul(*plain)
    return sp.Add(*[sp.Mul(head, t) for t in products[sums]])


def _no_denominator(term) -> bool:
    """An integer coefficient and no negative powers: fraction() finds no denominator."""
    return all(
        not (f.is_Rational and not f.is_Integer) and not (type(f) is sp.Pow and f.exp.is_negative)
        for f in sp.Mul.make_args(term)
    )


def _distribute(sums) -> tuple:
    """The terms of the expanded product of ``sums`` (as Mul._expandsums forms them)."""
    terms = [sp.Integer(1)]
    for s in sums:
        terms = sp.Add.make_args(sp.Add(*[sp.Mul(t, u) for t in terms for u in s.args]))
    return tuple(terms)
