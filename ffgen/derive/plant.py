"""Continuous SISO plant models G(s) = N(s)/D(s) of a servo-hydraulic actuator.

A :class:`Plant` holds exact coefficients (:class:`fractions.Fraction`) in **descending**
powers of s, as scipy.signal does. Floats given through the API are taken at their shortest
decimal repr (``1.061e5`` is the integer 106100, not the nearest binary double), strings
are parsed exactly. Nothing here imports SymPy, so loading a model stays cheap.

Constructors: :meth:`Plant.from_coeffs`, :meth:`Plant.from_zpk`, :meth:`Plant.from_string`
(a grammar of our own; user text is never evaluated), :meth:`Plant.from_physical` (Eq. 7),
:meth:`Plant.builtin` (Eqs. 38-40 and the Fig. 5 example) and :func:`as_plant`, which also
takes scipy.signal and python-control objects.

Examples
--------
>>> g = Plant.from_string("1.600e7/((s+151.7)*(s^2+250.4*s+1.061e5))")
>>> g.den[:2]
(Fraction(1, 1), Fraction(4021, 10))
>>> g.relative_degree
3
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction
from numbers import Number

from ffgen.errors import ModelError, ModelSyntaxError, UnknownModelError

__all__ = ["Plant", "as_plant", "builtin_names", "parse_model"]

# Guards against absurd input in model strings.
MAX_MODEL_CHARS = 4000
MAX_EXPONENT = 20
MAX_DEGREE = 40


def _exact(value, what: str) -> Fraction:
    """One coefficient as an exact Fraction; floats at their shortest decimal repr."""
    if isinstance(value, Fraction):
        out = value
    elif isinstance(value, bool):
        raise ModelError(f"{what}: {value!r} is not a number")
    elif isinstance(value, int):
        out = Fraction(value)
    elif isinstance(value, str):
        try:
            out = Fraction(value.strip())
        except (ValueError, ZeroDivisionError):
            raise ModelError(f"{what}: {value!r} is not a number") from None
    elif isinstance(value, Number) or hasattr(value, "__float__"):
        if isinstance(value, complex) or (hasattr(value, "imag") and value.imag != 0):
            raise ModelError(f"{what}: {value!r} is complex; coefficients must be real")
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ModelError(f"{what}: {value!r} is not a number") from None
        if not math.isfinite(x):
            raise ModelError(f"{what}: {value!r} is not finite")
        out = Fraction(repr(x))
    elif _is_sympy_rational(value):
        out = Fraction(int(value.p), int(value.q))
    else:
        raise ModelError(f"{what}: {value!r} is not a number")
    if not _in_double_range(out):
        raise ModelError(f"{what}: {value!r} is out of the double range")
    return out


def _in_double_range(value: Fraction) -> bool:
    """True when the value survives the final rounding to double (no overflow/underflow)."""
    try:
        x = float(value)
    except OverflowError:
        return False
    return math.isfinite(x) and (x != 0 or value == 0)


def _is_sympy_rational(value) -> bool:
    return type(value).__module__.startswith("sympy") and getattr(value, "is_Rational", False)


def _reversed(coeffs):
    if isinstance(coeffs, (str, bytes)) or not hasattr(coeffs, "__iter__"):
        return [coeffs]
    return list(coeffs)[::-1]


def _poly(coeffs, what: str) -> tuple[Fraction, ...]:
    """Descending coefficient list -> tuple of Fractions, with a nonzero leading term."""
    if isinstance(coeffs, (str, bytes)) or not hasattr(coeffs, "__iter__"):
        coeffs = [coeffs]
    values = [_exact(c, f"{what}[{i}]") for i, c in enumerate(list(coeffs))]
    if not values:
        raise ModelError(f"{what} is empty")
    if all(v == 0 for v in values):
        raise ModelError(f"{what} is zero")
    if values[0] == 0:
        raise ModelError(f"{what} has a zero leading coefficient (descending powers of s expected)")
    return tuple(values)


@dataclass(frozen=True)
class Plant:
    """Continuous transfer function G(s) = N(s)/D(s).

    Parameters
    ----------
    num, den : tuple of Fraction
        Coefficients in descending powers of s, leading terms nonzero.
    name : str
        Short name used in banners and tables ("avgA", "custom", ...).
    source : str
        How the plant was made (an equation number, the user's string, a file).
    """

    num: tuple
    den: tuple
    name: str = "plant"
    source: str = ""

    # -- constructors -------------------------------------------------------------------
    @classmethod
    def from_coeffs(cls, num, den, name: str = "plant", source: str = "coefficients", *,
                    order: str = "descending") -> "Plant":
        """From numerator and denominator coefficients.

        ``order="descending"`` (default, as scipy.signal: ``[1, 2, 3]`` is s^2 + 2 s + 3) or
        ``"ascending"`` (as the paper writes b_0 + b_1 s + ...).
        """
        if order not in ("descending", "ascending"):
            raise ModelError(f"order must be 'descending' or 'ascending', got {order!r}")
        if order == "ascending":
            num, den = _reversed(num), _reversed(den)
        return cls(_poly(num, "numerator"), _poly(den, "denominator"), name, source)

    @classmethod
    def from_zpk(cls, zeros, poles, gain, name: str = "plant", source: str = "zpk") -> "Plant":
        """From zeros and poles (rad/s, conjugate pairs) and the gain k of k*prod(s-z)/prod(s-p)."""
        num = [_exact(gain, "gain")]
        if num[0] == 0:
            raise ModelError("gain is zero")
        return cls(_poly_from_roots(zeros, "zeros", num[0]), _poly_from_roots(poles, "poles", 1),
                   name, source)

    @classmethod
    def from_string(cls, text: str, name: str = "plant") -> "Plant":
        """Parse an expression in s, e.g. ``"1.6e7/((s+151.7)*(s^2+250.4*s+1.061e5))"``."""
        num, den = parse_model(text)
        return cls(num, den, name, text.strip())

    @classmethod
    def from_physical(cls, K_p, K_q, K_c, A, V_t, beta_e, m, c, k, name: str = "physical") -> "Plant":
        """Eq. 7: servo-valve/actuator/specimen parameters (SI units) -> three-pole model."""
        p = {n: _exact(v, n) for n, v in dict(K_p=K_p, K_q=K_q, K_c=K_c, A=A, V_t=V_t,
                                              beta_e=beta_e, m=m, c=c, k=k).items()}
        for n in ("K_c", "beta_e"):
            if p[n] <= 0:
                raise ModelError(f"{n} must be positive")
        tau = p["V_t"] / (4 * p["beta_e"] * p["K_c"])
        gain = p["K_p"] * p["K_q"] * p["A"] / p["K_c"]
        den = (tau * p["m"], p["m"] + tau * p["c"], p["c"] + tau * p["k"] + p["A"] ** 2 / p["K_c"],
               p["k"] + gain)
        return cls(_poly([gain], "numerator"), _poly(den, "denominator"), name, "Eq. 7")

    @classmethod
    def builtin(cls, name: str) -> "Plant":
        """One of :func:`builtin_names` (case-insensitive)."""
        key = name.strip().lower()
        for known, (text, source) in _BUILTINS.items():
            if known.lower() == key:
                num, den = parse_model(text)
                return cls(num, den, known, source)
        raise UnknownModelError(f"unknown model {name!r}; built-in models are: "
                                + ", ".join(_BUILTINS))

    # -- properties ---------------------------------------------------------------------
    @property
    def n_poles(self) -> int:
        return len(self.den) - 1

    @property
    def n_zeros(self) -> int:
        return len(self.num) - 1

    @property
    def relative_degree(self) -> int:
        """n - m; the inverse D/N is improper when this is positive."""
        return self.n_poles - self.n_zeros

    @property
    def num_float(self):
        import numpy as np
        return np.array([float(c) for c in self.num])

    @property
    def den_float(self):
        import numpy as np
        return np.array([float(c) for c in self.den])

    def zeros(self):
        """Zeros of G (rad/s), numpy array."""
        import numpy as np
        return np.roots(self.num_float) if self.n_zeros else np.zeros(0, complex)

    def poles(self):
        """Poles of G (rad/s), numpy array."""
        import numpy as np
        return np.roots(self.den_float)

    def dc_gain(self) -> float:
        return float(self.num[-1] / self.den[-1]) if self.den[-1] != 0 else math.inf

    def freqresp(self, f_hz):
        """G(j 2 pi f) for frequencies in Hz (numpy array)."""
        import numpy as np
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        return np.polyval(self.num_float, s) / np.polyval(self.den_float, s)

    def to_scipy(self):
        """scipy.signal.TransferFunction of this plant."""
        from scipy import signal
        return signal.TransferFunction(self.num_float, self.den_float)

    def to_string(self) -> str:
        """An expression string that :meth:`from_string` parses back to this plant."""
        return f"{_wrapped(self.num)}/{_wrapped(self.den)}"

    def describe(self) -> str:
        return f"{self.name}: G(s) = {self.to_string()}"

    def to_dict(self) -> dict:
        return {"name": self.name, "source": self.source,
                "num": [float(c) for c in self.num], "den": [float(c) for c in self.den],
                "num_exact": [str(c) for c in self.num], "den_exact": [str(c) for c in self.den]}

    def with_name(self, name: str) -> "Plant":
        return Plant(self.num, self.den, name, self.source)


def _wrapped(coeffs) -> str:
    """A polynomial for use as a numerator or denominator: parenthesised unless one term."""
    text = _poly_str(coeffs)
    single = sum(1 for c in coeffs if c != 0) == 1
    return text if single and (text.startswith("(") or "*" not in text) else f"({text})"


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


def _poly_from_roots(roots, what: str, lead: Fraction) -> tuple[Fraction, ...]:
    import numpy as np
    try:
        r = np.atleast_1d(np.asarray(list(roots) if not np.isscalar(roots) else [roots],
                                     dtype=complex))
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be numbers") from None
    if not np.all(np.isfinite(r)):
        raise ModelError(f"{what} must be finite")
    if len(r) > MAX_DEGREE:
        raise ModelError(f"too many {what} ({len(r)} > {MAX_DEGREE})")
    coeffs = np.poly(r) if len(r) else np.array([1.0 + 0j])
    scale = max(1.0, float(np.max(np.abs(coeffs))))
    if np.max(np.abs(coeffs.imag)) > 1e-9 * scale:
        raise ModelError(f"complex {what} must come in conjugate pairs")
    return tuple(lead * _exact(float(c.real), what) for c in coeffs)


# -- expression parser ------------------------------------------------------------------
# Grammar (our own; never eval/sympify):
#   expr  := term (('+' | '-') term)*
#   term  := unary (('*' | '/') unary)*
#   unary := ('+' | '-') unary | power
#   power := atom (('^' | '**') ['+' | '-'] INTEGER)?
#   atom  := NUMBER | 's' | '(' expr ')'
# Values are rational functions (num, den) with exact coefficients, ascending powers.

_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<op>\*\*|[-+*/^()])"
                    r"|(?P<s>s)(?![A-Za-z0-9_])|(?P<bad>\S))")


def _tokenize(text: str):
    tokens = []
    pos = 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m.group("bad") is not None:
            word = re.match(r"[A-Za-z_][A-Za-z0-9_]*|\S", text[m.start("bad"):]).group(0)
            raise ModelSyntaxError(f"unknown token {word!r} at column {m.start('bad') + 1} "
                                   "(allowed: numbers, s, + - * / ^ **, parentheses)")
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
                raise ModelSyntaxError(f"exponent {exponent} at column {col} is too large "
                                       f"(|exponent| <= {MAX_EXPONENT})")
            return _rpow(base, exponent)
        return base

    def atom(self):
        kind, text, col = self.take()
        if kind == "num":
            value = Fraction(text)
            if not _in_double_range(value):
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


def _trim(p):
    p = list(p)
    while len(p) > 1 and p[-1] == 0:
        p.pop()
    return tuple(p)


def _padd(p, q):
    n = max(len(p), len(q))
    return _trim((p[i] if i < len(p) else 0) + (q[i] if i < len(q) else 0) for i in range(n))


def _pmul(p, q):
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        if a:
            for j, b in enumerate(q):
                out[i + j] += a * b
    if len(out) - 1 > MAX_DEGREE and any(out[MAX_DEGREE + 1:]):
        raise ModelSyntaxError(f"model degree exceeds {MAX_DEGREE}")
    return _trim(out)


def _is_zero(p):
    return all(c == 0 for c in p)


def _radd(x, y):
    return _reduce_lead(_padd(_pmul(x[0], y[1]), _pmul(y[0], x[1])), _pmul(x[1], y[1]))


def _rneg(x):
    return (tuple(-c for c in x[0]), x[1])


def _rmul(x, y):
    return _reduce_lead(_pmul(x[0], y[0]), _pmul(x[1], y[1]))


def _rdiv(x, y):
    if _is_zero(y[0]):
        raise ModelSyntaxError("division by zero in model string")
    return _reduce_lead(_pmul(x[0], y[1]), _pmul(x[1], y[0]))


def _rpow(x, e):
    if e < 0:
        if _is_zero(x[0]):
            raise ModelSyntaxError("division by zero in model string")
        x, e = (x[1], x[0]), -e
    out = ((Fraction(1),), (Fraction(1),))
    for _ in range(e):
        out = _rmul(out, x)
    return out


def _reduce_lead(num, den):
    """Keep the pair small: cancel common polynomial factors (exact Euclid over Q)."""
    g = _pgcd(num, den)
    if len(g) > 1:
        num, den = _pdiv_exact(num, g), _pdiv_exact(den, g)
    return num, den


def _pgcd(p, q):
    p, q = _trim(p), _trim(q)
    if _is_zero(p):
        return q
    while not _is_zero(q):
        p, q = q, _prem(p, q)
    lead = p[-1]
    return tuple(c / lead for c in p)


def _prem(p, q):
    p = list(p)
    while len(p) >= len(q) and not _is_zero(p):
        factor = p[-1] / q[-1]
        shift = len(p) - len(q)
        for i, c in enumerate(q):
            p[shift + i] -= factor * c
        p.pop()
        p = list(_trim(p)) if p else [Fraction(0)]
    return _trim(p) if p else (Fraction(0),)


def _pdiv_exact(p, q):
    p = list(p)
    out = [Fraction(0)] * (len(p) - len(q) + 1)
    for k in range(len(out) - 1, -1, -1):
        out[k] = p[k + len(q) - 1] / q[-1]
        for i, c in enumerate(q):
            p[k + i] -= out[k] * c
    return _trim(out)


def parse_model(text: str) -> tuple[tuple, tuple]:
    """Parse a model string into (num, den): exact Fractions, descending powers of s.

    Raises :class:`ModelSyntaxError` for anything outside the grammar (so Python code in a
    model string is rejected as an unknown token, never run) and :class:`ModelError` for a
    zero numerator.
    """
    if not isinstance(text, str):
        raise ModelSyntaxError("model must be a string")
    if len(text) > MAX_MODEL_CHARS:
        raise ModelSyntaxError(f"model string longer than {MAX_MODEL_CHARS} characters")
    num, den = _Parser(text).parse()
    if _is_zero(num):
        raise ModelError("numerator of the model is zero")
    lead = den[-1]  # make the denominator monic: a canonical form
    num = tuple(c / lead for c in reversed(num))
    den = tuple(c / lead for c in reversed(den))
    return num, den


# -- built-in models --------------------------------------------------------------------
# Eqs. 38-40 (identified with the MR damper at 0.0 A, 2.5 A and their average) and the
# feedforward coefficients given for Fig. 5 (G_FF = a0 + a1 s + a2 s^2 + a3 s^3, so the plant
# is 1/(a3 s^3 + a2 s^2 + a1 s + a0)).
_BUILTINS = {
    "0.0A": ("1.730e7/((s+182.7)*(s^2+225.3*s+9.499e4))", "Eq. 38 (MR damper at 0.0 A)"),
    "2.5A": ("1.613e7/((s+134.2)*(s^2+324.6*s+1.211e5))", "Eq. 39 (MR damper at 2.5 A)"),
    "avgA": ("1.600e7/((s+151.7)*(s^2+250.4*s+1.061e5))", "Eq. 40 (average of 0.0 A and 2.5 A)"),
    "fig5": ("1/(6.210e-8*s^3 + 2.497e-5*s^2 + 8.950e-3*s + 1.000)",
             "Fig. 5 example (a0 = 1.000, a1 = 8.950e-3, a2 = 2.497e-5, a3 = 6.210e-8)"),
}


def builtin_names() -> list[str]:
    """Names accepted by :meth:`Plant.builtin`."""
    return list(_BUILTINS)


def as_plant(obj, name: str | None = None) -> Plant:
    """Coerce a Plant, a built-in name or model string, a (num, den) pair, a scipy.signal
    LTI object or a python-control TransferFunction into a :class:`Plant`.

    python-control is recognised by duck typing, so it is never imported here.
    """
    if isinstance(obj, Plant):
        return obj if name is None else obj.with_name(name)
    if isinstance(obj, str):
        if obj.strip().lower() in (k.lower() for k in _BUILTINS):
            plant = Plant.builtin(obj)
            return plant if name is None else plant.with_name(name)
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.]*", obj.strip()) and obj.strip() != "s":
            raise UnknownModelError(f"unknown model {obj.strip()!r}; built-in models are: "
                                    + ", ".join(_BUILTINS))
        return Plant.from_string(obj, name or "plant")
    module = type(obj).__module__ or ""
    if module.startswith("control"):
        num, den = getattr(obj, "num", None), getattr(obj, "den", None)
        try:
            if getattr(obj, "ninputs", 1) != 1 or getattr(obj, "noutputs", 1) != 1:
                raise ModelError("only SISO python-control systems are supported")
            if getattr(obj, "dt", 0) not in (0, None):
                raise ModelError("python-control system is discrete; a continuous model is needed")
            num, den = num[0][0], den[0][0]
        except (TypeError, IndexError):
            raise ModelError("python-control object is not a transfer function") from None
        return Plant.from_coeffs(num, den, name or "plant", "python-control")
    if module.startswith("scipy.signal"):
        if getattr(obj, "dt", None) not in (None,):
            raise ModelError("scipy.signal system is discrete; a continuous model is needed")
        tf = obj.to_tf() if hasattr(obj, "to_tf") else obj
        import numpy as np
        num = np.atleast_1d(np.squeeze(tf.num))
        num = np.trim_zeros(num, "f") if np.any(num) else num
        return Plant.from_coeffs(num, tf.den, name or "plant", "scipy.signal")
    if isinstance(obj, (tuple, list)) and len(obj) == 2:
        return Plant.from_coeffs(obj[0], obj[1], name or "plant")
    raise ModelError(f"cannot make a plant model from {type(obj).__name__}")
