"""The continuous feedforward controller G_FF(s) = D(s)/N(s) and its variants.

* :func:`continuous_target`: D/N itself; the ZPETC form of Eqs. 16-20 when the plant has
  right-half-plane zeros and ZPETC is asked for; the low-pass-filtered inverse of Eq. 11.
* :func:`split_improper`: Eqs. 12-13, D/N = P/N + sum_j (a_{m+j} s^m / N) s^j, j = 1..n-m,
  with P = a_0 + ... + a_m s^m. (The extracted text of the paper indexes the first derivative
  coefficient as a_{n-m}; its own m = 0, n = 3 example, Eq. 14, shows a_{m+1}, which is what
  the algebra gives.)

Polynomials here are lists of SymPy expressions in **ascending** powers of s, as the paper
writes D = a_0 + a_1 s + ... + a_n s^n and N = b_0 + ... + b_m s^m; the same code runs on
symbols (closed forms) and on exact numbers.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from fractions import Fraction

import mpmath  # loaded by SymPy anyway
import sympy as sp

from ffgen.checks import integer_in, positive_number
from ffgen.derive.exact import ascending_rationals, to_fraction, to_rational
from ffgen.derive.plant import Plant
from ffgen.derive.polynomials import padd, pdiv_exact, pgcd, pmul, ptrim
from ffgen.errors import DesignError, FFGenWarning

__all__ = [
    "Target",
    "continuous_target",
    "split_improper",
    "Split",
    "butterworth_asc",
    "polynomial_roots",
    "FFGenWarning",
    "ROOT_DIGITS",
    "MAX_LOWPASS_ORDER",
]

ROOT_DIGITS = 50  # precision of the roots behind ZPETC factors
MAX_LOWPASS_ORDER = 12


@dataclass(frozen=True)
class Target:
    """G_FF(s) = num(s)/den(s), exact coefficients in ascending powers of s."""

    num: tuple  # a_0 .. a_n (the plant's denominator for the plain inverse)
    den: tuple  # b_0 .. b_m
    kind: str  # "inverse", "zpetc" or "lowpass"
    info: tuple = ()

    @property
    def relative_degree(self) -> int:
        return (len(self.num) - 1) - (len(self.den) - 1)

    def descending(self):
        return tuple(reversed(self.num)), tuple(reversed(self.den))


@dataclass(frozen=True)
class Split:
    """Eqs. 12-13: proper part P/N plus derivative terms (j, coefficient of s^m s^j / N)."""

    proper_num: tuple  # P, ascending, degree m
    den: tuple  # N, ascending
    terms: tuple  # ((j, a_{m+j}), ...) for j = 1..n-m


def polynomial_roots(asc):
    """Roots of an ascending exact polynomial, at ROOT_DIGITS digits (mpmath), with their
    multiplicities.

    Repeated roots slow mpmath's simultaneous iteration down to a standstill, so a rational
    polynomial is first split into square-free factors (Yun's algorithm, exact); each factor's
    roots are found alone and repeated as often as the factor divides the polynomial.

    Parameters
    ----------
    asc : sequence
        The polynomial's exact coefficients, ascending powers.
    """
    if len(asc) < 2:
        return []
    if all(getattr(c, "is_Rational", False) for c in asc):
        factors = _square_free([to_fraction(c) for c in asc])
        if not (len(factors) == 1 and factors[0][1] == 1):
            return [
                r
                for factor, times in factors
                for r in _simple_roots([to_rational(c) for c in factor]) * times
            ]
    return _simple_roots(asc)


def _simple_roots(asc):
    """mpmath's roots of an ascending exact polynomial of distinct roots (DesignError if its
    iteration does not converge)."""
    with mpmath.workdps(ROOT_DIGITS + 10):
        # exact coefficients may be irrational (a Butterworth factor): evaluate them first
        coeffs = [mpmath.mpf(str(sp.N(c, ROOT_DIGITS + 10))) for c in reversed(asc)]
        try:
            return list(mpmath.polyroots(coeffs, maxsteps=400, extraprec=4 * ROOT_DIGITS))
        except mpmath.libmp.NoConvergence:
            raise DesignError(
                f"the roots of a polynomial of degree {len(asc) - 1} of the model "
                "did not converge (clustered roots?); simplify the model"
            ) from None


def _square_free(asc) -> list:
    """Yun's square-free factorization of an ascending Fraction polynomial:
    [(factor, multiplicity), ...], the factors monic and without repeated roots."""

    def deriv(p):
        return ptrim([k * c for k, c in enumerate(p)][1:] or [Fraction(0)])

    def minus(p, q):
        return ptrim(padd(p, [-c for c in q]))

    f = ptrim(asc)
    g = pgcd(f, deriv(f))
    b, c = pdiv_exact(f, g), pdiv_exact(deriv(f), g)
    d = minus(c, deriv(b))
    out, times = [], 1
    while len(b) > 1:
        a = pgcd(b, d)
        if len(a) > 1:
            out.append((a, times))
        b, c = pdiv_exact(b, a), pdiv_exact(d, a)
        d = minus(c, deriv(b))
        times += 1
    return out


def _poly_from_roots(roots, lead) -> tuple:
    """Ascending exact (Rational at ROOT_DIGITS) real polynomial lead * prod(s - r)."""
    with mpmath.workdps(ROOT_DIGITS + 10):
        poly = [mpmath.mpc(1)]
        for r in roots:
            poly = [
                (poly[i - 1] if i > 0 else 0) - r * (poly[i] if i < len(poly) else 0)
                for i in range(len(poly) + 1)
            ]
        return tuple(lead * sp.Rational(mpmath.nstr(mpmath.re(c), ROOT_DIGITS)) for c in poly)


def _rhp(roots):
    return [r for r in roots if r.real >= 0]


def _fmt_root(r) -> str:
    re_, im_ = float(r.real) + 0.0, float(r.imag) + 0.0  # + 0.0: no "-0"
    return f"{re_:.6g}" if abs(im_) < 1e-12 * max(1.0, abs(re_)) else f"{re_:.6g}{im_:+.6g}j"


def continuous_target(
    plant: Plant,
    *,
    zpetc: bool = False,
    lowpass_order: int | None = None,
    lowpass_cutoff_hz: float | None = None,
) -> Target:
    """The continuous controller the discrete design approximates.

    Raises :class:`DesignError` for right-half-plane zeros without ``zpetc``, and for a zero
    at s = 0 (its inverse is an integrator). An unstable plant pole gives an
    :class:`FFGenWarning`: the inverse cancels it, which is legitimate but worth knowing.

    Parameters
    ----------
    plant : Plant
        G(s) = N(s)/D(s).
    zpetc : bool
        Apply ZPETC to right-half-plane zeros instead of refusing them.
    lowpass_order : int, optional
        Order of a Butterworth low-pass that multiplies the inverse (Eq. 11).
    lowpass_cutoff_hz : float, optional
        Its cut-off in Hz.
    """
    num = ascending_rationals(plant.den)  # G_FF numerator: the plant's D
    den = ascending_rationals(plant.num)  # G_FF denominator: the plant's N
    if den[0] == 0:
        raise DesignError("the plant has a zero at s = 0; its inverse would be an integrator")
    unstable = [p for p in plant.poles() if p.real >= 0]
    if unstable:
        warnings.warn(
            "the plant has unstable poles at s = "
            + ", ".join(map(_fmt_root, unstable))
            + "; the inverse cancels them",
            FFGenWarning,
            stacklevel=3,
        )
    zeros = polynomial_roots(den)
    bad = _rhp(zeros)
    kind, info = "inverse", []
    if bad and not zpetc:
        raise DesignError(
            "the plant has right-half-plane zeros at s = "
            + ", ".join(_fmt_root(complex(z)) for z in bad)
            + " rad/s, so its inverse is unstable; use ZPETC (--zpetc) or a model "
            "without them"
        )
    if bad:
        num, den, zinfo = _zpetc(num, den, zeros)
        kind, info = "zpetc", zinfo
    if lowpass_order is not None or lowpass_cutoff_hz is not None:
        num, den, linfo = _lowpass(num, den, lowpass_order, lowpass_cutoff_hz)
        kind, info = ("lowpass" if kind == "inverse" else kind + "+lowpass"), info + linfo
    return Target(tuple(num), tuple(den), kind, tuple(info))


def _zpetc(num, den, zeros):
    """Eq. 20: G_FF = d(s) n_u*(s) / (n_a(s) [n_u(0)]^2), with n_u*(s) = n_u(-s).

    On the j-omega axis n_u(-jw) is the complex conjugate of n_u(jw), so the phase equals that
    of 1/n_u (the unstable inverse) and the DC gain is 1/n_u(0), as Eqs. 19-20 require.
    """
    unstable = _rhp(zeros)
    stable = [z for z in zeros if z.real < 0]
    n_u = _poly_from_roots(unstable, 1)
    n_a = _poly_from_roots(stable, den[-1])
    n_u_mirror = tuple(c * (-1) ** k for k, c in enumerate(n_u))
    new_num = pmul(num, n_u_mirror)
    new_den = tuple(c * n_u[0] ** 2 for c in n_a)
    info = [
        ("zpetc_unstable_zeros", [_fmt_root(complex(z)) for z in unstable]),
        ("zpetc_nu0", float(n_u[0])),
    ]
    return new_num, new_den, info


def butterworth_asc(order: int, cutoff_hz) -> tuple:
    """Ascending coefficients of the Butterworth polynomial with C(0) = 1, exact SymPy.

    c_k = prod_{mu=1..k} cos((mu-1) g) / sin(mu g), g = pi/(2 order), times wc^-k.

    Parameters
    ----------
    order : int
        The filter order.
    cutoff_hz : float or Fraction
        The cut-off frequency in Hz.
    """
    g = sp.pi / (2 * order)
    wc = 2 * sp.pi * sp.nsimplify(cutoff_hz, rational=True)
    coeffs, c = [], sp.Integer(1)
    for k in range(order + 1):
        if k:
            c = c * sp.cos((k - 1) * g) / sp.sin(k * g)
        coeffs.append(sp.nsimplify(c) / wc**k)
    return tuple(coeffs)


def _butterworth_at_root_digits(order: int, cutoff_hz) -> tuple:
    """:func:`butterworth_asc` to ROOT_DIGITS significant digits, as exact Rationals.

    The coefficients are irrational (cosines and sines of multiples of pi/(2 order)); like the
    ZPETC factors they enter the design as decimals of ROOT_DIGITS digits, which keeps the
    design rational: exact polynomial arithmetic instead of nested radicals, and every tap
    still rounded once from a value good to far more digits than a double holds.
    """
    fc = sp.nsimplify(cutoff_hz, rational=True)
    with mpmath.workdps(ROOT_DIGITS + 10):
        g = mpmath.pi / (2 * order)
        wc = 2 * mpmath.pi * mpmath.mpf(int(fc.p)) / int(fc.q)
        coeffs, c = [], mpmath.mpf(1)
        for k in range(order + 1):
            if k:
                c = c * mpmath.cos((k - 1) * g) / mpmath.sin(k * g)
            value = c / wc**k
            coeffs.append(to_rational(Fraction(mpmath.nstr(value, ROOT_DIGITS))))
    return tuple(coeffs)


def _lowpass(num, den, order, cutoff_hz):
    if order is None or cutoff_hz is None:
        raise DesignError("the low-pass inverse needs both a filter order and a cut-off")
    order = integer_in(order, "low-pass filter order", 1, MAX_LOWPASS_ORDER, DesignError)
    positive_number(cutoff_hz, "low-pass cut-off", DesignError)
    filt = _butterworth_at_root_digits(order, cutoff_hz)
    return (
        num,
        pmul(den, filt),
        [
            ("lowpass_order", order),
            ("lowpass_cutoff_hz", cutoff_hz),
            ("lowpass_type", "butterworth"),
        ],
    )


def split_improper(num, den) -> Split:
    """Eq. 12 for ascending ``num`` (degree n) and ``den`` (degree m < n).

    Parameters
    ----------
    num : sequence
        The numerator, ascending powers of s (degree n).
    den : sequence
        The denominator, ascending powers of s (degree m < n).
    """
    n, m = len(num) - 1, len(den) - 1
    if n <= m:
        raise DesignError("split_improper needs an improper inverse (n > m)")
    return Split(
        tuple(num[: m + 1]), tuple(den), tuple((j, num[m + j]) for j in range(1, n - m + 1))
    )
