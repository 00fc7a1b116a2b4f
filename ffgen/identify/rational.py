"""A rational continuous model G(s) = B(s)/A(s) with stable poles fitted to a measured response.

:func:`fit_rational` fits ``n_poles`` poles and ``n_zeros`` zeros over a band, minimizing the
coherence-weighted relative error ``sum_k w_k |G(j w_k) - H_k|^2 / |H_k|^2``:

1. The start comes from Levy's linearized least squares followed by Sanathanan-Koerner
   iterations (each re-weighted by ``1/|A_prev|``), the core shared with the IIR fits
   (:mod:`ffgen.fit.sanathanan_koerner`); unstable start poles are reflected into the left
   half-plane.
2. CasADi (Opti + Ipopt, :mod:`ffgen.fit.solver`) then solves the nonlinear least-squares
   problem with the denominator written as a product of factors ``s^2 + e^alpha s + e^beta``
   (and ``s + e^gamma`` for an odd order). Every such factor is Hurwitz and every Hurwitz
   polynomial is such a product, so the poles stay stable without constraints.

An optional DC gain is imposed exactly (``B(0) = g A(0)``). The frequency axis is scaled by the
band's upper edge for conditioning.

Weights: ``w_k = coherence_k`` (``weighting="coherence"``, default) or 1 (``"none"``).
Fit error: ``100 * sqrt(sum_k w_k |G_k - H_k|^2/|H_k|^2 / sum_k w_k)`` percent over the band's
frequency points, i.e. the weighted RMS relative error of the final (rounded) model; the
largest relative error is reported too.

Examples
--------
>>> import numpy as np
>>> from ffgen.derive.plant import Plant
>>> g = Plant.builtin("avgA")
>>> f = np.linspace(0.5, 40, 80)
>>> fit = fit_rational(f, g.freqresp(f), n_poles=3, band=(0, 40))
>>> [round(c / float(g.den[i]), 6) for i, c in enumerate(fit.den)]
[1.0, 1.0, 1.0, 1.0]
>>> fit.error_percent < 1e-6
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ffgen.checks import frequency_band, integer_in
from ffgen.errors import IdentificationError
from ffgen.fit.sanathanan_koerner import SK_ITERATIONS, DCConstraint, numerator_for, sk_denominator
from ffgen.fit.solver import ipopt_options, run_ipopt
from ffgen.lti import continuous_response

__all__ = ["RationalFit", "fit_rational", "WEIGHTINGS", "MAX_POLES", "SIGNIFICANT_DIGITS"]

WEIGHTINGS = ("coherence", "none")
MAX_POLES = 20
SIGNIFICANT_DIGITS = 10  # identified coefficients are rounded to this many digits
_LOG_BOUND = 30.0  # |log| bound of the normalized factor coefficients (keeps exp() finite)
_REFINE_MAX_ITER = 300
_REFINE_TOL = 1e-10


@dataclass(frozen=True)
class RationalFit:
    """Outcome of :func:`fit_rational`.

    Attributes
    ----------
    num, den : tuple of float
        Descending powers of s (rad/s), ``den[0] == 1``, rounded to ``SIGNIFICANT_DIGITS``.
    band : (float, float)
        Fitted band in Hz.
    n_points : int
        Frequency points in the band.
    error_percent, max_error_percent : float
        Weighted RMS and largest relative error over the band (percent).
    start_error_percent : float
        The same RMS error of the Levy/SK start.
    sk_iterations : int
        SK iterations run.
    solver_status : str
        Ipopt's return status (or why the start was kept).
    reflected_poles : int
        Unstable start poles reflected into the left half-plane.
    """

    num: tuple
    den: tuple
    band: tuple
    n_points: int
    error_percent: float
    max_error_percent: float
    start_error_percent: float
    sk_iterations: int
    solver_status: str
    reflected_poles: int = 0

    def freqresp(self, f_hz):
        """The fitted model at frequencies in Hz (numpy array)."""
        return continuous_response(self.num, self.den, f_hz)


def _check_orders(n_poles, n_zeros):
    n = integer_in(n_poles, "number of poles", 1, MAX_POLES, IdentificationError)
    m = integer_in(
        n_zeros, "number of zeros (at most the number of poles)", 0, n, IdentificationError
    )
    return n, m


def _weights(coherence, n, weighting):
    if weighting not in WEIGHTINGS:
        raise IdentificationError(
            f"weighting must be one of {', '.join(WEIGHTINGS)}, got {weighting!r}"
        )
    if weighting == "none" or coherence is None:
        return np.ones(n)
    w = np.clip(np.asarray(coherence, dtype=float), 0.0, 1.0)
    if w.shape != (n,):
        raise IdentificationError("coherence must have one value per frequency")
    if not np.any(w > 0):
        raise IdentificationError("coherence is zero over the whole band; nothing to fit")
    return w


def _rel_error(G, H, w):
    e2 = np.abs(G - H) ** 2 / np.abs(H) ** 2
    return 100 * math.sqrt(float(np.sum(w * e2) / np.sum(w))), 100 * float(np.sqrt(e2.max()))


def _powers(sn, k):
    """Columns sn**0 .. sn**k."""
    return np.vander(sn, k + 1, increasing=True)


def _linear_problem(sn, H, rw, n, m, dc_gain):
    """Rows of the error r (B - H A) for the shared core (ascending powers of sn), and the
    DC constraint b_0 = g a_0."""
    powers = _powers(sn, max(n, m))
    den_basis = powers[:, : n + 1]
    dc = None
    if dc_gain is not None:  # s = 0: B(0) = b_0, A(0) = a_0
        dc = DCConstraint(np.eye(m + 1)[0], np.eye(n + 1)[0], dc_gain)
    return rw[:, None] * powers[:, : m + 1], (rw * H)[:, None] * den_basis, den_basis, dc


def _levy_sk(sn, H, rw, n, m, dc_gain, iterations):
    """Levy start then SK iterations; A monic (a_n = 1) in the normalized variable.

    Returns (a ascending, iterations run).
    """
    num_cols, den_cols, den_basis, dc = _linear_problem(sn, H, rw, n, m, dc_gain)
    _, a, passes = sk_denominator(
        num_cols, den_cols, den_basis, fixed=n, dc=dc, iterations=iterations
    )
    return a, passes


def _numerator_for(sn, H, rw, a, m, dc_gain):
    """Best numerator (ascending, normalized) for a fixed denominator ``a`` (ascending)."""
    num_cols, den_cols, den_basis, dc = _linear_problem(sn, H, rw, len(a) - 1, m, dc_gain)
    b = numerator_for(num_cols, den_cols, den_basis, a, dc)
    if dc_gain is not None:
        b[0] = dc_gain * a[0]  # exact, not to the rounding of the null-space solve
    return b


def _stable_factors(a):
    """Reflect unstable roots of ``a`` (ascending) and group them into Hurwitz factors.

    Returns (list of (c1, c0) for s^2 + c1 s + c0, c for s + c or None, reflected count).
    """
    roots = np.roots(a[::-1])
    scale = max(1e-6, float(np.max(np.abs(roots)))) if roots.size else 1.0
    reflected = int(np.sum(roots.real >= 0))
    floor = 1e-6 * scale
    roots = np.where(
        roots.real >= -floor, -np.maximum(np.abs(roots.real), floor) + 1j * roots.imag, roots
    )
    tol = 1e-9 * scale
    upper = sorted((r for r in roots if r.imag > tol), key=lambda r: abs(r))
    real = sorted(float(r.real) for r in roots if abs(r.imag) <= tol)
    n_lower = sum(1 for r in roots if r.imag < -tol)
    if n_lower != len(upper):  # should not happen for a real polynomial; pair by magnitude
        real = sorted(float(-abs(r)) for r in roots)
        upper = []
    quads = [(-2 * r.real, abs(r) ** 2) for r in upper]
    while len(real) >= 2:
        r1, r2 = real.pop(0), real.pop(0)
        quads.append((-(r1 + r2), r1 * r2))
    lin = -real[0] if real else None
    return quads, lin, reflected


def _refine(wn, H, w, quads, lin, b0, m, dc_gain):
    """Nonlinear least squares in CasADi; returns (quads, lin, b, status)."""
    import casadi as ca  # casadi costs 0.15 s to import: only the refinement needs it

    opti = ca.Opti()
    nq = len(quads)
    first_b = 1 if dc_gain is not None else 0
    alpha = opti.variable(nq) if nq else None
    beta = opti.variable(nq) if nq else None
    gamma = opti.variable() if lin is not None else None
    bvar = opti.variable(m + 1 - first_b) if m + 1 - first_b else None
    W = ca.DM(wn)
    Dr, Di = ca.DM.ones(wn.size), ca.DM.zeros(wn.size)
    d0 = 1
    for i in range(nq):
        qr, qi = ca.exp(beta[i]) - W**2, ca.exp(alpha[i]) * W
        Dr, Di = Dr * qr - Di * qi, Dr * qi + Di * qr
        d0 = d0 * ca.exp(beta[i])
    if lin is not None:
        lr, li = ca.exp(gamma), W
        Dr, Di = Dr * lr - Di * li, Dr * li + Di * lr
        d0 = d0 * ca.exp(gamma)
    # N(j w) = sum_j b_j (j w)^j: real and imaginary parts of j^j are cos, sin(j pi/2)
    Nr, Ni = 0, 0
    for j in range(m + 1):
        bj = dc_gain * d0 if (j == 0 and dc_gain is not None) else bvar[j - first_b]
        cr, ci = round(math.cos(j * math.pi / 2)), round(math.sin(j * math.pi / 2))
        Nr = Nr + bj * cr * ca.DM(wn**j)
        Ni = Ni + bj * ci * ca.DM(wn**j)
    den2 = Dr**2 + Di**2
    Gr = (Nr * Dr + Ni * Di) / den2
    Gi = (Ni * Dr - Nr * Di) / den2
    weight = ca.DM(w / np.abs(H) ** 2 / np.sum(w))
    J = ca.sum1(weight * ((Gr - ca.DM(H.real)) ** 2 + (Gi - ca.DM(H.imag)) ** 2))

    start = []
    if nq:
        start += [(alpha, np.log([q[0] for q in quads])), (beta, np.log([q[1] for q in quads]))]
    if lin is not None:
        start.append((gamma, math.log(lin)))
    for var, val in start:
        opti.set_initial(var, np.clip(val, -_LOG_BOUND + 1, _LOG_BOUND - 1))
        opti.subject_to(opti.bounded(-_LOG_BOUND, var, _LOG_BOUND))
    if bvar is not None:
        opti.set_initial(bvar, b0[first_b:])
    J0 = float(opti.value(J, opti.initial()))
    opti.minimize(J / max(J0, 1e-300))  # scaled so Ipopt's tolerances are relative
    value, stats = run_ipopt(opti, ipopt_options(_REFINE_MAX_ITER, _REFINE_TOL))
    status = stats.get("return_status", "failed")
    q_out = [(math.exp(float(value(alpha[i]))), math.exp(float(value(beta[i])))) for i in range(nq)]
    lin_out = math.exp(float(value(gamma))) if lin is not None else None
    b_free = (
        np.atleast_1d(np.asarray(value(bvar), dtype=float)).ravel()
        if bvar is not None
        else np.zeros(0)
    )
    return q_out, lin_out, b_free, str(status)


def _denominator(quads, lin):
    """Ascending coefficients of prod(s^2 + c1 s + c0) * (s + c)."""
    poly = np.array([1.0])  # descending while multiplying
    for c1, c0 in quads:
        poly = np.polymul(poly, [1.0, c1, c0])
    if lin is not None:
        poly = np.polymul(poly, [1.0, lin])
    return poly[::-1]


def _round_sig(x, digits=SIGNIFICANT_DIGITS):
    return float(f"{x:.{digits - 1}e}") if x != 0 and math.isfinite(x) else float(x)


def fit_rational(
    f,
    H,
    n_poles: int,
    n_zeros: int = 0,
    band=(0.0, 40.0),
    coherence=None,
    weighting: str = "coherence",
    dc_gain: float | None = None,
    refine: bool = True,
    sk_iterations: int = SK_ITERATIONS,
) -> RationalFit:
    """Fit ``G(s) = B(s)/A(s)`` (``n_zeros``, ``n_poles``; stable poles) to ``H`` over ``band``.

    Parameters
    ----------
    f : array_like
        Frequencies in Hz (points with f = 0 or outside the band are ignored).
    H : array_like
        Complex frequency response at ``f``.
    n_poles, n_zeros : int
        Model orders, ``1 <= n_poles <= MAX_POLES``, ``0 <= n_zeros <= n_poles``.
    band : (float, float)
        Band in Hz; the upper edge must not pass the largest frequency of ``f`` (Nyquist).
    coherence : array_like, optional
        Coherence at ``f``, the weights with ``weighting="coherence"``.
    weighting : {"coherence", "none"}
    dc_gain : float, optional
        Impose ``G(0) = dc_gain`` exactly.
    refine : bool
        Run the CasADi refinement (default); False keeps the Levy/SK start (poles reflected).
    sk_iterations : int
        Largest number of SK iterations after Levy's step.

    Returns
    -------
    RationalFit
    """
    n, m = _check_orders(n_poles, n_zeros)
    f = np.asarray(f, dtype=float)
    H = np.asarray(H, dtype=complex)
    if f.ndim != 1 or H.shape != f.shape or f.size == 0:
        raise IdentificationError("f and H must be 1-D arrays of the same length")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(H))):
        raise IdentificationError("frequency response has non-finite values")
    lo, hi = frequency_band(
        band, float(np.max(f)), IdentificationError, "the highest frequency of the data"
    )
    if dc_gain is not None:
        dc_gain = float(dc_gain)
        if not math.isfinite(dc_gain) or dc_gain == 0:
            raise IdentificationError(f"DC gain must be a nonzero finite number, got {dc_gain}")
    w_all = _weights(coherence, f.size, weighting)
    mask = (f > 0) & (f >= lo) & (f <= hi) & (np.abs(H) > 0) & (w_all > 0)
    n_params = n + m + 1 - (dc_gain is not None)
    n_points = int(np.sum(mask))
    if n_params > n_points:
        raise IdentificationError(
            f"{n_params} model parameters but only {n_points} frequency points in the band "
            f"{lo:g}-{hi:g} Hz; widen the band, lengthen the segment or lower the orders"
        )
    fk, Hk, wk = f[mask], H[mask], w_all[mask]
    omega0 = 2 * np.pi * hi
    wn = 2 * np.pi * fk / omega0
    sn = 1j * wn
    rw = np.sqrt(wk) / np.abs(Hk)

    a, its = _levy_sk(sn, Hk, rw, n, m, dc_gain, int(sk_iterations))
    quads, lin, reflected = _stable_factors(a)
    a_start = _denominator(quads, lin)
    b_start = _numerator_for(sn, Hk, rw, a_start, m, dc_gain)
    G_start = np.polyval(b_start[::-1], sn) / np.polyval(a_start[::-1], sn)
    start_err, _ = _rel_error(G_start, Hk, wk)
    status = "not refined"
    a_fin, b_fin = a_start, b_start
    if refine:
        q2, lin2, b_free, status = _refine(wn, Hk, wk, quads, lin, b_start, m, dc_gain)
        a_ref = _denominator(q2, lin2)
        b_ref = np.concatenate([[dc_gain * a_ref[0]], b_free]) if dc_gain is not None else b_free
        G_ref = np.polyval(b_ref[::-1], sn) / np.polyval(a_ref[::-1], sn)
        if np.all(np.isfinite(G_ref)) and _rel_error(G_ref, Hk, wk)[0] <= start_err:
            a_fin, b_fin = a_ref, b_ref
        else:
            status = f"{status}; start kept (refinement did not improve it)"
    # back to s in rad/s: s' = s/omega0, then make the denominator monic
    den = [_round_sig(a_fin[k] * omega0 ** (n - k)) for k in range(n, -1, -1)]
    num = [_round_sig(b_fin[k] * omega0 ** (n - k)) for k in range(m, -1, -1)]
    if num[0] == 0:
        raise IdentificationError(
            "fitted numerator has a zero leading coefficient; lower the number of zeros"
        )
    G = continuous_response(num, den, fk)
    err, err_max = _rel_error(G, Hk, wk)
    return RationalFit(
        tuple(num), tuple(den), (lo, hi), n_points, err, err_max, start_err, its, status, reflected
    )
