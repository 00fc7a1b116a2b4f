"""Finite-difference stencils for the derivatives of the desired displacement.

A stencil of derivative k estimates x_i^(k) as ``sum_j w_j x_{i+o_j} / dt^k`` with offsets
``o_j <= 0`` (causal: only the current and past samples are known in RTHS).

* BDM (Section 4.2): backward differences of any derivative order k >= 1 and accuracy order
  p >= 1 on the k + p points x_i ... x_{i-k-p+1}; the weights solve the Taylor system of
  Eq. 33 exactly (SymPy's Fornberg recursion, ``finite_diff_weights``).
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

from dataclasses import dataclass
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
        return {"method": self.method, "derivative": self.derivative, "accuracy": self.accuracy,
                "offsets": list(self.offsets), "weights": [str(w) for w in self.weights]}

    def padded(self, length: int) -> tuple:
        """Weights on x_i, x_{i-1}, ..., x_{i-length+1} (zeros beyond the stencil)."""
        out = [sp.Integer(0)] * length
        for o, w in zip(self.offsets, self.weights):
            out[-o] = w
        return tuple(out)


_TABLE = []  # cache: [Fornberg table]; one table serves every smaller request


def _fornberg(points: int):
    """All backward weights on x_i..x_{i-points+1}: table[k][n-1] uses the first n points."""
    if not _TABLE or len(_TABLE[0][0]) < points:
        grid = [sp.Integer(-j) for j in range(points)]
        _TABLE[:] = [sp.finite_diff_weights(points - 1, grid, 0)]
    return _TABLE[0]


def prepare(max_points: int) -> None:
    """Compute the weights for up to ``max_points`` points in one go (a speed-up only)."""
    _fornberg(max_points)


def bdm_stencil(derivative: int, accuracy: int) -> Stencil:
    """Backward-difference stencil of ``derivative`` with error O(dt^accuracy)."""
    k = integer_in(derivative, "derivative order", 1, MAX_ORDER, StencilError)
    p = integer_in(accuracy, "accuracy order", 1, MAX_ORDER, StencilError)
    n = k + p
    table = _fornberg(max(n, 8))
    weights = tuple(sp.Rational(w) for w in table[k][n - 1][:n])
    return Stencil("bdm", k, p, tuple(range(0, -n, -1)), weights)


@cache
def _cdm_table():
    """Eqs. 26-30 as exact linear combinations of x_i..x_{i-3} (times dt^-k)."""
    dt = sp.Symbol("dt", positive=True)
    x = sp.symbols("x0:4")  # x[j] = x_{i-j}

    def accel(j):  # Eq. 27 centred at step i-j
        return (x[j - 1] - 2 * x[j] + x[j + 1]) / dt**2

    velocity_prev = (x[0] - x[2]) / (2 * dt)            # Eq. 26 at i-1
    accel_i = 2 * accel(1) - accel(2)                    # Eq. 28
    velocity_i = velocity_prev + dt / 2 * (accel(1) + accel_i)   # Eq. 29
    jerk_i = (accel(1) - accel(2)) / dt                  # Eq. 30
    table = {}
    for k, expr in enumerate((x[0], velocity_i, accel_i, jerk_i)):
        scaled = sp.expand(expr * dt**k)
        table[k] = tuple(sp.Rational(scaled.coeff(x[j])) for j in range(4))
    return table


def cdm_stencil(derivative: int) -> Stencil:
    """CDM with linear acceleration extrapolation: derivative 0..3 from x_i..x_{i-3}."""
    derivative = integer_in(derivative, "derivative order", 0, None, StencilError)
    if derivative > CDM_MAX_DERIVATIVE:
        raise StencilError(f"CDM with linear acceleration extrapolation has no derivative of "
                           f"order {derivative} (it gives up to the third); use BDM")
    weights = _cdm_table()[derivative]
    last = max(j for j, w in enumerate(weights) if w != 0)
    return Stencil("cdm", derivative, None, tuple(range(0, -last - 1, -1)), weights[:last + 1])


def stencil(method: str, derivative: int, accuracy: int | None = None) -> Stencil:
    """Dispatch on ``method`` ("bdm" or "cdm")."""
    if method == "bdm":
        return bdm_stencil(derivative, accuracy if accuracy is not None else 2)
    if method == "cdm":
        return cdm_stencil(derivative)
    raise StencilError(f"unknown stencil method {method!r} (bdm or cdm)")
