"""The numbers a realization multiplies by, with their closed forms and exact values."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import comb

import sympy

from ffgen.analysis.precision import difference_weights
from ffgen.backends.checks import check_realization
from ffgen.backends.mathtext import common_sums, plant_symbol
from ffgen.derive.exact import to_float

__all__ = [
    "Coefficients",
    "coefficients",
    "numerator_values",
    "exact_symbol_lines",
    "dc_gain",
]


@dataclass(frozen=True)
class Coefficients:
    """The coefficients a realization multiplies by, for comments and literals.

    Attributes
    ----------
    realization : str
        ``"direct"`` or ``"difference"``.
    rows : tuple of dict
        One per coefficient: kind "b", "w" or "a", index, label like ``b[2]``, macro suffix
        like ``B2``, literal, closed form text or None, exact text or None.
    definitions : tuple
        ``(r_k, text)`` of the common subexpressions the closed forms use.
    symbols : tuple
        ``d_0 = ...`` lines of the model values they are evaluated at.
    """

    realization: str
    rows: tuple
    definitions: tuple
    symbols: tuple

    def of(self, kind: str) -> list:
        """The rows of one kind (``"b"``, ``"w"`` or ``"a"``)."""
        return [r for r in self.rows if r["kind"] == kind]


def numerator_values(ff, realization: str):
    """(floats, exact values or None, closed forms or None) of the numerator coefficients the
    realization multiplies by: the taps b_k, or the weights w_k of B in powers of nabla.

    Parameters
    ----------
    ff : DiscreteFeedforward
    realization : {"direct", "difference"}
    """
    if realization == "direct":
        return tuple(ff.b), ff.b_exact, ff.b_closed
    exact = closed = None
    if ff.b_exact is not None:
        exact = tuple(
            sympy.sympify(w) if sympy.sympify(w).is_Rational else sympy.together(w)
            for w in difference_weights(list(ff.b_exact))
        )
        floats = tuple(to_float(w) for w in exact)
    else:  # a fitted design is its floats: their weights, rounded once from exact arithmetic
        floats = tuple(float(w) for w in difference_weights([Fraction(v) for v in ff.b]))
    if ff.b_closed is not None:
        closed = tuple(_combine(t) for t in _weight_terms(ff.b_closed))
    return floats, exact, closed


def _weight_terms(b):
    n = len(b)
    return [[((-1) ** k * comb(j, k), b[j]) for j in range(k, n)] for k in range(n)]


def _combine(terms):
    """sum c * expr, tidy: over a shared denominator when the expressions have one."""
    parts = [sympy.fraction(sympy.sympify(e)) for _, e in terms]
    dens = {d for _, d in parts}
    if len(dens) == 1:
        (den,) = dens
        return sympy.expand(sum(c * n for (c, _), (n, _) in zip(terms, parts))) / den
    return sympy.expand(sum(c * e for c, e in terms))


def coefficients(ff, printer, realization: str = "direct") -> Coefficients:
    """The rows of :class:`Coefficients` of a design in a realization.

    Parameters
    ----------
    ff : DiscreteFeedforward
    printer : Printer
        The language's printer (:mod:`ffgen.backends.printer`): literals, closed forms and
        exact values.
    realization : {"direct", "difference"}
    """
    check_realization(realization)
    floats, exact, closed = numerator_values(ff, realization)
    kind = "b" if realization == "direct" else "w"
    groups = [(kind, floats, closed, exact, 0), ("a", ff.a, ff.a_closed, ff.a_exact, 1)]
    flat = [e for _, v, c, _, start in groups if c is not None for e in c[start:]]
    definitions, reduced = common_sums([sympy.sympify(e) for e in flat])
    reduced = iter(reduced)
    rows = []
    for kind_, values, closed_, exact_, start in groups:
        for k in range(start, len(values)):
            rows.append(
                {
                    "kind": kind_,
                    "index": k,
                    "label": f"{kind_}[{k}]",
                    "macro": f"{kind_.upper()}{k}",
                    "literal": printer.literal(values[k]),
                    "closed": printer.math(next(reduced)) if closed_ is not None else None,
                    "exact": printer.exact(exact_[k]) if exact_ is not None else None,
                }
            )
    return Coefficients(
        realization,
        tuple(rows),
        tuple((str(n), printer.math(d)) for n, d in definitions),
        tuple(exact_symbol_lines(ff, printer)),
    )


def exact_symbol_lines(ff, printer) -> list[str]:
    """``d_0 = 16095370`` lines of the model values the closed forms are evaluated at.

    Parameters
    ----------
    ff : DiscreteFeedforward
    printer : Printer
    """
    return [f"{printer.comment_safe(plant_symbol(k))} = {printer.exact(v)}" for k, v in ff.symbols]


def dc_gain(ff) -> float:
    """B(1)/A(1), from the exact values when the design has them (rounded once).

    Parameters
    ----------
    ff : DiscreteFeedforward
    """
    if ff.b_exact is not None and ff.a_exact is not None:
        return float(sympy.N(sympy.Add(*ff.b_exact) / sympy.Add(*ff.a_exact), 40))
    return float(sum(map(Fraction, ff.b)) / sum(map(Fraction, ff.a)))
