"""Arithmetic on coefficient lists in ascending powers (of s or of w = z^-1).

The entries may be SymPy numbers, SymPy expressions or elements of a SymPy polynomial ring:
only + and * are used, so one implementation serves the exact values and the closed forms.
"""

import sympy as sp

__all__ = ["padd", "pmul", "ppow"]


def padd(p, q) -> list:
    n = max(len(p), len(q))
    return [(p[i] if i < len(p) else 0) + (q[i] if i < len(q) else 0) for i in range(n)]


def pmul(p, q) -> list:
    out = [sp.Integer(0)] * (len(p) + len(q) - 1)
    for i, x in enumerate(p):
        if x != 0:
            for j, y in enumerate(q):
                if y != 0:
                    out[i + j] += x * y
    return out


def ppow(p, k: int) -> list:
    out = [sp.Integer(1)]
    for _ in range(k):
        out = pmul(out, p)
    return out
