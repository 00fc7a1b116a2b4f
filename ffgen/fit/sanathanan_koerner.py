"""Sanathanan-Koerner (Steiglitz-McBride) iterations: the linearized rational least squares
from which both the IIR fits and the identification of a rational plant start.

A rational B/A is fitted over rows k (frequencies, stacked over plants) through the linear
error

    e_k = (N_k . b - D_k . a) / |A_prev(k)|,

where the rows ``N_k`` of ``num_cols`` and ``D_k`` of ``den_cols`` already carry the data and
the weights, and ``A_prev(k) = den_basis[k] . a_prev`` is the previous iterate's denominator.
The first pass (``A_prev = 1``) is Levy's linearized least squares; at a fixed point
``e_k = (N_k . b - D_k . a) / |A(k)|``, the weighted error of B/A itself. The callers:

* :mod:`ffgen.fit.iir` fits a controller B/A(z^-1) to a plant-side response H with the error
  W (H B - A): ``N = W H z^-i``, ``D = W z^-i``, ``a_0 = 1``;
* :mod:`ffgen.identify.rational` fits a plant B/A(s) to a measured response H with the error
  r (B - H A): ``N = r s^j``, ``D = r H s^i``, ``a_n = 1``.

One coefficient of ``a`` (``fixed``) is 1. An optional :class:`DCConstraint`
``B(DC) = gain * A(DC)`` holds exactly in every least-squares solve (null-space method).

Examples
--------
A second-order discrete system is recovered from its exact response:

>>> import numpy as np
>>> z = np.exp(-1j * np.linspace(0.0, 3.0, 40))            # z^-1 on the unit circle
>>> powers = z[:, None] ** np.arange(3)
>>> b_true, a_true = np.array([0.5, 0.2, 0.0]), np.array([1.0, -0.9, 0.2])
>>> h = (powers @ b_true) / (powers @ a_true)
>>> b, a, _ = sk_denominator(powers, h[:, None] * powers, powers, fixed=0)
>>> np.allclose(a, a_true) and np.allclose(b, b_true)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["DCConstraint", "constrained_lstsq", "sk_denominator", "numerator_for", "SK_ITERATIONS"]

SK_ITERATIONS = 30  # re-weighted passes after Levy's; SK converges in a few when it does
_CONVERGED = 1e-10  # largest change of a, relative to its largest coefficient


@dataclass(frozen=True)
class DCConstraint:
    """``num_row . b == gain * (den_row . a)``: the numerator and denominator bases evaluated
    at DC (all ones for powers of z^-1 at z = 1; the unit vector of the constant term for
    powers of s at s = 0)."""

    num_row: object
    den_row: object
    gain: float


def constrained_lstsq(m, rhs, row=None, value: float = 0.0):
    """Least-squares ``u`` of ``m u = rhs`` subject to ``row . u == value`` (``row`` None: free).

    The columns of ``m`` are scaled to unit norm first: the powers of s or z^-1 of a
    rational fit differ by orders of magnitude.

    Parameters
    ----------
    m : ndarray
        The matrix (rows: equations).
    rhs : ndarray
        The right-hand side.
    row : ndarray, optional
        The constraint's coefficients; None: unconstrained.
    value : float
        The constraint's value.
    """
    m = np.asarray(m, dtype=float)
    norms = np.linalg.norm(m, axis=0)
    norms[norms == 0] = 1.0
    ms = m / norms
    if row is None:
        return np.linalg.lstsq(ms, rhs, rcond=None)[0] / norms
    rs = np.asarray(row, dtype=float) / norms
    n = rs.size
    u0 = rs * (value / float(rs @ rs))  # the point of the constraint nearest 0
    if n == 1:
        return u0 / norms
    q, _ = np.linalg.qr(np.column_stack([rs, np.eye(n)]))
    basis = q[:, 1:n]  # orthonormal basis of {u : rs . u = 0}
    y = np.linalg.lstsq(ms @ basis, rhs - ms @ u0, rcond=None)[0]
    return (u0 + basis @ y) / norms


def _solve_pass(num_cols, den_cols, scale, fixed, dc):
    """One weighted linear solve: (b, a) with a[fixed] = 1."""
    nb, na = num_cols.shape[1], den_cols.shape[1]
    free = [i for i in range(na) if i != fixed]
    mc = np.column_stack([num_cols, -den_cols[:, free]]) * scale[:, None]
    rc = den_cols[:, fixed] * scale
    row, value = None, 0.0
    if dc is not None:
        den_row = np.asarray(dc.den_row, dtype=float)
        row = np.r_[np.asarray(dc.num_row, dtype=float), -dc.gain * den_row[free]]
        value = dc.gain * float(den_row[fixed])
    u = constrained_lstsq(
        np.vstack([mc.real, mc.imag]), np.concatenate([rc.real, rc.imag]), row, value
    )
    a = np.empty(na)
    a[fixed] = 1.0
    a[free] = u[nb:]
    return u[:nb], a


def _inverse_magnitude(values):
    mag = np.abs(values)
    return 1.0 / np.maximum(mag, max(1e-12 * float(np.max(mag)), np.finfo(float).tiny))


def sk_denominator(
    num_cols,
    den_cols,
    den_basis,
    fixed: int,
    dc: DCConstraint | None = None,
    iterations: int = SK_ITERATIONS,
):
    """Levy's solve, then up to ``iterations`` Sanathanan-Koerner re-weighted solves.

    Parameters
    ----------
    num_cols, den_cols : numpy.ndarray, complex, shapes (R, nb) and (R, na)
        Rows of the weighted linear error ``num_cols @ b - den_cols @ a``.
    den_basis : numpy.ndarray, complex, shape (R, na)
        The denominator's basis on the rows: ``A = den_basis @ a``.
    fixed : int
        Index of the coefficient of ``a`` that is 1.
    dc : DCConstraint, optional
        Exact DC gain of B/A.
    iterations : int
        Largest number of re-weighted solves after Levy's.

    Returns
    -------
    (b, a, passes)
        Coefficients in the bases' order and the re-weighted solves run. A solve that gives
        non-finite values ends the iterations with the previous iterate.
    """
    num_cols, den_cols = np.asarray(num_cols), np.asarray(den_cols)
    a = np.zeros(den_cols.shape[1])
    a[fixed] = 1.0
    b = np.zeros(num_cols.shape[1])
    scale = np.ones(den_cols.shape[0])
    passes = 0
    for it in range(int(iterations) + 1):
        b_new, a_new = _solve_pass(num_cols, den_cols, scale, fixed, dc)
        if not (np.all(np.isfinite(a_new)) and np.all(np.isfinite(b_new))):
            break
        done = it > 0 and (
            float(np.max(np.abs(a_new - a))) <= _CONVERGED * max(1.0, float(np.max(np.abs(a_new))))
        )
        b, a, passes = b_new, a_new, it
        if done:
            break
        scale = _inverse_magnitude(den_basis @ a)
    return b, a, passes


def numerator_for(num_cols, den_cols, den_basis, a, dc: DCConstraint | None = None):
    """The least-squares ``b`` of the true weighted error ``(num_cols @ b - den_cols @ a) / A``
    for a fixed denominator ``a`` (``A = den_basis @ a``), with the DC constraint if given.

    Parameters
    ----------
    num_cols : ndarray
        Weighted numerator basis (columns: powers).
    den_cols : ndarray
        Weighted denominator basis times the target.
    den_basis : ndarray
        Denominator basis, for A = den_basis @ a.
    a : ndarray
        The fixed denominator.
    dc : DCConstraint, optional
        The DC constraint on b.
    """
    a = np.asarray(a, dtype=float)
    scale = 1.0 / (np.asarray(den_basis) @ a)
    mc = np.asarray(num_cols) * scale[:, None]
    rc = (np.asarray(den_cols) @ a) * scale
    row, value = None, 0.0
    if dc is not None:
        row = np.asarray(dc.num_row, dtype=float)
        value = dc.gain * math.fsum(np.asarray(dc.den_row, dtype=float) * a)
    return constrained_lstsq(
        np.vstack([mc.real, mc.imag]), np.concatenate([rc.real, rc.imag]), row, value
    )
