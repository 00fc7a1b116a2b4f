"""System identification: test records -> H1 frequency response -> rational continuous Plant.

The lab pipeline of Section 5 of the paper, in three steps:

1. :func:`estimate_frf` -- the H1 estimate ``H(f) = P_uy(f) / P_uu(f)`` of the displacement
   transfer function from command ``u`` to measured displacement ``y``, with Welch averaging
   (``scipy.signal.csd``/``welch``: chosen window, segment length, 50 % overlap, segment means
   removed) and the coherence ``|P_uy|^2 / (P_uu P_yy)``. H1 assumes the noise is on the
   measurement only, which holds for a digitally generated command.
2. :func:`fit_rational` -- a model ``G(s) = B(s)/A(s)`` with ``n_poles`` poles and ``n_zeros``
   zeros over a band, minimising the coherence-weighted relative error
   ``sum_k w_k |G(j w_k) - H_k|^2 / |H_k|^2``. The start comes from Levy's linearised least
   squares followed by Sanathanan-Koerner iterations (each re-weighted by ``1/|A_prev|``);
   unstable start poles are reflected into the left half-plane; CasADi (Opti + Ipopt) then
   solves the nonlinear least-squares problem with the denominator written as a product of
   factors ``s^2 + e^alpha s + e^beta`` (and ``s + e^gamma`` for an odd order). Every such
   factor is Hurwitz and every Hurwitz polynomial is such a product, so the poles stay stable
   without constraints. An optional DC gain is imposed exactly (``B(0) = g A(0)``). The
   frequency axis is scaled by the band's upper edge for conditioning.
3. :func:`average_frfs` -- the complex mean of several records' frequency responses (same fs
   and segment), fitted into one general model: how the paper made its avgA model (Eq. 40)
   from the 0.0 A and 2.5 A tests.

:func:`identify` runs steps 1-3 on one or more records and returns
:class:`IdentificationResult` objects whose ``plant`` is an ordinary
:class:`ffgen.derive.plant.Plant` (``ffgen.design`` and the other commands take it).
:func:`plot_identification` draws a Fig. 8 style figure (magnitude, phase, time lag, plus the
coherence), importing matplotlib (Agg) only then.

Warnings (:class:`~ffgen.errors.FFGenWarning`): coherence below ``LOW_COHERENCE`` inside
the band, and a refinement that stopped without converging.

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
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffgen.errors import FFGenWarning, IdentificationError
from ffgen.derive.plant import Plant
from ffgen.files.records import Record, check_segment

__all__ = ["FRFEstimate", "RationalFit", "IdentificationResult", "estimate_frf",
           "default_segment", "average_frfs", "fit_rational", "identify", "identify_frf",
           "plot_identification", "write_atomic", "WEIGHTINGS", "MAX_POLES", "LOW_COHERENCE"]

WEIGHTINGS = ("coherence", "none")
LOW_COHERENCE = 0.5  # coherence below this inside the band draws a warning
MAX_POLES = 20
SIGNIFICANT_DIGITS = 10  # identified coefficients are rounded to this many digits
_SK_ITERATIONS = 30
_LOG_BOUND = 30.0  # |log| bound of the normalised factor coefficients (keeps exp() finite)


# -- step 1: frequency response ------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class FRFEstimate:
    """A measured (or averaged) frequency response with its coherence.

    Attributes
    ----------
    f : numpy.ndarray
        Frequencies in Hz, 0 .. fs/2 (the Welch grid, spacing fs/nperseg).
    H : numpy.ndarray
        Complex response from command to measured displacement.
    coherence : numpy.ndarray
        Magnitude-squared coherence in [0, 1] (for an average: the smallest of its members).
    fs : float
        Sampling rate of the records (Hz).
    nperseg, noverlap : int
        Welch segment length and overlap (samples).
    window : str
        Window name (any ``scipy.signal.get_window`` name).
    n_segments : int
        Welch segments averaged (for an average: the smallest of its members).
    label : str
        Specimen condition or "avg".
    sources : tuple of str
        Records it came from.
    """

    f: object
    H: object
    coherence: object
    fs: float
    nperseg: int
    noverlap: int
    window: str
    n_segments: int
    label: str = "record"
    sources: tuple = ()

    @property
    def magnitude(self):
        """|H| (dimensionless displacement ratio)."""
        return np.abs(self.H)

    @property
    def phase_deg(self):
        """Phase in degrees, unwrapped from low to high frequency."""
        return np.degrees(np.unwrap(np.angle(self.H)))

    @property
    def time_lag(self):
        """Time lag in seconds, ``-phase / (2 pi f)`` (NaN at f = 0)."""
        return _time_lag(self.f, self.H)

    def to_csv(self) -> str:
        """CSV text ``freq_hz,re,im,coherence`` (``repr`` numbers; f = 0 left out), a layout
        that :func:`ffgen.files.frf.read_frf_csv` reads (``ffgen fit --frf``)."""
        rows = ["freq_hz,re,im,coherence"]
        for fk, hk, ck in zip(self.f, self.H, self.coherence):
            if fk > 0:
                rows.append(f"{float(fk)!r},{float(hk.real)!r},{float(hk.imag)!r},{float(ck)!r}")
        return "\n".join(rows) + "\n"


def _time_lag(f, H):
    f = np.asarray(f, dtype=float)
    phase = np.unwrap(np.angle(H))
    with np.errstate(divide="ignore", invalid="ignore"):
        lag = -phase / (2 * np.pi * f)
    return np.where(f > 0, lag, np.nan)


def default_segment(fs: float, n_samples: int) -> int:
    """Default Welch segment: the power of two nearest 2 s of data, halved (down to 64)
    until the record holds at least 8 half-overlapping segments."""
    nperseg = 2 ** max(6, round(math.log2(2.0 * fs)))
    while nperseg > 64 and 1 + (n_samples - nperseg) // (nperseg // 2) < 8:
        nperseg //= 2
    return nperseg


def _check_window(window: str, nperseg: int):
    from scipy import signal
    try:
        return signal.get_window(window, nperseg)
    except (ValueError, TypeError) as exc:
        raise IdentificationError(f"unknown window {window!r} ({exc})") from None


def estimate_frf(record: Record, segment: int | None = None, window: str = "hann",
                 overlap: float = 0.5) -> FRFEstimate:
    """H1 frequency response estimate of ``record`` with Welch averaging and its coherence.

    Parameters
    ----------
    record : Record
    segment : int, optional
        Welch segment length in samples (default :func:`default_segment`); the record must
        hold at least ``MIN_SEGMENTS`` segments.
    window : str
        Window name for ``scipy.signal.get_window`` ("hann", "hamming", "boxcar", ...).
    overlap : float
        Segment overlap as a fraction in [0, 1).

    Returns
    -------
    FRFEstimate
    """
    from scipy import signal
    if not isinstance(record, Record):
        raise IdentificationError("estimate_frf needs a Record (see ffgen.files.records)")
    if not (isinstance(overlap, (int, float)) and 0 <= overlap < 1):
        raise IdentificationError(f"overlap must be a fraction in [0, 1), got {overlap!r}")
    if segment is None:
        segment = default_segment(record.fs, record.n_samples)
    if isinstance(segment, bool) or not isinstance(segment, (int, np.integer)) or segment < 8:
        raise IdentificationError(f"segment length must be an integer >= 8, got {segment!r}")
    nperseg = int(segment)
    noverlap = int(round(overlap * nperseg))
    if noverlap >= nperseg:
        noverlap = nperseg - 1
    n_seg = check_segment(record, nperseg, noverlap)
    win = _check_window(window, nperseg)
    u, y = record.command, record.measured
    opts = dict(fs=record.fs, window=win, nperseg=nperseg, noverlap=noverlap,
                detrend="constant")
    f, p_uu = signal.welch(u, **opts)
    _, p_yy = signal.welch(y, **opts)
    _, p_uy = signal.csd(u, y, **opts)  # conj(U) Y: H1 = P_uy / P_uu is y over u
    tiny = np.finfo(float).tiny
    H = p_uy / np.maximum(p_uu, tiny)
    coherence = np.clip(np.abs(p_uy) ** 2 / np.maximum(p_uu * p_yy, tiny), 0.0, 1.0)
    source = record.source if record.source != "arrays" else f"arrays ({record.label})"
    return FRFEstimate(f, H, coherence, record.fs, nperseg, noverlap, str(window), n_seg,
                       record.label, (source,))


def average_frfs(frfs, label: str = "avg") -> FRFEstimate:
    """Complex mean of several frequency responses on the same grid (same fs and segment).

    The coherence of the average is the smallest coherence of its members at each
    frequency: the average is only as trustworthy as its least certain member.
    """
    frfs = list(frfs)
    if not frfs:
        raise IdentificationError("nothing to average")
    first = frfs[0]
    for other in frfs[1:]:
        if other.fs != first.fs or other.f.shape != first.f.shape \
                or not np.allclose(other.f, first.f):
            raise IdentificationError(
                f"cannot average frequency responses on different grids ({other.label}: fs "
                f"{other.fs:g} Hz, segment {other.nperseg}; {first.label}: fs {first.fs:g} Hz, "
                f"segment {first.nperseg})")
    H = np.mean([r.H for r in frfs], axis=0)
    coherence = np.min([r.coherence for r in frfs], axis=0)
    sources = tuple(s for r in frfs for s in r.sources)
    return FRFEstimate(first.f, H, coherence, first.fs, first.nperseg, first.noverlap,
                             first.window, min(r.n_segments for r in frfs), label, sources)


# -- step 2: rational fit ------------------------------------------------------------------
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
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        return np.polyval(self.num, s) / np.polyval(self.den, s)


def _check_band(band, f_max: float, what: str = "the highest frequency of the data"
                ) -> tuple[float, float]:
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise IdentificationError(f"band must be two numbers (Hz), got {band!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
        raise IdentificationError(f"band must satisfy 0 <= low < high, got {lo:g},{hi:g} Hz")
    if hi > f_max * (1 + 1e-12):
        raise IdentificationError(f"band upper edge {hi:g} Hz is beyond {what}, {f_max:g} Hz")
    return lo, hi


def _check_orders(n_poles, n_zeros):
    for what, v in (("number of poles", n_poles), ("number of zeros", n_zeros)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise IdentificationError(f"{what} must be an integer, got {v!r}")
    if not 1 <= n_poles <= MAX_POLES:
        raise IdentificationError(f"number of poles must be 1..{MAX_POLES}, got {n_poles}")
    if not 0 <= n_zeros <= n_poles:
        raise IdentificationError(f"number of zeros must be 0..{n_poles} (the number of "
                                  f"poles), got {n_zeros}")
    return int(n_poles), int(n_zeros)


def _weights(coherence, n, weighting):
    if weighting not in WEIGHTINGS:
        raise IdentificationError(f"weighting must be one of {', '.join(WEIGHTINGS)}, "
                                  f"got {weighting!r}")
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


def _levy_sk(sn, H, rw, n, m, dc_gain, iterations):
    """Levy start then SK iterations; monic A in the normalised variable.

    Returns (a ascending with a[n] = 1, b ascending, iterations run).
    """
    P = _powers(sn, max(n, m))
    a_prev_abs = np.ones(sn.size)
    a = b = None
    done = 0
    for it in range(iterations + 1):
        scale = rw / a_prev_abs
        cols = [-H * P[:, i] for i in range(n)]
        if dc_gain is not None:
            cols[0] = cols[0] + dc_gain  # b_0 = g a_0
        first_b = 1 if dc_gain is not None else 0
        cols += [P[:, j] for j in range(first_b, m + 1)]
        M = np.column_stack(cols) * scale[:, None]
        rhs = H * P[:, n] * scale
        A_ri = np.vstack([M.real, M.imag])
        r_ri = np.concatenate([rhs.real, rhs.imag])
        col_norm = np.linalg.norm(A_ri, axis=0)
        col_norm[col_norm == 0] = 1.0
        theta = np.linalg.lstsq(A_ri / col_norm, r_ri, rcond=None)[0] / col_norm
        a_new = np.append(theta[:n], 1.0)
        b_new = theta[n:]
        if dc_gain is not None:
            b_new = np.concatenate([[dc_gain * a_new[0]], b_new])
        converged = a is not None and np.allclose(a_new, a, rtol=1e-10, atol=1e-13)
        a, b, done = a_new, b_new, it
        if converged:
            break
        a_prev_abs = np.maximum(np.abs(P[:, :n + 1] @ a), 1e-300)
    return a, b, done


def _numerator_for(sn, H, rw, a, m, dc_gain):
    """Best numerator (ascending, normalised) for a fixed denominator ``a`` (ascending)."""
    A = np.polyval(a[::-1], sn)
    P = _powers(sn, m)
    first_b = 1 if dc_gain is not None else 0
    M = P[:, first_b:] / A[:, None] * rw[:, None]
    rhs = H * rw
    if dc_gain is not None:
        rhs = rhs - dc_gain * a[0] / A * rw
    if M.shape[1] == 0:
        return np.array([dc_gain * a[0]])
    theta = np.linalg.lstsq(np.vstack([M.real, M.imag]),
                            np.concatenate([rhs.real, rhs.imag]), rcond=None)[0]
    return np.concatenate([[dc_gain * a[0]], theta]) if dc_gain is not None else theta


def _stable_factors(a):
    """Reflect unstable roots of ``a`` (ascending) and group them into Hurwitz factors.

    Returns (list of (c1, c0) for s^2 + c1 s + c0, c for s + c or None, reflected count).
    """
    roots = np.roots(a[::-1])
    scale = max(1e-6, float(np.max(np.abs(roots)))) if roots.size else 1.0
    reflected = int(np.sum(roots.real >= 0))
    floor = 1e-6 * scale
    roots = np.where(roots.real >= -floor, -np.maximum(np.abs(roots.real), floor) + 1j * roots.imag,
                     roots)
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
    import casadi as ca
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
        qr, qi = ca.exp(beta[i]) - W ** 2, ca.exp(alpha[i]) * W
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
        Nr = Nr + bj * cr * ca.DM(wn ** j)
        Ni = Ni + bj * ci * ca.DM(wn ** j)
    den2 = Dr ** 2 + Di ** 2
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
    opti.solver("ipopt", {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                          "ipopt.max_iter": 300, "ipopt.tol": 1e-10})
    try:
        sol = opti.solve()
        value, status = sol.value, sol.stats().get("return_status", "Solve_Succeeded")
    except RuntimeError:
        value, status = opti.debug.value, opti.debug.stats().get("return_status", "failed")
    q_out = [(math.exp(float(value(alpha[i]))), math.exp(float(value(beta[i]))))
             for i in range(nq)]
    lin_out = math.exp(float(value(gamma))) if lin is not None else None
    b_free = np.atleast_1d(np.asarray(value(bvar), dtype=float)).ravel() \
        if bvar is not None else np.zeros(0)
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


def fit_rational(f, H, n_poles: int, n_zeros: int = 0, band=(0.0, 40.0), coherence=None,
                 weighting: str = "coherence", dc_gain: float | None = None,
                 refine: bool = True, sk_iterations: int = _SK_ITERATIONS) -> RationalFit:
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
    lo, hi = _check_band(band, float(np.max(f)))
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
            f"{lo:g}-{hi:g} Hz; widen the band, lengthen the segment or lower the orders")
    fk, Hk, wk = f[mask], H[mask], w_all[mask]
    omega0 = 2 * np.pi * hi
    wn = 2 * np.pi * fk / omega0
    sn = 1j * wn
    rw = np.sqrt(wk) / np.abs(Hk)

    a, b, its = _levy_sk(sn, Hk, rw, n, m, dc_gain, int(sk_iterations))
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
        b_ref = np.concatenate([[dc_gain * a_ref[0]], b_free]) if dc_gain is not None \
            else b_free
        G_ref = np.polyval(b_ref[::-1], sn) / np.polyval(a_ref[::-1], sn)
        if np.all(np.isfinite(G_ref)) and _rel_error(G_ref, Hk, wk)[0] <= start_err:
            a_fin, b_fin = a_ref, b_ref
        else:
            status = f"{status}; start kept (refinement did not improve it)"
    # back to s in rad/s: s' = s/omega0, then make the denominator monic
    den = [_round_sig(a_fin[k] * omega0 ** (n - k)) for k in range(n, -1, -1)]
    num = [_round_sig(b_fin[k] * omega0 ** (n - k)) for k in range(m, -1, -1)]
    if num[0] == 0:
        raise IdentificationError("fitted numerator has a zero leading coefficient; "
                                  "lower the number of zeros")
    s = 2j * np.pi * fk
    G = np.polyval(num, s) / np.polyval(den, s)
    err, err_max = _rel_error(G, Hk, wk)
    return RationalFit(tuple(num), tuple(den), (lo, hi), n_points, err, err_max, start_err,
                       its, status, reflected)


# -- step 3: the whole pipeline ------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """An identified model with the measurement it was fitted to.

    Attributes
    ----------
    plant : Plant
        The identified model (name, source "identified from ...").
    frf : FRFEstimate
        The measured (or averaged) frequency response.
    fit : RationalFit
        Fit details (band, errors, solver status).
    n_poles, n_zeros : int
    dc_gain : float or None
        The imposed DC gain, if any.
    weighting : str
    """

    plant: Plant
    frf: FRFEstimate
    fit: RationalFit
    n_poles: int
    n_zeros: int
    dc_gain: float | None = None
    weighting: str = "coherence"

    @property
    def band(self):
        return self.fit.band

    @property
    def fit_error_percent(self) -> float:
        return self.fit.error_percent

    @property
    def coherence(self):
        return self.frf.coherence

    def model_response(self, f_hz=None):
        """The identified model's response at ``f_hz`` (default: the measurement's grid)."""
        return self.plant.freqresp(self.frf.f if f_hz is None else f_hz)

    def to_dict(self) -> dict:
        """JSON-ready summary (coefficients in descending powers of s)."""
        band_mask = (self.frf.f >= self.band[0]) & (self.frf.f <= self.band[1])
        poles = self.plant.poles()
        return {
            "name": self.plant.name, "source": self.plant.source, "label": self.frf.label,
            "records": list(self.frf.sources),
            "num": [float(c) for c in self.plant.num], "den": [float(c) for c in self.plant.den],
            "n_poles": self.n_poles, "n_zeros": self.n_zeros,
            "poles": [[float(p.real), float(p.imag)] for p in poles],
            "zeros": [[float(z.real), float(z.imag)] for z in self.plant.zeros()],
            "dc_gain": self.plant.dc_gain(), "dc_gain_fixed": self.dc_gain,
            "fit_error_percent": self.fit.error_percent,
            "max_error_percent": self.fit.max_error_percent,
            "start_error_percent": self.fit.start_error_percent,
            "band": [self.band[0], self.band[1]], "n_points": self.fit.n_points,
            "weighting": self.weighting, "sk_iterations": self.fit.sk_iterations,
            "solver_status": self.fit.solver_status,
            "reflected_poles": self.fit.reflected_poles,
            "fs": self.frf.fs, "segment": self.frf.nperseg, "overlap": self.frf.noverlap,
            "window": self.frf.window, "n_segments": self.frf.n_segments,
            "min_coherence_in_band": float(np.min(self.frf.coherence[band_mask
                                                                     & (self.frf.f > 0)])),
            "response": self.response_table(),
        }

    def response_table(self, f_hz=None) -> list:
        """Magnitude, phase (deg), time lag (ms) and coherence, measured and model, at grid
        frequencies nearest ``f_hz`` (default 1, 5, 10, 20, 30, 40 Hz scaled to the band)."""
        lo, hi = self.band
        if f_hz is None:
            f_hz = [x * hi / 40.0 for x in (1, 5, 10, 20, 30, 40)]
        f = self.frf.f
        rows, seen = [], set()
        # unwrap over the whole grid from the lowest frequency, then pick the band's points
        positive = np.flatnonzero(f > 0)
        H_phase = np.degrees(np.unwrap(np.angle(self.frf.H[positive])))
        G_pos = self.plant.freqresp(f[positive])
        G_phase = np.degrees(np.unwrap(np.angle(G_pos)))
        in_band = np.flatnonzero((f[positive] >= lo) & (f[positive] <= hi))
        valid = positive[in_band]
        H_phase, G_all, G_phase = H_phase[in_band], G_pos[in_band], G_phase[in_band]
        for target in f_hz:
            j = int(np.argmin(np.abs(f[valid] - target)))
            if j in seen:
                continue
            seen.add(j)
            k = valid[j]
            rows.append({"f_hz": float(f[k]), "magnitude": float(abs(self.frf.H[k])),
                         "phase_deg": float(H_phase[j]),
                         "time_lag_ms": float(-H_phase[j] / 360.0 / f[k] * 1e3),
                         "coherence": float(self.frf.coherence[k]),
                         "model_magnitude": float(abs(G_all[j])),
                         "model_phase_deg": float(G_phase[j]),
                         "model_time_lag_ms": float(-G_phase[j] / 360.0 / f[k] * 1e3)})
        return rows

    def summary(self) -> str:
        """A few lines for the terminal, with a short magnitude/phase/time-lag table."""
        d = self.to_dict()
        poles = ", ".join(_complex_str(complex(*p)) for p in d["poles"])
        lines = [f"{self.plant.name}: G(s) = {_poly_text(d['num'])} / ({_poly_text(d['den'])})",
                 f"  from {', '.join(d['records'])}",
                 f"  poles (rad/s): {poles}",
                 f"  DC gain {d['dc_gain']:.6g}{' (fixed)' if self.dc_gain is not None else ''}",
                 f"  fit error {d['fit_error_percent']:.3f} % RMS, {d['max_error_percent']:.3f} % "
                 f"max over {d['band'][0]:g}-{d['band'][1]:g} Hz ({d['n_points']} points; "
                 f"start {d['start_error_percent']:.3f} %; {d['solver_status']})",
                 f"  H1 estimate: fs {d['fs']:g} Hz, {d['window']} window, segment "
                 f"{d['segment']}, {d['n_segments']} segments, min coherence in band "
                 f"{d['min_coherence_in_band']:.4f}",
                 "      f Hz   |H|  phase deg  lag ms  coher | model |G|  phase deg  lag ms"]
        for r in d["response"]:
            lines.append(f"  {r['f_hz']:8.3f} {r['magnitude']:6.3f} {r['phase_deg']:9.2f} "
                         f"{r['time_lag_ms']:7.3f} {r['coherence']:6.4f} | "
                         f"{r['model_magnitude']:9.3f} {r['model_phase_deg']:10.2f} "
                         f"{r['model_time_lag_ms']:7.3f}")
        return "\n".join(lines)


def _complex_str(p: complex) -> str:
    if abs(p.imag) <= 1e-12 * max(1.0, abs(p)):
        return f"{p.real:.6g}"
    return f"{p.real:.6g}{'+' if p.imag >= 0 else '-'}{abs(p.imag):.6g}j"


def _poly_text(coeffs) -> str:
    n = len(coeffs) - 1
    terms = []
    for i, c in enumerate(coeffs):
        p = n - i
        terms.append(f"{c:.10g}" + ("" if p == 0 else " s" if p == 1 else f" s^{p}"))
    return " + ".join(terms).replace("+ -", "- ")


def identify_frf(frf: FRFEstimate, n_poles: int, n_zeros: int = 0, band=(0.0, 40.0),
                 weighting: str = "coherence", dc_gain: float | None = None,
                 name: str | None = None, refine: bool = True) -> IdentificationResult:
    """Fit a model to a measured frequency response; see :func:`fit_rational`."""
    band = _check_band(band, frf.fs / 2, "the Nyquist frequency")
    fit = fit_rational(frf.f, frf.H, n_poles, n_zeros, band, frf.coherence, weighting,
                       dc_gain, refine)
    what = ", ".join(frf.sources) if len(frf.sources) == 1 else \
        "the average of " + ", ".join(frf.sources)
    source = (f"identified from {what} ({n_poles} poles, {n_zeros} zeros, "
              f"{fit.band[0]:g}-{fit.band[1]:g} Hz, fit error {fit.error_percent:.3g} %)")
    plant = Plant.from_coeffs(fit.num, fit.den, name=name or frf.label, source=source)
    _warn_about(frf, fit)
    return IdentificationResult(plant, frf, fit, int(n_poles), int(n_zeros), dc_gain, weighting)


_SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Search_Direction_Becomes_Too_Small")


def _warn_about(frf: FRFEstimate, fit: RationalFit) -> None:
    """Warn (FFGenWarning; the CLI prints one line) about a fit worth a second look."""
    lo, hi = fit.band
    sel = np.flatnonzero((frf.f > 0) & (frf.f >= lo) & (frf.f <= hi))
    worst = sel[np.argmin(frf.coherence[sel])]
    if frf.coherence[worst] < LOW_COHERENCE:
        warnings.warn(f"{frf.label}: coherence falls to {frf.coherence[worst]:.2f} at "
                      f"{frf.f[worst]:g} Hz inside the band {lo:g}-{hi:g} Hz; is the record "
                      "excited there?", FFGenWarning, stacklevel=3)
    if fit.solver_status.split(";")[0] not in _SOLVED + ("not refined",):
        warnings.warn(f"{frf.label}: the nonlinear refinement ended with "
                      f"{fit.solver_status}", FFGenWarning, stacklevel=3)


def identify(records, n_poles: int, n_zeros: int = 0, band=(0.0, 40.0),
             segment: int | None = None, window: str = "hann", overlap: float = 0.5,
             weighting: str = "coherence", dc_gain: float | None = None,
             average: bool = False, name: str | None = None, refine: bool = True):
    """Identify models from one or more records.

    Parameters
    ----------
    records : Record or sequence of Record
    n_poles, n_zeros, band, weighting, dc_gain, refine
        See :func:`fit_rational`.
    segment, window, overlap
        See :func:`estimate_frf`; all records use the same settings. With several records
        and no explicit segment, the default of the shortest record is used.
    average : bool
        Also average the records' frequency responses (complex mean) and fit one general
        model to it (the avgA of the paper, Eq. 40).
    name : str, optional
        Name of the averaged model (default "avg"), or of the model of a single record
        (default its label).

    Returns
    -------
    list of IdentificationResult
        One per record, in order, followed by the averaged model when ``average`` is set.
    """
    if isinstance(records, Record):
        records = [records]
    records = list(records)
    if not records:
        raise IdentificationError("no records given")
    if any(not isinstance(r, Record) for r in records):
        raise IdentificationError("identify needs Record objects (see ffgen.files.records)")
    if average and len(records) < 2:
        raise IdentificationError("averaging needs at least two records")
    if len({r.fs for r in records}) > 1:
        raise IdentificationError("records have different sampling rates")
    if segment is None:
        segment = default_segment(records[0].fs, min(r.n_samples for r in records))
    frfs = [estimate_frf(r, segment, window, overlap) for r in records]
    single_name = name if (name and len(records) == 1) else None
    results = [identify_frf(frf, n_poles, n_zeros, band, weighting, dc_gain, single_name,
                            refine) for frf in frfs]
    if average:
        avg = average_frfs(frfs, label=name or "avg")
        results.append(identify_frf(avg, n_poles, n_zeros, band, weighting, dc_gain,
                                    name or "avg", refine))
    return results


# -- plot ----------------------------------------------------------------------------------
def plot_identification(results, path=None, f_max: float | None = None):
    """Fig. 8 style figure: magnitude, phase, time lag and coherence, measured (solid) and
    identified model (dashed black) for each result.

    Parameters
    ----------
    results : IdentificationResult or sequence of them
    path : str or Path, optional
        PNG file to write (atomically); when None the PNG bytes are returned.
    f_max : float, optional
        Upper frequency of the plot (default 1.25 times the largest band edge, at most
        Nyquist).

    Returns
    -------
    bytes or None
    """
    import io

    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    if isinstance(results, IdentificationResult):
        results = [results]
    results = list(results)
    if not results:
        raise IdentificationError("nothing to plot")
    if f_max is None:
        f_max = min(max(r.band[1] for r in results) * 1.25, min(r.frf.fs for r in results) / 2)
    fig = Figure(figsize=(7.0, 8.5))
    axes = fig.subplots(4, 1, sharex=True)
    for r in results:
        sel = (r.frf.f > 0) & (r.frf.f <= f_max)
        f = r.frf.f[sel]
        Gm = r.plant.freqresp(f)
        H = r.frf.H[sel]
        line, = axes[0].plot(f, np.abs(H), lw=1.2, label=f"{r.frf.label} measured")
        axes[0].plot(f, np.abs(Gm), "k--", lw=1.0)
        axes[1].plot(f, np.degrees(np.unwrap(np.angle(H))), lw=1.2, color=line.get_color())
        axes[1].plot(f, np.degrees(np.unwrap(np.angle(Gm))), "k--", lw=1.0)
        axes[2].plot(f, 1e3 * _time_lag(f, H), lw=1.2, color=line.get_color())
        axes[2].plot(f, 1e3 * _time_lag(f, Gm), "k--", lw=1.0)
        axes[3].plot(f, r.frf.coherence[sel], lw=1.2, color=line.get_color())
    axes[0].plot([], [], "k--", lw=1.0, label="identified models")
    axes[0].set_ylabel("magnitude")
    axes[1].set_ylabel("phase (deg)")
    axes[2].set_ylabel("time lag (ms)")
    axes[3].set_ylabel("coherence")
    axes[3].set_ylim(0, 1.05)
    axes[3].set_xlabel("frequency (Hz)")
    axes[3].set_xlim(0, f_max)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        for r in results[:1]:
            ax.axvspan(r.band[0], r.band[1], color="0.9", zorder=0)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle("Measured displacement transfer functions and identified models")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, metadata={"Software": None})
    data = buf.getvalue()
    if path is None:
        return data
    write_atomic(path, data)
    return None


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomic(path, data) -> None:
    """Write bytes or text to ``path`` through a temporary file in the same folder."""
    path = Path(path)
    if not path.parent.is_dir():
        raise IdentificationError(f"folder {str(path.parent)!r} does not exist")
    payload = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except OSError as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise IdentificationError(f"cannot write {str(path)!r}: {exc.strerror}") from None
