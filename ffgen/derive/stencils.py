"""Finite-difference stencils for the derivatives of the desired displacement.

A stencil of derivative k estimates x_i^(k) as ``sum_j w_j x_{i+o_j} / dt^k`` with offsets
``o_j <= 0`` (causal: only the current and past samples are known in RTHS).

* BDM (Section 4.2): backward differences of any derivative order k >= 1 and accuracy order
  p >= 1 on the k + p points x_i ... x_{i-k-p+1}; the weights solve the Taylor system of
  Eq. 33 exactly. They are computed in exact Fractions from the operator identity
  dt D = -ln(1 - nabla) = nabla + nabla^2/2 + nabla^3/3 + ...: (dt D)^k is that series to the
  k-th power, truncated after nabla^(k+p-1), and nabla^j = (1 - z^-1)^j gives the weights on
  x_{i-l}. The truncated series is exact on polynomials of degree k + p - 1, so it is the one
  stencil on those points with that accuracy (the same weights as Fornberg's recursion, SymPy's
  ``finite_diff_weights``, at a small fraction of its cost).
* CDM (Section 4.1): central differences at step i-1 with linear acceleration extrapolation,
  Eqs. 26-30, derived here symbolically; it gives x_i and its first three derivatives from
  x_i..x_{i-3}, and nothing higher.

Examples
--------
>>> bdm_stencil(1, 2).weights
(3/2, -2, 1/2)
>>> cdm_stencil(3).weights
(1, -3, 3, -1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import cache

import sympy as sp

from ffgen.checks import integer_in
from ffgen.errors import StencilError

__all__ = ["Stencil", "bdm_stencil", "cdm_stencil", "stencil", "CDM_MAX_DERIVATIVE"]

CDM_MAX_DERIVATIVE = 3
MAX_ORDER = 40  # derivative or accuracy order; beyond this the taps are meaningless in double


@dataclass(frozen=True)
class Stencil:
    """Weights w_j on x_{i+offsets[j]}, to be divided by dt**derivative."""

    method: str
    derivative: int
    accuracy: int | None
    offsets: tuple
    weights: tuple

    def as_dict(self) -> dict:
        return {
            "method": self.method,
            "derivative": self.derivative,
            "accuracy": self.accuracy,
            "offsets": list(self.offsets),
            "weights": [str(w) for w in self.weights],
        }

    def padded(self, length: int) -> tuple:
        """Weights on x_i, x_{i-1}, ..., x_{i-length+1} (zeros beyond the stencil)."""
        out = [sp.Integer(0)] * length
        for o, w in zip(self.offsets, self.weights):
            out[-o] = w
        return tuple(out)


@cache
def _log_series_power(k: int, length: int) -> tuple:
    """Coefficients of nabla^0..nabla^(length-1) in (-ln(1 - nabla) / nabla)^k, exact.

    f = sum_j nabla^j / (j + 1) has f_0 = 1, and g = f^k follows from J. C. P. Miller's
    recurrence g_n = (1/n) sum_{j=1..n} ((k + 1) j - n) f_j g_{n-j}.
    """
    f = [Fraction(1, j + 1) for j in range(length)]
    g = [Fraction(1)]
    for n in range(1, length):
        g.append(sum(((k + 1) * j - n) * f[j] * g[n - j] for j in range(1, n + 1)) / n)
    return tuple(g)


@cache
def _binomials(n: int) -> tuple:
    """Rows 0..n-1 of Pascal's triangle."""
    rows = [(1,)]
    for _ in range(1, n):
        prev = rows[-1]
        rows.append((1,) + tuple(prev[i] + prev[i + 1] for i in range(len(prev) - 1)) + (1,))
    return tuple(rows)


def _bdm_weights(derivative: int, accuracy: int) -> tuple:
    """Exact BDM weights (Fractions) on x_i, x_{i-1}, ..., x_{i-k-p+1}, times dt^-k.

    (dt D)^k = nabla^k g(nabla) with g = (-ln(1 - nabla)/nabla)^k, truncated after
    nabla^(k+p-1); nabla^j x_i = sum_l (-1)^l C(j, l) x_{i-l}. Sums run in integers over the
    common denominator of g.
    """
    k, n = derivative, derivative + accuracy
    g = _log_series_power(k, accuracy)  # nabla^j has the coefficient g_{j-k}
    den = math.lcm(*(c.denominator for c in g))
    num = [c.numerator * (den // c.denominator) for c in g]
    rows = _binomials(n)
    return tuple(
        Fraction((-1) ** lag * sum(num[j - k] * rows[j][lag] for j in range(max(lag, k), n)), den)
        for lag in range(n)
    )


def bdm_stencil(derivative: int, accuracy: int) -> Stencil:
    """Backward-difference stencil of ``derivative`` with error O(dt^accuracy).

    Parameters
    ----------
    derivative : int
        The derivative order k, 1..MAX_ORDER.
    accuracy : int
        The accuracy order p, 1..MAX_ORDER.
    """
    k = integer_in(derivative, "derivative order", 1, MAX_ORDER, StencilError)
    p = integer_in(accuracy, "accuracy order", 1, MAX_ORDER, StencilError)
    weights = tuple(sp.Rational(w.numerator, w.denominator) for w in _bdm_weights(k, p))
    return Stencil("bdm", k, p, tuple(range(0, -(k + p), -1)), weights)


@cache
def _cdm_table():
    """Eqs. 26-30 as exact linear combinations of x_i..x_{i-3} (times dt^-k)."""
    dt = sp.Symbol("dt", positive=True)
    x = sp.symbols("x0:4")  # x[j] = x_{i-j}

    def accel(j):  # Eq. 27 centred at step i-j
        return (x[j - 1] - 2 * x[j] + x[j + 1]) / dt**2

    velocity_prev = (x[0] - x[2]) / (2 * dt)  # Eq. 26 at i-1
    accel_i = 2 * accel(1) - accel(2)  # Eq. 28
    velocity_i = velocity_prev + dt / 2 * (accel(1) + accel_i)  # Eq. 29
    jerk_i = (accel(1) - accel(2)) / dt  # Eq. 30
    table = {}
    for k, expr in enumerate((x[0], velocity_i, accel_i, jerk_i)):
        scaled = sp.expand(expr * dt**k)
        table[k] = tuple(sp.Rational(scaled.coeff(x[j])) for j in range(4))
    return table


def cdm_stencil(derivative: int) -> Stencil:
    """CDM with linear acceleration extrapolation: derivative 0..3 from x_i..x_{i-3}.

    Parameters
    ----------
    derivative : int
        The derivative order, 0..3.
    """
    derivative = integer_in(derivative, "derivative order", 0, None, StencilError)
    if derivative > CDM_MAX_DERIVATIVE:
        raise StencilError(
            f"CDM with linear acceleration extrapolation has no derivative of "
            f"order {derivative} (it gives up to the third); use BDM"
        )
    weights = _cdm_table()[derivative]
    last = max(j for j, w in enumerate(weights) if w != 0)
    return Stencil("cdm", derivative, None, tuple(range(0, -last - 1, -1)), weights[: last + 1])


def stencil(method: str, derivative: int, accuracy: int | None = None) -> Stencil:
    """Dispatch on ``method`` ("bdm" or "cdm").

    Parameters
    ----------
    method : {"bdm", "cdm"}
        Backward differences or CDM.
    derivative : int
        The derivative order.
    accuracy : int, optional
        The BDM accuracy order (not used by CDM).
    """
    if method == "bdm":
        return bdm_stencil(derivative, accuracy if accuracy is not None else 2)
    if method == "cdm":
        return cdm_stencil(derivative)
    raise StencilError(f"unknown stencil method {method!r} (bdm or cdm)")
