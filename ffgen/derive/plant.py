"""Continuous SISO plant models G(s) = N(s)/D(s) of a servo-hydraulic actuator.

A :class:`Plant` holds exact coefficients (:class:`fractions.Fraction`) in **descending**
powers of s, as scipy.signal does. Floats given through the API are taken at their shortest
decimal repr (``1.061e5`` is the integer 106100, not the nearest binary double), strings
are parsed exactly. Nothing here imports SymPy, so loading a model stays cheap; NumPy and
SciPy are imported by the methods that use them, since ``import ffgen`` loads this module.

Constructors: :meth:`Plant.from_coeffs`, :meth:`Plant.from_zpk`, :meth:`Plant.from_string`
(the grammar of :mod:`ffgen.derive.parser`; user text is never evaluated),
:meth:`Plant.from_physical` (Eq. 7), :meth:`Plant.builtin` (:mod:`ffgen.derive.builtins`:
Eqs. 38-40 and the Fig. 5 example) and :func:`as_plant`, which also takes scipy.signal and
python-control objects.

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
from numbers import Number, Rational

from ffgen.derive.builtins import builtin_model, is_builtin
from ffgen.derive.parser import MAX_DEGREE, format_model, in_double_range, parse_model
from ffgen.errors import ModelError
from ffgen.lti import continuous_response

__all__ = ["Plant", "as_plant"]


def _exact(value, what: str) -> Fraction:
    """One coefficient as an exact Fraction; floats at their shortest decimal repr.

    Exact rationals (int, Fraction, SymPy Rational, NumPy integer) are taken as they are.
    """
    if isinstance(value, bool):
        raise ModelError(f"{what}: {value!r} is not a number")
    elif isinstance(value, Rational):
        out = Fraction(int(value.numerator), int(value.denominator))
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
    else:
        raise ModelError(f"{what}: {value!r} is not a number")
    if not in_double_range(out):
        raise ModelError(f"{what}: {value!r} is out of the double range")
    return out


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
    def from_coeffs(
        cls,
        num,
        den,
        name: str = "plant",
        source: str = "coefficients",
        *,
        order: str = "descending",
    ) -> Plant:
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
    def from_zpk(cls, zeros, poles, gain, name: str = "plant", source: str = "zpk") -> Plant:
        """From zeros and poles (rad/s, conjugate pairs) and the gain k of k*prod(s-z)/prod(s-p)."""
        num = [_exact(gain, "gain")]
        if num[0] == 0:
            raise ModelError("gain is zero")
        return cls(
            _poly_from_roots(zeros, "zeros", num[0]),
            _poly_from_roots(poles, "poles", 1),
            name,
            source,
        )

    @classmethod
    def from_string(cls, text: str, name: str = "plant") -> Plant:
        """Parse an expression in s, e.g. ``"1.6e7/((s+151.7)*(s^2+250.4*s+1.061e5))"``."""
        num, den = parse_model(text)
        return cls(num, den, name, text.strip())

    @classmethod
    def from_physical(cls, K_p, K_q, K_c, A, V_t, beta_e, m, c, k, name: str = "physical") -> Plant:
        """Eq. 7: servo-valve/actuator/specimen parameters (SI units) -> three-pole model."""
        p = {
            n: _exact(v, n)
            for n, v in dict(
                K_p=K_p, K_q=K_q, K_c=K_c, A=A, V_t=V_t, beta_e=beta_e, m=m, c=c, k=k
            ).items()
        }
        for n in ("K_c", "beta_e"):
            if p[n] <= 0:
                raise ModelError(f"{n} must be positive")
        tau = p["V_t"] / (4 * p["beta_e"] * p["K_c"])
        gain = p["K_p"] * p["K_q"] * p["A"] / p["K_c"]
        den = (
            tau * p["m"],
            p["m"] + tau * p["c"],
            p["c"] + tau * p["k"] + p["A"] ** 2 / p["K_c"],
            p["k"] + gain,
        )
        return cls(_poly([gain], "numerator"), _poly(den, "denominator"), name, "Eq. 7")

    @classmethod
    def builtin(cls, name: str) -> Plant:
        """One of :func:`ffgen.derive.builtins.builtin_names` (case-insensitive)."""
        known, text, source = builtin_model(name)
        num, den = parse_model(text)
        return cls(num, den, known, source)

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
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        return np.array([float(c) for c in self.num])

    @property
    def den_float(self):
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        return np.array([float(c) for c in self.den])

    def zeros(self):
        """Zeros of G (rad/s), numpy array."""
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        return np.roots(self.num_float) if self.n_zeros else np.zeros(0, complex)

    def poles(self):
        """Poles of G (rad/s), numpy array."""
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        return np.roots(self.den_float)

    def dc_gain(self) -> float:
        return float(self.num[-1] / self.den[-1]) if self.den[-1] != 0 else math.inf

    def freqresp(self, f_hz):
        """G(j 2 pi f) for frequencies in Hz (numpy array)."""
        return continuous_response(self.num_float, self.den_float, f_hz)

    def to_scipy(self):
        """scipy.signal.TransferFunction of this plant."""
        from scipy import signal  # lazy: scipy.signal costs about 1 s to import

        return signal.TransferFunction(self.num_float, self.den_float)

    def to_string(self) -> str:
        """An expression string that :meth:`from_string` parses back to this plant."""
        return format_model(self.num, self.den)

    def describe(self) -> str:
        return f"{self.name}: G(s) = {self.to_string()}"

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "source": self.source,
            "num": [float(c) for c in self.num],
            "den": [float(c) for c in self.den],
            "num_exact": [str(c) for c in self.num],
            "den_exact": [str(c) for c in self.den],
        }

    def with_name(self, name: str) -> Plant:
        return Plant(self.num, self.den, name, self.source)


def _poly_from_roots(roots, what: str, lead: Fraction) -> tuple[Fraction, ...]:
    """Descending coefficients of lead * prod(s - r), real (conjugate pairs), exact Fractions."""
    import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

    try:
        r = np.atleast_1d(
            np.asarray(list(roots) if not np.isscalar(roots) else [roots], dtype=complex)
        )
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


def as_plant(obj, name: str | None = None) -> Plant:
    """Coerce a Plant, a built-in name or model string, a (num, den) pair, a scipy.signal
    LTI object or a python-control TransferFunction into a :class:`Plant`.

    python-control is recognised by duck typing, so it is never imported here.

    Parameters
    ----------
    obj : Plant, str, tuple or LTI object
        The plant: a Plant, a built-in name, a model string, ``(num, den)`` in descending
        powers of s, a scipy.signal LTI object or a python-control TransferFunction.
    name : str, optional
        The name of the Plant (default: from ``obj``).
    """
    if isinstance(obj, Plant):
        return obj if name is None else obj.with_name(name)
    if isinstance(obj, str):
        text = obj.strip()
        if is_builtin(text) or (re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.]*", text) and text != "s"):
            plant = Plant.builtin(text)  # a name that is not built in: UnknownModelError
            return plant if name is None else plant.with_name(name)
        return Plant.from_string(obj, name or "plant")
    module = type(obj).__module__ or ""
    if module.startswith(("control", "scipy.signal")) and all(
        hasattr(obj, m) for m in ("A", "B", "C", "D")
    ):
        if getattr(obj, "dt", None) not in (0, None):
            raise ModelError("the state-space system is discrete; a continuous model is needed")
        source = "python-control" if module.startswith("control") else "scipy.signal"
        num, den = state_space_polynomials(obj.A, obj.B, obj.C, obj.D)
        return Plant.from_coeffs(num, den, name or "plant", source)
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
        import numpy as np  # lazy: import ffgen stays free of NumPy (0.12 s)

        num = np.atleast_1d(np.squeeze(tf.num))
        num = np.trim_zeros(num, "f") if np.any(num) else num
        return Plant.from_coeffs(num, tf.den, name or "plant", "scipy.signal")
    if isinstance(obj, (tuple, list)) and len(obj) == 2:
        return Plant.from_coeffs(obj[0], obj[1], name or "plant")
    raise ModelError(f"cannot make a plant model from {type(obj).__name__}")


MAX_STATE_SPACE_ORDER = 20
"""Largest state-space model :func:`state_space_polynomials` converts (exact Berkowitz
determinants grow with the order)."""
NEGLIGIBLE_TERM = 1e-8
"""A leading numerator term whose size at the plant's largest pole frequency is below this
fraction of the largest term is rounding in the matrix entries, not a zero: the zero it adds
lies beyond 1e8 times that frequency, and the response up to it changes by less than 1e-8
(see :func:`state_space_polynomials`)."""


def state_space_polynomials(a, b, c, d) -> tuple:
    """Exact numerator and denominator (descending powers of s) of a SISO state-space model.

    Parameters
    ----------
    a, b, c, d : array_like
        The model ``x' = A x + B u``, ``y = C x + D u`` (n x n, n x 1, 1 x n, 1 x 1); each
        float entry is taken at its shortest decimal repr, as every float ffgen reads.

    Returns
    -------
    num, den : tuple of Fraction
        ``den = det(sI - A)`` and ``num = C adj(sI - A) B + D det(sI - A)``, from the SISO
        identity ``C adj(sI - A) B = det(sI - A + B C) - det(sI - A)`` (two exact
        characteristic polynomials, no float root-finding).

    Notes
    -----
    scipy's ``ss2tf`` works in floating point and leaves leading numerator terms of about
    1e-13 where the exact numerator has none (avgA: a zero at +7.5e9 rad/s). Here the
    arithmetic is exact; a realization with dense matrices still carries the rounding of its
    entries, so leading numerator terms smaller than :data:`NEGLIGIBLE_TERM` of the largest
    term, both evaluated at the largest pole's frequency, are dropped as that rounding.
    """
    import numpy as np  # lazy: import ffgen stays free of NumPy and SymPy
    import sympy as sp

    def matrix(m, what):
        try:
            arr = np.atleast_2d(np.asarray(m, dtype=float))
        except (TypeError, ValueError):
            raise ModelError(f"state-space {what} is not numeric") from None
        if not np.all(np.isfinite(arr)):
            raise ModelError(f"state-space {what} has a non-finite entry")
        return arr

    A, B, C, D = (matrix(m, w) for m, w in zip((a, b, c, d), "ABCD"))
    n = A.shape[0]
    if A.shape != (n, n) or n == 0:
        raise ModelError(f"state-space A must be square and nonempty, got shape {A.shape}")
    if B.shape != (n, 1) or C.shape != (1, n) or D.shape != (1, 1):
        raise ModelError("only single-input single-output state-space systems are supported")
    if n > MAX_STATE_SPACE_ORDER:
        raise ModelError(f"state-space order {n} is above the limit {MAX_STATE_SPACE_ORDER}")

    def exact(m):
        return sp.Matrix(*m.shape, [sp.Rational(_exact(float(v), "entry")) for v in m.flat])

    s = sp.Symbol("s")
    A_, B_, C_ = exact(A), exact(B), exact(C)
    den = A_.charpoly(s).all_coeffs()
    coupled = (A_ - B_ * C_).charpoly(s).all_coeffs()
    d0 = sp.Rational(_exact(float(D[0, 0]), "D"))
    num = [cp - dp + d0 * dp for cp, dp in zip(coupled, den)]
    num = [Fraction(int(v.p), int(v.q)) for v in num]
    den = [Fraction(int(v.p), int(v.q)) for v in den]
    scale = max(1.0, float(np.max(np.abs(np.roots([float(v) for v in den])))))
    size = [abs(float(v)) * scale ** (len(num) - 1 - k) for k, v in enumerate(num)]
    while len(num) > 1 and size[0] <= NEGLIGIBLE_TERM * max(size):
        num, size = num[1:], size[1:]
    return tuple(num), tuple(den)
