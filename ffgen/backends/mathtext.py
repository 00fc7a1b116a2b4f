"""Closed forms and exact values as an engineer reads them: ``3*d_3/(2*n_0*dt^3)``.

One printing of expressions (:func:`ffgen.derive.printing.expr_str`, SymPy's ``str`` rules),
with ``^`` for powers and the plant's coefficients renamed (:func:`plant_symbol`); each
language's printer (:mod:`ffgen.backends.printer`) makes the text safe for its comments.
"""

from __future__ import annotations

import re

import sympy

from ffgen.derive.printing import expr_str

__all__ = ["plant_symbol", "math_text", "exact_text", "common_sums"]

_PLANT_SYMBOL = re.compile(r"([ab])_(\d+)\Z")


def plant_symbol(name: str) -> str:
    """The comment name of a design symbol: ``a_k`` (coefficient of s^k in the plant's D(s))
    is ``d_k``, ``b_k`` (of N(s)) is ``n_k``, so they never read like the taps b[k], a[k].

    Parameters
    ----------
    name : str
        A symbol's name.

    Returns
    -------
    str
    """
    m = _PLANT_SYMBOL.match(str(name))
    if not m:
        return str(name)
    return ("d_" if m.group(1) == "a" else "n_") + m.group(2)


def _renamed(expr):
    expr = sympy.sympify(expr)
    return expr.xreplace(
        {
            s: sympy.Symbol(plant_symbol(s.name), **s.assumptions0)
            for s in expr.free_symbols
            if plant_symbol(s.name) != s.name
        }
    )


def math_text(expr) -> str:
    """An expression as mathematics: ``3*d_3/(2*n_0*dt^3)``.

    Parameters
    ----------
    expr : sympy.Expr or str
        A closed form of the design symbols.

    Returns
    -------
    str
        SymPy's ``str`` (:func:`~ffgen.derive.printing.expr_str`) with ``^`` for powers and
        the plant symbols renamed by :func:`plant_symbol`.
    """
    return expr_str(_renamed(expr)).replace("**", "^")


def exact_text(value) -> str:
    """An exact value: ``p/q = 25 digits``.

    Parameters
    ----------
    value : sympy number or expression
        Integers print as they are, Floats to 25 digits; a rational longer than 60
        characters by its first 40 digits only.

    Returns
    -------
    str
    """
    value = sympy.sympify(value)
    if value.is_Integer:
        return str(value)
    if value.is_Float:
        return str(sympy.N(value, 25))
    text = str(value).replace("**", "^")
    if value.is_Rational and len(text) > 60:  # a ratio of long integers: its 40 digits
        return str(sympy.N(value, 40))
    return f"{text} = {sympy.N(value, 25)}"


def common_sums(exprs):
    """Common subexpressions an engineer would name: sums and exponentials that occur two
    or more times in ``exprs`` (``r_1 = n_0 dt^3 + 2 n_1 dt^2 + ...``, ``r_2 = exp(dt p_1)``).

    Parameters
    ----------
    exprs : list of sympy.Expr

    Returns
    -------
    tuple
        ``([(r_k, definition)], expressions in terms of r_k)``; a definition uses the
        smaller ones.
    """
    counts = {}
    for x in exprs:
        for e in sympy.preorder_traversal(x):
            if (e.is_Add or isinstance(e, sympy.exp)) and e is not x:
                counts[e] = counts.get(e, 0) + 1
    candidates = sorted(
        (e for e, n in counts.items() if n >= 2),
        key=lambda e: (sympy.count_ops(e), sympy.default_sort_key(e)),
    )
    names = [sympy.Symbol(f"r_{k}") for k in range(1, len(candidates) + 1)]
    defs = [e.xreplace(dict(zip(candidates[:k], names[:k]))) for k, e in enumerate(candidates)]
    table = dict(zip(candidates, names))
    return list(zip(names, defs)), [x.xreplace(table) for x in exprs]
