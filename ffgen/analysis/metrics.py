"""Tracking metrics: desired displacement r_i against measured displacement y_i at fs.

Definitions (e_i = y_i - r_i)
-----------------------------
``rms_error_percent``
    Eq. 41 of the paper: 100 sqrt(sum e_i^2 / sum r_i^2).
``peak_error_percent``
    100 max|e_i| / max|r_i| (the same quantity as J3, under the paper's style of name).
``J1_ms``
    RTHS benchmark (Silva, Dyke et al. 2020), evaluation code ``F4_evaluation.m``: the lag k
    (samples) that maximises the correlation coefficient ``corr(y[k:], r[:N-k])``, as a
    delay k/fs in ms. The benchmark searches k = 0..49; here k runs over
    ``-max_lag..max_lag`` (default 0.1 s) so that a lead (overcompensation) shows as a negative
    delay. ``J1_interp_ms`` refines the peak by a parabola through the three best lags.
``J2_percent``
    Same source: 100 std(e) / std(r) (standard deviations, i.e. means removed; this differs
    from Eq. 41, which does not remove means).
``J3_percent``
    Same source: 100 max|e| / max|r|.
``TI``
    Tracking indicator of Mercan and Ricles (2007), from the synchronized subspace plot
    (desired on the horizontal axis, measured on the vertical)::

        A_i  = A_{i-1}  + (r_i + r_{i-1}) (y_i - y_{i-1}) / 2
        TA_i = TA_{i-1} + (y_i + y_{i-1}) (r_i - r_{i-1}) / 2
        TI_i = (A_i - TA_i) / 2

    i.e. the signed area enclosed by the plot, in m^2: it grows when the measurement lags
    (a sine lagging by phi adds pi X^2 sin(phi) per cycle) and falls when it leads. The value
    reported is TI at the last sample. (Definition as recalled from Mercan & Ricles,
    Earthquake Engng Struct. Dyn. 36, 2007; the sign convention is tested on sines.)
``fei_*``
    Frequency evaluation index of Guo et al. (2014), as in the benchmark's
    ``Freq_Resp_Tong.m``: over the one-sided FFT bins f_j of r (X_d) and y (X_m),
    FEI = sum_j (X_m/X_d)(f_j) |X_d(f_j)|^l / sum_j |X_d(f_j)|^l (computed as
    sum X_m conj(X_d) |X_d|^(l-2), which is the same and needs no division), amplitude |FEI|,
    phase arg FEI (atan2, not atan), equivalent frequency f_eq = sum f_j |X_d|^l / sum
    |X_d|^l and equivalent delay -arg(FEI) / (2 pi f_eq); l = 2 unless given. The bins are
    those of numpy's rfft (DC to Nyquist) without the one-sided doubling, which only changes
    the relative weight of the DC and Nyquist bins.

All functions take array_likes of equal length and raise :class:`EvaluationError` on bad
input: different lengths, NaN or infinity, a displacement beyond :data:`MAX_METRIC_M` or a
desired signal below :data:`MIN_METRIC_M` (their squares would overflow or underflow). Memory
beyond the two signals is bounded: every sum, and J1's FFT correlations, go block by block
(:data:`BLOCK` samples); the FEI holds the two spectra.
"""

from __future__ import annotations

import math

import numpy as np

from ffgen.errors import EvaluationError

__all__ = [
    "rms_error_percent",
    "peak_error_percent",
    "j1_delay",
    "j2_percent",
    "j3_percent",
    "tracking_indicator",
    "fei",
    "tracking_metrics",
    "MAX_METRIC_M",
    "MIN_METRIC_M",
    "BLOCK",
    "convergence_time",
    "CONVERGENCE_WINDOW_S",
    "CONVERGENCE_MARGIN",
]

#: Largest displacement (m) the metrics take: sums of squares of larger values overflow.
MAX_METRIC_M = 1e150
#: Smallest peak (m) of a desired signal the metrics take: squares of smaller values underflow.
MIN_METRIC_M = 1e-150
#: Samples per block of the blockwise sums (and of J1's FFT correlations).
BLOCK = 1 << 16


def _pair(desired, measured):
    r = np.asarray(desired, dtype=float).ravel()
    y = np.asarray(measured, dtype=float).ravel()
    if r.shape != y.shape:
        raise EvaluationError(f"desired and measured differ in length ({r.size} and {y.size})")
    if r.size < 2:
        raise EvaluationError("metrics need at least two samples")
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(y))):
        raise EvaluationError("desired or measured contains NaN or infinite values")
    peak_r = max(float(r.max()), -float(r.min()))
    peak = max(peak_r, float(y.max()), -float(y.min()))
    if peak > MAX_METRIC_M:
        raise EvaluationError(
            f"desired or measured displacement reaches {peak:.3g} m; the "
            f"metrics square displacements, which overflows beyond "
            f"{MAX_METRIC_M:g} m (metres expected)"
        )
    if 0 < peak_r < MIN_METRIC_M:
        raise EvaluationError(
            f"the desired displacement peaks at only {peak_r:.3g} m; the "
            f"metrics square displacements, which underflows below "
            f"{MIN_METRIC_M:g} m (metres expected)"
        )
    return r, y


def _nonzero(value, what):
    if not value > 0:
        raise EvaluationError(f"{what} of the desired signal is zero; the metric is undefined")
    return value


def _blockwise(reduce, fn, *arrays):
    """``reduce`` (math.fsum or max) of ``fn`` over blocks of the arrays: the temporaries of
    ``fn`` hold one block, never a copy of a whole signal."""
    n = arrays[0].size
    return reduce(float(fn(*(x[a : a + BLOCK] for x in arrays))) for a in range(0, n, BLOCK))


def _sum_sq(x, center=0.0) -> float:
    return _blockwise(math.fsum, lambda xb: np.sum((xb - center) ** 2), x)


def _error_sum_sq(r, y, center=0.0) -> float:
    return _blockwise(math.fsum, lambda rb, yb: np.sum((yb - rb - center) ** 2), r, y)


def _error_peak(r, y) -> float:
    return _blockwise(max, lambda rb, yb: np.max(np.abs(yb - rb)), r, y)


def _std(x) -> float:
    mean = _blockwise(math.fsum, np.sum, x) / x.size
    return math.sqrt(_sum_sq(x, mean) / x.size)


def _error_std(r, y) -> float:
    mean = _blockwise(math.fsum, lambda rb, yb: np.sum(yb - rb), r, y) / r.size
    return math.sqrt(_error_sum_sq(r, y, mean) / r.size)


def rms_error_percent(desired, measured) -> float:
    """Eq. 41: 100 sqrt(sum (r - y)^2 / sum r^2).

    Parameters
    ----------
    desired, measured : array_like
        Reference r and measured displacement y, sample by sample.

    >>> round(rms_error_percent([1.0, -1.0], [0.9, -0.9]), 12)
    10.0
    """
    r, y = _pair(desired, measured)
    return 100.0 * math.sqrt(_error_sum_sq(r, y) / _nonzero(_sum_sq(r), "energy"))


def peak_error_percent(desired, measured) -> float:
    """100 max|y - r| / max|r|.

    Parameters
    ----------
    desired, measured : array_like
        Reference r and measured displacement y, sample by sample.
    """
    r, y = _pair(desired, measured)
    peak = max(float(r.max()), -float(r.min()))
    return 100.0 * _error_peak(r, y) / _nonzero(peak, "peak")


def j2_percent(desired, measured) -> float:
    """RTHS benchmark J2: 100 std(y - r) / std(r).

    Parameters
    ----------
    desired, measured : array_like
        Reference r and measured displacement y, sample by sample.
    """
    r, y = _pair(desired, measured)
    return 100.0 * _error_std(r, y) / _nonzero(_std(r), "standard deviation")


def j3_percent(desired, measured) -> float:
    """RTHS benchmark J3: 100 max|y - r| / max|r|.

    Parameters
    ----------
    desired, measured : array_like
        Reference r and measured displacement y, sample by sample.
    """
    return peak_error_percent(desired, measured)


def j1_delay(desired, measured, fs: float, max_lag_s: float = 0.1) -> dict:
    """RTHS benchmark J1: delay (ms) maximising the correlation coefficient.

    Returns ``{"J1_ms": integer-lag delay, "J1_interp_ms": parabolic refinement,
    "correlation": the best coefficient}``. Positive: the measurement lags.

    Parameters
    ----------
    desired, measured : array_like
        Reference and measured displacement, sample by sample.
    fs : float
        Sampling rate in Hz.
    max_lag_s : float
        Largest delay searched, in seconds.

    >>> import numpy as np
    >>> x = np.sin(np.linspace(0.0, 20.0, 2000)) ** 3
    >>> y = np.concatenate([np.zeros(3), x[:-3]])   # x delayed by 3 samples
    >>> j1_delay(x, y, 1000.0)["J1_ms"]
    3.0
    """
    r, y = _pair(desired, measured)
    n = r.size
    max_lag = max(1, min(int(round(max_lag_s * fs)), n // 2))
    lags = np.arange(-max_lag, max_lag + 1)
    sxy = _lagged_products(y, r, max_lag)  # sum_i y[i + k] r[i] over the overlap
    head_y, tail_y, total_y = _edge_sums(y, max_lag, 1)
    head_r, tail_r, total_r = _edge_sums(r, max_lag, 1)
    head_y2, tail_y2, total_y2 = _edge_sums(y, max_lag, 2)
    head_r2, tail_r2, total_r2 = _edge_sums(r, max_lag, 2)
    m = n - np.abs(lags)
    kp = np.maximum(lags, 0)  # k >= 0: y[k:] against r[:n-k]
    kn = np.maximum(-lags, 0)  # k < 0:  y[:n+k] against r[-k:]
    sy, sy2 = total_y - tail_y[kn] - head_y[kp], total_y2 - tail_y2[kn] - head_y2[kp]
    sr, sr2 = total_r - tail_r[kp] - head_r[kn], total_r2 - tail_r2[kp] - head_r2[kn]
    cov = sxy - sy * sr / m
    var = np.maximum(sy2 - sy * sy / m, 0.0) * np.maximum(sr2 - sr * sr / m, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.where(var > 0, cov / np.sqrt(var), -np.inf)
    if not np.any(np.isfinite(rho)):
        raise EvaluationError("J1 is undefined: a signal is constant")
    best = int(np.argmax(rho))
    k = float(lags[best])
    fine = k
    if 0 < best < len(lags) - 1 and np.all(np.isfinite(rho[best - 1 : best + 2])):
        lo, mid, hi = rho[best - 1], rho[best], rho[best + 1]
        curvature = lo - 2 * mid + hi
        if curvature < 0:
            fine = k + 0.5 * (lo - hi) / curvature
    return {
        "J1_ms": 1000.0 * k / fs,
        "J1_interp_ms": float(1000.0 * fine / fs),
        "correlation": float(rho[best]),
    }


def _lagged_products(y, r, max_lag):
    """``out[L + k] = sum_i y[i + k] r[i]`` (i and i + k in range) for k = -L..L, by FFT
    correlations of blocks of r against y around them: O(n log block) time, O(block) memory."""
    n, lag = r.size, max_lag
    block = max(BLOCK, 4 * lag)
    size = 1 << int(block + 2 * lag - 1).bit_length()
    out = np.zeros(2 * lag + 1)
    ext = np.zeros(block + 2 * lag)
    for a in range(0, n, block):
        rb = r[a : a + block]
        lo, hi = a - lag, a + rb.size + lag  # y[lo:hi], zero outside 0..n
        ext[:] = 0.0
        ext[max(0, -lo) : max(0, -lo) + min(hi, n) - max(lo, 0)] = y[max(lo, 0) : min(hi, n)]
        full = np.fft.irfft(np.fft.rfft(ext, size) * np.conj(np.fft.rfft(rb, size)), size)
        out += full[: 2 * lag + 1]  # full[L + k] = sum_i y[a+i+k] r[a+i]
    return out


def _edge_sums(x, lag, power):
    """Sums of x**power over x[:j] (head) and x[n-j:] (tail) for j = 0..lag, and in all."""
    head = np.concatenate([[0.0], np.cumsum(x[:lag] ** power)])
    tail = np.concatenate([[0.0], np.cumsum(x[::-1][:lag] ** power)])
    total = math.fsum(float(np.sum(x[a : a + BLOCK] ** power)) for a in range(0, x.size, BLOCK))
    return head, tail, total


def tracking_indicator(desired, measured, history: bool = False):
    """Mercan-Ricles tracking indicator TI (m^2) at the last sample, or its whole history.

    Parameters
    ----------
    desired, measured : array_like
        Reference and measured displacement (m), sample by sample.
    history : bool
        Return TI at every sample instead of the last.

    >>> import numpy as np
    >>> t = np.linspace(0, 1, 100001)
    >>> ti = tracking_indicator(np.sin(2*np.pi*t), np.sin(2*np.pi*t - 0.1))
    >>> round(float(ti / (np.pi * np.sin(0.1))), 6)
    1.0
    """
    r, y = _pair(desired, measured)
    if not history:  # the last value only: a blockwise sum, blocks overlapping by one sample
        return 0.5 * math.fsum(
            float(_ti_steps(r[a : a + BLOCK + 1], y[a : a + BLOCK + 1]).sum())
            for a in range(0, r.size - 1, BLOCK)
        )
    return 0.5 * np.concatenate([[0.0], np.cumsum(_ti_steps(r, y))])


def _ti_steps(r, y):
    """(A_i - A_{i-1}) - (TA_i - TA_{i-1}) for each step of r, y."""
    return 0.5 * (r[1:] + r[:-1]) * np.diff(y) - 0.5 * (y[1:] + y[:-1]) * np.diff(r)


def fei(desired, measured, fs: float, l: float = 2.0) -> dict:  # noqa: E741 - the paper's l
    """Frequency evaluation index (Guo et al. 2014): amplitude, phase, f_eq, delay.

    Returns ``{"amplitude", "phase_rad", "f_eq_hz", "delay_ms"}``.

    Parameters
    ----------
    desired, measured : array_like
        Reference and measured displacement, sample by sample.
    fs : float
        Sampling rate in Hz.
    l : float
        The index's exponent l.
    """
    r, y = _pair(desired, measured)
    if not (isinstance(l, (int, float)) and math.isfinite(l) and l > 0):
        raise EvaluationError(f"FEI exponent l must be positive, got {l!r}")
    xd = np.fft.rfft(r)
    xm = np.fft.rfft(y)
    # everything relative to the largest bin M of X_d: the index is the same, and neither
    # |X_d|^l nor X_m conj(X_d) can overflow
    weight = np.abs(xd)
    top = _nonzero(float(weight.max()), "spectrum")
    weight /= top
    mag = weight.copy() if l != 2.0 else None  # |X_d| / M, for the weights' l - 2 power
    weight **= l
    total = float(np.sum(weight))  # >= 1: the largest bin counts 1
    # sum f_j w_j with f_j = j fs / n, without an array of frequencies
    f_eq = (
        math.fsum(
            float(np.sum(np.arange(a, min(a + BLOCK, weight.size)) * weight[a : a + BLOCK]))
            for a in range(0, weight.size, BLOCK)
        )
        * fs
        / r.size
        / total
    )
    xd /= top
    xm /= top
    np.conjugate(xd, out=xd)
    xd *= xm  # X_m conj(X_d) / M^2, in place
    del xm
    if l != 2.0:
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            xd *= np.where(mag > 0, mag ** (l - 2.0), 0.0)
    index = complex(np.sum(xd)) / total
    if not (math.isfinite(index.real) and math.isfinite(index.imag)):
        raise EvaluationError(
            f"the FEI with l = {l:g} is undefined for this record (its "
            "weights overflow on nearly empty frequency bins); use l >= 1"
        )
    phase = float(np.angle(index))
    delay = -phase / (2 * math.pi * f_eq) if f_eq > 0 else math.nan
    return {
        "amplitude": float(abs(index)),
        "phase_rad": phase,
        "f_eq_hz": f_eq,
        "delay_ms": 1000.0 * delay,
    }


def tracking_metrics(
    desired, measured, fs: float, *, fei_exponent: float = 2.0, max_lag_s: float = 0.1
) -> dict:
    """Every metric above in one dict (keys as in ``ffgen track --format json``).

    Parameters
    ----------
    desired, measured : array_like
        Reference and measured displacement, sample by sample.
    fs : float
        Sampling rate in Hz.
    fei_exponent : float
        The exponent l of :func:`fei`.
    max_lag_s : float
        Largest delay :func:`j1_delay` searches, in seconds.
    """
    r, y = _pair(desired, measured)
    j1 = j1_delay(r, y, fs, max_lag_s)
    index = fei(r, y, fs, fei_exponent)
    return {
        "rms_error_percent": rms_error_percent(r, y),
        "peak_error_percent": peak_error_percent(r, y),
        "J1_ms": j1["J1_ms"],
        "J1_interp_ms": j1["J1_interp_ms"],
        "J1_correlation": j1["correlation"],
        "J2_percent": j2_percent(r, y),
        "J3_percent": j3_percent(r, y),
        "TI_m2": tracking_indicator(r, y),
        "fei_amplitude": index["amplitude"],
        "fei_phase_deg": math.degrees(index["phase_rad"]),
        "fei_f_eq_hz": index["f_eq_hz"],
        "fei_delay_ms": index["delay_ms"],
        "fei_exponent": float(fei_exponent),
        "rms_error_m": math.sqrt(_error_sum_sq(r, y) / r.size),
        "peak_error_m": _error_peak(r, y),
        "desired_rms_m": math.sqrt(_sum_sq(r) / r.size),
        "samples": int(r.size),
        "duration_s": r.size / fs,
    }


CONVERGENCE_WINDOW_S = 0.25  # s: the running error's window
CONVERGENCE_MARGIN = 1.1  # converged: at most this many times the final level


def convergence_time(error, desired, fs: float, window_s: float = CONVERGENCE_WINDOW_S):
    """(t_c, final): the first time after which the running error of Eq. 41 over
    ``window_s`` (100 rms(e) / rms(x) of the window ending at t) stays at or below
    ``CONVERGENCE_MARGIN`` x its final level, the largest running value over the last quarter
    of the run (the top of the band it settles in: the windowed error of a BLWN track varies
    with the reference's content even at fixed theta). Normalized by the desired signal of
    the same window, so a loud stretch of the reference is not taken for a slow convergence.
    t_c = 0 when the first full window already meets it; (None, None) without a full
    window.

    Parameters
    ----------
    error : array_like
        Tracking error e, sample by sample.
    desired : array_like
        The desired signal x of the same samples.
    fs : float
        Sampling rate in Hz.
    window_s : float
        Length of the running window in seconds.
    """
    e, x = np.asarray(error, float), np.asarray(desired, float)
    w = max(1, int(round(window_s * fs)))
    if e.size < w:
        return None, None
    ce = np.concatenate([[0.0], np.cumsum(e * e)])
    cx = np.concatenate([[0.0], np.cumsum(x * x)])
    running = 100.0 * np.sqrt((ce[w:] - ce[:-w]) / np.maximum(cx[w:] - cx[:-w], 1e-300))
    final = float(np.max(running[-max(1, running.size // 4) :]))
    above = np.nonzero(running > CONVERGENCE_MARGIN * final)[0]
    t_c = 0.0 if above.size == 0 else (above[-1] + w) / fs  # end of the last window above
    return t_c, final
