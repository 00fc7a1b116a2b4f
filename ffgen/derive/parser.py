"""The model-string grammar: text such as ``1.6e7/((s+151.7)*(s^2+250.4*s+1.061e5))`` to exact
coefficients, and back.

The grammar is our own and small; user text is tokenized and parsed by recursive descent,
never evaluated (no ``eval``, no ``sympify``), so Python code in a model string is rejected
as an unknown token. Numbers are read exactly (``1.061e5`` is the integer 106100), and sizes
are bounded (:data:`MAX_MODEL_CHARS`, :data:`MAX_EXPONENT`, :data:`MAX_DEGREE`).

Grammar::

    expr  := term (('+' | '-') term)*
    term  := unary (('*' | '/') unary)*
    unary := ('+' | '-') unary | power
    power := atom (('^' | '**') ['+' | '-'] INTEGER)?
    atom  := NUMBER | 's' | '(' expr ')'

Examples
--------
>>> num, den = parse_model("2/(s^2 + 3*s + 2)")
>>> den
(Fraction(1, 1), Fraction(3, 1), Fraction(2, 1))
>>> format_model(num, den)
'2/(s^2 + 3*s + 2)'
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

from ffgen.derive.polynomials import is_zero, padd, pdiv_exact, pgcd, pmul, ptrim
from ffgen.errors import ModelError, ModelSyntaxError

__all__ = [
    "parse_model",
    "format_model",
    "in_double_range",
    "MAX_MODEL_CHARS",
    "MAX_EXPONENT",
    "MAX_DEGREE",
]

# Guards against absurd input in model strings.
MAX_MODEL_CHARS = 4000
MAX_EXPONENT = 20
MAX_DEGREE = 40


def in_double_range(value: Fraction) -> bool:
    """True when the value survives the final rounding to double (no overflow/underflow).

    Parameters
    ----------
    value : Fraction
        The exact value.
    """
    try:
        x = float(value)
    except OverflowError:
        return False
    return math.isfinite(x) and (x != 0 or value == 0)


# Values are rational functions (num, den) with exact coefficients, ascending powers.

# ASCII only: no Unicode digits (Python's \d and Fraction accept "１" or "١") or blanks.
_TOKEN = re.compile(
    r"[ \t\n\r\f\v]*(?:(?P<num>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)"
    r"|(?P<op>\*\*|[-+*/^()])|(?P<s>s)(?![A-Za-z0-9_])|(?P<bad>.))",
    re.DOTALL,
)
_BLANKS = " \t\n\r\f\v"


def _tokenize(text: str):
    tokens = []
    pos = 0
    text = text.rstrip(_BLANKS)
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m.group("bad") is not None:
            word = re.match(r"[A-Za-z_][A-Za-z0-9_]*|.", text[m.start("bad") :], re.DOTALL).group(0)
            raise ModelSyntaxError(
                f"unknown token {word!r} at column {m.start('bad') + 1} "
                "(allowed: ASCII numbers, s, + - * / ^ **, parentheses)"
            )
        kind = "num" if m.group("num") is not None else "op" if m.group("op") else "s"
        tokens.append((kind, m.group(kind), m.start(kind) + 1))
        pos = m.end()
    return tokens


class _Parser:
    def __init__(self, text: str):
        self.tokens = _tokenize(text)
        self.i = 0

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else ("end", "", 0)

    def take(self):
        tok = self.peek()
        self.i += 1
        return tok

    def expect(self, value):
        tok = self.take()
        if tok[1] != value:
            where = f"at column {tok[2]}" if tok[0] != "end" else "at the end"
            raise ModelSyntaxError(f"expected {value!r} {where}, found {tok[1] or 'nothing'!r}")

    def parse(self):
        if not self.tokens:
            raise ModelSyntaxError("model string is empty")
        value = self.expr()
        tok = self.peek()
        if tok[0] != "end":
            msg = "unbalanced ')'" if tok[1] == ")" else f"unexpected {tok[1]!r}"
            raise ModelSyntaxError(f"{msg} at column {tok[2]}")
        return value

    def expr(self):
        value = self.term()
        while self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            rhs = self.term()
            value = _radd(value, rhs if op == "+" else _rneg(rhs))
        return value

    def term(self):
        value = self.unary()
        while self.peek()[1] in ("*", "/"):
            op = self.take()[1]
            rhs = self.unary()
            value = _rmul(value, rhs) if op == "*" else _rdiv(value, rhs)
        return value

    def unary(self):
        if self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            value = self.unary()
            return value if op == "+" else _rneg(value)
        return self.power()

    def power(self):
        base = self.atom()
        if self.peek()[1] in ("^", "**"):
            self.take()
            sign = 1
            if self.peek()[1] in ("+", "-"):
                sign = -1 if self.take()[1] == "-" else 1
            kind, text, col = self.take()
            if kind != "num" or not text.isdigit():
                raise ModelSyntaxError(f"exponent at column {col} must be an integer")
            exponent = sign * int(text)
            if abs(exponent) > MAX_EXPONENT:
                raise ModelSyntaxError(
                    f"exponent {exponent} at column {col} is too large "
                    f"(|exponent| <= {MAX_EXPONENT})"
                )
            return _rpow(base, exponent)
        return base

    def atom(self):
        kind, text, col = self.take()
        if kind == "num":
            value = Fraction(text)
            if not in_double_range(value):
                raise ModelSyntaxError(f"number {text!r} at column {col} is out of range")
            return ((value,), (Fraction(1),))
        if kind == "s":
            return ((Fraction(0), Fraction(1)), (Fraction(1),))
        if text == "(":
            value = self.expr()
            self.expect(")")
            return value
        if kind == "end":
            raise ModelSyntaxError("unexpected end of model string")
        raise ModelSyntaxError(f"unexpected {text!r} at column {col}")


def _add(p, q):
    return ptrim(padd(p, q))


def _mul(p, q):
    out = ptrim(pmul(p, q))
    if len(out) - 1 > MAX_DEGREE:
        raise ModelSyntaxError(f"model degree exceeds {MAX_DEGREE}")
    return out


def _radd(x, y):
    return _reduce(_add(_mul(x[0], y[1]), _mul(y[0], x[1])), _mul(x[1], y[1]))


def _rneg(x):
    return (tuple(-c for c in x[0]), x[1])


def _rmul(x, y):
    return _reduce(_mul(x[0], y[0]), _mul(x[1], y[1]))


def _rdiv(x, y):
    if is_zero(y[0]):
        raise ModelSyntaxError("division by zero in model string")
    return _reduce(_mul(x[0], y[1]), _mul(x[1], y[0]))


def _rpow(x, e):
    if e < 0:
        if is_zero(x[0]):
            raise ModelSyntaxError("division by zero in model string")
        x, e = (x[1], x[0]), -e
    out = ((Fraction(1),), (Fraction(1),))
    for _ in range(e):
        out = _rmul(out, x)
    return out


def _reduce(num, den):
    """Keep the pair small: cancel common polynomial factors (exact Euclid over Q)."""
    g = pgcd(num, den)
    if len(g) > 1:
        num, den = pdiv_exact(num, g), pdiv_exact(den, g)
    return num, den


def parse_model(text: str) -> tuple[tuple, tuple]:
    """Parse a model string into (num, den): exact Fractions, descending powers of s.

    Raises :class:`ModelSyntaxError` for anything outside the grammar (so Python code in a
    model string is rejected as an unknown token, never run) and :class:`ModelError` for a
    zero numerator.

    Parameters
    ----------
    text : str
        The model string, e.g. ``"1.6e7/((s+151.7)*(s^2+250.4*s+1.061e5))"``.
    """
    if not isinstance(text, str):
        raise ModelSyntaxError("model must be a string")
    if len(text) > MAX_MODEL_CHARS:
        raise ModelSyntaxError(f"model string longer than {MAX_MODEL_CHARS} characters")
    num, den = _Parser(text).parse()
    if is_zero(num):
        raise ModelError("numerator of the model is zero")
    lead = den[-1]  # make the denominator monic: a canonical form
    num = tuple(c / lead for c in reversed(num))
    den = tuple(c / lead for c in reversed(den))
    return num, den


def format_model(num, den) -> str:
    """Descending exact coefficients as a model string that :func:`parse_model` reads back.

    Parameters
    ----------
    num, den : sequence of Fraction
        Exact coefficients, descending powers of s.
    """
    return f"{_wrapped(num)}/{_wrapped(den)}"


def _wrapped(coeffs) -> str:
    """A polynomial for use as a numerator or denominator: in parentheses unless one term."""
    text = _poly_str(coeffs)
    single = sum(1 for c in coeffs if c != 0) == 1
    # a bare atom only: "1/(1/2)*s" would read back as (1/(1/2))*s
    atom = single and not any(ch in text for ch in "*/-+ ")
    return text if atom else f"({text})"


def _poly_str(coeffs) -> str:
    """Descending exact coefficients as text our parser reads back: 2*s^2 - (1/5)*s + 3."""
    n = len(coeffs) - 1
    out = ""
    for i, c in enumerate(coeffs):
        if c == 0:
            continue
        p, mag = n - i, abs(c)
        power = "" if p == 0 else "s" if p == 1 else f"s^{p}"
        number = str(mag) if mag.denominator == 1 else f"({mag})"
        term = power if power and mag == 1 else number + ("*" + power if power else "")
        if not out:
            out = ("-" if c < 0 else "") + term
        else:
            out += (" - " if c < 0 else " + ") + term
    return out or "0"
