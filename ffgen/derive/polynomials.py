"""Arithmetic on coefficient lists in ascending powers (of s or of w = z^-1).

The entries may be Fractions, SymPy numbers, SymPy expressions or elements of a SymPy
polynomial ring: :func:`padd`, :func:`pmul` and :func:`ppow` use only + and *, so one
implementation serves the model parser, the exact values and the closed forms. The division
steps (:func:`prem`, :func:`pdiv_exact`, :func:`pgcd`) need field elements (Fractions or
SymPy Rationals). Nothing here imports SymPy: the model parser uses it on Fractions.

Examples
--------
>>> from fractions import Fraction
>>> p = [Fraction(-1), Fraction(0), Fraction(1)]        # s^2 - 1
>>> pgcd(p, [Fraction(1), Fraction(1)])                 # with s + 1
(Fraction(1, 1), Fraction(1, 1))
>>> pdiv_exact(p, [Fraction(1), Fraction(1)])
(Fraction(-1, 1), Fraction(1, 1))
"""

__all__ = ["padd", "pmul", "ppow", "ptrim", "is_zero", "prem", "pdiv_exact", "pgcd"]


def padd(p, q) -> list:
    """p + q.

    Parameters
    ----------
    p, q : sequence
        Coefficients, ascending powers.
    """
    n = max(len(p), len(q))
    return [(p[i] if i < len(p) else 0) + (q[i] if i < len(q) else 0) for i in range(n)]


def pmul(p, q) -> list:
    """p q, skipping zero coefficients (the closed forms stay small).

    Parameters
    ----------
    p, q : sequence
        Coefficients, ascending powers.
    """
    out = [_zero(p)] * (len(p) + len(q) - 1)
    for i, x in enumerate(p):
        if x != 0:
            for j, y in enumerate(q):
                if y != 0:
                    out[i + j] += x * y
    return out


def ppow(p, k: int) -> list:
    """p**k for an integer k >= 0.

    Parameters
    ----------
    p : sequence
        Coefficients, ascending powers.
    k : int
        The exponent, >= 0.
    """
    out = [p[0] ** 0]  # one, of the coefficients' own type
    for _ in range(k):
        out = pmul(out, p)
    return out


def ptrim(p) -> tuple:
    """p without zero coefficients of the highest powers (the zero polynomial keeps one).

    Parameters
    ----------
    p : sequence
        Coefficients, ascending powers.
    """
    p = list(p)
    while len(p) > 1 and p[-1] == 0:
        p.pop()
    return tuple(p)


def is_zero(p) -> bool:
    """True for the zero polynomial.

    Parameters
    ----------
    p : sequence
        Coefficients, ascending powers.
    """
    return all(c == 0 for c in p)


def prem(p, q) -> tuple:
    """Remainder of p divided by a nonzero q (trimmed).

    Parameters
    ----------
    p : sequence
        The dividend's coefficients, ascending powers (field elements).
    q : sequence
        The divisor's, nonzero.
    """
    p = list(p)
    while len(p) >= len(q) and not is_zero(p):
        factor = p[-1] / q[-1]
        shift = len(p) - len(q)
        for i, c in enumerate(q):
            p[shift + i] -= factor * c
        p.pop()
        p = list(ptrim(p)) if p else [_zero(q)]
    return ptrim(p) if p else (_zero(q),)


def pdiv_exact(p, q) -> tuple:
    """p / q when q divides p (trimmed); the zero polynomial when p is zero.

    Parameters
    ----------
    p : sequence
        The dividend's coefficients, ascending powers (field elements).
    q : sequence
        The divisor's, which divides p.
    """
    if len(p) < len(q):  # only the zero polynomial is divisible by a q of higher degree
        return (_zero(q),)
    p = list(p)
    out = [_zero(q)] * (len(p) - len(q) + 1)
    for k in range(len(out) - 1, -1, -1):
        out[k] = p[k + len(q) - 1] / q[-1]
        for i, c in enumerate(q):
            p[k + i] -= out[k] * c
    return ptrim(out)


def pgcd(p, q) -> tuple:
    """Monic greatest common divisor of p and q (Euclid).

    Parameters
    ----------
    p, q : sequence
        Coefficients, ascending powers (field elements).
    """
    p, q = ptrim(p), ptrim(q)
    if is_zero(p):
        return q
    while not is_zero(q):
        p, q = q, prem(p, q)
    lead = p[-1]
    return tuple(c / lead for c in p)


def _zero(p):
    """Zero of the coefficients' own type (a SymPy zero, a ring's zero, Fraction(0))."""
    return p[0] * 0
