"""``str`` of the closed forms, fast: the text SymPy's ``StrPrinter`` gives, without its cost.

A closed form of a design is a sum of products of a rational number, symbols (a_k, b_k, dt,
the roots p_k, q_k) to integer powers, ``exp`` of such products and at most one sum raised
to a power. SymPy's printer spends most of its time on assumptions (``is_negative``) and on
re-deriving the order of the terms, a millisecond per term; for a 40-pole design that is
most of ``ffgen design``. :func:`expr_str` prints exactly those shapes by the same rules
(the term order of ``Expr.as_ordered_terms``, the factor order of ``Mul.as_ordered_factors``,
the parentheses of ``StrPrinter``) and hands anything else to ``str``. The tests compare it
with ``str`` on the closed forms of many designs.

Examples
--------
>>> import sympy as sp
>>> a_1, b_0, dt = sp.symbols("a_1 b_0 dt")
>>> expr_str(3 * a_1 / (2 * b_0 * dt) - 1)
'3*a_1/(2*b_0*dt) - 1'
>>> expr_str(1 - 2 * a_1) == str(1 - 2 * a_1) == '1 - 2*a_1'
True
>>> expr_str(sp.sin(a_1)) == str(sp.sin(a_1))   # not one of the shapes: str itself
True
"""

from __future__ import annotations

import sympy as sp

__all__ = ["expr_str"]

_ADD, _MUL, _POW, _ATOM = 40, 50, 60, 1000  # StrPrinter's precedence values
_NUMBER_KEY = (1, 0, "Number")
_SYMBOL_KEY = (2, 0, "Symbol")
_ONE = sp.S.One
_ONE_KEY = (_NUMBER_KEY, (0, ()), (), _ONE)


class _Unsupported(Exception):
    """The expression has a shape :func:`expr_str` does not print itself."""


def expr_str(expr) -> str:
    """``str(expr)`` (SymPy's ``StrPrinter``), fast for the shapes of closed forms.

    Parameters
    ----------
    expr : sympy.Expr
        A closed form.
    """
    _SUMS.clear()
    try:
        return _print(expr)
    except _Unsupported:
        return str(expr)
    finally:
        _SUMS.clear()


# Text of the sums printed during one expr_str call, by object: the denominator of a matched
# design recurs (as one object, from SymPy's cache) in every term. By identity, not equality:
# the objects are alive during the call, and SymPy < 1.13 calls Float(1.0) == 1.
_SUMS: dict = {}


# -- what the printer accepts ----------------------------------------------------------------
def _is_symbol(x) -> bool:
    return type(x) is sp.Symbol


def _is_number(x) -> bool:
    return isinstance(x, sp.Rational)


def _power(x):
    """(base, integer exponent) of a Pow with an integer exponent, else raise."""
    base, exp = x.args
    if not isinstance(exp, sp.Integer):
        raise _Unsupported
    return base, int(exp)


# -- sort keys, identical to SymPy's sort_key for the shapes here ----------------------------
def _sort_key(x):
    if _is_number(x):
        return (_NUMBER_KEY, (0, ()), (), x)
    if _is_symbol(x):
        return (_SYMBOL_KEY, (1, (x.name,)), _ONE_KEY, _ONE)
    if type(x) is sp.Pow and _is_symbol(x.base) and isinstance(x.exp, sp.Integer):
        return (_SYMBOL_KEY, (1, (x.base.name,)), (_NUMBER_KEY, (0, ()), (), x.exp), _ONE)
    return x.sort_key()


# -- precedence (sympy.printing.precedence) --------------------------------------------------
def _precedence(x) -> int:
    kind = type(x)
    if kind is sp.Add:
        return _ADD
    if kind is sp.Mul:
        return _ADD if _is_number(x.args[0]) and x.args[0].p < 0 else _MUL
    if kind is sp.Pow:
        return _POW
    if _is_number(x):
        if x.q == 1:
            return _ADD if x.p < 0 else _ATOM
        return _ADD if x.p < 0 else _MUL
    if _is_symbol(x):
        return _ATOM
    if kind is sp.exp:
        return 70
    raise _Unsupported


def _parenthesize(x, level: int) -> str:
    text = _print(x)
    return f"({text})" if _precedence(x) <= level else text


# -- the printers ----------------------------------------------------------------------------
def _print(x) -> str:
    kind = type(x)
    if kind is sp.Add:
        return _print_add(x)
    if kind is sp.Mul:
        return _print_mul(x)
    if kind is sp.Pow:
        return _print_pow(x)
    if _is_symbol(x):
        return x.name
    if _is_number(x):
        return str(x.p) if x.q == 1 else f"{x.p}/{x.q}"
    if kind is sp.exp:
        return f"exp({_parenthesize(x.args[0], 0)})"
    raise _Unsupported


def _print_pow(x) -> str:
    base, exp = _power(x)
    if exp == -1:
        return "1/" + _parenthesize(base, _POW)
    exponent = str(exp) if exp >= 0 else f"({exp})"
    return _parenthesize(base, _POW) + "**" + exponent


def _print_mul(x) -> str:
    args = x.args
    if args[0] is _ONE or any(
        isinstance(a, sp.Number)
        or (type(a) is sp.Pow and all(isinstance(e, sp.Integer) for e in a.args))
        for a in args[1:]
    ):
        raise _Unsupported  # an unevaluated Mul: StrPrinter prints it verbatim
    prec = _precedence(x)
    coeff = args[0] if _is_number(args[0]) else _ONE
    rest = list(args[1:] if coeff is not _ONE else args)
    sign = ""
    if coeff.p < 0:
        coeff, sign = -coeff, "-"
    factors = ([coeff] if coeff is not _ONE or not rest else []) + rest
    factors.sort(key=_sort_key)
    numer, denom = [], []
    for item in factors:
        if type(item) is sp.Pow:
            base, exp = _power(item)
            if exp < 0:
                if type(base) in (sp.Mul, sp.Pow):
                    raise _Unsupported  # StrPrinter's special parentheses for those
                denom.append(base if exp == -1 else sp.Pow(base, -exp, evaluate=False))
                continue
            numer.append(item)
        elif _is_number(item):
            if item.p != 1:
                numer.append(sp.Integer(item.p))
            if item.q != 1:
                denom.append(sp.Integer(item.q))
        else:
            numer.append(item)
    numer = numer or [_ONE]
    text = sign + "*".join(_parenthesize(f, prec) for f in numer)
    if not denom:
        return text
    if len(denom) == 1:
        return text + "/" + _parenthesize(denom[0], prec)
    return text + "/(" + "*".join(_parenthesize(f, prec) for f in denom) + ")"


def _print_add(x) -> str:
    key = id(x)
    if key not in _SUMS:
        _SUMS[key] = (x, _print_sum(x))  # x kept: its id stays its own
    return _SUMS[key][1]


def _print_sum(x) -> str:
    parts = []
    for term in _ordered_terms(x):
        text = _print(term)
        if text.startswith("-") and type(term) is not sp.Add:
            sign, text = "-", text[1:]
        else:
            sign = "+"
        if _precedence(term) < _ADD or type(term) is sp.Add:
            text = f"({text})"
        parts += [sign, text]
    sign = parts.pop(0)
    return ("" if sign == "+" else sign) + " ".join(parts)


def _decompose(factor):
    """(base, integer exponent) as sympy.core.exprtools.decompose_power gives them (kept for
    the call, as the sums are)."""
    key = ("decompose", id(factor))
    if key not in _SUMS:
        _SUMS[key] = (factor, _decompose_power(factor))
    return _SUMS[key][1]


def _decompose_power(factor):
    if _is_symbol(factor):
        return factor, 1
    if type(factor) is sp.Pow:
        base, exp = _power(factor)
        if not _is_symbol(base) and not base.free_symbols:
            raise _Unsupported  # a number: SymPy folds it into the coefficient
        return base, exp
    if type(factor) is sp.exp and factor.args[0].free_symbols:
        coeff, tail = factor.args[0].as_coeff_Mul(rational=True)
        if coeff is _ONE:
            return factor, 1
        if coeff.q == 1:  # exp(c*u) is the power c of exp(u)
            return sp.exp(tail), int(coeff)
    raise _Unsupported


def _ordered_terms(x):
    """Expr.as_ordered_terms() of a sum: lex order of the exponents, highest first."""
    args = x.args
    numbers = [a for a in args if _is_number(a)]
    if len(args) == 2 and len(numbers) == 1:  # "1 - 2*x": the number first
        other = args[1] if args[0] is numbers[0] else args[0]
        if (
            type(other) is sp.Mul
            and len(other.args) == 2
            and _is_number(other.args[0])
            and numbers[0].p > 0
            and other.args[0].p < 0
        ):
            return [numbers[0], other]
    decomposed, gens = [], {}
    for term in args:
        coeff, rest = term.as_coeff_Mul()
        if not _is_number(coeff):
            raise _Unsupported
        powers = {}
        if rest is not _ONE:
            for factor in sp.Mul.make_args(rest):
                if _is_number(factor):
                    raise _Unsupported
                base, exp = _decompose(factor)
                powers[base] = exp
                gens.setdefault(base, None)
        decomposed.append((term, coeff, powers))
    order = sorted(gens, key=_sort_key)
    try:
        keyed = [
            (tuple(-powers.get(g, 0) for g in order), coeff.p / coeff.q, term)
            for term, coeff, powers in decomposed
        ]
    except OverflowError:  # as SymPy's own ordering would
        raise _Unsupported from None
    keyed.sort(key=lambda t: t[:2])
    return [term for _, _, term in keyed]
